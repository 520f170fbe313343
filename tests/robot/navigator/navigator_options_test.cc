// NavigatorOptions: their checks, and their scaling to the camera's width
// (robot/navigator/navigator.h, ScaledToImageWidth): the pixel settings tuned at 320 px wide keep
// their angles at other widths.
#include <string>

#include <gtest/gtest.h>

#include "robot/navigator/navigator.h"

namespace fbn::robot {
namespace {

TEST(NavigatorOptions, NamesANegativeLegClearance) {
  EXPECT_EQ(NavigatorOptions().Problems(), "");
  NavigatorOptions o;
  o.leg_clearance_m = -0.01;
  EXPECT_NE(o.Problems().find("leg_clearance_m must be >= 0, is -0.01"), std::string::npos)
      << o.Problems();
}

TEST(NavigatorOptions, TheTightMarginLiesBetweenZeroAndTheClearanceMargin) {
  NavigatorOptions o;
  o.tight_clearance_margin_m = o.clearance_margin_m;
  EXPECT_EQ(o.Problems(), "");
  o.tight_clearance_margin_m = o.clearance_margin_m + 0.01;
  EXPECT_NE(o.Problems().find("tight_clearance_margin_m must lie in [0, clearance_margin_m"),
            std::string::npos)
      << o.Problems();
  o.tight_clearance_margin_m = -0.01;
  EXPECT_NE(o.Problems().find("tight_clearance_margin_m"), std::string::npos) << o.Problems();
}

// The defaults plan on the checked map; the basic map's options differ only in that and in the
// margins it was tuned with, the wider ones of the checked map.
TEST(NavigatorOptions, TheBasicMapsOptionsKeepItsMargins) {
  const NavigatorOptions checked;
  const NavigatorOptions basic = NavigatorOptions::ForBasicObstacleMap();
  EXPECT_TRUE(checked.plan_on_checked_obstacles);
  EXPECT_FALSE(basic.plan_on_checked_obstacles);
  EXPECT_EQ(basic.Problems(), "");
  EXPECT_DOUBLE_EQ(basic.clearance_margin_m, 0.06);
  EXPECT_DOUBLE_EQ(basic.tight_clearance_margin_m, 0.02);
  EXPECT_DOUBLE_EQ(basic.leg_clearance_m, 0.02);
  EXPECT_GT(checked.clearance_margin_m, basic.clearance_margin_m);
  EXPECT_GT(checked.tight_clearance_margin_m, basic.tight_clearance_margin_m);
  EXPECT_GE(checked.leg_clearance_m, basic.leg_clearance_m);
  EXPECT_EQ(checked.planner, basic.planner);
  EXPECT_EQ(checked.max_cycles, basic.max_cycles);
}

TEST(NavigatorOptions, TheFacesHeightBandRangeAndCountsAreChecked) {
  NavigatorOptions o;
  o.face_min_height_m = o.face_max_height_m;
  EXPECT_NE(o.Problems().find("face_min_height_m and face_max_height_m must satisfy"),
            std::string::npos)
      << o.Problems();
  o = NavigatorOptions();
  o.face_range_m = o.plan_range_m + 0.1;
  EXPECT_NE(o.Problems().find("face_range_m must lie in (0, plan_range_m]"), std::string::npos)
      << o.Problems();
  o = NavigatorOptions();
  o.face_stride_px = 0;
  o.face_min_points = 0;
  EXPECT_NE(o.Problems().find("face_stride_px must be >= 1, is 0"), std::string::npos);
  EXPECT_NE(o.Problems().find("face_min_points must be >= 1, is 0"), std::string::npos);
}

TEST(NavigatorOptions, NamesTheImageChecksOptionsUnderTheirField) {
  NavigatorOptions o;
  o.floor_layer.window_half_height_px = -1;
  EXPECT_NE(o.Problems().find("floor_layer.window_half_height_px must be >= 0, is -1"),
            std::string::npos)
      << o.Problems();
}

TEST(ScaledToImageWidth, LeavesTheTunedWidthAlone) {
  const NavigatorOptions tuned;
  const NavigatorOptions same = ScaledToImageWidth(tuned, kTunedImageWidth_px);
  EXPECT_EQ(same.plan_downsample, tuned.plan_downsample);
  EXPECT_EQ(same.depth.min_texture_eigenvalue, tuned.depth.min_texture_eigenvalue);
  EXPECT_EQ(same.depth.texture_window_sigma_px, tuned.depth.texture_window_sigma_px);
  EXPECT_EQ(same.obstacles.unknown_bottom_rows, tuned.obstacles.unknown_bottom_rows);
  EXPECT_EQ(same.floor_motion.inlier_threshold_px, tuned.floor_motion.inlier_threshold_px);
}

TEST(ScaledToImageWidth, DoublesPixelLengthsAndQuartersTheSquaredDerivativeAtVga) {
  constexpr int kVgaWidth_px = 640;  // s = 2
  const NavigatorOptions tuned;
  const NavigatorOptions vga = ScaledToImageWidth(tuned, kVgaWidth_px);
  EXPECT_EQ(vga.plan_downsample, 2 * tuned.plan_downsample);
  EXPECT_DOUBLE_EQ(vga.depth.min_parallax_px, 2.0 * tuned.depth.min_parallax_px);
  EXPECT_DOUBLE_EQ(vga.depth.texture_window_sigma_px, 2.0 * tuned.depth.texture_window_sigma_px);
  EXPECT_DOUBLE_EQ(vga.depth.texture_presmoothing_sigma_px,
                   2.0 * tuned.depth.texture_presmoothing_sigma_px);
  // A derivative per pixel halves when the pixels do; its square quarters.
  EXPECT_DOUBLE_EQ(vga.depth.min_texture_eigenvalue, tuned.depth.min_texture_eigenvalue / 4.0);
  EXPECT_EQ(vga.obstacles.derivative_step_px, 2 * tuned.obstacles.derivative_step_px);
  EXPECT_EQ(vga.obstacles.unknown_bottom_rows, 2 * tuned.obstacles.unknown_bottom_rows);
  EXPECT_EQ(vga.floor_motion.sample_stride_px, 2 * tuned.floor_motion.sample_stride_px);
  // The faces' points keep their density on the floor, so face_min_points keeps its meaning.
  EXPECT_EQ(vga.face_stride_px, 2 * tuned.face_stride_px);
  EXPECT_EQ(vga.face_min_points, tuned.face_min_points);
  EXPECT_DOUBLE_EQ(vga.floor_motion.cauchy_scale_px, 2.0 * tuned.floor_motion.cauchy_scale_px);
  EXPECT_DOUBLE_EQ(vga.floor_motion.inlier_threshold_px,
                   2.0 * tuned.floor_motion.inlier_threshold_px);
  EXPECT_EQ(vga.floor_layer.search_half_width_px, 2 * tuned.floor_layer.search_half_width_px);
  EXPECT_EQ(vga.floor_layer.window_half_height_px, 2 * tuned.floor_layer.window_half_height_px);
  EXPECT_EQ(vga.floor_layer.uniform_min_area_px, 4 * tuned.floor_layer.uniform_min_area_px);
  EXPECT_DOUBLE_EQ(vga.floor_layer.uniform_max_eigenvalue,
                   tuned.floor_layer.uniform_max_eigenvalue / 4.0);
  // Fractions and grey levels are not pixel settings.
  EXPECT_EQ(vga.floor_layer.max_floor_residual, tuned.floor_layer.max_floor_residual);
  EXPECT_EQ(vga.floor_layer.min_nearest_parallax_fraction,
            tuned.floor_layer.min_nearest_parallax_fraction);
  // Metric settings and the flow's are not pixel settings of the navigator.
  EXPECT_EQ(vga.baseline_m, tuned.baseline_m);
  EXPECT_EQ(vga.flow.window_sigma_px, tuned.flow.window_sigma_px);
  EXPECT_NO_THROW(vga.Validate());
}

TEST(ScaledToImageWidth, CountsStayAtLeastOneOnSmallImages) {
  constexpr int kTinyWidth_px = 40;  // s = 1/8
  const NavigatorOptions tiny = ScaledToImageWidth(NavigatorOptions{}, kTinyWidth_px);
  EXPECT_EQ(tiny.plan_downsample, 1);
  EXPECT_EQ(tiny.obstacles.derivative_step_px, 1);
  EXPECT_EQ(tiny.obstacles.unknown_bottom_rows, 1);
  EXPECT_EQ(tiny.floor_motion.sample_stride_px, 1);
  EXPECT_NO_THROW(tiny.Validate());
}

}  // namespace
}  // namespace fbn::robot
