// Faults on the links, end to end with real processes on loopback: the B12 emulator (a simulated
// base on a pty, its camera on a socket), fbn robot-server driving it over serial, and fbn
// navigate connecting both remote:. Each test prints the figures it measured.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "robot/remote/fbn_link.pb.h"
#include "tests/robot/fbn_process.h"
#include "tests/robot/link_processes.h"
#include "tests/robot/promise.h"

namespace {

using fbn::test::AwaitEndpoint;
using fbn::test::AwaitOutput;
using fbn::test::FbnProcess;
using fbn::test::ProcessEnd;
using fbn::test::ScratchDir;

const std::string kScene = FBN_SOURCE_DIR "/scenes/paper_room.yaml";
constexpr int kExitFailure = 1;
/// The issue's bounds: a dead robot server is named within this of its death ...
constexpr double kRobotServerNoticed_s = 2.0;
/// ... and the robot server's heartbeat timeout (fbn robot-server's default).
constexpr double kHeartbeatTimeout_s = 0.3;
/// The robot server checks the heartbeat every poll period (10 ms): the halt may come this much
/// after the timeout (the server stamps it on the system clock, as this test stamps the kill).
constexpr double kHeartbeatPoll_s = 0.02;
/// How long a run may take before the test gives up on it (real time: the emulator moves the base
/// in wall-clock time).
constexpr double kRunLimit_s = 300.0;
/// After the first cycle's line the robot drives its plan for seconds; a kill this long after it
/// lands in the middle of that motion.
constexpr double kIntoTheMotion_s = 0.5;

double SystemSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double Since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// The emulator (robot on a pty link, camera on a socket) and a robot server on its link.
struct Rig {
  explicit Rig(const std::filesystem::path& dir)
      : link((dir / "b12").string()),
        emulator({"b12-emulator", "--link", link, "--scene", kScene, "--camera-bind",
                  "tcp://127.0.0.1:0"},
                 dir) {
    camera = AwaitEndpoint(emulator, "b12-emulator: camera");
    if (!camera) return;
    server.emplace(std::vector<std::string>{"robot-server", "--robot", "b12:" + link, "--bind",
                                            "tcp://127.0.0.1:0"},
                   dir);
    robot = AwaitEndpoint(*server, "robot-server:");
  }
  bool ready() const { return camera && robot; }
  std::vector<std::string> Navigate() const {
    return {"navigate",
            "--robot",
            "remote:" + *robot,
            "--camera",
            "remote:" + *camera,
            "--goal",
            "5,0",
            "--camera-model",
            kScene,
            "--goal-radius",
            "0.125",
            "--max-cycles",
            "20"};
  }

