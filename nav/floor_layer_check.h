#pragma once
/// @file
/// Stage 4's check against the images (paper section 2.4; docs/obstacles.md, "Checked against the
/// images"): an obstacle pixel of the basic map is given back to the floor when image 2 shows what
/// the floor there would show at least as well as what the nearest surface beside the pixel
/// would.
///
/// Why. Beside an obstacle the estimated flow of the floor takes on the obstacle's: the sideways
/// baseline puts all parallax along the image rows, and at grazing angles the floor's texture is
/// weakest along the rows (on the rendered carpet the structure tensor's horizontal entry is a
/// tenth of the vertical one and 1/25 of the smoothness α), so the smoothness carries the
/// obstacle's flow 5–15 px into the floor, and the derivative stencils and the window of eq. 2.2
/// carry the obstacle's edge, which moves with the obstacle, a few pixels further. Eq. 2.4 makes
/// that a ramp of depth, raised and tilted: false obstacles along every obstacle's sides. Cutting
/// the smoothness at the true outlines does not remove it (measured), so no tuning of the flow's
/// smoothness can; the images can. Two hypotheses per pixel x of the map at or above
/// kDefaultObstacleThreshold:
///
///     floor:    w_F(x)              the floor's flow under the estimated motion (FloorPriorFlow)
///     nearest:  w_F(x) + Δ,  Δ = w(x*) − w_F(x*)
///
/// with w the estimated flow and x* the top of the ramp x sits on: from x along its row, each
/// way, as long as the parallax beyond the floor, e = (w − w_F)·ŵ_F(x), does not fall more than
/// ramp_tolerance_px below the highest met, within search_half_width_px; x* is where e is
/// highest. For a pixel of an obstacle that is the obstacle itself, for a pixel of a ramp the
/// obstacle beside it. Each hypothesis is scored by the mean squared difference
///
///     r = mean over the window W(x) of ( I₂(y + w_H(y)) − I₁(y) )²,  grey levels²
///
/// (I₂ bilinear; samples whose match leaves image 2 are skipped), W a (2·window_half_width_px + 1)
/// × (2·window_half_height_px + 1) window, tall because obstacles' sides are near-vertical image
/// edges and a narrow window on one side of them does not reach the other. The pixel becomes
/// floor (0) when
///
///     e(x) ≤ max_own_parallax_fraction · e(x*)          x lies on a ramp, below its top
///     e(x*) ≥ min_nearest_parallax_fraction · |w_F(x)|  the nearest surface stands clear of the
///                                                       floor (a face point at height h has
///                                                       h / (c − h), c the camera's height)
///     r_floor ≤ max_floor_residual                      the floor explains x, up to the noise
///     r_floor ≤ r_nearest                               at least as well as the nearest surface
///
/// The two hypotheses differ by |Δ|, the obstacle's whole parallax over the floor, not by the
/// ramp's share of it, so the weak texture still tells them apart. A pixel occluded in image 2
/// fits neither and stays an obstacle; so does a pixel of an obstacle, which the nearest
/// hypothesis fits, and a low obstacle (the 2 cm marker), which the second condition leaves
/// alone. Unknown (NaN) pixels are left as they are.

#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/floor_plane.h"
#include "nav/obstacle_map.h"

namespace fbn::nav {

struct FloorLayerCheckOptions {
  /// Half-width of the row segment searched for the nearest surface, px. It must reach across
  /// the ramp beside an obstacle (5–15 px at 320×240).
  int search_half_width_px = 16;
  /// The ramp from a pixel to the nearest surface rises along the row; it ends where the
  /// parallax beyond the floor falls more than this below the highest met on the way, px. An
  /// obstacle of its own (a marker on the floor) is no ramp to another one farther along.
  double ramp_tolerance_px = 0.1;
  /// Half-sizes of the residual's window, px.
  int window_half_width_px = 1;
  int window_half_height_px = 4;
  /// The floor explains a pixel when its residual is at most this, grey levels² (8-bit): twice
  /// the 2σ² that two images with σ = 2 grey levels of noise give for a perfect match.
  double max_floor_residual = 16.0;
  /// A pixel is tested only when its own parallax beyond the floor is at most this fraction of
  /// the nearest surface's: a pixel of the ramp. One that moves as the nearest surface does
  /// belongs to it — the lowest rows of a face, where the face's flow and the floor's nearly
  /// agree and the floor fits as well, would otherwise be cleared, and the obstacle's contact
  /// seen farther than it is.
  double max_own_parallax_fraction = 0.85;
  /// The images tell the two hypotheses apart only when they differ enough, and only a standing
  /// obstacle casts a ramp worth clearing: a pixel is tested only when the nearest surface's
  /// parallax beyond the floor is at least this fraction of the floor's own parallax |w_F(x)|.
  /// A face point at height h above the floor has the fraction h / (c − h), c the camera's
  /// height: 0.1 is h ≈ 4.5 cm at c = 0.5 m. A low obstacle (the 2 cm marker, 0.04) and the
  /// lowest centimetres of every face are left as the basic map has them.
  double min_nearest_parallax_fraction = 0.1;

