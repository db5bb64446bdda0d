#include "skelcap/silhouette/background_model.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"

namespace skelcap {

void BackgroundModelOptions::Check() const {
  SKELCAP_REQUIRE(min_spread > 0.0 && std::isfinite(min_spread),
                  "BackgroundModelOptions: min_spread must be > 0 levels, got " << min_spread);
  SKELCAP_REQUIRE(max_spread >= min_spread && std::isfinite(max_spread),
                  "BackgroundModelOptions: max_spread must be >= min_spread ("
                      << min_spread << "), got " << max_spread);
  SKELCAP_REQUIRE(
      relative_spread >= 0.0 && relative_spread < 1.0,
      "BackgroundModelOptions: relative_spread must be in [0, 1), got " << relative_spread);
  SKELCAP_REQUIRE(
      saturated_level > 0.0 && saturated_level <= 256.0,
      "BackgroundModelOptions: saturated_level must be in (0, 256], got " << saturated_level);
  SKELCAP_REQUIRE(
      saturated_spread >= 0.0 && std::isfinite(saturated_spread),
      "BackgroundModelOptions: saturated_spread must be >= 0, got " << saturated_spread);
  SKELCAP_REQUIRE(max_frames >= 1,
                  "BackgroundModelOptions: max_frames must be >= 1, got " << max_frames);
}

namespace {

void CheckFrames(const std::vector<cv::Mat>& frames, const char* what) {
  SKELCAP_REQUIRE(!frames.empty(), what << ": no frames given");
  for (size_t i = 0; i < frames.size(); ++i) {
    SKELCAP_REQUIRE(frames[i].type() == CV_8UC3,
                    what << ": frame " << i << " is not an 8-bit BGR image");
    SKELCAP_REQUIRE(frames[i].size() == frames[0].size(),
                    what << ": frame " << i << " is " << frames[i].cols << "x" << frames[i].rows
                         << ", frame 0 is " << frames[0].cols << "x" << frames[0].rows);
  }
}

}  // namespace

BackgroundModel BackgroundModel::FromMeanAndVariance(const cv::Mat& mean, const cv::Mat& variance,
                                                     const BackgroundModelOptions& options,
                                                     int frames) {
  options.Check();
  const float min_var = static_cast<float>(options.min_spread * options.min_spread);
  const float max_var = static_cast<float>(options.max_spread * options.max_spread);
  const float rel2 = static_cast<float>(options.relative_spread * options.relative_spread);
  const float sat_level = static_cast<float>(options.saturated_level);
  const float sat_var = static_cast<float>(options.saturated_spread * options.saturated_spread);
  BackgroundModel model;
  model.frames_used_ = frames;
  for (cv::Mat& p : model.planes_) p.create(mean.size(), CV_32F);
  for (int r = 0; r < mean.rows; ++r) {
    const cv::Vec3f* m = mean.ptr<cv::Vec3f>(r);
    const float* v = variance.ptr<float>(r);
    float* out[4];
    for (int k = 0; k < 4; ++k) out[k] = model.planes_[k].ptr<float>(r);
    for (int c = 0; c < mean.cols; ++c) {
      // A mean of exactly zero has no colour direction; one level is below
      // any noise floor and keeps the distortion measures defined.
      float mu2 = 0.0f, mu_max = 0.0f;
      for (int k = 0; k < 3; ++k) {
        out[k][c] = std::max(m[c][k], 1.0f);
        mu2 += out[k][c] * out[k][c];
        mu_max = std::max(mu_max, out[k][c]);
      }
      float var = std::max(v[c], min_var) + rel2 * mu2;
      if (mu_max >= sat_level) var = std::max(var, sat_var);
      out[3][c] = std::clamp(var, min_var, max_var);
    }
  }
  return model;
}

BackgroundModel BackgroundModel::FromImage(const cv::Mat& plate_bgr,
                                           const BackgroundModelOptions& options) {
  SKELCAP_REQUIRE(plate_bgr.type() == CV_8UC3 && !plate_bgr.empty(),
                  "BackgroundModel::FromImage: the plate is not an 8-bit BGR image");
  cv::Mat mean;
  plate_bgr.convertTo(mean, CV_32FC3);
  const cv::Mat variance(plate_bgr.size(), CV_32F, cv::Scalar(0));
  return FromMeanAndVariance(mean, variance, options, 1);
}

BackgroundModel BackgroundModel::FromFrames(const std::vector<cv::Mat>& frames_bgr,
                                            const BackgroundModelOptions& options) {
  options.Check();
  CheckFrames(frames_bgr, "BackgroundModel::FromFrames");
  const int n = std::min<int>(frames_bgr.size(), options.max_frames);
  const cv::Size size = frames_bgr[0].size();
  cv::Mat sum(size, CV_64FC3, cv::Scalar::all(0)), sum2(size, CV_64FC3, cv::Scalar::all(0));
  for (int i = 0; i < n; ++i) {
    cv::accumulate(frames_bgr[i], sum);
    cv::accumulateSquare(frames_bgr[i], sum2);
  }
  cv::Mat mean(size, CV_32FC3), variance(size, CV_32F);
  for (int r = 0; r < size.height; ++r) {
    const cv::Vec3d* s = sum.ptr<cv::Vec3d>(r);
    const cv::Vec3d* s2 = sum2.ptr<cv::Vec3d>(r);
    cv::Vec3f* m = mean.ptr<cv::Vec3f>(r);
    float* v = variance.ptr<float>(r);
    for (int c = 0; c < size.width; ++c) {
      double var = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double mk = s[c][k] / n;
        m[c][k] = static_cast<float>(mk);
        var += std::max(0.0, s2[c][k] / n - mk * mk);
      }
      v[c] = static_cast<float>(var / 3.0);
    }
  }
  return FromMeanAndVariance(mean, variance, options, n);
}

