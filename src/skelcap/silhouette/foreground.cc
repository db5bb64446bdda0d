#include "skelcap/silhouette/foreground.h"

#include <cmath>
#include <cstring>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video.hpp>

#include "skelcap/core/error.h"

namespace skelcap {

const char* ForegroundMethodName(ForegroundMethod method) {
  switch (method) {
    case ForegroundMethod::kHorprasert:
      return "horprasert";
    case ForegroundMethod::kMog2:
      return "mog2";
    case ForegroundMethod::kKnn:
      return "knn";
  }
  return "?";
}

ForegroundMethod ParseForegroundMethod(const std::string& name) {
  if (name == "horprasert") return ForegroundMethod::kHorprasert;
  if (name == "mog2") return ForegroundMethod::kMog2;
  if (name == "knn") return ForegroundMethod::kKnn;
  SKELCAP_THROW("unknown foreground method '" << name << "' (horprasert, mog2 or knn)");
}

void ForegroundOptions::Check() const {
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  SKELCAP_REQUIRE(positive(chroma_threshold),
                  "ForegroundOptions: chroma_threshold must be > 0, got " << chroma_threshold);
  SKELCAP_REQUIRE(chroma_threshold_low > 0.0 && chroma_threshold_low <= chroma_threshold,
                  "ForegroundOptions: chroma_threshold_low must be in (0, chroma_threshold = "
                      << chroma_threshold << "], got " << chroma_threshold_low);
  SKELCAP_REQUIRE(brightness_min > 0.0 && brightness_min < 1.0,
                  "ForegroundOptions: brightness_min must be in (0, 1), got " << brightness_min);
  SKELCAP_REQUIRE(brightness_max > 1.0 && std::isfinite(brightness_max),
                  "ForegroundOptions: brightness_max must be > 1, got " << brightness_max);
  SKELCAP_REQUIRE(
      positive(brightness_threshold),
      "ForegroundOptions: brightness_threshold must be > 0, got " << brightness_threshold);
  SKELCAP_REQUIRE(
      gain_sample_step >= 1 && gain_sample_step <= 64,
      "ForegroundOptions: gain_sample_step must be in [1, 64], got " << gain_sample_step);
  SKELCAP_REQUIRE(positive(mog2_var_threshold),
                  "ForegroundOptions: mog2_var_threshold must be > 0, got " << mog2_var_threshold);
  SKELCAP_REQUIRE(
      positive(knn_dist2_threshold),
      "ForegroundOptions: knn_dist2_threshold must be > 0, got " << knn_dist2_threshold);
  SKELCAP_REQUIRE(
      shadow_threshold > 0.0 && shadow_threshold < 1.0,
      "ForegroundOptions: shadow_threshold must be in (0, 1), got " << shadow_threshold);
}

namespace {

// One row of the per-pixel test (see foreground.h). Divisions are avoided by
// comparing both sides multiplied by q = |mu|^2 > 0:
//   CD^2 q               = |I|^2 q - (I . mu)^2,
//   alpha q              = I . mu,
//   (alpha-1)^2 |mu|^2 q = (I . mu - q)^2.
// (|I|^2 q is below 4e10, so the float rounding of the difference stays far
// below the threshold tc2 s^2 q >= tc2 min_spread^2 * 3.)
// Written branch-free over planar model rows so that the compiler vectorizes
// it; on x86-64 an AVX2 clone is chosen at load time when the CPU has it.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void HorprasertRow(const uint8_t* __restrict in, const float* __restrict mean_b,
                   const float* __restrict mean_g, const float* __restrict mean_r,
                   const float* __restrict variance, uint8_t* __restrict out, int width,
                   float tc2, float tcl2, float tb2, float amin, float amax, float gb, float gg,
                   float gr) {
  for (int c = 0; c < width; ++c) {
    const float b = in[3 * c], g = in[3 * c + 1], r = in[3 * c + 2];
    const float mb = gb * mean_b[c], mg = gg * mean_g[c], mr = gr * mean_r[c];
    const float q = mb * mb + mg * mg + mr * mr;
    const float p = b * mb + g * mg + r * mr;
    const float i2 = b * b + g * g + r * r;
    const float s2q = variance[c] * q;
    const float d = p - q;
    const float cd2q = i2 * q - p * p;
    const int chroma = cd2q > tc2 * s2q;
    const int weak = cd2q > tcl2 * s2q;  // tcl2 <= tc2: chroma implies weak
    const int range = (p < amin * q) | (p > amax * q);
    const int bright = range & (d * d > tb2 * s2q);
    // 255 strong, 1 weak only, 0 background.
    out[c] = static_cast<uint8_t>(254 * (chroma | bright) + (weak | bright));
  }
}

}  // namespace

