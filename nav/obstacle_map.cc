#include "nav/obstacle_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

namespace fbn::nav {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

bool IsValidDepth(float z_m, double max_depth_m) {
  return std::isfinite(z_m) && z_m != kInvalidDepth_m && z_m > 0.0f && z_m <= max_depth_m;
}

/// Median of the valid depths in a side × side window around each valid pixel. Near the image
/// border the window shrinks symmetrically (a one-sided window would bias the median on a
/// slanted surface).
cv::Mat ValidMedian(const cv::Mat& depth_m, int side_px, double max_depth_m) {
  const int half = side_px / 2;
  cv::Mat out(depth_m.size(), CV_32FC1, cv::Scalar(kInvalidDepth_m));
  std::vector<float> window;
  window.reserve(static_cast<std::size_t>(side_px) * side_px);
  for (int l = 0; l < depth_m.rows; ++l) {
    const int half_l = std::min({half, l, depth_m.rows - 1 - l});
    for (int k = 0; k < depth_m.cols; ++k) {
      if (!IsValidDepth(depth_m.at<float>(l, k), max_depth_m)) continue;
      const int half_k = std::min({half, k, depth_m.cols - 1 - k});
      window.clear();
      for (int j = l - half_l; j <= l + half_l; ++j) {
        const float* row = depth_m.ptr<float>(j);
        for (int i = k - half_k; i <= k + half_k; ++i) {
          if (IsValidDepth(row[i], max_depth_m)) window.push_back(row[i]);
        }
      }
      const auto middle = window.begin() + static_cast<std::ptrdiff_t>(window.size() / 2);
      std::nth_element(window.begin(), middle, window.end());
      out.at<float>(l, k) = *middle;
    }
  }
  return out;
}

/// One row of the points X = Z·p, p = (x_of_k[k], y, 1), for k < w: NaN where the depth z[k] is
/// invalid; known[k] says whether X[k] is finite. The arrays must not overlap.
void PointsRow(const float* __restrict z, const double* __restrict x_of_k, double y, int w,
               double max_depth_m, Eigen::Vector3d* __restrict X, unsigned char* __restrict known) {
  for (int k = 0; k < w; ++k) {
    X[k] = IsValidDepth(z[k], max_depth_m)
               ? Eigen::Vector3d(z[k] * Eigen::Vector3d(x_of_k[k], y, 1.0))
               : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    known[k] = X[k].allFinite();
  }
}

double Ramp(double value, double start, double end) {
  return std::clamp((value - start) / (end - start), 0.0, 1.0);
}

/// out[k] = a[k] | b[k] | c[k] for k < n; out must not overlap the inputs.
void ColumnsAny(const unsigned char* a, const unsigned char* b, const unsigned char* c, int n,
                unsigned char* __restrict out) {
  for (int k = 0; k < n; ++k) out[k] = a[k] | b[k] | c[k];
}

/// out[k] = 255 where test(in[k]) holds, else 0, for k < n. The pointers must not overlap
/// (__restrict: a store through unsigned char may otherwise alias anything, and the loop reloads).
template <typename Test>
void MaskRow(const float* __restrict in, int n, Test test, unsigned char* __restrict out) {
  for (int k = 0; k < n; ++k) out[k] = test(in[k]) ? 255 : 0;
}

/// CV_8UC1, 255 where test(map value) holds, else 0; map must be non-empty CV_32FC1.
template <typename Test>
cv::Mat MaskWhere(const cv::Mat& map, const char* function, Test test) {
  if (map.empty() || map.type() != CV_32FC1) {
    throw std::invalid_argument(std::string(function) + ": map must be a non-empty CV_32FC1 image");
  }
  cv::Mat mask(map.size(), CV_8UC1);
  for (int l = 0; l < map.rows; ++l) MaskRow(map.ptr<float>(l), map.cols, test, mask.ptr(l));
  return mask;
}

bool CheckRange(std::ostringstream& out, const char* name, double value, double lo) {
  if (!std::isfinite(value) || !(value >= lo)) {
    out << name << " must be finite and >= " << lo << ", is " << value << "\n";
    return false;
  }
  return true;
}

}  // namespace

