#include "skelcap/synth/png_writer.h"

#include <png.h>

#include <algorithm>
#include <csetjmp>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

void AppendBytes(png_structp png, png_bytep data, png_size_t size) {
  auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + size);
}
void NoFlush(png_structp) {}

// The libpng calls. libpng reports errors by longjmp: this function holds
// nothing with a destructor, so the jump back is safe; returns false on an error.
bool WithLibpng(const cv::Mat& image, int bit_depth, int filter, int compression, int strategy,
                uint8_t* packed, std::vector<uint8_t>* bytes) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  const bool colour = image.channels() == 3;
  png_set_write_fn(png, bytes, AppendBytes, NoFlush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols),
               static_cast<png_uint_32>(image.rows), bit_depth,
               colour ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  static constexpr int kFilterFlags[5] = {PNG_FILTER_NONE, PNG_FILTER_SUB, PNG_FILTER_UP,
                                          PNG_FILTER_AVG, PNG_FILTER_PAETH};
  png_set_filter(png, PNG_FILTER_TYPE_BASE, kFilterFlags[filter]);
  png_set_compression_level(png, compression);
  png_set_compression_strategy(png, strategy);
  png_write_info(png, info);
  if (colour) png_set_bgr(png);
  const size_t packed_bytes = (static_cast<size_t>(image.cols) + 7) / 8;
  for (int r = 0; r < image.rows; ++r) {
    const uint8_t* row = image.ptr<uint8_t>(r);
    if (bit_depth == 1) {
      std::fill(packed, packed + packed_bytes, uint8_t{0});
      for (int c = 0; c < image.cols; ++c)
        if (row[c] != 0) packed[c >> 3] |= static_cast<uint8_t>(0x80u >> (c & 7));
      png_write_row(png, packed);
    } else {
      png_write_row(png, const_cast<png_bytep>(row));
    }
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

bool IsBinary(const cv::Mat& grey) {
  for (int r = 0; r < grey.rows; ++r) {
    const uint8_t* p = grey.ptr<uint8_t>(r);
    for (int c = 0; c < grey.cols; ++c)
      if (p[c] != 0 && p[c] != 255) return false;
  }
  return true;
}

}  // namespace

void PngOptions::Check() const {
  SKELCAP_REQUIRE(compression >= 0 && compression <= 9,
                  "png: compression = " << compression << " outside [0, 9]");
  SKELCAP_REQUIRE(strategy >= -1 && strategy <= 4,
                  "png: strategy = " << strategy << " outside [-1, 4]");
  SKELCAP_REQUIRE(filter >= -1 && filter <= 4, "png: filter = " << filter << " outside [-1, 4]");
  SKELCAP_REQUIRE(grey_bit_depth == 0 || grey_bit_depth == 1 || grey_bit_depth == 8,
                  "png: grey_bit_depth = " << grey_bit_depth << " is not 0 (auto), 1 or 8");
}

void EncodePng(const cv::Mat& image, const PngOptions& options, std::vector<uint8_t>* bytes) {
  options.Check();
  SKELCAP_REQUIRE(image.type() == CV_8UC1 || image.type() == CV_8UC3,
                  "png: only 8-bit grey or BGR images are written (type " << image.type() << ")");
  SKELCAP_REQUIRE(!image.empty(), "png: empty image");
  const bool colour = image.channels() == 3;
  int bit_depth = 8;
  if (!colour && options.grey_bit_depth != 8) {
    const bool binary = IsBinary(image);
    SKELCAP_REQUIRE(binary || options.grey_bit_depth == 0,
                    "png: grey_bit_depth = 1 needs a binary image (only 0 and 255)");
    if (binary) bit_depth = 1;
  }
  // Packed 1-bit rows, most significant bit first (255 -> 1).
  std::vector<uint8_t> packed(bit_depth == 1 ? (static_cast<size_t>(image.cols) + 7) / 8 : 0);
  bytes->clear();
  bytes->reserve(image.total() * image.elemSize() / 2 + 1024);
  const int filter = options.filter >= 0 ? options.filter : (colour ? 1 : 0);
  const int strategy = options.strategy >= 0 ? options.strategy : (colour ? 2 : 3);
  if (!WithLibpng(image, bit_depth, filter, options.compression, strategy, packed.data(), bytes))
    SKELCAP_THROW("png: libpng failed to encode a " << image.cols << "x" << image.rows << " image");
}

}  // namespace skelcap