cv::Vec3f EstimateColourGains(const BackgroundModel& model, const cv::Mat& image_bgr, int step) {
  SKELCAP_CHECK(image_bgr.type() == CV_8UC3 && image_bgr.size() == model.size() && step >= 1);
  // Median of I_k / mu_k per channel over a pixel grid, by histogram (bins
  // of 1/512, gains up to 4). Dark pixels (either side below 16 levels) carry
  // little information and saturated ones are clipped: both are skipped.
  constexpr int kBins = 2048;
  constexpr float kScale = 512.0f;
  std::vector<int> hist(3 * kBins, 0);
  int n[3] = {0, 0, 0};
  for (int r = step / 2; r < image_bgr.rows; r += step) {
    const uint8_t* in = image_bgr.ptr<uint8_t>(r);
    for (int k = 0; k < 3; ++k) {
      const float* m = model.plane(k).ptr<float>(r);
      int* h = hist.data() + k * kBins;
      for (int c = step / 2; c < image_bgr.cols; c += step) {
        const float v = in[3 * c + k];
        if (v < 16.0f || m[c] < 16.0f || v > 250.0f) continue;
        const int bin = static_cast<int>(v / m[c] * kScale + 0.5f);
        if (bin >= kBins) continue;
        ++h[bin];
        ++n[k];
      }
    }
  }
  cv::Vec3f gains(1.0f, 1.0f, 1.0f);
  for (int k = 0; k < 3; ++k) {
    if (n[k] < 100) continue;  // too dark or too small to tell: no correction
    int acc = 0, bin = 0;
    while (bin < kBins && 2 * (acc + hist[k * kBins + bin]) < n[k]) acc += hist[k * kBins + bin++];
    gains[k] = static_cast<float>(bin) / kScale;
  }
  return gains;
}

int GrowWeakForeground(cv::Mat* mask, std::vector<int>* stack) {
  SKELCAP_CHECK(mask->type() == CV_8U && mask->isContinuous());
  std::vector<int> local;
  std::vector<int>& st = stack ? *stack : local;
  st.clear();
  const int w = mask->cols, h = mask->rows;
  uint8_t* m = mask->ptr<uint8_t>(0);
  int kept = 0;
  // Sets the weak 8-neighbours of (r, c) to 255 and pushes them.
  auto push_weak_neighbours = [&](int r, int c) {
    const int r0 = r > 0 ? r - 1 : r, r1 = r + 1 < h ? r + 1 : r;
    const int c0 = c > 0 ? c - 1 : c, c1 = c + 1 < w ? c + 1 : c;
    for (int rr = r0; rr <= r1; ++rr) {
      uint8_t* row = m + static_cast<size_t>(rr) * w;
      for (int cc = c0; cc <= c1; ++cc) {
        if (row[cc] == 1) {
          row[cc] = 255;
          st.push_back(rr * w + cc);
          ++kept;
        }
      }
    }
  };
  for (int r = 0; r < h; ++r) {
    const uint8_t* row = m + static_cast<size_t>(r) * w;
    for (int c = 0; c < w; ++c) {
      // Weak pixels are rare: jump to the next one (memchr is vectorized).
      const void* next = std::memchr(row + c, 1, static_cast<size_t>(w - c));
      if (next == nullptr) break;
      c = static_cast<int>(static_cast<const uint8_t*>(next) - row);
      // A weak pixel next to a strong one seeds a flood through weak pixels.
      const int r0 = r > 0 ? r - 1 : r, r1 = r + 1 < h ? r + 1 : r;
      const int c0 = c > 0 ? c - 1 : c, c1 = c + 1 < w ? c + 1 : c;
      bool seed = false;
      for (int rr = r0; rr <= r1 && !seed; ++rr) {
        const uint8_t* nb = m + static_cast<size_t>(rr) * w;
        for (int cc = c0; cc <= c1; ++cc) seed |= nb[cc] == 255;
      }
      if (!seed) continue;
      m[static_cast<size_t>(r) * w + c] = 255;
      ++kept;
      st.push_back(r * w + c);
      while (!st.empty()) {
        const int i = st.back();
        st.pop_back();
        push_weak_neighbours(i / w, i % w);
      }
    }
  }
  cv::threshold(*mask, *mask, 254, 255, cv::THRESH_BINARY);
  return kept;
}