ObstacleMapOptions ObstacleMapOptions::ForExactDepth() {
  ObstacleMapOptions o;
  o.depth_median_px = 0;
  o.derivative_step_px = 1;
  o.height_free_m = 0.005;
  o.height_obstacle_m = 0.01;
  o.unknown_bottom_rows = 0;
  return o;
}

std::string ObstacleMapOptions::Problems() const {
  std::ostringstream out;
  if (depth_median_px < 0 || (depth_median_px > 1 && depth_median_px % 2 == 0)) {
    out << "depth_median_px must be 0, 1 or odd, is " << depth_median_px << "\n";
  }
  if (derivative_step_px < 1) {
    out << "derivative_step_px must be >= 1, is " << derivative_step_px << "\n";
  }
  if (CheckRange(out, "slope_free_rad", slope_free_rad, 0.0) &&
      CheckRange(out, "slope_obstacle_rad", slope_obstacle_rad, 0.0) &&
      !(slope_obstacle_rad > slope_free_rad)) {
    out << "slope_obstacle_rad must exceed slope_free_rad, are " << slope_obstacle_rad << " and "
        << slope_free_rad << "\n";
  }
  if (CheckRange(out, "height_free_m", height_free_m, 0.0) &&
      CheckRange(out, "height_obstacle_m", height_obstacle_m, 0.0) &&
      !(height_obstacle_m > height_free_m)) {
    out << "height_obstacle_m must exceed height_free_m, are " << height_obstacle_m << " and "
        << height_free_m << "\n";
  }
  if (std::isnan(fill_unknown_min_obstacle_fraction) || fill_unknown_min_obstacle_fraction < 0.0) {
    out << "fill_unknown_min_obstacle_fraction must be >= 0, is "
        << fill_unknown_min_obstacle_fraction << "\n";
  }
  CheckRange(out, "height_tolerance_per_m", height_tolerance_per_m, 0.0);
  if (!(max_depth_m > 0.0)) out << "max_depth_m must be > 0, is " << max_depth_m << "\n";
  if (unknown_bottom_rows < 0) {
    out << "unknown_bottom_rows must be >= 0, is " << unknown_bottom_rows << "\n";
  }
  return out.str();
}

void ObstacleMapOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad ObstacleMapOptions:\n" + problems);
}

