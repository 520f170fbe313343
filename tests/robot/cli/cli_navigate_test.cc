// fbn navigate as a user runs it: bad input refused before anything moves or is written, and the
// simulator behind the HAL reaching the goal given in the start frame.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "robot/remote/endpoint.h"
#include "robot/remote/status_link.h"
#include "tests/robot/fbn_process.h"
#include "tests/robot/promise.h"

namespace {

namespace fs = std::filesystem;
using fbn::test::ExpectBadInput;
using fbn::test::kPromiseTime_s;
using fbn::test::ProcessEnd;
using fbn::test::RunFbnLimited;
using fbn::test::ScratchDir;

constexpr int kExitOk = 0;
/// A simulated run of a few cycles takes seconds; this bounds it (×4 under the sanitizers).
constexpr double kRunTimeLimit_s = 120.0;
const std::string kScene = FBN_SOURCE_DIR "/scenes/empty_room.yaml";

std::vector<std::string> Navigate(const std::string& camera, const std::string& robot,
                                  const std::string& goal, const std::vector<std::string>& more) {
  std::vector<std::string> args = {"navigate", "--camera", camera,  "--robot", robot,
                                   "--goal",   goal,       "--out", "out"};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

TEST(NavigateBadInput, AnUnknownSourceSchemeNamesTheOptionAndTheForms) {
  ScratchDir dir("navigate_scheme");
  ExpectBadInput(Navigate("kinect:/dev/x", "sim:" + kScene, "1,0", {}), dir.path(),
                 {"--camera", "kinect:/dev/x", "unknown source", "v4l2:"});
  ExpectBadInput(Navigate("sim:" + kScene, "roomba:/dev/ttyS0", "1,0", {}), dir.path(),
                 {"--robot", "roomba:/dev/ttyS0", "b12:DEVICE"});
  ExpectBadInput(Navigate("sim:" + kScene, "sim", "1,0", {}), dir.path(), {"--robot", "expected"});
}

TEST(NavigateBadInput, AMissingDeviceOrFileIsNamed) {
  ScratchDir dir("navigate_missing");
  ExpectBadInput(Navigate("sim:" + kScene, "b12:/dev/fbn-no-such-tty", "1,0", {}), dir.path(),
                 {"--robot", "/dev/fbn-no-such-tty", "no such device"});
  ExpectBadInput(Navigate("video:/nonexistent/run.avi", "sim:" + kScene, "1,0", {}), dir.path(),
                 {"--camera", "/nonexistent/run.avi", "no such file"});
  ExpectBadInput(Navigate("v4l2:/dev/video97", "sim:" + kScene, "1,0", {}), dir.path(),
                 {"--camera", "/dev/video97", "no such device"});
  ExpectBadInput(Navigate("sim:/nonexistent.yaml", "sim:/nonexistent.yaml", "1,0", {}), dir.path(),
                 {"/nonexistent.yaml", "no such file"});
}

TEST(NavigateBadInput, AMalformedEndpointIsNamed) {
  ScratchDir dir("navigate_endpoint");
  for (const std::string endpoint :
       {"remote:tcp://", "remote:tcp://host", "remote:tcp://host:0", "remote:tcp://host:70000",
        "remote:udp://host:5555", "remote:tcp://host:55x"}) {
    ExpectBadInput(Navigate(endpoint, "sim:" + kScene, "1,0", {}), dir.path(),
                   {"--camera", endpoint});
  }
}

TEST(NavigateBadInput, AGoalThatIsNotTwoNumbersIsNamed) {
  ScratchDir dir("navigate_goal");
  for (const std::string goal : {"5", "5,", ",0", "a,b", "1,2,3", "nan,0", "inf,1", "1;2"}) {
    ExpectBadInput(Navigate("sim:" + kScene, "sim:" + kScene, goal, {}), dir.path(),
                   {"--goal", goal, "two finite numbers"});
  }
}

TEST(NavigateBadInput, ACameraModelThatIsNotAValidFileIsNamed) {
  ScratchDir dir("navigate_model");
  {
    std::ofstream(dir.path() / "bad_model.yaml") << "camera:\n  model: WAT-902A\n  tilt_deg: 95\n";
    std::ofstream(dir.path() / "no_camera.yaml") << "robot: {radius_m: 0.2}\n";
  }
  const std::string remote = "remote:tcp://127.0.0.1:9";
  ExpectBadInput(Navigate(remote, "sim:" + kScene, "1,0", {"--camera-model", "bad_model.yaml"}),
                 dir.path(), {"--camera-model", "bad_model.yaml:3", "tilt_deg"});
  ExpectBadInput(Navigate(remote, "sim:" + kScene, "1,0", {"--camera-model", "no_camera.yaml"}),
                 dir.path(), {"--camera-model", "no_camera.yaml", "camera"});
  ExpectBadInput(Navigate(remote, "sim:" + kScene, "1,0", {"--camera-model", "absent.yaml"}),
                 dir.path(), {"--camera-model", "absent.yaml"});
  ExpectBadInput(Navigate("sim:" + kScene, "sim:" + kScene, "1,0",
                          {"--camera-model", FBN_SOURCE_DIR "/scenes/paper_room.yaml"}),
                 dir.path(), {"--camera-model", "sim:"});
}

TEST(NavigateBadInput, ASimulatedCameraNeedsTheSimulatedRobotOfItsScene) {
  ScratchDir dir("navigate_sim_pair");
  ExpectBadInput(
      Navigate("sim:" + kScene, "sim:" FBN_SOURCE_DIR "/scenes/paper_room.yaml", "1,0", {}),
      dir.path(), {"--camera", "--robot sim:"});
}

TEST(NavigateBadInput, OutOfRangeOptionsAreNamed) {
  ScratchDir dir("navigate_options");
  const std::string sim = "sim:" + kScene;
  ExpectBadInput(Navigate(sim, sim, "1,0", {"--max-cycles", "0"}), dir.path(), {"--max-cycles"});
  ExpectBadInput(Navigate(sim, sim, "1,0", {"--goal-radius", "-1"}), dir.path(), {"--goal-radius"});
  ExpectBadInput(Navigate(sim, sim, "1,0", {"--planner", "rrt"}), dir.path(), {"--planner", "rrt"});
}

TEST(ServersBadInput, ABadSourceBindOrFollowIsNamed) {
  ScratchDir dir("servers_bad");
  const std::string sim = "sim:" + kScene;
  ExpectBadInput({"camera-server", "--camera", sim, "--bind", "tcp://127.0.0.1:x"}, dir.path(),
                 {"--bind", "tcp://127.0.0.1:x"});
  ExpectBadInput(
      {"robot-server", "--robot", "b12:/dev/fbn-no-such-tty", "--bind", "tcp://127.0.0.1:0"},
      dir.path(), {"--robot", "/dev/fbn-no-such-tty", "no such device"});
  ExpectBadInput({"camera-server", "--camera", "kinect:0", "--bind", "tcp://127.0.0.1:0"},
                 dir.path(), {"--camera", "kinect:0"});
  // Any existing file passes the source check; the --follow check comes before it is opened.
  ExpectBadInput({"camera-server", "--camera", "video:" + kScene, "--follow", "tcp://127.0.0.1:9",
                  "--bind", "tcp://127.0.0.1:0"},
                 dir.path(), {"--follow", "sim:"});
  ExpectBadInput(
      {"robot-server", "--robot", sim, "--bind", "tcp://127.0.0.1:0", "--heartbeat-timeout", "2"},
      dir.path(), {"--heartbeat-timeout"});
  ExpectBadInput(
      {"robot-server", "--robot", "remote:tcp://127.0.0.1:9", "--bind", "tcp://127.0.0.1:0"},
      dir.path(), {"--robot", "local robot"});
}

TEST(NavigateLinks, AnEndpointWithNobodyListeningFailsWithinFiveSecondsNamingIt) {
  ScratchDir dir("navigate_nobody");
  constexpr double kNobodyListening_s = 5.0;
  // A port bound and closed again: nobody listens there now.
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(fbn::test::UnusedPort());
  const std::string other = "tcp://127.0.0.1:" + std::to_string(fbn::test::UnusedPort());
  // {camera, robot, the endpoint the message must name}
  const std::vector<std::array<std::string, 3>> cases = {
      {"remote:" + endpoint, "sim:" + kScene, endpoint},
      {"remote:" + other, "remote:" + endpoint, endpoint}};
  for (const auto& [camera, robot, named] : cases) {
    const ProcessEnd end =
        RunFbnLimited(Navigate(camera, robot, "1,0", {}), 4.0 * kNobodyListening_s, dir.path());
    EXPECT_EQ(end.exit_code, 1) << end.Describe();
    EXPECT_LT(end.wall_time_s, kNobodyListening_s * fbn::test::kSanitizerSlack) << end.Describe();
    EXPECT_NE(end.output.find(named), std::string::npos) << end.Describe();
    EXPECT_NE(end.output.find("answered within"), std::string::npos) << end.Describe();
    EXPECT_FALSE(fs::exists(dir.path() / "out")) << "nothing is written";
    std::printf("nobody listening at %s: exit %d after %.2f s\n", named.c_str(), end.exit_code,
                end.wall_time_s);
  }
}

TEST(Navigate, PublishesEachCyclesStatusAndPanelsAndTheOutcome) {
  ScratchDir dir("navigate_publish");
  const std::string sim = "sim:" + kScene;
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(fbn::test::UnusedPort());
  // Subscribed before the publisher binds: ZeroMQ connects once it is there.
  fbn::robot::remote::StatusSubscriber subscriber(
      fbn::robot::remote::ParseEndpoint(endpoint).endpoint.value());
  fbn::test::FbnProcess navigate(
      Navigate(sim, sim, "2,0", {"--max-cycles", "10", "--publish", endpoint}), dir.path());
  constexpr int kPaperPanels = 8;
  int statuses = 0, with_panels = 0;
  std::string last_kind, outcome;
  while (last_kind != "end") {
    const fbn::robot::remote::StatusReceipt r = subscriber.Receive(kRunTimeLimit_s);
    ASSERT_TRUE(r.status.ok()) << r.status.message << "\n" << navigate.output();
    ++statuses;
    last_kind = r.cycle->kind;
    outcome = r.cycle->outcome;
    if (static_cast<int>(r.cycle->panels.size()) == kPaperPanels) ++with_panels;
  }
  EXPECT_EQ(navigate.Wait(kRunTimeLimit_s).exit_code, kExitOk);
  EXPECT_EQ(outcome, "goal_reached");
  EXPECT_GE(with_panels, 1) << statuses << " statuses received";
}

TEST(Navigate, TheSimulatorBehindTheHalReachesAGoalGivenInTheStartFrame) {
  ScratchDir dir("navigate_sim");
  const std::string sim = "sim:" + kScene;
  const ProcessEnd end =
      RunFbnLimited(Navigate(sim, sim, "2,0", {"--max-cycles", "10"}), kRunTimeLimit_s, dir.path());
  ASSERT_EQ(end.exit_code, kExitOk) << end.Describe();
  EXPECT_NE(end.output.find("cycle  0:"), std::string::npos) << end.output;
  EXPECT_NE(end.output.find("goal_reached"), std::string::npos) << end.output;
  for (const char* file : {"metrics.json", "report.html", "memory.png", "cycles/00/panels.png"}) {
    EXPECT_TRUE(fs::exists(dir.path() / "out" / file)) << file;
  }
  std::ifstream in(dir.path() / "out" / "metrics.json");
  const nlohmann::json m = nlohmann::json::parse(in);
  EXPECT_EQ(m["outcome"], "goal_reached");
  // The navigator's own figures carry no ground truth; the simulator's are apart.
  for (const char* key : {"collisions", "path_length_m", "final_ground_truth_W", "success"}) {
    EXPECT_FALSE(m.contains(key)) << key;
  }
  EXPECT_EQ(m["ground_truth"]["collisions"], 0);
  // Goal (2, 0) in the start frame: the run ends within the goal radius (0.25 m by default) of
  // it on the odometry, and the true pose agrees within the odometry's drift.
  const double kGoalRadius_m = 0.25;
  const double x = m["final_odometry_start_frame"]["x_m"],
               y = m["final_odometry_start_frame"]["y_m"];
  EXPECT_LT(std::hypot(x - 2.0, y), kGoalRadius_m);
  EXPECT_LT(m["ground_truth"]["final_distance_to_goal_m"].get<double>(), 2.0 * kGoalRadius_m);
}

}  // namespace
