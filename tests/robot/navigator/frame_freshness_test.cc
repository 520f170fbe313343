// A frame captured before the last motion ended must never be taken as a view: the timestamps
// are checked (JudgeFrame), stale frames are grabbed past, and a run of them ends the navigation
// with the robot halted.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "robot/navigator/navigator.h"
#include "robot/sim_backend/sim_backend.h"
#include "sim/camera_mount.h"
#include "sim/scene.h"

namespace fbn::robot {
namespace {

/// The robot counts as halted when its axes are at rest within this much simulated time after
/// the run returned (the halt decelerates at the acceleration limits).
constexpr double kHaltSettle_s = 2.0;

TEST(JudgeFrame, FreshOnlyAfterTheMotionEndedAndAfterTheFirstView) {
  EXPECT_EQ(JudgeFrame(2.0, 2.0, std::nullopt), FrameFreshness::kFresh);
  EXPECT_EQ(JudgeFrame(2.5, 2.0, 1.0), FrameFreshness::kFresh);
  EXPECT_EQ(JudgeFrame(1.999, 2.0, std::nullopt), FrameFreshness::kBeforeMotionEnd);
  EXPECT_EQ(JudgeFrame(3.0, std::nullopt, 3.0), FrameFreshness::kNotAfterFirstView);
  EXPECT_EQ(JudgeFrame(3.0, std::nullopt, std::nullopt), FrameFreshness::kFresh);
  EXPECT_EQ(JudgeFrame(std::nan(""), 1.0, std::nullopt), FrameFreshness::kBeforeMotionEnd);
  EXPECT_EQ(JudgeFrame(std::nan(""), std::nullopt, 1.0), FrameFreshness::kNotAfterFirstView);
}

/// The simulator's camera, except that from the `stale_from`-th grab on it hands out the first
/// frame it ever grabbed again, with that frame's timestamp: a camera stuck on an old frame.
class StuckCamera final : public Camera {
 public:
  StuckCamera(Camera& camera, int stale_from) : camera_(camera), stale_from_(stale_from) {}
  GrabResult Grab() override {
    ++grabs_;
    GrabResult g = camera_.Grab();
    if (grabs_ == 1) first_ = g;
    if (grabs_ >= stale_from_) return first_;
    return g;
  }
  const nav::PinholeCamera& model() const override { return camera_.model(); }
  HalClock clock() const override { return camera_.clock(); }
  int grabs() const { return grabs_; }

 private:
  Camera& camera_;
  int stale_from_;
  int grabs_ = 0;
  GrabResult first_;
};

sim::Scene OpenFloor() {
  sim::Scene scene;
  scene.name = "open_floor";
  scene.room.size_x_m = 8.0;
  scene.room.size_y_m = 8.0;
  scene.goal_W = {2.0, 0.0};
  return scene;
}

TEST(FrameFreshness, AStaleSecondViewIsRefusedAndTheRobotHalted) {
  const sim::Scene scene = OpenFloor();
  SimBackend backend(scene);
  StuckCamera camera(backend.camera(), 2);  // the second view is the first frame again
  NavigatorOptions options;
  options.max_cycles = 3;
  Navigator navigator(camera, backend.robot(),
                      {sim::CameraInRobot(scene.camera), scene.robot.radius_m}, options);
  std::vector<CycleRecord> records;
  const NavigationResult result =
      navigator.Run(scene.goal_W, [&](const CycleRecord& r) { records.push_back(r); });
  EXPECT_EQ(result.outcome, NavigationOutcome::kFault);
  EXPECT_EQ(result.status.error, HalError::kTimeout);
  EXPECT_NE(result.status.message.find("no fresh frame"), std::string::npos)
      << result.status.message;
  EXPECT_NE(result.status.message.find("before the last motion ended"), std::string::npos)
      << result.status.message;
  // One good grab, then fresh_frame_grabs stale ones for the second view, none taken as a view.
  EXPECT_EQ(camera.grabs(), 1 + options.fresh_frame_grabs);
  for (const CycleRecord& r : records) EXPECT_TRUE(r.frame2.image.empty()) << "cycle " << r.index;
  EXPECT_EQ(backend.robot().WaitUntilIdle(kHaltSettle_s).outcome, MotionOutcome::kDone);
  EXPECT_FALSE(backend.robot().moving());
}

TEST(FrameFreshness, FreshFramesAfterEveryMotionAreTakenAsViews) {
  const sim::Scene scene = OpenFloor();
  SimBackend backend(scene);
  NavigatorOptions options;
  options.max_cycles = 2;
  Navigator navigator(backend.camera(), backend.robot(),
                      {sim::CameraInRobot(scene.camera), scene.robot.radius_m}, options);
  std::vector<CycleRecord> records;
  navigator.Run(scene.goal_W, [&](const CycleRecord& r) { records.push_back(r); });
  int views = 0;
  for (const CycleRecord& r : records) {
    if (r.frame2.image.empty()) continue;
    ++views;
    EXPECT_GT(r.frame2.timestamp_s, r.frame1.timestamp_s) << "cycle " << r.index;
  }
  EXPECT_GE(views, 1);
}

TEST(FrameFreshness, AStopFlagEndsTheRunStoppedWithTheRobotHalted) {
  const sim::Scene scene = OpenFloor();
  SimBackend backend(scene);
  Navigator navigator(backend.camera(), backend.robot(),
                      {sim::CameraInRobot(scene.camera), scene.robot.radius_m});
  std::atomic<bool> stop{false};
  int cycles_seen = 0;
  const NavigationResult result = navigator.Run(
      scene.goal_W,
      [&](const CycleRecord&) {
        ++cycles_seen;
        stop = true;
      },
      &stop);
  EXPECT_EQ(result.outcome, NavigationOutcome::kStopped);
  EXPECT_EQ(cycles_seen, 1);
  EXPECT_EQ(result.cycles, 1);
  EXPECT_FALSE(backend.robot().moving());
}

}  // namespace
}  // namespace fbn::robot