cv::Mat BasicObstacleMap(const cv::Mat& depth_m, const PinholeCamera& camera,
                         const FloorPlane& floor, const ObstacleMapOptions& options) {
  options.Validate();
  if (depth_m.empty() || depth_m.type() != CV_32FC1) {
    throw std::invalid_argument("BasicObstacleMap: depth must be a non-empty CV_32FC1 image");
  }
  if (depth_m.cols != camera.width_px() || depth_m.rows != camera.height_px()) {
    throw std::invalid_argument("BasicObstacleMap: depth is " + std::to_string(depth_m.cols) + "x" +
                                std::to_string(depth_m.rows) + ", the camera " +
                                std::to_string(camera.width_px()) + "x" +
                                std::to_string(camera.height_px()));
  }
  const cv::Mat z_m = options.depth_median_px > 1
                          ? ValidMedian(depth_m, options.depth_median_px, options.max_depth_m)
                          : depth_m;
  const int w = depth_m.cols, h = depth_m.rows;
  // X = Z·p per pixel; NaN marks unknown, and `known` says which are finite.
  std::vector<Eigen::Vector3d> X(static_cast<std::size_t>(w) * h);
  std::vector<unsigned char> known(X.size());
  // p = K⁻¹(k, l, 1) = ((k − c_x)/α_x, (l − c_y)/α_y, 1), its two coordinates per column and row.
  std::vector<double> x_of_k(w), y_of_l(h);
  for (int k = 0; k < w; ++k) x_of_k[k] = camera.Normalized(k, 0).x();
  for (int l = 0; l < h; ++l) y_of_l[l] = camera.Normalized(0, l).y();
  // Every pixel on its own: rows may go to different threads, the same bytes.
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& range) {
    for (int l = range.start; l < range.end; ++l) {
      const std::size_t i0 = static_cast<std::size_t>(l) * w;
      PointsRow(z_m.ptr<float>(l), x_of_k.data(), y_of_l[l], w, options.max_depth_m, X.data() + i0,
                known.data() + i0);
    }
  });
  // The shorter of the forward and backward difference along (dk, dl); NaN if neither exists.
  // Squares within this factor of each other may have equal roots: their roots are compared.
  constexpr double kCloseSquares = 1.0 - 1e-12;
  const int step = options.derivative_step_px;
  auto derivative = [&](int k, int l, int dk, int dl) {
    const Eigen::Vector3d& x0 = X[static_cast<std::size_t>(l) * w + k];
    Eigen::Vector3d best = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    double best_squared = std::numeric_limits<double>::infinity();
    for (int sign : {1, -1}) {
      const int kk = k + sign * step * dk, ll = l + sign * step * dl;
      if (kk < 0 || ll < 0 || kk >= w || ll >= h) continue;
      const std::size_t j = static_cast<std::size_t>(ll) * w + kk;
      if (!known[j]) continue;
      const Eigen::Vector3d d = sign * (X[j] - x0);
      // ‖d‖ < best, without the square roots where the squares settle it: √ is monotone, so a
      // larger square never wins, and a clearly smaller one always does.
      const double squared = d.squaredNorm();
      if (!(squared <= best_squared)) continue;
      if (squared > best_squared * kCloseSquares) {
        const double norm = std::sqrt(squared);
        if (!(norm < std::sqrt(best_squared))) continue;
      }
      best_squared = squared;
      best = d;
    }
    return best;
  };
  // acos is monotone: tilts whose cosine lies clearly (kSlopeCosMargin) beyond cos of a ramp's
  // end have that end's ramp value, 0 or 1, without acos (the ramp clamps them there).
  constexpr double kSlopeCosMargin = 1e-9;
  const double cos_free = std::cos(options.slope_free_rad) + kSlopeCosMargin;
  const double cos_obstacle = std::cos(options.slope_obstacle_rad) - kSlopeCosMargin;
  const Eigen::Vector3d& N = floor.normal_C();
  // Most pixels are clearly floor or clearly obstacle, which the unnormalised normal m = ∂X/∂k ×
  // ∂X/∂l settles without its square root and divisions. With ν = ‖m‖ as computed, the cosine
  // the full computation gives is c = ±(m/ν)·N, + when m·X < 0; its rounding error is below
  // 1e-15·‖N‖ (the divisions and the two dot products, each within a few units of 2⁻⁵³ of
  // Σ|mᵢNᵢ|/ν ≤ ‖N‖, plus ν's own rounding). So when m·X is clearly non-zero (beyond kSignMargin of
  // Σ|mᵢXᵢ|, which the rounding of both dot products stays far within) it gives the sign, and with
  // t = ±m·N: t/ν beyond cos_free or cos_obstacle by kShortcutMargin·‖N‖ puts c beyond it too —
  // tested on squares, t² against (cos·(1 ± 1e-12))²·‖m‖², which covers the square root's
  // rounding. Those pixels take the branch c would take; all others take the full computation.
  constexpr double kSignMargin = 1e-9;
  constexpr double kShortcutMargin = 2e-9;
  const double n_norm = N.norm();
  const bool shortcuts = n_norm > 0.5 && n_norm < 2.0;
  const double hi = cos_free + kShortcutMargin * n_norm;
  const double lo = cos_obstacle - kShortcutMargin * n_norm;
  // Beyond hi: c > cos_free even clamped to 1; below lo (> 0): c < cos_obstacle.
  const bool free_shortcut = shortcuts && hi > 0.0 && hi < 1.0;
  const bool obstacle_shortcut = shortcuts && lo > 0.0;
  const double hi2 = hi * hi * (1.0 + 1e-12), lo2 = lo * lo * (1.0 - 1e-12);
  // The height ramp of point x0, and the map's value where the slope ramp is 0.
  // At or below the ramp's start it is 0 (or −0 on underflow, which the maximum with a slope ramp
  // ≥ 0 treats alike), without its division.
  auto height_ramp = [&](const Eigen::Vector3d& x0) {
    const double height_m = std::abs(N.dot(x0) - floor.n_dot_p_floor_m());
    const double tolerance_m = options.height_tolerance_per_m * x0.z();
    const double start = options.height_free_m + tolerance_m;
    const double end = options.height_obstacle_m + tolerance_m;
    if (height_m <= start && end > start) return 0.0;
    return Ramp(height_m, start, end);
  };
  cv::Mat map(h, w, CV_32FC1, cv::Scalar(kNan));
  // Every pixel on its own: rows may go to different threads, the same bytes.
  const int rows = std::max(0, h - options.unknown_bottom_rows);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range) {
    for (int l = range.start; l < range.end; ++l) {
      float* out = map.ptr<float>(l);
      for (int k = 0; k < w; ++k) {
        const std::size_t i = static_cast<std::size_t>(l) * w + k;
        if (!known[i]) continue;
        const Eigen::Vector3d& x0 = X[i];
        const Eigen::Vector3d dk = derivative(k, l, 1, 0);
        const Eigen::Vector3d dl = derivative(k, l, 0, 1);
        Eigen::Vector3d n = dk.cross(dl);
        // ‖n‖ = √‖n‖² is finite and > 0 exactly when ‖n‖² is.
        const double squared = n.squaredNorm();
        if (!std::isfinite(squared) || !(squared > 0.0)) continue;
        if (shortcuts) {
          const double a = n.dot(x0);
          const double a_bound =
              std::abs(n.x() * x0.x()) + std::abs(n.y() * x0.y()) + std::abs(n.z() * x0.z());
          if (std::abs(a) > kSignMargin * a_bound) {
            const double t = a > 0.0 ? -n.dot(N) : n.dot(N);
            if (obstacle_shortcut && (t < 0.0 || t * t < lo2 * squared)) {
              out[k] = 1.0f;
              continue;
            }
            if (free_shortcut && t > 0.0 && t * t > hi2 * squared) {
              out[k] = static_cast<float>(std::max(0.0, height_ramp(x0)));
              continue;
            }
          }
        }
        const double norm = n.norm();
        n /= norm;
        if (n.dot(x0) > 0.0) n = -n;  // towards the camera, which sits at the origin of C
        const double cos_slope = std::clamp(n.dot(N), -1.0, 1.0);
        if (cos_slope < cos_obstacle) {
          out[k] = 1.0f;  // the slope ramp is 1, and so is the maximum
          continue;
        }
        const double slope_ramp =
            cos_slope > cos_free
                ? 0.0
                : Ramp(std::acos(cos_slope), options.slope_free_rad, options.slope_obstacle_rad);
        out[k] = static_cast<float>(std::max(slope_ramp, height_ramp(x0)));
      }
    }
  });
  if (options.fill_unknown_min_obstacle_fraction <= 1.0) {
    FillEnclosedUnknown(map, options.fill_unknown_min_obstacle_fraction);
  }
  return map;
}

