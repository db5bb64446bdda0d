#include "skelcap/io/mask_file.h"

#include <libdeflate.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace skelcap {
namespace {

// The 8 mask bytes (0 / 255) of one packed 1-bit byte, most significant bit
// first (PNG's order), as they lie in memory.
const std::array<uint64_t, 256>& BitTable() {
  static const std::array<uint64_t, 256> table = [] {
    std::array<uint64_t, 256> t{};
    for (int b = 0; b < 256; ++b) {
      uint8_t bytes[8];
      for (int i = 0; i < 8; ++i) bytes[i] = (b >> (7 - i)) & 1 ? 255 : 0;
      std::memcpy(&t[b], bytes, 8);
    }
    return t;
  }();
  return table;
}

void ExpandBits(const uint8_t* packed, int width, uint8_t* out) {
  const std::array<uint64_t, 256>& table = BitTable();
  const int full = width / 8;
  for (int i = 0; i < full; ++i) std::memcpy(out + 8 * i, &table[packed[i]], 8);
  for (int c = 8 * full; c < width; ++c) out[c] = (packed[c >> 3] >> (7 - (c & 7))) & 1 ? 255 : 0;
}

void ThresholdRow(const uint8_t* grey, int width, uint8_t* out) {
  for (int c = 0; c < width; ++c) out[c] = grey[c] >= 128 ? 255 : 0;
}

uint32_t BigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
}

int Paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// Undoes the PNG row filter (PNG spec, section 9) of one row of n bytes in
// place; `prev` is the previous row after its own reconstruction (zeros for
// the first row). The pixels are 1 byte or less, so the "left" byte is the
// previous one. False for an unknown filter type.
bool Unfilter(int type, uint8_t* row, const uint8_t* prev, size_t n) {
  switch (type) {
    case 0:
      return true;
    case 1:
      for (size_t i = 1; i < n; ++i) row[i] = static_cast<uint8_t>(row[i] + row[i - 1]);
      return true;
    case 2:
      for (size_t i = 0; i < n; ++i) row[i] = static_cast<uint8_t>(row[i] + prev[i]);
      return true;
    case 3:
      for (size_t i = 0; i < n; ++i) {
        const int left = i > 0 ? row[i - 1] : 0;
        row[i] = static_cast<uint8_t>(row[i] + ((left + prev[i]) >> 1));
      }
      return true;
    case 4:
      for (size_t i = 0; i < n; ++i) {
        const int left = i > 0 ? row[i - 1] : 0;
        const int upper_left = i > 0 ? prev[i - 1] : 0;
        row[i] = static_cast<uint8_t>(row[i] + Paeth(left, prev[i], upper_left));
      }
      return true;
    default:
      return false;
  }
}

struct File {
  FILE* f = nullptr;
  ~File() {
    if (f != nullptr) std::fclose(f);
  }
};

// Buffers reused by the calls of one thread.
struct Buffers {
  std::vector<uint8_t> file;      // the whole file
  std::vector<uint8_t> deflated;  // the IDAT chunks' data, concatenated
  std::vector<uint8_t> raw;       // the inflated scanlines (filter byte + row)
  std::vector<uint8_t> zero_row;
};

