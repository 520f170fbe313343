// Path search pieces: digital segments, line of sight, segmentation, tightening, commands.
#include "nav/path_search.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace fbn::nav {
namespace {

constexpr double kAngleTolerance_rad = 1e-12;
constexpr double kDistanceTolerance_m = 1e-12;

TEST(PathSearch, DigitalSegmentIsEightConnectedWithOctileLength) {
  const GridCell a{2, 3}, b{17, -4};
  const std::vector<GridCell> s = DigitalSegment(a, b);
  EXPECT_EQ(s.front(), a);
  EXPECT_EQ(s.back(), b);
  for (size_t i = 1; i < s.size(); ++i) {
    EXPECT_LE(std::max(std::abs(s[i].x - s[i - 1].x), std::abs(s[i].y - s[i - 1].y)), 1);
  }
  EXPECT_NEAR(OctileLength(s), 8.0 + 7.0 * std::sqrt(2.0), 1e-12);
}

TEST(PathSearch, LineOfSightBlockedByWallsAndCorners) {
  cv::Mat rho(10, 10, CV_64FC1, cv::Scalar(1.0));
  rho.at<double>(5, 5) = 0.0;
  EXPECT_TRUE(LineOfSightFree(rho, {0, 0}, {9, 0}));
  EXPECT_FALSE(LineOfSightFree(rho, {0, 5}, {9, 5}));
  // A diagonal step past the blocked cell's corner is corner cutting.
  EXPECT_FALSE(LineOfSightFree(rho, {4, 4}, {5, 3}) && LineOfSightFree(rho, {4, 5}, {5, 4}));
  EXPECT_FALSE(IsValidStep(rho, {4, 5}, {5, 4}));
}

TEST(PathSearch, SegmentationTurnsAtTheCorner) {
  std::vector<GridCell> line;
  for (int x = 0; x <= 10; ++x) line.push_back({x, 0});
  for (int y = 1; y <= 10; ++y) line.push_back({10, y});
  const std::vector<size_t> turns = SegmentTurningIndices(line, 0.5);
  ASSERT_EQ(turns.size(), 3u);
  EXPECT_EQ(turns.front(), 0u);
  EXPECT_EQ(turns.back(), line.size() - 1);
  EXPECT_NEAR(static_cast<double>(turns[1]), 10.0, 2.0);  // at or just past the corner
}

TEST(PathSearch, TighteningRemovesDetoursAndNeverLengthens) {
  cv::Mat rho(20, 20, CV_64FC1, cv::Scalar(1.0));
  cv::Mat(rho, cv::Rect(8, 0, 2, 12)).setTo(0.0);  // a wall hanging from the top
  // A detour down to the bottom row and back.
  const std::vector<GridCell> vertices{{2, 2}, {2, 19}, {17, 19}, {17, 2}};
  const DrivenPath taut = TightenPath(rho, vertices);
  const double before = OctileLength(DigitalSegment({2, 2}, {2, 19})) +
                        OctileLength(DigitalSegment({2, 19}, {17, 19})) +
                        OctileLength(DigitalSegment({17, 19}, {17, 2}));
  EXPECT_LT(OctileLength(taut.points), before);
  for (size_t i = 1; i < taut.points.size(); ++i) {
    ASSERT_TRUE(IsValidStep(rho, taut.points[i - 1], taut.points[i])) << i;
  }
  EXPECT_EQ(taut.points.front(), (GridCell{2, 2}));
  EXPECT_EQ(taut.points.back(), (GridCell{17, 2}));
}

TEST(PathSearch, CommandsFromTurningPoints) {
  // Pixel (x, y) → floor: forward = −y (up the image), left = −x, in metres at 1 cm a pixel.
  constexpr double kMetresPerPixel = 0.01;
  const PixelToFloor to_floor = [](const Eigen::Vector2d& px) -> std::optional<Eigen::Vector2d> {
    return Eigen::Vector2d(-px.y() * kMetresPerPixel, -px.x() * kMetresPerPixel);
  };
  const auto commands = TurningPointsToCommands({{50, 100}, {50, 60}, {20, 60}}, to_floor);
  ASSERT_TRUE(commands);
  ASSERT_EQ(commands->size(), 3u);
  EXPECT_EQ((*commands)[0].kind, MotionCommand::Kind::kTranslate);
  EXPECT_NEAR((*commands)[0].value, 0.40, kDistanceTolerance_m);
  EXPECT_EQ((*commands)[1].kind, MotionCommand::Kind::kRotate);
  EXPECT_NEAR((*commands)[1].value, std::numbers::pi / 2.0, kAngleTolerance_rad);  // turn left
  EXPECT_NEAR((*commands)[2].value, 0.30, kDistanceTolerance_m);
  const PixelToFloor sky = [](const Eigen::Vector2d&) -> std::optional<Eigen::Vector2d> {
    return std::nullopt;
  };
  EXPECT_FALSE(TurningPointsToCommands({{1, 1}, {2, 2}}, sky));
}

}  // namespace
}  // namespace fbn::nav
