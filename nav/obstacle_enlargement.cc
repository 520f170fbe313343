#include "nav/obstacle_enlargement.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <compare>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core/utility.hpp>

#include "nav/flow_prior.h"

namespace fbn::nav {
namespace {

/// Below this length of the optical axis projected on the floor there is no forward direction.
constexpr double kMinForwardNorm = 1e-6;

/// Rows whose floor flow moves less than this vertically keep every sample of the sweep in the row.
constexpr double kMaxInRowDrift_px = 0.49;

/// Turns a pixel's swept samples into table runs (ObstacleEnlarger).
class RunWriter {
 public:
  RunWriter(int width_px, int height_px, int row_levels, std::vector<std::uint32_t>& first,
            std::vector<std::uint16_t>& delta)
      : w_(width_px), h_(height_px), row_levels_(row_levels), first_(first), delta_(delta) {}

  /// Pixels k ∈ [a, b] of row l (a ≤ b), for the current pixel.
  void RowRun(int l, int a, int b) { pending_.push_back({false, l, a, b}); }

  /// Pixels l ∈ [a, b] of column k (a ≤ b), for the current pixel.
  void ColumnRun(int k, int a, int b) { pending_.push_back({true, k, a, b}); }

  /// Writes the current pixel's runs: those of one row (column) that overlap or touch become one,
  /// which covers the same pixels.
  void EndPixel() {
    std::sort(pending_.begin(), pending_.end());
    for (std::size_t i = 0; i < pending_.size();) {
      Interval merged = pending_[i];
      for (++i; i < pending_.size() && pending_[i].column == merged.column &&
                pending_[i].line == merged.line && pending_[i].a <= merged.b + 1;
           ++i) {
        merged.b = std::max(merged.b, pending_[i].b);
      }
      const int t = Level(merged.b - merged.a + 1);
      const std::int64_t line_start =
          merged.column ? Flat(row_levels_ + t) + static_cast<std::int64_t>(merged.line) * h_
                        : Flat(t) + static_cast<std::int64_t>(merged.line) * w_;
      Emit(line_start + merged.a, merged.b - (1 << t) + 1 - merged.a);
    }
    pending_.clear();
  }

  /// The pixels of `path` (x = k, y = l), as maximal row intervals or as maximal column
  /// intervals, whichever are fewer. Each interval grows only by pixels next to it or inside
  /// it, so the runs cover exactly the path's pixels, in any order.
  void PathRuns(const std::vector<cv::Point>& path) {
    if (path.empty()) return;
    if (Intervals(path, false, nullptr) <= Intervals(path, true, nullptr)) {
      Intervals(path, false, this);
    } else {
      Intervals(path, true, this);
    }
  }

 private:
  static int Level(int length) {
    int t = 0;
    while ((2 << t) <= length) ++t;
    return t;
  }
  std::int64_t Flat(int level) const { return static_cast<std::int64_t>(level) * w_ * h_; }
  void Emit(std::int64_t first, int delta) {
    first_.push_back(static_cast<std::uint32_t>(first));
    delta_.push_back(static_cast<std::uint16_t>(delta));
  }

  /// The number of maximal intervals along rows (by_column false) or columns; emits them to
  /// `out` when set.
  static int Intervals(const std::vector<cv::Point>& path, bool by_column, RunWriter* out) {
    int count = 0;
    auto line = [&](const cv::Point& p) { return by_column ? p.x : p.y; };
    auto along = [&](const cv::Point& p) { return by_column ? p.y : p.x; };
    int current = line(path[0]), lo = along(path[0]), hi = lo;
    auto flush = [&] {
      ++count;
      if (out == nullptr) return;
      if (by_column) {
        out->ColumnRun(current, lo, hi);
      } else {
        out->RowRun(current, lo, hi);
      }
    };
    for (std::size_t i = 1; i < path.size(); ++i) {
      const int c = line(path[i]), v = along(path[i]);
      if (c == current && v >= lo - 1 && v <= hi + 1) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        continue;
      }
      flush();
      current = c;
      lo = hi = v;
    }
    flush();
    return count;
  }

  struct Interval {
    bool column;  ///< of a column (else of a row)
    int line;     ///< the row l or column k
    int a, b;     ///< first and last pixel along it
    auto operator<=>(const Interval&) const = default;
  };