  /// ObstacleMapFromPair's filling of uniform unknown regions (FillUniformUnknown): the larger
  /// structure-tensor eigenvalue below which a pixel is uniform (intensities on 0…1, derivatives
  /// per px; 0: no such filling), and the least area of a region filled, px.
  double uniform_max_eigenvalue = 1.5e-5;
  int uniform_min_area_px = 1000;
  /// The filled region also takes the unknown pixels within this many px of it: along a uniform
  /// face's outline the structure tensor's window straddles the edge, so the rim is not uniform,
  /// and without it the face's lowest rows — its contact with the floor — stay unknown.
  int uniform_edge_reach_px = 4;

  /// Calls visit(key, field) for every field of `self` (an options object, const or not) in
  /// declaration order, the key being the field's name: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("search_half_width_px", self.search_half_width_px);
    visit("ramp_tolerance_px", self.ramp_tolerance_px);
    visit("window_half_width_px", self.window_half_width_px);
    visit("window_half_height_px", self.window_half_height_px);
    visit("max_floor_residual", self.max_floor_residual);
    visit("max_own_parallax_fraction", self.max_own_parallax_fraction);
    visit("min_nearest_parallax_fraction", self.min_nearest_parallax_fraction);
    visit("uniform_max_eigenvalue", self.uniform_max_eigenvalue);
    visit("uniform_min_area_px", self.uniform_min_area_px);
    visit("uniform_edge_reach_px", self.uniform_edge_reach_px);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
  /// Throws std::invalid_argument with Problems() unless it is empty.
  void Validate() const;
};

/// Sets to 0 (floor) each obstacle pixel of map (CV_32FC1, the basic map: 1 obstacle, NaN
/// unknown) that the check above gives to the floor, in place. image1, image2: the pair (8-bit
/// single channel); flow: the estimated flow 1 → 2 (CV_32FC2); floor_flow: the floor's flow under
/// the estimated motion (CV_32FC2, NaN where undefined: such pixels are not tested, and their
/// samples are skipped; it need only be defined within search_half_width_px + window_half_width_px
/// columns and window_half_height_px rows of the obstacle pixels). All of one
/// size. Each pixel's result depends on the inputs alone, so any thread count (rows are split
/// over OpenCV's threads) gives the same bytes. Returns the number of pixels cleared. Throws
/// std::invalid_argument on empty, mistyped or differently sized inputs, or bad options.
int ClearFloorExplainedObstacles(cv::Mat& map, const cv::Mat& image1, const cv::Mat& image2,
                                 const cv::Mat& flow, const cv::Mat& floor_flow,
                                 const FloorLayerCheckOptions& options = {});

/// What stage 4 takes from the pair beside the depth.
struct PairEvidence {
  cv::Mat image1, image2;     ///< CV_8UC1
  cv::Mat flow;               ///< the estimated flow 1 → 2, CV_32FC2
  cv::Mat larger_eigenvalue;  ///< TextureEigenvalue's `larger` of image 1, CV_32FC1
  Eigen::Isometry3d X_C2C1;   ///< the motion the depth used (X₂ = R·X₁ + T)
};

/// Stage 4 on a pair: BasicObstacleMap without its filling, ClearFloorExplainedObstacles (with the
/// floor's flow, FloorPriorFlow under pair.X_C2C1, computed where the check reads it), then the
/// filling of enclosed unknown regions (map_options.fill_unknown_min_obstacle_fraction, as
/// BasicObstacleMap has it) and FillUniformUnknown. The order matters: the ramps beside obstacles
/// would otherwise enclose the unknown floor next to them, and only the uniform rule, not those
/// ramps, then finds textureless walls. With basic non-null it also receives BasicObstacleMap's
/// own result (the same map filled as it fills, before the check), at the cost of one filling.
/// Throws std::invalid_argument as the stages it runs.
cv::Mat ObstacleMapFromPair(const cv::Mat& depth_m, const PinholeCamera& camera,
                            const FloorPlane& floor, const PairEvidence& pair,
                            const ObstacleMapOptions& map_options = {},
                            const FloorLayerCheckOptions& options = {}, cv::Mat* basic = nullptr);

}  // namespace fbn::nav
