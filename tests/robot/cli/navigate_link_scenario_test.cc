// The paper's subsystems as processes over ZeroMQ on loopback: fbn robot-server --robot sim:S,
// fbn camera-server --camera sim:S --follow (its camera riding on that simulated base) and fbn
// navigate connecting both remote:. The paper scene reaches its goal with 0 collisions (the
// robot server's ground truth), also with every message delayed by 100 ms; a camera server
// killed mid-run ends the run naming it, with the robot halted at once.
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "robot/remote/endpoint.h"
#include "tests/robot/fbn_process.h"
#include "tests/robot/link_processes.h"
#include "tests/robot/promise.h"
#include "tests/robot/remote/link_delay_proxy.h"

namespace {

using fbn::robot::remote::LinkDelayProxy;
using fbn::robot::remote::ParseEndpoint;
using fbn::test::AwaitEndpoint;
using fbn::test::AwaitOutput;
using fbn::test::FbnProcess;
using fbn::test::ParsePrintedGroundTruth;
using fbn::test::ProcessEnd;
using fbn::test::ScratchDir;

const std::string kScene = FBN_SOURCE_DIR "/scenes/paper_room.yaml";
constexpr double kSceneGoalRadius_m = 0.25;  ///< the scene's expect.goal_radius_m
constexpr int kExitFailure = 1;
/// The bound: the robot is halted within this of the navigator noticing a dead camera.
constexpr double kHaltAfterNoticing_s = 0.2;
constexpr auto kLinkDelay = std::chrono::milliseconds(100);
/// The runs take about a second, several minutes with every message delayed (each wait slice
/// is a round trip); this bounds them.
constexpr double kRunLimit_s = 900.0;

/// A robot server and a camera server following it, both on the paper scene.
struct Servers {
  explicit Servers(const std::filesystem::path& dir)
      : robot_server({"robot-server", "--robot", "sim:" + kScene, "--bind", "tcp://127.0.0.1:0"},
                     dir) {
    robot = AwaitEndpoint(robot_server, "robot-server:");
    if (!robot) return;
    camera_server.emplace(
        std::vector<std::string>{"camera-server", "--camera", "sim:" + kScene, "--follow", *robot,
                                 "--bind", "tcp://127.0.0.1:0"},
        dir);
    camera = AwaitEndpoint(*camera_server, "camera-server:");
  }
  bool ready() const { return robot && camera; }
  /// Stops the robot server and reads the ground truth it prints.
  std::optional<fbn::test::PrintedGroundTruth> Truth() {
    robot_server.Signal(SIGINT);
    const ProcessEnd end = robot_server.Wait(kRunLimit_s + fbn::test::kServerStart_s);
    EXPECT_EQ(end.exit_code, 0) << end.Describe();
    return ParsePrintedGroundTruth(end.output);
  }

  FbnProcess robot_server;
  std::optional<FbnProcess> camera_server;
  std::optional<std::string> robot, camera;
};

std::vector<std::string> Navigate(const std::string& camera, const std::string& robot) {
  return {"navigate",
          "--camera",
          "remote:" + camera,
          "--robot",
          "remote:" + robot,
          "--camera-model",
          kScene,
          "--goal",
          "5,0",
          "--goal-radius",
          "0.125",
          "--max-cycles",
          "20",
          "--no-panels",
          "--out",
          "nav"};
}

void ExpectGoalWithoutCollision(const std::optional<fbn::test::PrintedGroundTruth>& truth) {
  ASSERT_TRUE(truth.has_value());
  EXPECT_LE(truth->goal_distance_m, kSceneGoalRadius_m);
  EXPECT_EQ(truth->collisions, 0);
}

TEST(OverZeroMq, CameraAndRobotServersOnTheSimulatorReachThePaperScenesGoal) {
  ScratchDir dir("zmq_paper");
  Servers servers(dir.path());
  ASSERT_TRUE(servers.ready()) << servers.robot_server.output();
  const ProcessEnd end =
      fbn::test::RunFbnLimited(Navigate(*servers.camera, *servers.robot), kRunLimit_s, dir.path());
  EXPECT_EQ(end.exit_code, 0) << end.Describe();
  const auto truth = servers.Truth();
  if (truth) {
    std::printf("over ZeroMQ: %.3f s, %.4f m from the goal, %d collisions, path %.4f m\n",
                end.wall_time_s, truth->goal_distance_m, truth->collisions, truth->path_length_m);
  }
  ExpectGoalWithoutCollision(truth);
}

TEST(OverZeroMq, EveryMessageDelayedBy100MsStillReachesTheGoal) {
  ScratchDir dir("zmq_delay");
  Servers servers(dir.path());
  ASSERT_TRUE(servers.ready()) << servers.robot_server.output();
  LinkDelayProxy robot(ParseEndpoint(*servers.robot).endpoint.value(), kLinkDelay);
  LinkDelayProxy camera(ParseEndpoint(*servers.camera).endpoint.value(), kLinkDelay);
  const ProcessEnd end = fbn::test::RunFbnLimited(
      Navigate(camera.endpoint().ToString(), robot.endpoint().ToString()), kRunLimit_s, dir.path());
  EXPECT_EQ(end.exit_code, 0) << end.Describe() << "\nrobot server:\n"
                              << servers.robot_server.output();
  const auto truth = servers.Truth();
  if (truth) {
    std::printf(
        "every message delayed 100 ms: %.1f s, %d + %d messages forwarded, %.4f m from "
        "the goal, %d collisions\n",
        end.wall_time_s, robot.forwarded(), camera.forwarded(), truth->goal_distance_m,
        truth->collisions);
  }
  ExpectGoalWithoutCollision(truth);
}

TEST(OverZeroMq, ACameraServerKilledMidRunIsNamedAndTheRobotHaltedAtOnce) {
  ScratchDir dir("zmq_camera_killed");
  Servers servers(dir.path());
  ASSERT_TRUE(servers.ready()) << servers.robot_server.output();
  FbnProcess navigate(Navigate(*servers.camera, *servers.robot), dir.path());
  ASSERT_TRUE(AwaitOutput(navigate, "(cycle  0:)", kRunLimit_s)) << navigate.output();
  servers.camera_server->Signal(SIGKILL);
  const ProcessEnd end = navigate.Wait(kRunLimit_s);
  EXPECT_EQ(end.exit_code, kExitFailure) << end.Describe();
  EXPECT_NE(end.output.find(*servers.camera), std::string::npos) << end.Describe();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(end.output, m,
                                std::regex("halted ([0-9.]+) ms after the run noticed the fault "
                                           "\\(halt sent\\)")))
      << end.Describe();
  const double halt_s = std::stod(m[1].str()) / 1000.0;
  std::printf(
      "camera server killed: fbn navigate exited %d; the robot was halted %.1f ms after "
      "it noticed\n",
      end.exit_code, 1e3 * halt_s);
  EXPECT_LE(halt_s, kHaltAfterNoticing_s);
}

}  // namespace
