// Fast PNG encoding for synthetic captures. cv::imencode lets libpng try all
// five row filters on every row (adaptive filtering), which costs more than
// the compression itself on noisy 780x580 frames; here the filter is fixed
// (SUB for colour, which suits smooth images with sensor noise; NONE for
// binary masks, which RLE compresses best) and zlib runs at a fast level and
// strategy. The output is a standard 8-bit PNG that any reader decodes to the
// same pixels (tested against cv::imread). Measured in docs/results/render.md.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace skelcap {

struct PngOptions {
  int compression = 1;  // zlib level, [0, 9]
  // zlib strategy: 0 default, 1 filtered, 2 Huffman only, 3 RLE, 4 fixed;
  // -1 = Huffman only for 3-channel images (noise defeats string matching),
  // RLE for 1-channel (masks are long runs).
  int strategy = -1;
  // Row filter: -1 = SUB for 3-channel images, NONE for 1-channel; else a
  // PNG filter type 0..4 (none, sub, up, average, Paeth) for every row.
  int filter = -1;
  void Check() const;
};

// Encodes an 8-bit 1-channel (grey) or 3-channel (BGR, written as RGB) image.
// Throws skelcap::Error for another type or when libpng fails.
void EncodePng(const cv::Mat& image, const PngOptions& options, std::vector<uint8_t>* bytes);

}  // namespace skelcap