  std::string link;
  FbnProcess emulator;
  std::optional<FbnProcess> server;
  std::optional<std::string> camera, robot;
};

TEST(LinkFaults, ARobotServerKilledMidRunIsNamedWithinTwoSeconds) {
  ScratchDir dir("fault_robot_server");
  Rig rig(dir.path());
  ASSERT_TRUE(rig.ready()) << rig.emulator.output();
  FbnProcess navigate(rig.Navigate(), dir.path());
  ASSERT_TRUE(AwaitOutput(navigate, "(cycle  0:)", kRunLimit_s)) << navigate.output();
  rig.server->Signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  const ProcessEnd end = navigate.Wait(kRunLimit_s);
  const double noticed_s = Since(killed);
  std::printf("robot server killed: fbn navigate exited %d %.3f s later\n", end.exit_code,
              noticed_s);
  EXPECT_EQ(end.exit_code, kExitFailure) << end.Describe();
  EXPECT_NE(end.output.find(*rig.robot), std::string::npos) << end.Describe();
  EXPECT_LT(noticed_s, kRobotServerNoticed_s) << end.Describe();
}

TEST(LinkFaults, ANavigatorKilledMidMotionIsHaltedByTheRobotServerWithinItsHeartbeat) {
  ScratchDir dir("fault_navigator_killed");
  Rig rig(dir.path());
  ASSERT_TRUE(rig.ready()) << rig.emulator.output();
  FbnProcess navigate(rig.Navigate(), dir.path());
  ASSERT_TRUE(AwaitOutput(navigate, "(cycle  0:)", kRunLimit_s)) << navigate.output();
  std::this_thread::sleep_for(std::chrono::duration<double>(kIntoTheMotion_s));
  navigate.Signal(SIGKILL);
  const double killed_s = SystemSeconds();
  const std::optional<std::string> halted_at =
      AwaitOutput(*rig.server, "heartbeat lost[^\\n]*\\(at ([0-9.]+) s on the system clock",
                  10.0 * kHeartbeatTimeout_s);
  ASSERT_TRUE(halted_at) << rig.server->output();
  const double halted_s = std::stod(*halted_at) - killed_s;
  std::printf(
      "navigator killed (SIGKILL) mid-motion: the robot server halted the robot %.3f s "
      "later (heartbeat period 0.1 s, timeout %.1f s)\n",
      halted_s, kHeartbeatTimeout_s);
  EXPECT_LE(halted_s, kHeartbeatTimeout_s + kHeartbeatPoll_s) << rig.server->output();
  EXPECT_GT(halted_s, 0.0) << "the halt came before the kill: " << rig.server->output();
  EXPECT_EQ(navigate.Wait(kRunLimit_s).signal, SIGKILL);
}

TEST(NavigateStops, SigtermOrSigintMidMotionHaltsTheRobotBeforeExit) {
  constexpr int kExitSignalBase = 128;
  /// The interrupt reaches a blocking wait within the driver's pump slice (20 ms); the halt is
  /// then sent at once.
  constexpr double kStopToHalt_s = 0.2;
  for (const int sig : {SIGTERM, SIGINT}) {
    ScratchDir dir("stop_" + std::to_string(sig));
    const std::string link = (dir.path() / "b12").string();
    FbnProcess emulator(
        {"b12-emulator", "--link", link, "--scene", kScene, "--camera-bind", "tcp://127.0.0.1:0"},
        dir.path());
    const std::optional<std::string> camera = AwaitEndpoint(emulator, "b12-emulator: camera");
    ASSERT_TRUE(camera) << emulator.output();
    FbnProcess navigate({"navigate", "--robot", "b12:" + link, "--camera", "remote:" + *camera,
                         "--camera-model", kScene, "--goal", "5,0", "--out", "out"},
                        dir.path());
    ASSERT_TRUE(AwaitOutput(navigate, "(cycle  0:)", kRunLimit_s)) << navigate.output();
    std::this_thread::sleep_for(std::chrono::duration<double>(kIntoTheMotion_s));
    navigate.Signal(sig);
    const ProcessEnd end = navigate.Wait(kRunLimit_s);
    EXPECT_EQ(end.exit_code, kExitSignalBase + sig) << end.Describe();
    std::smatch m;
    ASSERT_TRUE(std::regex_search(
        end.output, m,
        std::regex("halted ([0-9.]+) ms after the run noticed the stop \\(halt sent")))
        << end.Describe();
    std::printf("signal %d mid-motion: exit %d, the robot halted %s ms after the run noticed\n",
                sig, end.exit_code, m[1].str().c_str());
    EXPECT_LE(std::stod(m[1].str()) / 1000.0, kStopToHalt_s);
    EXPECT_TRUE(std::filesystem::exists(dir.path() / "out" / "metrics.json"))
        << "a stopped run's record is written whole";
  }
}

/// A server that answers every message with the same envelope under protocol version 2.
class OtherVersionServer {
 public:
  OtherVersionServer() : socket_(context_, zmq::socket_type::router) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.bind("tcp://127.0.0.1:*");
    endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] { Serve(); });
  }
  ~OtherVersionServer() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }
  int answered() const { return answered_; }

 private:
  void Serve() {
    while (!stop_) {
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(20));
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(socket_, std::back_inserter(parts), zmq::recv_flags::dontwait)) {
        continue;
      }
      fbn::link::Envelope envelope;
      envelope.ParseFromString(parts.back().to_string());
      envelope.set_protocol_version(2);
      parts.back() = zmq::message_t(envelope.SerializeAsString());
      zmq::send_multipart(socket_, parts);
      ++answered_;
    }
  }
  zmq::context_t context_;
  zmq::socket_t socket_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::atomic<int> answered_{0};
  std::thread thread_;
};

TEST(LinkFaults, APeerOfAnotherProtocolVersionIsRefusedBeforeAnyMotion) {
  ScratchDir dir("fault_version");
  Rig rig(dir.path());
  ASSERT_TRUE(rig.ready()) << rig.emulator.output();
  OtherVersionServer other;
  std::vector<std::string> args = rig.Navigate();
  args[4] = "remote:" + other.endpoint();  // the camera speaks version 2
  const ProcessEnd end = fbn::test::RunFbnLimited(args, kRunLimit_s, dir.path());
  std::printf("version-2 camera: exit %d after %.3f s: %s", end.exit_code, end.wall_time_s,
              end.output.c_str());
  EXPECT_EQ(end.exit_code, kExitFailure) << end.Describe();
  EXPECT_NE(end.output.find("protocol version 2"), std::string::npos) << end.Describe();
  EXPECT_NE(end.output.find(other.endpoint()), std::string::npos) << end.Describe();
  EXPECT_GE(other.answered(), 1);
  // No motion: the robot server executed no command.
  rig.server->Signal(SIGTERM);
  const ProcessEnd server = rig.server->Wait(kRunLimit_s);
  EXPECT_NE(server.output.find(" 0 commands"), std::string::npos) << server.Describe();
  args = rig.Navigate();
  args[2] = "remote:" + other.endpoint();  // the robot speaks version 2
  const ProcessEnd robot = fbn::test::RunFbnLimited(args, kRunLimit_s, dir.path());
  EXPECT_EQ(robot.exit_code, kExitFailure) << robot.Describe();
  EXPECT_NE(robot.output.find("protocol version 2"), std::string::npos) << robot.Describe();
}

}  // namespace
