#pragma once
/// @file
/// Stage 5 of the FBN pipeline, enlarging the obstacles by the robot's size (paper section 2.4,
/// figure 2.1). docs/obstacles.md derives it and records what it measures.
///
/// The obstacle map lives in the image, where a robot radius is many pixels near the robot and
/// few far away, so a fixed dilation is wrong. The paper warps the map with U, the motion field
/// of the floor under a move of one robot radius,
///
///     I′[x] = I[x + U(x)],                                            (section 2.4)
///
/// which shifts everything the map shows along the floor by that move, in metres, whatever its
/// distance; the enlarged map is the most obstacle-like (largest) value of the map and its warped
/// copies. U comes from FloorPriorFlow (eq. 2.3 depth, then the motion): with X_C2C1 the pure
/// translation s (in C, parallel to the floor), x + U(x) is the pixel of the floor point
/// P(x) + s, so I′ shows at P what I shows at P + s: the map shifted by −s on the floor.
///
/// Moves. A move d(φ) = cos φ·left + sin φ·back, φ = π·j/(half_disc_moves − 1), j = 0 … n − 1,
/// where back is the floor direction from the scene towards the robot (minus the optical axis
/// projected on the floor) and left = N × forward: n = 3 gives the paper's left, right and
/// forward moves (the forward move of the robot brings obstacles closer by r: their near side
/// grows towards the robot); n = 5 adds the two diagonals, which round the near corners.
/// grow_far_side adds the mirrored moves (the far side, usually hidden behind the obstacle).
///
/// Sweeps. A single warp of one radius copies a thin obstacle (a 2 cm marker) r away and leaves
/// the floor between copy and original free. Each move is therefore swept from 0 to r: on the
/// floor the image is a homography, so the floor points P(x) + λ·s, λ ∈ [0, 1], lie on the image
/// segment from x to x + U(x), which is sampled every sweep_step_px (nearest pixel). Rows whose
/// flow stays within the row (the lateral moves of a camera without roll) get the same samples
/// from a sparse table of the row's maxima, one O(1) query per pixel.
///
/// Unknown (NaN) pixels do not grow. A NaN pixel stays NaN unless an enlarged obstacle of at
/// least obstacle_threshold covers it; NaN samples are skipped in the maximum. Pixels whose ray
/// misses the floor (above the horizon) or meets it beyond max_floor_depth_m are not warped.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/floor_plane.h"
#include "nav/obstacle_map.h"

namespace fbn::nav {

struct EnlargementOptions {
  /// Moves spread over the half disc on the robot's side (≥ 3; 3 = the paper's left, right,
  /// forward).
  int half_disc_moves = 5;
  /// Also the mirrored moves, growing the far side of obstacles.
  bool grow_far_side = false;
  /// Sample spacing along each swept move, px (> 0).
  double sweep_step_px = 1.0;
  /// An enlarged value at least this large overwrites an unknown pixel.
  double obstacle_threshold = kDefaultObstacleThreshold;
  /// Floor beyond this depth is not warped, metres.
  double max_floor_depth_m = 20.0;
  /// ObstacleEnlarger: pack each run's table index and delta into one 32-bit word where they
  /// fit (cameras up to 640×480): four bytes a run instead of six, which Enlarge reads faster.
  /// False keeps six bytes, what larger cameras get. The same bytes either way.
  bool pack_runs = true;