  int w_, h_, row_levels_;
  std::vector<Interval> pending_;
  std::vector<std::uint32_t>& first_;
  std::vector<std::uint16_t>& delta_;
};

/// Levels of a sparse table over n entries: 2ᵗ ≤ n.
int SparseLevels(int n) {
  int levels = 1;
  while ((2 << (levels - 1)) <= n) ++levels;
  return levels;
}

/// Lines [range.start, range.end) of a sparse table of maxima (lines × n entries a level,
/// level 0 filled): T[t](i) = max(T[t − 1](i), T[t − 1](i + 2ᵗ⁻¹)) wherever both exist.
void BuildLevels(const cv::Range& range, float* level0, int lines, int n, int levels) {
  const std::size_t plane_size = static_cast<std::size_t>(lines) * n;
  for (int line = range.start; line < range.end; ++line) {
    for (int t = 1; t < levels; ++t) {
      const int half = 1 << (t - 1);
      const float* prev = level0 + (t - 1) * plane_size + static_cast<std::size_t>(line) * n;
      float* next = level0 + t * plane_size + static_cast<std::size_t>(line) * n;
      for (int i = 0; i + 2 * half <= n; ++i) next[i] = std::max(prev[i], prev[i + half]);
    }
  }
}

/// The runs as two arrays: run j is max(T[first[j]], T[first[j] + delta[j]]).
struct SplitRuns {
  const std::uint32_t* first;
  const std::uint16_t* delta;
  float operator()(const float* table, std::int32_t j) const {
    const float* t = table + first[j];
    return std::max(t[0], t[delta[j]]);
  }
};

/// Bits of a packed run's table index (the low bits; its delta in the 9 above): enough for
/// 640×480 (19 table levels, 5.8 M entries, deltas below 2⁹).
constexpr int kPackedIndexBits = 23;
constexpr std::uint32_t kPackedIndexMask = (std::uint32_t{1} << kPackedIndexBits) - 1;

/// The runs packed into one word each: the table index in the low kPackedIndexBits bits, the
/// delta above.
struct PackedRuns {
  const std::uint32_t* packed;
  float operator()(const float* table, std::int32_t j) const {
    const std::uint32_t p = packed[j];
    const float* t = table + (p & kPackedIndexMask);
    return std::max(t[0], t[p >> kPackedIndexBits]);
  }
};

/// Rows [range.start, range.end) of ObstacleEnlarger::Enlarge: each pixel's largest run
/// maximum s, then I′ = max(I, s), or s where I is unknown and s ≥ obstacle_threshold. With
/// `in_order`, the runs' maxima are taken one after the other in run order, which fixes the sign
/// of a zero maximum when +0 and −0 tie; without, in two interleaved chains (twice the
/// throughput), which gives the same bits when the table holds no −0.
template <typename Runs>
void EnlargeRows(const cv::Range& range, const cv::Mat& obstacle_map, const float* table,
                 const std::int32_t* pixel_begin, const Runs& run, double obstacle_threshold,
                 bool in_order, cv::Mat& enlarged) {
  const int w = obstacle_map.cols;
  constexpr float kMinusInf = -std::numeric_limits<float>::infinity();
  for (int l = range.start; l < range.end; ++l) {
    const float* in = obstacle_map.ptr<float>(l);
    float* out = enlarged.ptr<float>(l);
    const std::int32_t* begin = pixel_begin + static_cast<std::size_t>(l) * w;
    for (int k = 0; k < w; ++k) {
      // The largest known value this pixel sees along any swept move.
      float s = kMinusInf;
      std::int32_t j = begin[k];
      const std::int32_t end = begin[k + 1];
      if (!in_order) {
        float s1 = kMinusInf;
        for (; j + 1 < end; j += 2) {
          s = std::max(s, run(table, j));
          s1 = std::max(s1, run(table, j + 1));
        }
        s = std::max(s, s1);
      }
      for (; j < end; ++j) s = std::max(s, run(table, j));
      if (std::isnan(in[k])) {
        out[k] = s >= obstacle_threshold ? s : in[k];
      } else {
        out[k] = std::max(in[k], s);
      }
    }
  }
}

void CheckMap(const cv::Mat& obstacle_map, int width_px, int height_px) {
  if (obstacle_map.empty() || obstacle_map.type() != CV_32FC1) {
    throw std::invalid_argument("EnlargeObstacles: the map must be a non-empty CV_32FC1 image");
  }
  if (obstacle_map.cols != width_px || obstacle_map.rows != height_px) {
    throw std::invalid_argument("EnlargeObstacles: the map is " +
                                std::to_string(obstacle_map.cols) + "x" +
                                std::to_string(obstacle_map.rows) + ", the camera " +
                                std::to_string(width_px) + "x" + std::to_string(height_px));
  }
}

}  // namespace

