// The links over loopback (docs/remote.md, "Measured"): a frame from grab request to decoded
// image at 320x240 and 640x480, and a robot command's round trip. The served camera is a
// fixed-image Camera (this measures the link, not the renderer: render_bench has that); the
// served robot is the simulator's. Each iteration is one request; the counters give the median
// and the 99th percentile in milliseconds. Target: p99 <= 2 ms for a 320x240 frame.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <random>
#include <thread>
#include <vector>

#include "robot/remote/camera_server.h"
#include "robot/remote/remote_camera.h"
#include "robot/remote/remote_robot.h"
#include "robot/remote/robot_server.h"
#include "robot/sim_backend/sim_backend.h"
#include "sim/scene.h"

namespace fbn::robot::remote {
namespace {

/// A camera that returns one noise image (seeded), stamped with a count: the link's cost alone.
class FixedImageCamera final : public Camera {
 public:
  FixedImageCamera(int width_px, int height_px)
      : model_(nav::PinholeCamera::Wat902a(width_px, height_px)),
        image_(height_px, width_px, CV_8UC1) {
    std::mt19937_64 random(42);
    for (std::size_t i = 0; i < image_.total(); ++i) image_.data[i] = random() & 0xFF;
  }
  GrabResult Grab() override { return {{}, {image_, static_cast<double>(frames_++)}}; }
  const nav::PinholeCamera& model() const override { return model_; }
  HalClock clock() const override { return HalClock::kMedia; }

 private:
  nav::PinholeCamera model_;
  cv::Mat image_;
  int frames_ = 0;
};

/// Serves one server on a thread for the benchmark's lifetime.
class Serving {
 public:
  explicit Serving(LinkServer& server)
      : thread_([this, &server] { ServeUntil({&server}, stop_); }) {}
  ~Serving() {
    stop_.store(true);
    thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Median and 99th percentile of the iterations' wall times, in milliseconds.
void ReportLatency(benchmark::State& state, std::vector<double> latencies_ms) {
  if (latencies_ms.empty()) return;
  std::sort(latencies_ms.begin(), latencies_ms.end());
  const auto at = [&](double q) {
    return latencies_ms[std::min(latencies_ms.size() - 1,
                                 static_cast<std::size_t>(q * latencies_ms.size()))];
  };
  state.counters["median_ms"] = at(0.5);
  state.counters["p99_ms"] = at(0.99);
  state.counters["samples"] = static_cast<double>(latencies_ms.size());
}

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

void BM_FrameLatency(benchmark::State& state) {
  FixedImageCamera served(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  CameraServer server(served, LoopbackAnyPort());
  Serving serving(server);
  RemoteCamera camera(server.endpoint());
  if (!camera.status().ok()) state.SkipWithError(camera.status().message.c_str());
  std::vector<double> latencies_ms;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    GrabResult grab = camera.Grab();
    latencies_ms.push_back(MillisecondsSince(start));
    if (!grab.status.ok()) state.SkipWithError(grab.status.message.c_str());
    benchmark::DoNotOptimize(grab.frame.image.data);
  }
  ReportLatency(state, std::move(latencies_ms));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0) *
                          state.range(1));
}
BENCHMARK(BM_FrameLatency)
    ->ArgNames({"w", "h"})
    ->Args({320, 240})
    ->Args({640, 480})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

void BM_CommandRoundTrip(benchmark::State& state) {
  SimBackend backend(sim::LoadScene(FBN_SOURCE_DIR "/scenes/empty_room.yaml"));
  RobotServer server(backend.robot(), LoopbackAnyPort());
  Serving serving(server);
  RemoteRobot robot(server.endpoint());
  if (!robot.status().ok()) state.SkipWithError(robot.status().message.c_str());
  std::vector<double> latencies_ms;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const HalStatus status = robot.SetTranslateVelocity(0.3);
    latencies_ms.push_back(MillisecondsSince(start));
    if (!status.ok()) state.SkipWithError(status.message.c_str());
  }
  ReportLatency(state, std::move(latencies_ms));
}
BENCHMARK(BM_CommandRoundTrip)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace fbn::robot::remote

BENCHMARK_MAIN();