void FillEnclosedUnknown(cv::Mat& map, double min_fraction) {
  const cv::Mat unknown = UnknownMask(map);  // checks the map
  cv::Mat component;
  const int count = cv::connectedComponents(unknown, component, 8, CV_32S);
  std::vector<long> border(count, 0), obstacle(count, 0);
  // Whether a row has unknown pixels: a known pixel with none in its own or the adjacent rows
  // borders no region.
  std::vector<unsigned char> row_unknown(map.rows);
  for (int l = 0; l < map.rows; ++l) row_unknown[l] = cv::countNonZero(unknown.row(l)) > 0;
  // Per column of a row: whether it or the rows beside it are unknown there.
  std::vector<unsigned char> near_unknown(map.cols);
  for (int l = 0; l < map.rows; ++l) {
    if (!row_unknown[l] && !(l > 0 && row_unknown[l - 1]) &&
        !(l + 1 < map.rows && row_unknown[l + 1])) {
      continue;
    }
    const float* row = map.ptr<float>(l);
    ColumnsAny(unknown.ptr(std::max(l - 1, 0)), unknown.ptr(l),
               unknown.ptr(std::min(l + 1, map.rows - 1)), map.cols, near_unknown.data());
    for (int k = 0; k < map.cols; ++k) {
      const float v = row[k];
      if (std::isnan(v)) continue;
      // Each unknown region next to this pixel counts it once; without unknown neighbours: none.
      if (!(near_unknown[std::max(k - 1, 0)] | near_unknown[k] |
            near_unknown[std::min(k + 1, map.cols - 1)])) {
        continue;
      }
      int seen[8] = {};
      int seen_count = 0;
      for (int dl = -1; dl <= 1; ++dl) {
        const int ll = l + dl;
        if (ll < 0 || ll >= map.rows) continue;
        const int* labels = component.ptr<int>(ll);
        for (int dk = -1; dk <= 1; ++dk) {
          const int kk = k + dk;
          if (kk < 0 || kk >= map.cols) continue;
          const int c = labels[kk];
          if (c == 0 || std::find(seen, seen + seen_count, c) != seen + seen_count) continue;
          seen[seen_count++] = c;
          ++border[c];
          if (v >= kDefaultObstacleThreshold) ++obstacle[c];
        }
      }
    }
  }
  std::vector<unsigned char> fill(count, 0);
  for (int c = 1; c < count; ++c)
    fill[c] = border[c] > 0 && obstacle[c] >= min_fraction * border[c];
  for (int l = 0; l < map.rows; ++l) {
    if (!row_unknown[l]) continue;
    const int* labels = component.ptr<int>(l);
    float* row = map.ptr<float>(l);
    for (int k = 0; k < map.cols; ++k) {
      if (fill[labels[k]]) row[k] = 1.0f;
    }
  }
}

