// Reading a silhouette mask file (a capture's mask/<cam>/NNNNNN.png|jpg,
// docs/FORMATS.md) straight into a binary mask: 255 where the file's grey
// value is >= 128, 0 elsewhere (what cv::imread(IMREAD_GRAYSCALE) followed by
// a threshold at 127 gives, pixel for pixel).
//
// Why not cv::imread: tracking reads one mask per camera and frame, and on the
// exact masks of a synthetic capture (1-bit PNGs, synth/png_writer.h) the
// decode was the largest part of the silhouette stage. libpng inflates the
// image row by row (a zlib call per 98-byte row, too short for zlib's fast
// loop), expands 1-bit pixels by its generic transform into a freshly
// allocated image, and the threshold is a second pass. Here a well-formed
// grey PNG of 1 or 8 bits per pixel (not interlaced, no transparency, every
// chunk's CRC checked) is inflated in one call by libdeflate (whole-buffer
// DEFLATE, ~1.3x zlib's one-call inflate on these masks: the mask runs are
// long overlapping copies, which zlib makes byte by byte), its rows unfiltered
// (PNG spec, section 9) and expanded by a table (1 bit) or thresholded
// (8 bits) into the caller's buffer. Every other file (another PNG type, a
// damaged or unusual PNG, JPEG) goes through cv::imread and the threshold as
// before, so it gives the same pixels or the same failure as before.
#pragma once

#include <filesystem>

#include <opencv2/core.hpp>

namespace skelcap {

struct MaskReadStats {
  bool fast_path = false;  // decoded by the grey-PNG path (else by cv::imread)
};

// Reads `file` into *mask (CV_8U, 0 / 255; its buffer is reused when it has
// the file's size and type). Returns false, *mask left empty, when the file
// cannot be read or decoded (missing, not an image, corrupt or truncated
// data): the caller names the file and camera in its error.
bool ReadBinaryMask(const std::filesystem::path& file, cv::Mat* mask,
                    MaskReadStats* stats = nullptr);

}  // namespace skelcap