  /// Calls visit(key, field) for every field of `self` (an options object, const or not) in
  /// declaration order, the key being the field's name: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("half_disc_moves", self.half_disc_moves);
    visit("grow_far_side", self.grow_far_side);
    visit("sweep_step_px", self.sweep_step_px);
    visit("obstacle_threshold", self.obstacle_threshold);
    visit("max_floor_depth_m", self.max_floor_depth_m);
    visit("pack_runs", self.pack_runs);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
  /// Throws std::invalid_argument with Problems() unless it is empty.
  void Validate() const;
};

/// The floor directions of the moves, in C, unit length: d(φ) = cos φ·left − sin φ·forward,
/// φ = π·j/(n − 1), n = half_disc_moves, plus the mirrored moves with grow_far_side. Throws
/// std::invalid_argument when the optical axis is normal to the floor (no forward direction).
std::vector<Eigen::Vector3d> EnlargementMoveDirections_C(const FloorPlane& floor,
                                                         const EnlargementOptions& options);

/// Whether every finite flow vector of an image row of `width` vectors stays within the row
/// (|v| < 0.49 px: the lateral moves of a camera without roll), so its sweeps are row runs.
bool FlowStaysInRow(const cv::Vec2f* u, int width);

/// The enlargement for one camera, floor and radius, its sweeps tabulated once.
///
/// The moves' floor flows U depend on the camera, the floor and the radius only, so the
/// constructor computes them and turns every pixel's swept samples (the same samples as above,
/// the same arithmetic) into runs: maximal intervals of one image row or one image column,
/// whichever needs fewer for that pixel and move; a pixel's runs of one row (column) that
/// overlap or touch, from any moves, are merged. Enlarge then builds two sparse tables of
/// maxima over the map (NaN as −∞), along rows, T_r[t](k, l) = max I[k … k + 2ᵗ − 1, l], and
/// along columns, T_c[t](k, l) = max I[k, l … l + 2ᵗ − 1], and answers each run [a, b] by
/// max(T[t](a), T[t](b − 2ᵗ + 1)), 2ᵗ ≤ b − a + 1 < 2ᵗ⁺¹. Maxima are exact (no rounding), so
/// the result is the same map, bit for bit, as sampling every pixel of every sweep (for maps
/// without −0, whose sign a maximum of equal zeros leaves to the order of the samples); on the
/// paper's camera (320×240, nine moves, r = 0.23 m) 22.6 M samples become 6.4 M runs.
///
/// Memory: four bytes per run where a run's table index and delta fit in 32 bits together
/// (≈ 25 MB for the case above; 640×480 fits too), else six; plus 17 table levels of the map
/// (5 MB). Enlarge reads every run once a call, so the smaller form is the faster.
/// Threads: Enlarge splits the tables' lines and the image rows over cv::parallel_for_ (OpenCV's
/// thread count, cv::setNumThreads); every pixel is computed alone, so any count gives the same
/// bytes.
class ObstacleEnlarger {
 public:
  /// Throws std::invalid_argument on a radius that is not positive and finite, a camera whose
  /// optical axis is normal to the floor (no forward direction), or bad options.
  ObstacleEnlarger(const PinholeCamera& camera, const FloorPlane& floor, double robot_radius_m,
                   const EnlargementOptions& options = {});

  /// The obstacle map (CV_32FC1, obstacle-likeness, NaN unknown; the camera's size) enlarged
  /// by the radius on the floor. Same type and conventions. Throws std::invalid_argument on an
  /// empty or mistyped map or a size other than the camera's. Reuses scratch tables: one call
  /// at a time per object.
  cv::Mat Enlarge(const cv::Mat& obstacle_map);

  /// The number of runs every call answers (all pixels, all moves).
  std::size_t runs() const { return first_.size(); }

 private:
  int width_px_, height_px_;
  int row_levels_, column_levels_;  ///< levels of T_r (2ᵗ ≤ width) and T_c (2ᵗ ≤ height)
  double obstacle_threshold_;
  /// The runs of pixel i (row-major) are [pixel_begin_[i], pixel_begin_[i + 1]); run j is
  /// max(T[first_[j]], T[first_[j] + delta_[j]]) in the tables' flat layout (Enlarge); packed,
  /// first_[j] holds the delta in its top 9 bits and delta_ is empty.
  std::vector<std::int32_t> pixel_begin_;
  std::vector<std::uint32_t> first_;
  std::vector<std::uint16_t> delta_;
  bool packed_ = false;
  std::vector<float> table_;  ///< T_r's levels, then T_c's (column-major), each width × height
};

/// ObstacleEnlarger(camera, floor, robot_radius_m, options).Enlarge(obstacle_map): for one map;
/// hold an ObstacleEnlarger to enlarge many with the same camera, floor and radius. Throws
/// std::invalid_argument on anything either refuses.
cv::Mat EnlargeObstacles(const cv::Mat& obstacle_map, const PinholeCamera& camera,
                         const FloorPlane& floor, double robot_radius_m,
                         const EnlargementOptions& options = {});

}  // namespace fbn::nav
