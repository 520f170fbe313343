#include "nav/floor_layer_check.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "nav/flow_prior.h"
#include "nav/obstacle_map.h"
#include "nav/row_ranges.h"

namespace fbn::nav {
namespace {

/// The 8-bit image 2 sampled bilinearly at (x, y); NaN outside [0, w − 1] × [0, h − 1].
float Bilinear(const cv::Mat& image, float x, float y) {
  if (!(x >= 0.0f && y >= 0.0f && x <= image.cols - 1.0f && y <= image.rows - 1.0f)) {
    return std::nanf("");
  }
  const int x0 = std::min(static_cast<int>(x), image.cols - 2);
  const int y0 = std::min(static_cast<int>(y), image.rows - 2);
  const float a = x - x0, b = y - y0;
  const unsigned char* r0 = image.ptr(y0);
  const unsigned char* r1 = image.ptr(y0 + 1);
  return (1.0f - b) * ((1.0f - a) * r0[x0] + a * r0[x0 + 1]) +
         b * ((1.0f - a) * r1[x0] + a * r1[x0 + 1]);
}

struct Inputs {
  const cv::Mat& image1;
  const cv::Mat& image2;
  const cv::Mat& flow;
  const cv::Mat& floor_flow;
  const FloorLayerCheckOptions& options;
};

/// The floor hypothesis's squared differences (I₂(y + w_F(y)) − I₁(y))² as integral images (CV_64F,
/// one row and column larger): their sums and how many pixels have one (the floor flow defined and
/// the match inside image 2), so that a window's mean costs four lookups.
struct FloorEvidence {
  cv::Mat sum, count;
};

/// Computed where `where` (CV_8UC1) is non-zero, zero (no sample) elsewhere.
FloorEvidence FloorDifferences(const Inputs& in, const cv::Mat& where) {
  const int w = in.image1.cols, h = in.image1.rows;
  cv::Mat squared(h, w, CV_32FC1), valid(h, w, CV_32FC1);
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    for (int l = rows.start; l < rows.end; ++l) {
      const cv::Vec2f* wf = in.floor_flow.ptr<cv::Vec2f>(l);
      const unsigned char* i1 = in.image1.ptr(l);
      const unsigned char* needed = where.ptr(l);
      float* sq = squared.ptr<float>(l);
      float* ok = valid.ptr<float>(l);
      for (int k = 0; k < w; ++k) {
        const float d =
            needed[k] ? Bilinear(in.image2, k + wf[k][0], l + wf[k][1]) - i1[k] : std::nanf("");
        ok[k] = std::isnan(d) ? 0.0f : 1.0f;
        sq[k] = std::isnan(d) ? 0.0f : d * d;
      }
    }
  });
  FloorEvidence e;
  cv::integral(squared, e.sum, CV_64F);
  cv::integral(valid, e.count, CV_64F);
  return e;
}

/// The window W(k, l), clipped to the image.
struct Window {
  int l0, l1, k0, k1;
  Window(const Inputs& in, int k, int l)
      : l0(std::max(0, l - in.options.window_half_height_px)),
        l1(std::min(in.image1.rows - 1, l + in.options.window_half_height_px)),
        k0(std::max(0, k - in.options.window_half_width_px)),
        k1(std::min(in.image1.cols - 1, k + in.options.window_half_width_px)) {}
  /// The window's total of an integral image.
  double Total(const cv::Mat& integral) const {
    return integral.at<double>(l1 + 1, k1 + 1) - integral.at<double>(l0, k1 + 1) -
           integral.at<double>(l1 + 1, k0) + integral.at<double>(l0, k0);
  }
};

/// Whether the window's residual under the floor's flow plus delta (the nearest hypothesis), the
/// mean over the samples whose floor flow is defined and whose match lies in image 2, is at least
/// r_floor; false when no sample counts. Stops as soon as the sum reaches r_floor times the
/// window's size: later samples only add to it, and they are at most that many, so the mean can
/// no longer fall below r_floor (the answer is the full sum's).
bool NearestFitsNoBetter(const Inputs& in, const Window& w, cv::Vec2f delta, double r_floor) {
  const double enough = r_floor * (w.l1 - w.l0 + 1) * (w.k1 - w.k0 + 1);
  double sum = 0.0;
  int n = 0;
  for (int ll = w.l0; ll <= w.l1; ++ll) {
    const cv::Vec2f* wf = in.floor_flow.ptr<cv::Vec2f>(ll);
    const unsigned char* i1 = in.image1.ptr(ll);
    for (int kk = w.k0; kk <= w.k1; ++kk) {
      const float i2 = Bilinear(in.image2, kk + wf[kk][0] + delta[0], ll + wf[kk][1] + delta[1]);
      if (std::isnan(i2)) continue;  // also a NaN floor flow
      const double d = i2 - i1[kk];
      sum += d * d;
      ++n;
      if (sum >= enough) return true;
    }
  }
  return n > 0 && sum / n >= r_floor;
}

