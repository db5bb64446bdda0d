#include "skelcap/silhouette/gap_vote.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"
#include "skelcap/silhouette/view_masks.h"

namespace skelcap {

void GapVoteOptions::Check() const {
  SKELCAP_REQUIRE(close_radius_px >= 1,
                  "GapVoteOptions: close_radius_px must be >= 1, got " << close_radius_px);
  SKELCAP_REQUIRE(max_dissenting_views >= 0,
                  "GapVoteOptions: max_dissenting_views must be >= 0, got " << max_dissenting_views);
  SKELCAP_REQUIRE(min_hole_fill_fraction > 0 && min_hole_fill_fraction <= 1,
                  "GapVoteOptions: min_hole_fill_fraction must be in (0, 1], got "
                      << min_hole_fill_fraction);
  SKELCAP_REQUIRE(min_hole_aspect >= 0 && min_hole_aspect <= 1,
                  "GapVoteOptions: min_hole_aspect must be in [0, 1], got " << min_hole_aspect);
  SKELCAP_REQUIRE(std::isfinite(step_m) && step_m > 0,
                  "GapVoteOptions: step_m must be > 0, got " << step_m);
  SKELCAP_REQUIRE(std::isfinite(min_depth_m) && min_depth_m > 0,
                  "GapVoteOptions: min_depth_m must be > 0, got " << min_depth_m);
}

int64_t GapVoteStats::TotalRestoredPx() const {
  int64_t n = 0;
  for (int r : restored_px) n += r;
  return n;
}

namespace {

// One other view as seen along a ray of the restoring view: the ray in that
// view's camera frame is a + t b (t = distance along the ray, m).
struct RayInView {
  Vec3 a, b;
};

// Ideal-pixel box of a view's foreground (u0 <= u < u1, v0 <= v < v1).
struct IdealBox {
  double u0, v0, u1, v1;
};

IdealBox ForegroundIdealBox(const Camera& cam, const cv::Rect& rect) {
  if (!cam.HasDistortion()) {
    return {static_cast<double>(rect.x), static_cast<double>(rect.y),
            static_cast<double>(rect.x + rect.width), static_cast<double>(rect.y + rect.height)};
  }
  // The box's outline undistorted, then enlarged: only a search bound.
  double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
  constexpr int kPerEdge = 8;
  for (int k = 0; k <= kPerEdge; ++k) {
    const double s = static_cast<double>(k) / kPerEdge;
    const double x = rect.x + s * rect.width, y = rect.y + s * rect.height;
    for (const Vec2& q : {Vec2(x, rect.y), Vec2(x, rect.y + rect.height), Vec2(rect.x, y),
                          Vec2(rect.x + rect.width, y)}) {
      const Vec2 p = cam.Undistort(q);
      u0 = std::min(u0, p.x());
      v0 = std::min(v0, p.y());
      u1 = std::max(u1, p.x());
      v1 = std::max(v1, p.y());
    }
  }
  const double mu = 0.05 * (u1 - u0) + 2.0, mv = 0.05 * (v1 - v0) + 2.0;
  return {u0 - mu, v0 - mv, u1 + mu, v1 + mv};
}

// Narrows [*lo, *hi] to where c0 + t c1 >= 0.
void Clip(double c0, double c1, double* lo, double* hi) {
  if (c1 > 0) {
    *lo = std::max(*lo, -c0 / c1);
  } else if (c1 < 0) {
    *hi = std::min(*hi, -c0 / c1);
  } else if (c0 < 0) {
    *hi = -1e300;
  }
}

// Narrows [*lo, *hi] to where the ray projects inside `box` of `cam` (ideal
// pixels, in front of the camera).
void ClipToBox(const Camera& cam, const RayInView& r, const IdealBox& box, double* lo,
               double* hi) {
  // Depth > 1 mm.
  Clip(r.a.z() - 1e-3, r.b.z(), lo, hi);
  // u = (fx X + skew Y) / Z + cx in [u0, u1]: fx X + skew Y + (cx - u0) Z >= 0 ...
  auto row_u = [&](const Vec3& p, double u) { return cam.fx * p.x() + cam.skew * p.y() + (cam.cx - u) * p.z(); };
  auto row_v = [&](const Vec3& p, double v) { return cam.fy * p.y() + (cam.cy - v) * p.z(); };
  Clip(row_u(r.a, box.u0), row_u(r.b, box.u0), lo, hi);
  Clip(-row_u(r.a, box.u1), -row_u(r.b, box.u1), lo, hi);
  Clip(row_v(r.a, box.v0), row_v(r.b, box.v0), lo, hi);
  Clip(-row_v(r.a, box.v1), -row_v(r.b, box.v1), lo, hi);
}

// Foreground of view `cam` at the camera-frame point p (background when
// behind the camera or outside the image).
inline bool ForegroundAt(const Camera& cam, bool distorted, const cv::Mat& mask, const Vec3& p) {
  if (p.z() <= 1e-6) return false;
  Vec2 xn(p.x() / p.z(), p.y() / p.z());
  if (distorted) xn = cam.DistortNormalized(xn);
  const double u = cam.fx * xn.x() + cam.skew * xn.y() + cam.cx;
  const double v = cam.fy * xn.y() + cam.cy;
  if (!(u >= 0 && v >= 0 && u < mask.cols && v < mask.rows)) return false;
  return mask.ptr<uint8_t>(static_cast<int>(v))[static_cast<int>(u)] != 0;
}

// True when a sample point of the ray (t in (lo, hi), every step_m) is in
// the foreground of all views in `others` but at most max_dissenting_views.
// `others` is reordered (the view that said no is asked first next time).
bool Vote(const std::vector<Camera>& cameras, const std::vector<bool>& distorted,
          const std::vector<cv::Mat>& masks, const std::vector<RayInView>& rays, double lo,
          double hi, const GapVoteOptions& options, std::vector<int>* others, int64_t* samples) {
  for (double t = lo + 0.5 * options.step_m; t < hi; t += options.step_m) {
    ++*samples;
    int dissent = 0;
    for (size_t k = 0; k < others->size(); ++k) {
      const int j = (*others)[k];
      if (ForegroundAt(cameras[j], distorted[j], masks[j], rays[j].a + t * rays[j].b)) continue;
      if (++dissent > options.max_dissenting_views) {
        std::swap((*others)[k], (*others)[0]);
        break;
      }
    }
    if (dissent <= options.max_dissenting_views) return true;
  }
  return false;
}

// A connected gap region of one view (8-connected pixels that the closing
// adds), in ROI coordinates.
struct GapRegion {
  std::vector<cv::Point> px;
  bool hole = false;  // the closing fills it whole (no pixel touches background it left)
  bool bridge = false;  // it touches two or more of the mask's outer components
};

// Visits the 8-connected component of `seed` among the pixels where
// `in(v, u)` holds, marking them `mark` in `state` (which must be 0 there
// before); calls neighbour(u, v) for every 8-neighbour of the component
// outside it (u, v may lie outside the image).
template <typename In, typename Neighbour>
void FloodFill(const cv::Point& seed, In in, uint8_t mark, cv::Mat1b* state,
               std::vector<cv::Point>* component, std::vector<cv::Point>* stack,
               Neighbour neighbour) {
  component->clear();
  stack->assign(1, seed);
  (*state)(seed) = mark;
  while (!stack->empty()) {
    const cv::Point q = stack->back();
    stack->pop_back();
    component->push_back(q);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int u = q.x + dx, v = q.y + dy;
        if (u >= 0 && v >= 0 && u < state->cols && v < state->rows && (*state)(v, u) != mark &&
            in(u, v)) {
          (*state)(v, u) = mark;
          stack->push_back(cv::Point(u, v));
        } else if (!(u >= 0 && v >= 0 && u < state->cols && v < state->rows) ||
                   (*state)(v, u) != mark) {
          neighbour(u, v);
        }
      }
    }
  }
}

