#include "skelcap/io/mask_file.h"

#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <csetjmp>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace skelcap {
namespace {

namespace fs = std::filesystem;

fs::path TmpFile(const std::string& name) {
  const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / ("mask_file_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir / name;
}

// A grey test image: a blob of 255 with ragged edges, noise of all grey
// values (127 and 128 among them) in one band, an odd width so that the
// last packed byte of a 1-bit row is partial.
cv::Mat TestImage(int width = 101, int height = 37) {
  cv::Mat m(height, width, CV_8U, cv::Scalar(0));
  cv::ellipse(m, cv::Point(width / 2, height / 2), cv::Size(width / 3, height / 3), 20, 0, 360,
              cv::Scalar(255), -1);
  std::mt19937 rng(7);
  for (int c = 0; c < width; ++c) m.at<uint8_t>(2, c) = static_cast<uint8_t>(rng() & 0xFF);
  m.at<uint8_t>(3, 0) = 127;
  m.at<uint8_t>(3, 1) = 128;
  m.at<uint8_t>(height - 1, width - 1) = 255;
  return m;
}

cv::Mat Binary(const cv::Mat& grey) {
  cv::Mat b;
  cv::threshold(grey, b, 127, 255, cv::THRESH_BINARY);
  return b;
}

// The reference: what Capture::Mask did before ReadBinaryMask.
cv::Mat Reference(const fs::path& file) {
  const cv::Mat m = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (m.empty()) return m;
  return Binary(m);
}

bool Equal(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

// Writes `image` (8-bit grey, binary when bit_depth is 1) with libpng and the
// given row filter (0-4), colour type, interlace and tRNS.
struct PngSpec {
  int bit_depth = 8;
  int filter = 0;
  bool interlaced = false;
  bool trns = false;
  int colour_type = PNG_COLOR_TYPE_GRAY;
};

bool WriteRows(png_structp png, png_infop info, const cv::Mat& image, const PngSpec& spec,
               FILE* f, std::vector<png_bytep>* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, f);
  png_set_IHDR(png, info, image.cols, image.rows, spec.bit_depth, spec.colour_type,
               spec.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  static constexpr int kFlags[5] = {PNG_FILTER_NONE, PNG_FILTER_SUB, PNG_FILTER_UP,
                                    PNG_FILTER_AVG, PNG_FILTER_PAETH};
  png_set_filter(png, PNG_FILTER_TYPE_BASE, kFlags[spec.filter]);
  if (spec.trns) {
    png_color_16 t{};
    t.gray = 0;
    png_set_tRNS(png, info, nullptr, 0, &t);
  }
  png_write_info(png, info);
  if (spec.bit_depth < 8) png_set_packing(png);  // rows given one pixel per byte (0/1)
  if (spec.interlaced) png_set_interlace_handling(png);
  png_write_image(png, rows->data());
  png_write_end(png, info);
  return true;
}

void WritePng(const fs::path& file, const cv::Mat& image, const PngSpec& spec) {
  cv::Mat pixels = image.clone();
  if (spec.bit_depth == 1) pixels = image / 255;  // 0 / 1 per byte
  std::vector<png_bytep> rows(pixels.rows);
  for (int r = 0; r < pixels.rows; ++r) rows[r] = pixels.ptr<uint8_t>(r);
  FILE* f = std::fopen(file.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  const bool ok = WriteRows(png, info, pixels, spec, f, &rows);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
  ASSERT_TRUE(ok) << file;
}

std::vector<char> Bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}
void Save(const fs::path& file, const std::vector<char>& bytes) {
  std::ofstream(file, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(MaskFileTest, GreyPngsOfEveryRowFilterDecodeAsImreadWithTheThreshold) {
  const cv::Mat grey = TestImage();
  const cv::Mat binary = Binary(grey);
  for (int bits : {1, 8}) {
    for (int filter = 0; filter < 5; ++filter) {
      SCOPED_TRACE("bits " + std::to_string(bits) + ", filter " + std::to_string(filter));
      const fs::path file = TmpFile("f" + std::to_string(bits) + std::to_string(filter) + ".png");
      PngSpec spec;
      spec.bit_depth = bits;
      spec.filter = filter;
      WritePng(file, bits == 1 ? binary : grey, spec);
      cv::Mat mask;
      MaskReadStats stats;
      ASSERT_TRUE(ReadBinaryMask(file, &mask, &stats));
      EXPECT_TRUE(stats.fast_path);
      EXPECT_TRUE(Equal(mask, Reference(file)));
      EXPECT_TRUE(Equal(mask, binary));
    }
  }
}

TEST(MaskFileTest, ImwriteFilesAndWidthsThatAreNotAMultipleOf8) {
  for (int width : {1, 7, 8, 9, 780}) {
    const cv::Mat grey = TestImage(width, 23);
    for (bool bilevel : {false, true}) {
      SCOPED_TRACE("width " + std::to_string(width) + (bilevel ? ", 1 bit" : ", 8 bits"));
      const fs::path file = TmpFile("w" + std::to_string(width) + (bilevel ? "b" : "g") + ".png");
      std::vector<int> params;
      if (bilevel) params = {cv::IMWRITE_PNG_BILEVEL, 1};
      ASSERT_TRUE(cv::imwrite(file.string(), bilevel ? Binary(grey) : grey, params));
      cv::Mat mask;
      MaskReadStats stats;
      ASSERT_TRUE(ReadBinaryMask(file, &mask, &stats));
      EXPECT_TRUE(stats.fast_path);
      EXPECT_TRUE(Equal(mask, Reference(file)));
    }
  }
}

TEST(MaskFileTest, OtherFilesTakeTheGeneralPathWithTheSamePixels) {
  const cv::Mat grey = TestImage();
  const cv::Mat binary = Binary(grey);
  struct Case {
    std::string name;
    PngSpec spec;
    const cv::Mat* image;
  };
  std::vector<Case> cases;
  PngSpec s;
  s.interlaced = true;
  cases.push_back({"interlaced.png", s, &grey});
  s = PngSpec();
  s.trns = true;
  cases.push_back({"trns.png", s, &grey});
  const cv::Mat two_bit = binary / 85;  // 0 / 3: the pixel values of a 2-bit file
  s = PngSpec();
  s.bit_depth = 2;
  cases.push_back({"two_bit.png", s, &two_bit});
  // A file the grey-PNG path declines: read by cv::imread, the same pixels.
  auto expect_general_path = [](const fs::path& file) {
    cv::Mat mask;
    MaskReadStats stats;
    ASSERT_TRUE(ReadBinaryMask(file, &mask, &stats));
    EXPECT_FALSE(stats.fast_path);
    EXPECT_TRUE(Equal(mask, Reference(file)));
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path file = TmpFile(c.name);
    WritePng(file, *c.image, c.spec);
    expect_general_path(file);
  }
  // Colour PNG, 16-bit grey, JPEG.
  cv::Mat colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  cv::Mat grey16;
  grey.convertTo(grey16, CV_16U, 257.0);
  const std::vector<std::pair<std::string, cv::Mat>> others = {
      {"colour.png", colour}, {"grey16.png", grey16}, {"grey.jpg", grey}};
  for (const auto& [name, image] : others) {
    SCOPED_TRACE(name);
    const fs::path file = TmpFile(name);
    ASSERT_TRUE(cv::imwrite(file.string(), image));
    expect_general_path(file);
  }
}

TEST(MaskFileTest, DamagedFilesBehaveAsImreadDoes) {
  const cv::Mat binary = Binary(TestImage(780, 58));
  const fs::path good = TmpFile("good.png");
  ASSERT_TRUE(cv::imwrite(good.string(), binary, {cv::IMWRITE_PNG_BILEVEL, 1}));
  const std::vector<char> bytes = Bytes(good);
  ASSERT_GT(bytes.size(), 100u);
  std::vector<std::pair<std::string, std::vector<char>>> damaged;
  damaged.push_back({"truncated.png", std::vector<char>(bytes.begin(), bytes.begin() + bytes.size() / 2)});
  damaged.push_back({"header_only.png", std::vector<char>(bytes.begin(), bytes.begin() + 20)});
  std::vector<char> bad_crc = bytes;
  bad_crc[bytes.size() / 2] ^= 0x55;  // inside the image data: its chunk's CRC fails
  damaged.push_back({"bad_crc.png", bad_crc});
  damaged.push_back({"not_png.png", std::vector<char>(200, 'x')});
  damaged.push_back({"empty.png", {}});
  for (const auto& [name, content] : damaged) {
    SCOPED_TRACE(name);
    const fs::path file = TmpFile(name);
    Save(file, content);
    cv::Mat mask = binary.clone();
    MaskReadStats stats;
    const cv::Mat reference = Reference(file);
    const bool ok = ReadBinaryMask(file, &mask, &stats);
    EXPECT_FALSE(stats.fast_path);
    EXPECT_EQ(ok, !reference.empty());
    if (ok)
      EXPECT_TRUE(Equal(mask, reference));
    else
      EXPECT_TRUE(mask.empty());
  }
  cv::Mat mask = binary.clone();
  EXPECT_FALSE(ReadBinaryMask(TmpFile("missing.png"), &mask));
  EXPECT_TRUE(mask.empty());
}

TEST(MaskFileTest, TheBufferIsReusedWhenTheSizeMatches) {
  const cv::Mat binary = Binary(TestImage(780, 58));
  const fs::path file = TmpFile("reuse.png");
  ASSERT_TRUE(cv::imwrite(file.string(), binary, {cv::IMWRITE_PNG_BILEVEL, 1}));
  cv::Mat mask;
  ASSERT_TRUE(ReadBinaryMask(file, &mask));
  const uint8_t* data = mask.data;
  mask.setTo(7);
  ASSERT_TRUE(ReadBinaryMask(file, &mask));
  EXPECT_EQ(mask.data, data);
  EXPECT_TRUE(Equal(mask, binary));
}

}  // namespace
}  // namespace skelcap