std::vector<Eigen::Vector3d> EnlargementMoveDirections_C(const FloorPlane& floor,
                                                         const EnlargementOptions& options) {
  const Eigen::Vector3d& N = floor.normal_C();
  const Eigen::Vector3d axis_C = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d forward_C = axis_C - axis_C.dot(N) * N;
  if (forward_C.norm() < kMinForwardNorm) {
    throw std::invalid_argument(
        "EnlargeObstacles: the optical axis is normal to the floor, no forward direction");
  }
  forward_C.normalize();
  const Eigen::Vector3d left_C = N.cross(forward_C);
  std::vector<Eigen::Vector3d> directions;
  const int n = options.half_disc_moves;
  for (int j = 0; j < n; ++j) {
    const double phi = std::numbers::pi * j / (n - 1);
    directions.push_back(std::cos(phi) * left_C - std::sin(phi) * forward_C);
    if (options.grow_far_side && j > 0 && j < n - 1) {
      directions.push_back(std::cos(phi) * left_C + std::sin(phi) * forward_C);
    }
  }
  return directions;
}

bool FlowStaysInRow(const cv::Vec2f* u, int width) {
  for (int k = 0; k < width; ++k) {
    if (std::isfinite(u[k][0]) && std::isfinite(u[k][1]) &&
        !(std::abs(u[k][1]) < kMaxInRowDrift_px)) {
      return false;
    }
  }
  return true;
}

std::string EnlargementOptions::Problems() const {
  std::ostringstream out;
  if (half_disc_moves < 3) out << "half_disc_moves must be >= 3, is " << half_disc_moves << "\n";
  if (!std::isfinite(sweep_step_px) || !(sweep_step_px > 0.0)) {
    out << "sweep_step_px must be finite and > 0, is " << sweep_step_px << "\n";
  }
  if (!std::isfinite(obstacle_threshold)) {
    out << "obstacle_threshold must be finite, is " << obstacle_threshold << "\n";
  }
  if (!(max_floor_depth_m > 0.0)) {
    out << "max_floor_depth_m must be > 0, is " << max_floor_depth_m << "\n";
  }
  return out.str();
}

void EnlargementOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad EnlargementOptions:\n" + problems);
}

ObstacleEnlarger::ObstacleEnlarger(const PinholeCamera& camera, const FloorPlane& floor,
                                   double robot_radius_m, const EnlargementOptions& options)
    : width_px_(camera.width_px()),
      height_px_(camera.height_px()),
      row_levels_(SparseLevels(camera.width_px())),
      column_levels_(SparseLevels(camera.height_px())),
      obstacle_threshold_(options.obstacle_threshold) {
  options.Validate();
  if (!std::isfinite(robot_radius_m) || !(robot_radius_m > 0.0)) {
    throw std::invalid_argument("EnlargeObstacles: robot_radius_m must be finite and > 0, is " +
                                std::to_string(robot_radius_m));
  }
  const int w = width_px_, h = height_px_;
  if (static_cast<std::int64_t>(row_levels_ + column_levels_) * w * h >
          std::numeric_limits<std::int32_t>::max() ||
      std::max(w, h) > std::numeric_limits<std::uint16_t>::max()) {
    throw std::invalid_argument("EnlargeObstacles: the camera is too large for the run tables");
  }
  // The moves' floor flows; per move and row, whether the row's sweeps stay in it.
  std::vector<cv::Mat> flows;
  std::vector<std::vector<char>> in_row;
  for (const Eigen::Vector3d& d_C : EnlargementMoveDirections_C(floor, options)) {
    // The map shifted by r·d on the floor is the warp with the floor flow of s = −r·d.
    const Eigen::Isometry3d X_C2C1(Eigen::Translation3d(-robot_radius_m * d_C));
    flows.push_back(FloorPriorFlow(camera, floor, X_C2C1, options.max_floor_depth_m));
    std::vector<char>& rows = in_row.emplace_back(h);
    for (int l = 0; l < h; ++l) {
      rows[l] = options.sweep_step_px <= 1.0 && FlowStaysInRow(flows.back().ptr<cv::Vec2f>(l), w);
    }
  }
  RunWriter runs(w, h, row_levels_, first_, delta_);
  std::vector<cv::Point> path;
  pixel_begin_.reserve(static_cast<std::size_t>(w) * h + 1);
  for (int l = 0; l < h; ++l) {
    for (int k = 0; k < w; ++k) {
      pixel_begin_.push_back(static_cast<std::int32_t>(first_.size()));
      for (std::size_t m = 0; m < flows.size(); ++m) {
        const cv::Vec2f* u = flows[m].ptr<cv::Vec2f>(l);
        if (in_row[m][l]) {
          // The 1 px sweep from k to k + u in the row: every pixel between k and ⌊k + ½ + u⌋.
          if (!std::isfinite(u[k][0]) || !std::isfinite(u[k][1]) || u[k][0] == 0.0f) continue;
          const int end = static_cast<int>(std::floor(k + 0.5 + u[k][0]));
          runs.RowRun(l, std::max(0, std::min(k, end)), std::min(w - 1, std::max(k, end)));
          continue;
        }
        const double length_px = std::hypot(u[k][0], u[k][1]);
        if (!std::isfinite(length_px)) continue;
        const int samples = static_cast<int>(std::ceil(length_px / options.sweep_step_px));
        if (samples == 0) continue;
        // Nearest pixel of (k, l) + λ·U, λ = i/samples: the +½ makes the truncation a rounding.
        const double dk = u[k][0] / samples, dl = u[k][1] / samples;
        double kk = k + 0.5, ll = l + 0.5;
        path.clear();
        for (int i = 1; i <= samples; ++i) {
          kk += dk;
          ll += dl;
          if (kk < 0.0 || ll < 0.0 || kk >= w || ll >= h) break;  // the segment left the image
          path.emplace_back(static_cast<int>(kk), static_cast<int>(ll));
        }
        runs.PathRuns(path);
      }
      runs.EndPixel();
    }
  }
  pixel_begin_.push_back(static_cast<std::int32_t>(first_.size()));
  if (first_.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    throw std::invalid_argument("EnlargeObstacles: too many runs for the run tables");
  }
  // A delta is below 2ᵗ ≤ the longer side: pack each run into one word where index and delta fit.
  const std::uint64_t table_entries =
      static_cast<std::uint64_t>(row_levels_ + column_levels_) * static_cast<std::uint64_t>(w) * h;
  const int index_bits = std::bit_width(table_entries - 1);  // indices lie in [0, entries)
  const int delta_bits = std::max(row_levels_, column_levels_) - 1;
  if (options.pack_runs && index_bits <= kPackedIndexBits && delta_bits <= 32 - kPackedIndexBits) {
    // In place, so the runs never take ten bytes each.
    for (std::size_t j = 0; j < first_.size(); ++j) {
      first_[j] |= static_cast<std::uint32_t>(delta_[j]) << kPackedIndexBits;
    }
    std::vector<std::uint16_t>().swap(delta_);
    packed_ = true;
  }
}