// Minor over major axis of the pixels' second moments: 1 for a disc, ~0 for
// a sliver.
double Aspect(const std::vector<cv::Point>& px) {
  double sx = 0, sy = 0;
  for (const cv::Point& q : px) {
    sx += q.x;
    sy += q.y;
  }
  const double n = static_cast<double>(px.size());
  const double mx = sx / n, my = sy / n;
  // Each pixel is a unit square: 1/12 of variance of its own along each axis.
  double cxx = 1.0 / 12, cyy = 1.0 / 12, cxy = 0;
  for (const cv::Point& q : px) {
    cxx += (q.x - mx) * (q.x - mx) / n;
    cyy += (q.y - my) * (q.y - my) / n;
    cxy += (q.x - mx) * (q.y - my) / n;
  }
  const double mean = 0.5 * (cxx + cyy);
  const double dev = std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
  return std::sqrt(std::max(0.0, mean - dev) / (mean + dev));
}

// The gap regions of `mask` (a sub-image) under its closing `closed` that
// change the mask's topology: holes and bridges. `labels` holds the mask's
// outer components, each filled with its own label > 0; `state` (the same
// size) is zeroed and marks every gap pixel 1.
std::vector<GapRegion> FindGapRegions(const cv::Mat& mask, const cv::Mat& closed,
                                      const cv::Mat1i& labels, cv::Mat1b* state) {
  *state = cv::Mat1b::zeros(mask.size());
  std::vector<GapRegion> regions;
  std::vector<cv::Point> stack;
  auto is_gap = [&](int u, int v) {
    return mask.at<uint8_t>(v, u) == 0 && closed.at<uint8_t>(v, u) != 0;
  };
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      if (!is_gap(x, y) || (*state)(y, x) != 0) continue;
      GapRegion region;
      bool open = false;
      int first_label = 0;
      FloodFill(cv::Point(x, y), is_gap, 1, state, &region.px, &stack, [&](int u, int v) {
        if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows || mask.at<uint8_t>(v, u) == 0) {
          open = true;  // background the closing left (the gap pixels are all marked)
          return;
        }
        const int l = labels(v, u);
        if (first_label == 0) {
          first_label = l;
        } else if (l != first_label) {
          region.bridge = true;
        }
      });
      region.hole = !open;
      if (region.hole || region.bridge) regions.push_back(std::move(region));
    }
  }
  return regions;
}

}  // namespace

