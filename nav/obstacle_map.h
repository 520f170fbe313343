#pragma once
/// @file
/// Stage 4 of the FBN pipeline, the basic obstacle map (paper section 2.4). docs/obstacles.md
/// derives it and records what it measures on rendered scenes.
///
/// Per pixel (k, l) with a depth Z (CV_32FC1 metres, kInvalidDepth_m = unknown):
///
///     X = Z·p,  p = K⁻¹(k, l, 1)                        the 3-D point in the camera frame C
///     n = ∂X/∂k × ∂X/∂l, normalised, flipped so n·X < 0  the surface normal, towards the camera
///     cos θ = n · N                                      N the floor normal (towards the camera)
///     h = N·X − N·P_floor                                the height above the floor, metres
///
/// The paper keeps cos θ: 1 on free floor, "very different from 1" on obstacles. A normal alone
/// cannot tell a box top or a table from the floor (both horizontal), so the height above the
/// known floor is used beside it, and the map is
///
///     o = max( ramp(θ; slope_free_rad, slope_obstacle_rad), ramp(|h|; height_free_m,
///              height_obstacle_m) )
///
/// with ramp(v; a, b) = clamp((v − a)/(b − a), 0, 1): 0 = floor, 1 = obstacle. |h| because a
/// drop below the floor is as impassable as a step up. The paper avoids a straight comparison of
/// measured and floor depth because calibration error and floor irregularities move the floor's
/// depth; the height is that comparison, but along the floor normal and with a tolerance of
/// height_free_m, which those errors (a few millimetres of floor, a camera height known to a
/// centimetre) stay inside.
///
/// Derivatives are one-sided differences over derivative_step_px: of the forward and the
/// backward difference the one with the smaller ‖ΔX‖ is taken, so a pixel beside a depth
/// discontinuity takes its normal from its own surface, not from the jump (a floor pixel next to
/// a box stays floor). A pixel is unknown (NaN in the map) when its depth is invalid or beyond
/// max_depth_m, when neither difference exists along either axis, or when it lies in the last
/// unknown_bottom_rows rows. Afterwards, unknown regions enclosed mostly by obstacles become
/// obstacles (fill_unknown_min_obstacle_fraction).

#include <string>

#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/floor_plane.h"

namespace fbn::nav {

/// Default threshold of ObstacleMask: the middle of obstacle-likeness.
inline constexpr double kDefaultObstacleThreshold = 0.5;

struct ObstacleMapOptions {
  /// Side of a median filter over the valid depths of each window before the points are formed,
  /// px (odd; 0 or 1: none). Invalid pixels stay invalid; a valid pixel takes the median of the
  /// valid depths around it. Removes isolated outliers of estimated depth.
  int depth_median_px = 0;
  /// h of the one-sided differences X(k ± h) − X(k), px (≥ 1). Larger h averages depth noise
  /// over a longer baseline but widens the band of mixed normals at obstacle edges.
  int derivative_step_px = 3;
  /// Surface tilt θ from the floor at which obstacle-likeness starts to rise above 0, and where
  /// it reaches 1, radians.
  double slope_free_rad = 0.8;
  double slope_obstacle_rad = 1.2;
  /// |height| above (or below) the floor at which obstacle-likeness starts to rise, and where it
  /// reaches 1, metres.
  double height_free_m = 0.03;
  double height_obstacle_m = 0.05;
  /// Both ends of the height ramp grow by this per metre of depth Z (metres per metre): depth
  /// from flow errs in proportion to Z², its height in proportion to Z.
  double height_tolerance_per_m = 0.0;
  /// Unknown regions (8-connected) at least this fraction of whose known 8-neighbours are
  /// obstacles (≥ kDefaultObstacleThreshold) become obstacles (1); > 1: never. Flow gives no
  /// depth on textureless surfaces — a uniform box face, a painted wall — but their outline,
  /// where they meet the floor, is seen; the region it encloses is taken to be the same obstacle.
  /// An unknown patch in the floor keeps its floor neighbours and stays unknown.
  double fill_unknown_min_obstacle_fraction = 0.5;
  /// Depths beyond this are unknown, metres.
  double max_depth_m = 20.0;
  /// The last rows of the image are unknown. Flow is biased at the bottom border (at 320×240 the
  /// depth of the last eight rows errs by 1–3.5 %, growing towards the border, which tilts the
  /// floor's normal past the slope ramp); those rows are left to the RCM's unknown rule rather
  /// than reported as a wall across the robot's feet, where the planner's source sits.
  int unknown_bottom_rows = 8;