/// Whether obstacle pixel (k, l) is given to the floor.
bool FloorExplains(const Inputs& in, const FloorEvidence& floor, int k, int l) {
  const Window window(in, k, l);
  const double n = window.Total(floor.count);
  if (!(n > 0.5)) return false;  // no sample of the floor hypothesis
  const double r_floor = window.Total(floor.sum) / n;
  if (!(r_floor <= in.options.max_floor_residual)) return false;
  const cv::Vec2f* w = in.flow.ptr<cv::Vec2f>(l);
  const cv::Vec2f* wf = in.floor_flow.ptr<cv::Vec2f>(l);
  const cv::Vec2f f0 = wf[k];
  const float norm = std::hypot(f0[0], f0[1]);
  if (!(norm > 0.0f)) return false;  // no floor parallax to compare along
  // The nearest surface the pixel's ramp rises to: from x along the row, each way, as long as the
  // parallax beyond the floor (along ŵ_F(x)) does not fall more than ramp_tolerance_px below the
  // highest met so far, within search_half_width_px; the higher of the two ends.
  const auto excess = [&](int kk) {
    const cv::Vec2f d = w[kk] - wf[kk];
    return (d[0] * f0[0] + d[1] * f0[1]) / norm;
  };
  const float own_excess = excess(k);
  if (std::isnan(own_excess)) return false;
  float best = own_excess;
  cv::Vec2f delta = w[k] - f0;
  const int r = in.options.search_half_width_px;
  const float tolerance = static_cast<float>(in.options.ramp_tolerance_px);
  for (const int step : {-1, 1}) {
    float top = own_excess;
    for (int kk = k + step; kk >= 0 && kk < in.flow.cols && std::abs(kk - k) <= r; kk += step) {
      const float e = excess(kk);
      if (!(e >= top - tolerance)) break;  // also NaN: the ramp ends
      if (e > top) {
        top = e;
        if (e > best) {
          best = e;
          delta = w[kk] - wf[kk];
        }
      }
    }
  }
  // Only a pixel of a ramp is tested: one that moves (nearly) as the nearest surface does belongs
  // to it, however well the floor fits it.
  if (!(best >= in.options.min_nearest_parallax_fraction * norm &&
        own_excess <= in.options.max_own_parallax_fraction * best)) {
    return false;
  }
  return NearestFitsNoBetter(in, window, delta, r_floor);
}

}  // namespace

std::string FloorLayerCheckOptions::Problems() const {
  std::ostringstream out;
  if (search_half_width_px < 0) {
    out << "search_half_width_px must be >= 0, is " << search_half_width_px << "\n";
  }
  if (window_half_width_px < 0) {
    out << "window_half_width_px must be >= 0, is " << window_half_width_px << "\n";
  }
  if (window_half_height_px < 0) {
    out << "window_half_height_px must be >= 0, is " << window_half_height_px << "\n";
  }
  if (!(max_floor_residual >= 0.0) || !std::isfinite(max_floor_residual)) {
    out << "max_floor_residual must be finite and >= 0, is " << max_floor_residual << "\n";
  }
  if (!(uniform_max_eigenvalue >= 0.0) || !std::isfinite(uniform_max_eigenvalue)) {
    out << "uniform_max_eigenvalue must be finite and >= 0, is " << uniform_max_eigenvalue << "\n";
  }
  if (!(ramp_tolerance_px >= 0.0) || !std::isfinite(ramp_tolerance_px)) {
    out << "ramp_tolerance_px must be finite and >= 0, is " << ramp_tolerance_px << "\n";
  }
  if (!(min_nearest_parallax_fraction >= 0.0) || !std::isfinite(min_nearest_parallax_fraction)) {
    out << "min_nearest_parallax_fraction must be finite and >= 0, is "
        << min_nearest_parallax_fraction << "\n";
  }
  if (!(max_own_parallax_fraction >= 0.0 && max_own_parallax_fraction <= 1.0)) {
    out << "max_own_parallax_fraction must lie in [0, 1], is " << max_own_parallax_fraction << "\n";
  }
  if (uniform_min_area_px < 1) {
    out << "uniform_min_area_px must be >= 1, is " << uniform_min_area_px << "\n";
  }
  if (uniform_edge_reach_px < 0) {
    out << "uniform_edge_reach_px must be >= 0, is " << uniform_edge_reach_px << "\n";
  }
  return out.str();
}