void FillUniformUnknown(cv::Mat& map, const cv::Mat& larger_eigenvalue, double max_eigenvalue,
                        int min_area_px, int edge_reach_px) {
  if (larger_eigenvalue.type() != CV_32FC1 || larger_eigenvalue.size() != map.size()) {
    throw std::invalid_argument(
        "FillUniformUnknown: larger_eigenvalue must be CV_32FC1 of the map's size");
  }
  cv::Mat uniform = UnknownMask(map);
  for (int l = 0; l < map.rows; ++l) {
    const float* e = larger_eigenvalue.ptr<float>(l);
    unsigned char* u = uniform.ptr(l);
    for (int k = 0; k < map.cols; ++k) u[k] = u[k] && e[k] < max_eigenvalue ? 255 : 0;
  }
  cv::Mat component, stats, centroids;
  cv::connectedComponentsWithStats(uniform, component, stats, centroids, 8, CV_32S);
  cv::Mat filled(map.size(), CV_8UC1, cv::Scalar(0));
  for (int l = 0; l < map.rows; ++l) {
    const int* c = component.ptr<int>(l);
    unsigned char* f = filled.ptr(l);
    for (int k = 0; k < map.cols; ++k) {
      f[k] = c[k] != 0 && stats.at<int>(c[k], cv::CC_STAT_AREA) >= min_area_px ? 255 : 0;
    }
  }
  // The region's rim: the unknown pixels within edge_reach_px of it, where the structure tensor's
  // window straddles the region's outline.
  if (edge_reach_px > 0) {
    cv::dilate(filled, filled,
               cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                         cv::Size(2 * edge_reach_px + 1, 2 * edge_reach_px + 1)));
  }
  for (int l = 0; l < map.rows; ++l) {
    const unsigned char* f = filled.ptr(l);
    float* row = map.ptr<float>(l);
    for (int k = 0; k < map.cols; ++k) {
      if (f[k] && std::isnan(row[k])) row[k] = 1.0f;
    }
  }
}

cv::Mat ObstacleMask(const cv::Mat& map, double threshold) {
  return MaskWhere(map, "ObstacleMask", [threshold](float v) { return v >= threshold; });
}

cv::Mat UnknownMask(const cv::Mat& map) {
  return MaskWhere(map, "UnknownMask", [](float v) { return std::isnan(v); });
}

}  // namespace fbn::nav
