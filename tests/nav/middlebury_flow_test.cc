// Our flow against OpenCV's Farneback and DIS on Middlebury training pairs (RubberWhale, Venus),
// no prior, one thread: the same pair, the same metric, in one test.
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "nav/flow.h"
#include "nav/flow_io.h"
#include "nav/lk_hs_flow.h"
#include "nav/opencv_flow.h"

namespace fbn::nav {
namespace {

namespace fs = std::filesystem;

constexpr double kRobustSmoothnessEpsilon_px = 0.05;
constexpr int kRobustWarpsPerLevel = 2;

struct PairErrors {
  FlowError fbn, fbn_robust, farneback, dis_fast, dis_medium;
};

fs::path PairDir(const std::string& name) {
  return fs::path(FBN_SHARED_DATA_DIR) / "middlebury" / name;
}

PairErrors Evaluate(const std::string& name) {
  const fs::path dir = PairDir(name);
  const cv::Mat i1 = cv::imread((dir / "frame10.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat i2 = cv::imread((dir / "frame11.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat gt = ReadFlo(dir / "flow10.flo");
  cv::setNumThreads(1);
  PairErrors e;
  LkHsFlow fbn;
  e.fbn = CompareFlow(gt, fbn.Compute(i1, i2));
  // The robust-smoothness variant (docs/flow.md), reported beside the default.
  LkHsFlowOptions robust_options;
  robust_options.smoothness_epsilon = kRobustSmoothnessEpsilon_px;
  robust_options.warps_per_level = kRobustWarpsPerLevel;
  LkHsFlow robust(robust_options);
  e.fbn_robust = CompareFlow(gt, robust.Compute(i1, i2));
  FarnebackFlow farneback;
  e.farneback = CompareFlow(gt, farneback.Compute(i1, i2));
  DisFlow dis_fast(DisFlow::Preset::kFast);
  e.dis_fast = CompareFlow(gt, dis_fast.Compute(i1, i2));
  DisFlow dis_medium(DisFlow::Preset::kMedium);
  e.dis_medium = CompareFlow(gt, dis_medium.Compute(i1, i2));
  std::printf(
      "%s mean EPE px: fbn %.3f, fbn robust %.3f, farneback %.3f, dis-fast %.3f, dis-medium "
      "%.3f\n",
      name.c_str(), e.fbn.mean_epe_px, e.fbn_robust.mean_epe_px, e.farneback.mean_epe_px,
      e.dis_fast.mean_epe_px, e.dis_medium.mean_epe_px);
  return e;
}

class MiddleburyFlow : public ::testing::TestWithParam<std::string> {};

TEST_P(MiddleburyFlow, BeatsFarneback) {
  const std::string name = GetParam();
  if (!fs::exists(PairDir(name) / "flow10.flo")) {
    GTEST_SKIP() << "Middlebury data absent: " << PairDir(name) << " (see FBN_SHARED_DATA_DIR)";
  }
  const PairErrors e = Evaluate(name);
  ASSERT_GT(e.fbn.pixel_count, 0);
  EXPECT_LT(e.fbn.mean_epe_px, e.farneback.mean_epe_px);
  EXPECT_LT(e.fbn_robust.mean_epe_px, e.fbn.mean_epe_px);
}

INSTANTIATE_TEST_SUITE_P(Training, MiddleburyFlow, ::testing::Values("RubberWhale", "Venus"));

}  // namespace
}  // namespace fbn::nav
