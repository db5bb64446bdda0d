// Fast PNG encoding for synthetic captures. cv::imencode lets libpng try all
// five row filters on every row (adaptive filtering), which costs more than
// the compression itself on noisy 780x580 frames; here the filter is fixed
// (SUB for colour, which suits smooth images with sensor noise; NONE for
// binary masks, which RLE compresses best) and zlib runs at a fast level and
// strategy. Binary masks (only 0 and 255) are written with 1 bit per pixel:
// a reader decodes them to the same 0/255 pixels, about 6x faster than the
// 8-bit file (silhouette_benchmark BM_FromMask: 0.3 vs 1.8 ms CPU per
// 780x580 mask), which is the tracking pipeline's per-camera cost on masks.
// The output is a standard PNG that any reader decodes to the same pixels
// (tested against cv::imread). Measured in docs/results/render.md.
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
  // Bits per grey pixel: 0 = 1 when the 1-channel image holds only 0 and 255
  // (a mask), else 8; 1 (the image must be binary 0/255) or 8 to force.
  // Colour images are always 8 bits per channel.
  int grey_bit_depth = 0;
  void Check() const;
};

// Encodes an 8-bit 1-channel (grey) or 3-channel (BGR, written as RGB) image.
// Throws skelcap::Error for another type or when libpng fails.
void EncodePng(const cv::Mat& image, const PngOptions& options, std::vector<uint8_t>* bytes);

}  // namespace skelcap