GapVoteStats RestoreVotedGaps(const std::vector<Camera>& cameras, const GapVoteOptions& options,
                              std::vector<cv::Mat>* masks) {
  options.Check();
  CheckViewMasks("RestoreVotedGaps", cameras, masks);
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(cameras.size());
  GapVoteStats stats;
  stats.candidate_px.assign(n, 0);
  stats.restored_px.assign(n, 0);
  auto finish = [&] {
    stats.total_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return stats;
  };
  if (!options.enabled || n < 3) return finish();
  SKELCAP_REQUIRE(options.max_dissenting_views < n - 2,
                  "GapVoteOptions: max_dissenting_views must be < " << n - 2 << " for " << n
                                                                   << " views (at least two must "
                                                                      "agree), got "
                                                                   << options.max_dissenting_views);
  std::vector<cv::Rect> rects(n);
  std::vector<IdealBox> boxes(n);
  std::vector<bool> distorted(n);
  for (int c = 0; c < n; ++c) {
    rects[c] = cv::boundingRect((*masks)[c]);  // of the nonzero pixels
    if (rects[c].area() == 0) return finish();  // a view with nothing in it: no vote
    boxes[c] = ForegroundIdealBox(cameras[c], rects[c]);
    distorted[c] = cameras[c].HasDistortion();
  }
  stats.ran = true;
  const int r = options.close_radius_px;
  cv::Mat1i labels;
  cv::Mat1b state;  // per ROI pixel: 0, 2 = it passed the vote, 3 = visited
  cv::Mat1b claimed;  // per ROI pixel: in a gap region found already
  std::vector<cv::Point> piece, stack;
  // Per view, the pixels to restore (image coordinates).
  std::vector<std::vector<cv::Point>> restored(n);
  std::vector<RayInView> rays(n);
  std::vector<int> others;
  others.reserve(n);
  for (int i = 0; i < n; ++i) {
    const cv::Mat& mask = (*masks)[i];
    const cv::Rect roi = (rects[i] + cv::Size(2 * r + 2, 2 * r + 2) - cv::Point(r + 1, r + 1)) &
                         cv::Rect(0, 0, mask.cols, mask.rows);
    const Camera& cam = cameras[i];
    const Vec3 centre = cam.Centre();
    others.clear();
    for (int j = 0; j < n; ++j)
      if (j != i) others.push_back(j);
    // 1. The mask's outer components (labels) and holes. A gap region that
    // is a hole lies in a hole of the mask; one that is a bridge lies within
    // 2 r + 1 px of a component other than the largest. So the closing is
    // only computed around those (windows padded by 2 r + 2 px, where it is
    // exact for the hole's pixels): on the exact walk there is one component
    // and a few small holes per view.
    std::vector<std::vector<cv::Point>> contours;
    std::vector<cv::Vec4i> hierarchy;
    cv::findContours(mask(roi).clone(), contours, hierarchy, cv::RETR_CCOMP,
                     cv::CHAIN_APPROX_SIMPLE);
    int outer = 0;
    for (const cv::Vec4i& h : hierarchy) outer += h[3] < 0 ? 1 : 0;
    // One component: no bridges, and the labels are all 1 (no drawing).
    if (outer > 1) {
      labels = cv::Mat1i::zeros(roi.size());
    } else {
      labels = cv::Mat1i(roi.size(), 1);
    }
    std::vector<cv::Rect> windows;
    std::vector<cv::Rect> component_boxes(contours.size() + 1);
    int largest = -1;
    double largest_area = -1;
    for (size_t k = 0; k < contours.size(); ++k) {
      if (hierarchy[k][3] >= 0) {
        windows.push_back(cv::boundingRect(contours[k]));
        continue;
      }
      if (outer > 1)
        cv::drawContours(labels, contours, static_cast<int>(k),
                         cv::Scalar(static_cast<int>(k) + 1), cv::FILLED);
      component_boxes[k + 1] = cv::boundingRect(contours[k]);
      const double area = cv::contourArea(contours[k]);
      if (area > largest_area) {
        largest_area = area;
        largest = static_cast<int>(k);
      }
    }
    for (size_t k = 0; k < contours.size(); ++k)
      if (hierarchy[k][3] < 0 && static_cast<int>(k) != largest)
        windows.push_back(cv::boundingRect(contours[k]));
    if (claimed.size() != roi.size()) claimed = cv::Mat1b(roi.size());
    claimed.setTo(0);
    std::vector<GapRegion> regions;
    for (cv::Rect w : windows) {
      w = (w + cv::Size(4 * r + 4, 4 * r + 4) - cv::Point(2 * r + 2, 2 * r + 2)) &
          cv::Rect(0, 0, roi.width, roi.height);
      // The closing by exact Euclidean distance transforms (a disc of
      // 2 r + 1 px through cv::dilate / cv::erode cost more than the vote):
      // dilated = within r + 0.5 of the mask, closed = farther than r + 0.5
      // from outside the dilation.
      const cv::Mat sub = mask(roi)(w);
      cv::Mat closed;
      {
        cv::Mat1f dist;
        cv::distanceTransform(sub == 0, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
        cv::Mat dilated = dist <= r + 0.5;
        cv::distanceTransform(dilated, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
        closed = dist > r + 0.5;
      }
      cv::Mat1b sub_state;
      for (GapRegion& region : FindGapRegions(sub, closed, labels(w), &sub_state)) {
        for (cv::Point& q : region.px) q += w.tl();
        if (claimed(region.px[0]) != 0) continue;  // found in an overlapping window
        for (const cv::Point& q : region.px) claimed(q) = 1;
        regions.push_back(std::move(region));
      }
    }
    if (state.size() != roi.size()) state = cv::Mat1b(roi.size());
    state.setTo(0);
    // The vote on the ray through the centre of ROI pixel q.
    auto VotePixel = [&](const cv::Point& q) {
      const Vec3 d = cam.RayDirection(Vec2(roi.x + q.x + 0.5, roi.y + q.y + 0.5));
      double lo = options.min_depth_m, hi = 1e300;
      for (int j : others) {
        const Rigid3& T = cameras[j].cam_from_world;
        rays[j].a = T * centre;
        rays[j].b = T.rotation * d;
        ClipToBox(cameras[j], rays[j], boxes[j], &lo, &hi);
      }
      return lo < hi &&
             Vote(cameras, distorted, *masks, rays, lo, hi, options, &others, &stats.samples);
    };
    // Whether the other views see a component of view i's mask: at least
    // half of up to kSupportSamples of its pixels (evenly spread) pass the
    // vote. A blob of noise next to the body is seen by view i alone, and a
    // bridge to it is not restored.
    std::map<int, bool> support;
    auto Supported = [&](int label) {
      std::vector<cv::Point> px;
      const cv::Rect& box = component_boxes[label];
      for (int y = box.y; y < box.y + box.height; ++y) {
        const int* row = labels.ptr<int>(y);
        const uint8_t* in = mask.ptr<uint8_t>(roi.y + y) + roi.x;
        for (int x = box.x; x < box.x + box.width; ++x)
          if (row[x] == label && in[x] != 0) px.push_back(cv::Point(x, y));
      }
      constexpr int kSupportSamples = 32;
      const size_t stride = std::max<size_t>(1, px.size() / kSupportSamples);
      int asked = 0, yes = 0;
      for (size_t k = stride / 2; k < px.size(); k += stride) {
        ++asked;
        if (VotePixel(px[k])) ++yes;
      }
      return asked > 0 && 2 * yes >= asked;
    };
    int candidates = 0;
    for (const GapRegion& region : regions) {
      candidates += static_cast<int>(region.px.size());
      // 2. The vote along the ray through each pixel's centre; state 2 = passed.
      int passed = 0;
      for (const cv::Point& q : region.px) {
        if (VotePixel(q)) {
          state(q) = 2;
          ++passed;
        }
      }
      if (passed == 0) continue;
      // 3. A hole is restored when nearly all of it passed; a bridge, the
      // passing pieces that join two of the mask's components.
      if (region.hole && passed >= options.min_hole_fill_fraction * region.px.size() &&
          Aspect(region.px) >= options.min_hole_aspect) {
        for (const cv::Point& q : region.px)
          if (state(q) == 2) restored[i].push_back(q + roi.tl());
        continue;
      }
      if (!region.bridge) continue;
      auto passed_px = [&](int u, int v) { return state(v, u) == 2; };
      for (const cv::Point& seed : region.px) {
        if (state(seed) != 2) continue;
        std::vector<int> touched;
        FloodFill(seed, passed_px, 3, &state, &piece, &stack, [&](int u, int v) {
          if (u < 0 || v < 0 || u >= state.cols || v >= state.rows) return;
          if (mask.at<uint8_t>(roi.y + v, roi.x + u) == 0) return;
          const int l = labels(v, u);
          if (std::find(touched.begin(), touched.end(), l) == touched.end()) touched.push_back(l);
        });
        if (touched.size() < 2) continue;
        int supported = 0;
        for (int l : touched) {
          auto it = support.find(l);
          if (it == support.end()) {
            it = support.emplace(l, Supported(l)).first;
          }
          supported += it->second ? 1 : 0;
        }
        if (supported >= 2)
          for (const cv::Point& q : piece) restored[i].push_back(q + roi.tl());
      }
    }
    stats.candidate_px[i] = candidates;
    stats.restored_px[i] = static_cast<int>(restored[i].size());
  }
  // The votes read the incoming masks; the restored pixels go in last.
  for (int i = 0; i < n; ++i)
    for (const cv::Point& q : restored[i]) (*masks)[i].at<uint8_t>(q) = 255;
  return finish();
}

}  // namespace skelcap