cv::Mat ObstacleEnlarger::Enlarge(const cv::Mat& obstacle_map) {
  CheckMap(obstacle_map, width_px_, height_px_);
  const int w = width_px_, h = height_px_;
  constexpr float kMinusInf = -std::numeric_limits<float>::infinity();
  const std::size_t plane = static_cast<std::size_t>(w) * h;
  table_.resize(plane * (row_levels_ + column_levels_));
  float* const rows = table_.data();
  float* const columns = table_.data() + plane * row_levels_;
  // Level 0 of both tables, each line on its own (lines may go to different threads), and
  // whether the map holds a −0 (EnlargeRows).
  std::atomic<bool> negative_zero = false;
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& range) {
    bool found = false;
    for (int l = range.start; l < range.end; ++l) {
      const float* in = obstacle_map.ptr<float>(l);
      float* out = rows + static_cast<std::size_t>(l) * w;
      for (int k = 0; k < w; ++k) {
        out[k] = std::isnan(in[k]) ? kMinusInf : in[k];
        found |= in[k] == 0.0f && std::signbit(in[k]);
      }
    }
    if (found) negative_zero = true;
  });
  cv::parallel_for_(cv::Range(0, w), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      float* out = columns + static_cast<std::size_t>(k) * h;
      for (int l = 0; l < h; ++l) out[l] = rows[static_cast<std::size_t>(l) * w + k];
    }
  });
  // Every line of a table on its own, so lines may go to different threads.
  auto build = [](float* level0, int lines, int n, int levels) {
    cv::parallel_for_(cv::Range(0, lines), [&](const cv::Range& range) {
      BuildLevels(range, level0, lines, n, levels);
    });
  };
  build(rows, h, w, row_levels_);
  build(columns, w, h, column_levels_);

  // Each pixel reads the tables only, so rows may go to different threads: the same bytes.
  cv::Mat enlarged(h, w, CV_32FC1);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& range) {
    if (packed_) {
      EnlargeRows(range, obstacle_map, table_.data(), pixel_begin_.data(),
                  PackedRuns{first_.data()}, obstacle_threshold_, negative_zero, enlarged);
    } else {
      EnlargeRows(range, obstacle_map, table_.data(), pixel_begin_.data(),
                  SplitRuns{first_.data(), delta_.data()}, obstacle_threshold_, negative_zero,
                  enlarged);
    }
  });
  return enlarged;
}

cv::Mat EnlargeObstacles(const cv::Mat& obstacle_map, const PinholeCamera& camera,
                         const FloorPlane& floor, double robot_radius_m,
                         const EnlargementOptions& options) {
  options.Validate();
  CheckMap(obstacle_map, camera.width_px(), camera.height_px());
  return ObstacleEnlarger(camera, floor, robot_radius_m, options).Enlarge(obstacle_map);
}

}  // namespace fbn::nav