void FloorLayerCheckOptions::Validate() const {
  const std::string p = Problems();
  if (!p.empty()) throw std::invalid_argument("FloorLayerCheckOptions:\n" + p);
}

int ClearFloorExplainedObstacles(cv::Mat& map, const cv::Mat& image1, const cv::Mat& image2,
                                 const cv::Mat& flow, const cv::Mat& floor_flow,
                                 const FloorLayerCheckOptions& options) {
  options.Validate();
  if (map.empty() || map.type() != CV_32FC1) {
    throw std::invalid_argument("ClearFloorExplainedObstacles: map must be a non-empty CV_32FC1");
  }
  const cv::Size size = map.size();
  if (size.width < 2 || size.height < 2) {
    throw std::invalid_argument("ClearFloorExplainedObstacles: the map must be at least 2×2 px");
  }
  if (image1.type() != CV_8UC1 || image2.type() != CV_8UC1 || image1.size() != size ||
      image2.size() != size) {
    throw std::invalid_argument(
        "ClearFloorExplainedObstacles: both images must be CV_8UC1 of the map's size");
  }
  if (flow.type() != CV_32FC2 || floor_flow.type() != CV_32FC2 || flow.size() != size ||
      floor_flow.size() != size) {
    throw std::invalid_argument(
        "ClearFloorExplainedObstacles: flow and floor_flow must be CV_32FC2 of the map's size");
  }
  const Inputs in{image1, image2, flow, floor_flow, options};
  // The floor hypothesis is read within the windows of the obstacle pixels only.
  cv::Mat windows;
  cv::dilate(
      ObstacleMask(map), windows,
      cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * options.window_half_width_px + 1,
                                                         2 * options.window_half_height_px + 1)));
  const FloorEvidence floor = FloorDifferences(in, windows);
  // Decisions read the flows and images only, never the map's other pixels: rows are
  // independent, and each row's count is kept apart and summed in order.
  std::vector<int> cleared(static_cast<std::size_t>(size.height), 0);
  ForRowRanges(size.height, size.width, [&](const cv::Range& rows) {
    for (int l = rows.start; l < rows.end; ++l) {
      float* m = map.ptr<float>(l);
      for (int k = 0; k < size.width; ++k) {
        if (!(m[k] >= kDefaultObstacleThreshold) || !FloorExplains(in, floor, k, l)) {
          continue;
        }
        m[k] = 0.0f;
        ++cleared[static_cast<std::size_t>(l)];
      }
    }
  });
  return std::accumulate(cleared.begin(), cleared.end(), 0);
}

cv::Mat ObstacleMapFromPair(const cv::Mat& depth_m, const PinholeCamera& camera,
                            const FloorPlane& floor, const PairEvidence& pair,
                            const ObstacleMapOptions& map_options,
                            const FloorLayerCheckOptions& options, cv::Mat* basic) {
  options.Validate();
  ObstacleMapOptions unfilled = map_options;
  unfilled.fill_unknown_min_obstacle_fraction = 2.0;  // > 1: BasicObstacleMap does not fill
  cv::Mat map = BasicObstacleMap(depth_m, camera, floor, unfilled);
  if (basic != nullptr) {
    *basic = map.clone();
    if (map_options.fill_unknown_min_obstacle_fraction <= 1.0) {
      FillEnclosedUnknown(*basic, map_options.fill_unknown_min_obstacle_fraction);
    }
  }
  cv::Mat read;  // where the check reads the floor's flow
  cv::dilate(ObstacleMask(map), read,
             cv::getStructuringElement(
                 cv::MORPH_RECT,
                 cv::Size(2 * (options.search_half_width_px + options.window_half_width_px) + 1,
                          2 * options.window_half_height_px + 1)));
  const cv::Mat floor_flow =
      FloorPriorFlow(camera, floor, pair.X_C2C1, kDefaultPriorMaxDepth_m, read);
  ClearFloorExplainedObstacles(map, pair.image1, pair.image2, pair.flow, floor_flow, options);
  if (map_options.fill_unknown_min_obstacle_fraction <= 1.0) {
    FillEnclosedUnknown(map, map_options.fill_unknown_min_obstacle_fraction);
  }
  if (options.uniform_max_eigenvalue > 0.0) {
    FillUniformUnknown(map, pair.larger_eigenvalue, options.uniform_max_eigenvalue,
                       options.uniform_min_area_px, options.uniform_edge_reach_px);
  }
  return map;
}

}  // namespace fbn::nav