// The fast path: a well-formed grey PNG with 1 or 8 bits per pixel, not
// interlaced, without a transparency chunk, every chunk's CRC right, the
// image data one zlib stream inflated in one call. Anything else (another
// PNG type, a damaged or unusual file, not a PNG) returns false with *mask
// untouched, and the caller takes the general path.
bool ReadGreyPng(const std::filesystem::path& file, cv::Mat* mask) {
  thread_local Buffers b;
  {
    File in;
    in.f = std::fopen(file.c_str(), "rb");
    if (in.f == nullptr) return false;
    b.file.resize(64 * 1024);
    size_t size = 0;
    for (;;) {
      if (size == b.file.size()) {
        if (size >= (size_t{1} << 30)) return false;
        b.file.resize(2 * size);
      }
      const size_t got = std::fread(b.file.data() + size, 1, b.file.size() - size, in.f);
      if (got == 0) break;
      size += got;
    }
    if (std::ferror(in.f)) return false;
    b.file.resize(size);
  }
  static constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  const uint8_t* p = b.file.data();
  const size_t size = b.file.size();
  if (size < 8 || std::memcmp(p, kSignature, 8) != 0) return false;
  uint32_t width = 0, height = 0;
  int bit_depth = 0;
  bool have_header = false, have_end = false, idat_done = false;
  b.deflated.clear();
  size_t pos = 8;
  while (pos + 12 <= size && !have_end) {
    const uint32_t length = BigEndian32(p + pos);
    if (length > size - pos - 12) return false;
    const uint8_t* type = p + pos + 4;
    const uint8_t* data = p + pos + 8;
    const uint32_t crc = BigEndian32(data + length);
    if (libdeflate_crc32(0, type, size_t{length} + 4) != crc) return false;
    const bool critical = (type[0] & 0x20) == 0;
    if (std::memcmp(type, "IHDR", 4) == 0) {
      if (have_header || length != 13) return false;
      width = BigEndian32(data);
      height = BigEndian32(data + 4);
      bit_depth = data[8];
      const int colour_type = data[9], compression = data[10], filter = data[11],
                interlace = data[12];
      if (colour_type != 0 || (bit_depth != 1 && bit_depth != 8) || compression != 0 ||
          filter != 0 || interlace != 0 || width == 0 || height == 0 || width > (1u << 16) ||
          height > (1u << 16))
        return false;
      have_header = true;
    } else if (!have_header) {
      return false;  // IHDR comes first
    } else if (std::memcmp(type, "IDAT", 4) == 0) {
      if (idat_done) return false;  // IDAT chunks are consecutive
      b.deflated.insert(b.deflated.end(), data, data + length);
    } else {
      if (!b.deflated.empty()) idat_done = true;
      if (std::memcmp(type, "IEND", 4) == 0) {
        have_end = true;
      } else if (critical || std::memcmp(type, "tRNS", 4) == 0) {
        return false;  // PLTE (invalid for grey) or an unknown critical chunk; transparency
      }
    }
    pos += size_t{length} + 12;
  }
  if (!have_end || b.deflated.empty()) return false;
  const size_t row_bytes = bit_depth == 1 ? (width + 7) / 8 : width;
  const size_t raw_size = height * (row_bytes + 1);
  b.raw.resize(raw_size + 1);  // one byte more: a stream longer than the image is an error
  struct Decompressor {
    libdeflate_decompressor* d = libdeflate_alloc_decompressor();
    ~Decompressor() { libdeflate_free_decompressor(d); }
  };
  thread_local Decompressor dec;
  if (dec.d == nullptr) return false;
  size_t raw_len = 0;
  if (libdeflate_zlib_decompress(dec.d, b.deflated.data(), b.deflated.size(), b.raw.data(),
                                 b.raw.size(), &raw_len) != LIBDEFLATE_SUCCESS ||
      raw_len != raw_size)
    return false;
  // Reconstruct the rows in the raw buffer first: a bad filter byte leaves
  // *mask untouched.
  b.zero_row.assign(row_bytes, 0);
  const uint8_t* prev = b.zero_row.data();
  for (uint32_t r = 0; r < height; ++r) {
    uint8_t* line = b.raw.data() + r * (row_bytes + 1);
    if (!Unfilter(line[0], line + 1, prev, row_bytes)) return false;
    prev = line + 1;
  }
  mask->create(static_cast<int>(height), static_cast<int>(width), CV_8U);
  for (uint32_t r = 0; r < height; ++r) {
    const uint8_t* line = b.raw.data() + r * (row_bytes + 1) + 1;
    uint8_t* out = mask->ptr<uint8_t>(static_cast<int>(r));
    if (bit_depth == 1)
      ExpandBits(line, static_cast<int>(width), out);
    else
      ThresholdRow(line, static_cast<int>(width), out);
  }
  return true;
}

}  // namespace

bool ReadBinaryMask(const std::filesystem::path& file, cv::Mat* mask, MaskReadStats* stats) {
  if (stats != nullptr) *stats = MaskReadStats();
  if (ReadGreyPng(file, mask)) {
    if (stats != nullptr) stats->fast_path = true;
    return true;
  }
  const cv::Mat m = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (m.empty()) {
    mask->release();
    return false;
  }
  cv::threshold(m, *mask, 127, 255, cv::THRESH_BINARY);
  return true;
}

}  // namespace skelcap