BackgroundModel BackgroundModel::FromMedian(const std::vector<cv::Mat>& frames_bgr,
                                            const BackgroundModelOptions& options) {
  options.Check();
  CheckFrames(frames_bgr, "BackgroundModel::FromMedian");
  const int n = std::min<int>(frames_bgr.size(), options.max_frames);
  const cv::Size size = frames_bgr[0].size();
  cv::Mat mean(size, CV_32FC3), variance(size, CV_32F);
  std::vector<float> values(n), dev(n);
  auto median = [](std::vector<float>& v) {
    const size_t h = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + h, v.end());
    float m = v[h];
    if (v.size() % 2 == 0) m = 0.5f * (m + *std::max_element(v.begin(), v.begin() + h));
    return m;
  };
  for (int r = 0; r < size.height; ++r) {
    cv::Vec3f* m = mean.ptr<cv::Vec3f>(r);
    float* var = variance.ptr<float>(r);
    for (int c = 0; c < size.width; ++c) {
      double acc = 0.0;
      for (int k = 0; k < 3; ++k) {
        for (int i = 0; i < n; ++i) values[i] = frames_bgr[i].ptr<uint8_t>(r)[3 * c + k];
        const float med = median(values);
        for (int i = 0; i < n; ++i) dev[i] = std::abs(values[i] - med);
        const double sigma = 1.4826 * median(dev);
        m[c][k] = med;
        acc += sigma * sigma;
      }
      var[c] = static_cast<float>(acc / 3.0);
    }
  }
  return FromMeanAndVariance(mean, variance, options, n);
}

BackgroundModel BackgroundModel::Clone() const {
  BackgroundModel m;
  m.frames_used_ = frames_used_;
  for (int k = 0; k < 4; ++k) m.planes_[k] = planes_[k].clone();
  return m;
}

cv::Vec4f BackgroundModel::At(int row, int col) const {
  cv::Vec4f v;
  for (int k = 0; k < 4; ++k) v[k] = planes_[k].at<float>(row, col);
  return v;
}

cv::Mat BackgroundModel::MeanImage() const {
  cv::Mat bgr, out;
  cv::merge(planes_, 3, bgr);
  bgr.convertTo(out, CV_8UC3);
  return out;
}

cv::Mat BackgroundModel::Spread() const {
  cv::Mat s;
  cv::sqrt(planes_[3], s);
  return s;
}

void BackgroundModel::Update(const cv::Mat& image_bgr, const cv::Mat& background, double rate) {
  SKELCAP_REQUIRE(rate >= 0.0 && rate <= 1.0,
                  "BackgroundModel::Update: rate must be in [0, 1], got " << rate);
  SKELCAP_REQUIRE(image_bgr.type() == CV_8UC3 && image_bgr.size() == size(),
                  "BackgroundModel::Update: the image is not an 8-bit BGR image of the model's "
                  "size");
  SKELCAP_REQUIRE(background.type() == CV_8U && background.size() == size(),
                  "BackgroundModel::Update: the background mask is not CV_8U of the model's size");
  if (rate == 0.0) return;
  const float a = static_cast<float>(rate);
  for (int r = 0; r < image_bgr.rows; ++r) {
    const uint8_t* in = image_bgr.ptr<uint8_t>(r);
    const uint8_t* bg = background.ptr<uint8_t>(r);
    for (int k = 0; k < 3; ++k) {
      float* m = planes_[k].ptr<float>(r);
      for (int c = 0; c < image_bgr.cols; ++c) {
        if (bg[c]) m[c] = std::max(1.0f, m[c] + a * (in[3 * c + k] - m[c]));
      }
    }
  }
}

}  // namespace skelcap