  /// For exact (rendered ground-truth) depth: no median, 1 px differences, a 0.5–1 cm height
  /// ramp, no unknown bottom rows; the slope ramp and the filling unchanged. The defaults above are
  /// for depth estimated from flow, whose error (several centimetres of height at 2–3 m,
  /// docs/obstacles.md) such tight tolerances would call obstacles everywhere.
  static ObstacleMapOptions ForExactDepth();

  /// Calls visit(key, field) for every field of `self` (an options object, const or not) in
  /// declaration order, the key being the field's name: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("depth_median_px", self.depth_median_px);
    visit("derivative_step_px", self.derivative_step_px);
    visit("slope_free_rad", self.slope_free_rad);
    visit("slope_obstacle_rad", self.slope_obstacle_rad);
    visit("height_free_m", self.height_free_m);
    visit("height_obstacle_m", self.height_obstacle_m);
    visit("height_tolerance_per_m", self.height_tolerance_per_m);
    visit("fill_unknown_min_obstacle_fraction", self.fill_unknown_min_obstacle_fraction);
    visit("max_depth_m", self.max_depth_m);
    visit("unknown_bottom_rows", self.unknown_bottom_rows);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
  /// Throws std::invalid_argument with Problems() unless it is empty.
  void Validate() const;
};

/// The basic obstacle map of a depth map (CV_32FC1, metres, the camera's size) seen by camera
/// above floor: CV_32FC1, obstacle-likeness in [0, 1] (1 = obstacle, 0 = floor), NaN = unknown.
/// Throws std::invalid_argument on an empty or mistyped depth map, a size other than the
/// camera's, or bad options.
cv::Mat BasicObstacleMap(const cv::Mat& depth_m, const PinholeCamera& camera,
                         const FloorPlane& floor, const ObstacleMapOptions& options = {});

/// The filling of BasicObstacleMap, in place on a map (CV_32FC1): sets to 1 every 8-connected
/// unknown (NaN) region at least min_fraction of whose known 8-neighbours are obstacles
/// (≥ kDefaultObstacleThreshold). Throws std::invalid_argument on an empty or mistyped map.
void FillEnclosedUnknown(cv::Mat& map, double min_fraction);

/// Sets to 1 (obstacle), in place, every 8-connected region of unknown (NaN) pixels of map whose
/// larger structure-tensor eigenvalue (TextureEigenvalue's `larger`, CV_32FC1 of the map's size)
/// is below max_eigenvalue, if it covers at least min_area_px, together with its rim: the unknown
/// pixels within edge_reach_px of it (along the region's outline the structure tensor's window
/// straddles the edge, so the rim is not uniform). World model: the floor is
/// textured, if only along one direction, so a large region uniform in every direction is a
/// wall or an untextured obstacle; flow gives it no depth (docs/obstacles.md). Throws
/// std::invalid_argument on mistyped or differently sized inputs.
void FillUniformUnknown(cv::Mat& map, const cv::Mat& larger_eigenvalue, double max_eigenvalue,
                        int min_area_px, int edge_reach_px = 0);

/// CV_8UC1, 255 where map (CV_32FC1) ≥ threshold, 0 elsewhere and where it is NaN (unknown).
/// Throws std::invalid_argument on an empty or mistyped map.
cv::Mat ObstacleMask(const cv::Mat& map, double threshold = kDefaultObstacleThreshold);

/// CV_8UC1, 255 where map (CV_32FC1) is NaN (unknown), 0 elsewhere.
cv::Mat UnknownMask(const cv::Mat& map);

}  // namespace fbn::nav