void ClassifyHorprasert(const BackgroundModel& model, const cv::Mat& image_bgr,
                        const ForegroundOptions& options, cv::Mat* mask, cv::Vec3f gains,
                        std::vector<int>* stack) {
  SKELCAP_CHECK(image_bgr.type() == CV_8UC3 && image_bgr.size() == model.size());
  mask->create(image_bgr.size(), CV_8U);
  const float tc2 = static_cast<float>(options.chroma_threshold * options.chroma_threshold);
  const float tcl2 =
      static_cast<float>(options.chroma_threshold_low * options.chroma_threshold_low);
  const float tb2 = static_cast<float>(options.brightness_threshold * options.brightness_threshold);
  const float amin = static_cast<float>(options.brightness_min);
  const float amax = static_cast<float>(options.brightness_max);
  for (int r = 0; r < image_bgr.rows; ++r) {
    HorprasertRow(image_bgr.ptr<uint8_t>(r), model.plane(0).ptr<float>(r),
                  model.plane(1).ptr<float>(r), model.plane(2).ptr<float>(r),
                  model.plane(3).ptr<float>(r), mask->ptr<uint8_t>(r), image_bgr.cols, tc2, tcl2,
                  tb2, amin, amax, gains[0], gains[1], gains[2]);
  }
  if (options.chroma_threshold_low < options.chroma_threshold) GrowWeakForeground(mask, stack);
}

ForegroundClassifier::ForegroundClassifier(const BackgroundModel& model,
                                           const std::vector<cv::Mat>& plate_frames,
                                           const ForegroundOptions& options)
    : options_(options), model_(model.Clone()) {
  options_.Check();
  SKELCAP_REQUIRE(!model_.empty(), "ForegroundClassifier: the background model is empty");
  if (options_.method == ForegroundMethod::kHorprasert) return;
  std::vector<cv::Mat> train = plate_frames;
  if (train.empty()) train.push_back(model_.MeanImage());
  const int history = std::max<int>(static_cast<int>(train.size()), 2);
  if (options_.method == ForegroundMethod::kMog2) {
    auto mog = cv::createBackgroundSubtractorMOG2(history, options_.mog2_var_threshold, true);
    mog->setShadowThreshold(options_.shadow_threshold);
    mog->setShadowValue(127);
    opencv_ = mog;
  } else {
    auto knn = cv::createBackgroundSubtractorKNN(history, options_.knn_dist2_threshold, true);
    knn->setShadowThreshold(options_.shadow_threshold);
    knn->setShadowValue(127);
    opencv_ = knn;
  }
  cv::Mat scratch;
  for (const cv::Mat& f : train) {
    SKELCAP_REQUIRE(f.type() == CV_8UC3 && f.size() == model_.size(),
                    "ForegroundClassifier: a plate frame is not 8-bit BGR of the model's size");
    opencv_->apply(f, scratch, -1.0);
  }
}

void ForegroundClassifier::Classify(const cv::Mat& image_bgr, cv::Mat* mask) {
  SKELCAP_CHECK(!model_.empty());
  if (!opencv_) {
    gains_ = options_.compensate_colour_gain
                 ? EstimateColourGains(model_, image_bgr, options_.gain_sample_step)
                 : cv::Vec3f(1.0f, 1.0f, 1.0f);
    ClassifyHorprasert(model_, image_bgr, options_, mask, gains_, &stack_);
    return;
  }
  // Frozen model: learning rate 0. Shadow (127) counts as background.
  opencv_->apply(image_bgr, opencv_mask_, 0.0);
  cv::threshold(opencv_mask_, *mask, 200, 255, cv::THRESH_BINARY);
}

}  // namespace skelcap
