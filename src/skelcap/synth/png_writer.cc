#include "skelcap/synth/png_writer.h"

#include <png.h>

#include <csetjmp>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

void AppendBytes(png_structp png, png_bytep data, png_size_t size) {
  auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + size);
}
void NoFlush(png_structp) {}

}  // namespace

void PngOptions::Check() const {
  SKELCAP_REQUIRE(compression >= 0 && compression <= 9,
                  "png: compression = " << compression << " outside [0, 9]");
  SKELCAP_REQUIRE(strategy >= -1 && strategy <= 4,
                  "png: strategy = " << strategy << " outside [-1, 4]");
  SKELCAP_REQUIRE(filter >= -1 && filter <= 4, "png: filter = " << filter << " outside [-1, 4]");
}

void EncodePng(const cv::Mat& image, const PngOptions& options, std::vector<uint8_t>* bytes) {
  options.Check();
  SKELCAP_REQUIRE(image.type() == CV_8UC1 || image.type() == CV_8UC3,
                  "png: only 8-bit grey or BGR images are written (type " << image.type() << ")");
  SKELCAP_REQUIRE(!image.empty(), "png: empty image");
  bytes->clear();
  bytes->reserve(image.total() * image.elemSize() / 2 + 1024);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  SKELCAP_CHECK(png != nullptr);
  png_infop info = png_create_info_struct(png);
  SKELCAP_CHECK(info != nullptr);
  // libpng reports errors by longjmp; nothing with a destructor lives
  // between here and the end of the encoding.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    SKELCAP_THROW("png: libpng failed to encode a " << image.cols << "x" << image.rows << " image");
  }
  png_set_write_fn(png, bytes, AppendBytes, NoFlush);
  const bool colour = image.channels() == 3;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols),
               static_cast<png_uint_32>(image.rows), 8,
               colour ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  static constexpr int kFilterFlags[5] = {PNG_FILTER_NONE, PNG_FILTER_SUB, PNG_FILTER_UP,
                                          PNG_FILTER_AVG, PNG_FILTER_PAETH};
  const int filter = options.filter >= 0 ? options.filter : (colour ? 1 : 0);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, kFilterFlags[filter]);
  png_set_compression_level(png, options.compression);
  png_set_compression_strategy(png, options.strategy >= 0 ? options.strategy : (colour ? 2 : 3));
  png_write_info(png, info);
  if (colour) png_set_bgr(png);
  for (int r = 0; r < image.rows; ++r) {
    png_write_row(png, const_cast<png_bytep>(image.ptr<uint8_t>(r)));
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
}

}  // namespace skelcap
