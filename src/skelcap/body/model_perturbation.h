// Model-size errors for the robustness experiment of the paper (Ménier,
// Boyer, Raffin 2006, §5.2: "noise was introduced in the dimensions of the
// model"; tracking holds up to 20 % error, 30 of 400 frames are mistracked at
// 30 %). `skelcap bench` uses it through the track option
// track.segment_length_error.
#pragma once

#include <array>
#include <cstdint>

#include "skelcap/body/skeleton_model.h"

namespace skelcap {

// Returns `spec` with every segment's length_fraction multiplied by
// (1 + fraction) or (1 - fraction), the sign drawn independently per segment
// from `seed` (std::mt19937_64, its top bit: the same on every platform).
// Every segment is wrong by exactly `fraction` of its length, so "30 %"
// means each of the 12 segments is 30 % too long or too short; left and
// right limbs are drawn independently. Everything else is unchanged.
// fraction in [0, 0.9] (0 returns `spec` unchanged); throws skelcap::Error
// otherwise. When `factors` is given, it receives the 12 length factors in
// kSegmentNames order.
ModelSpec PerturbSegmentLengths(const ModelSpec& spec, double fraction, uint64_t seed,
                                std::array<double, kNumSegments>* factors = nullptr);

}  // namespace skelcap
