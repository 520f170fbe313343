// fbn flow, flow-eval and depth as a user runs them: a rendered pair end to end, and bad input
// (missing file, not an image, a format not accepted, sizes that differ, a 1×1 image, no motion
// for the prior) exits 2 with a message naming the file, writing nothing.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include "tests/robot/run_fbn.h"

namespace {

namespace fs = std::filesystem;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
/// Our flow on the paper's sideways pair, mean EPE over all pixels (measured 0.40 px; the
/// occluded borders dominate).
constexpr double kMaxPairMeanEpe_px = 0.6;
constexpr char kSideways[] = "\"rotate -90deg; translate 0.05; rotate 90deg\"";

using Result = fbn::test::FbnRun;
using fbn::test::RunFbn;

fs::path FreshTempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("fbn_cli_flow_test_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// A textured grey image of the given size.
std::string WriteNoiseImage(const fs::path& path, int width, int height) {
  cv::Mat image(height, width, CV_8UC1);
  cv::randu(image, 0, 255);
  cv::imwrite(path.string(), image);
  return path.string();
}

/// A rendered sideways pair, made once for the suite.
class CliFlowPair : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(FreshTempDir("pair") / "pair");
    const Result r =
        RunFbn("render " + std::string(FBN_SOURCE_DIR) + "/scenes/paper_room.yaml --motion " +
               kSideways + " --out " + dir_->string());
    ASSERT_EQ(r.exit_code, kExitOk) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string P(const std::string& relative) { return (*dir_ / relative).string(); }
  static fs::path* dir_;
};
fs::path* CliFlowPair::dir_ = nullptr;

TEST(CliFlow, HelpExitsZero) {
  for (const char* args : {"flow --help", "flow-eval --help", "depth --help"}) {
    const Result r = RunFbn(args);
    EXPECT_EQ(r.exit_code, kExitOk) << args << "\n" << r.output;
  }
}

TEST_F(CliFlowPair, FlowWithPriorThenEvalMeetsAccuracy) {
  const fs::path out = FreshTempDir("flow_prior") / "f.flo";
  const Result r = RunFbn("flow " + P("before/image.png") + " " + P("after/image.png") + " --out " +
                          out.string() + " --motion-json " + P("motion.json") + " --camera " +
                          P("before/pose.json"));
  ASSERT_EQ(r.exit_code, kExitOk) << r.output;
  const Result e = RunFbn("flow-eval " + P("flow_gt.flo") + " " + out.string());
  ASSERT_EQ(e.exit_code, kExitOk) << e.output;
  const std::size_t at = e.output.find("mean_epe_px ");
  ASSERT_NE(at, std::string::npos) << e.output;
  const double mean_epe = std::stod(e.output.substr(at + std::string("mean_epe_px ").size()));
  EXPECT_LE(mean_epe, kMaxPairMeanEpe_px);
  EXPECT_NE(e.output.find("median_epe_px"), std::string::npos);
  EXPECT_NE(e.output.find("mean_angular_error_deg"), std::string::npos);
}

TEST_F(CliFlowPair, EveryMethodRunsWithoutPrior) {
  const fs::path out = FreshTempDir("methods");
  for (const char* method : {"fbn --no-prior", "dis-fast", "dis-medium", "farneback"}) {
    const Result r = RunFbn("flow " + P("before/image.png") + " " + P("after/image.png") +
                            " --out " + (out / "f.flo").string() + " --method " + method);
    EXPECT_EQ(r.exit_code, kExitOk) << method << "\n" << r.output;
  }
  const Result bad = RunFbn("flow " + P("before/image.png") + " " + P("after/image.png") +
                            " --out " + (out / "g.flo").string() + " --method sift");
  EXPECT_EQ(bad.exit_code, kExitBadInput) << bad.output;
  EXPECT_NE(bad.output.find("sift"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(out / "g.flo"));
}

TEST_F(CliFlowPair, PriorWithoutMotionIsAClearError) {
  const fs::path out = FreshTempDir("no_motion") / "f.flo";
  const Result r = RunFbn("flow " + P("before/image.png") + " " + P("after/image.png") + " --out " +
                          out.string());
  EXPECT_EQ(r.exit_code, kExitBadInput) << r.output;
  EXPECT_NE(r.output.find("--no-prior"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--motion-json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliFlowPair, DepthWritesEveryFile) {
  const fs::path out = FreshTempDir("depth") / "out";
  const Result r = RunFbn("depth " + dir_->string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, kExitOk) << r.output;
  for (const char* file :
       {"depth_mm.png", "depth_m.tiff", "confidence.tiff", "depth.png", "flow.flo", "flow.png"}) {
    EXPECT_TRUE(fs::exists(out / file)) << file;
  }
  const cv::Mat depth_mm = cv::imread((out / "depth_mm.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(depth_mm.type(), CV_16UC1);
  EXPECT_GT(cv::countNonZero(depth_mm), depth_mm.rows * depth_mm.cols / 2);
}

TEST(CliFlow, BadImagesExitTwoNamingTheFile) {
  const fs::path dir = FreshTempDir("bad_images");
  const std::string good = WriteNoiseImage(dir / "good.png", 64, 48);
  const std::string other = WriteNoiseImage(dir / "other_size.png", 32, 48);
  const std::string tiny = WriteNoiseImage(dir / "tiny.png", 1, 1);
  const std::string text = (dir / "text.png").string();
  std::ofstream(text) << "not an image\n";
  const std::string missing = (dir / "missing.png").string();
  const std::string webp = (dir / "picture.webp").string();
  std::ofstream(webp, std::ios::binary) << std::string("RIFF\x10\0\0\0WEBPVP8 ", 16);
  const std::string out = (dir / "f.flo").string();
  struct Case {
    std::string a, b, named;
  };
  for (const Case& c : {Case{missing, good, "missing.png"}, Case{good, text, "text.png"},
                        Case{good, other, "other_size.png"}, Case{tiny, tiny, "tiny.png"},
                        Case{webp, good,
                             "picture.webp: is a WebP image, not an accepted format "
                             "(accepted: PNG, JPEG, TIFF, BMP, PBM/PGM/PPM)"}}) {
    for (const char* method : {"fbn --no-prior", "dis-medium", "farneback"}) {
      const Result r = RunFbn("flow " + c.a + " " + c.b + " --out " + out + " --method " + method);
      EXPECT_EQ(r.exit_code, kExitBadInput) << c.a << " " << c.b << "\n" << r.output;
      EXPECT_NE(r.output.find(c.named), std::string::npos) << r.output;
      EXPECT_FALSE(fs::exists(out));
    }
  }
}

TEST(CliFlow, FlowEvalBadInputExitsTwo) {
  const fs::path dir = FreshTempDir("bad_eval");
  const std::string text = (dir / "text.flo").string();
  std::ofstream(text) << "not a flow\n";
  const std::string missing = (dir / "missing.flo").string();
  for (const std::string& args : {missing + " " + text, text + " " + text}) {
    const Result r = RunFbn("flow-eval " + args);
    EXPECT_EQ(r.exit_code, kExitBadInput) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(".flo"), std::string::npos) << r.output;
  }
}

TEST_F(CliFlowPair, FlowEvalSizesThatDifferExitTwo) {
  const fs::path dir = FreshTempDir("eval_sizes");
  const std::string small = WriteNoiseImage(dir / "a.png", 64, 48);
  const std::string small_b = WriteNoiseImage(dir / "b.png", 64, 48);
  const std::string flo = (dir / "small.flo").string();
  ASSERT_EQ(RunFbn("flow " + small + " " + small_b + " --no-prior --out " + flo).exit_code,
            kExitOk);
  const Result r = RunFbn("flow-eval " + P("flow_gt.flo") + " " + flo);
  EXPECT_EQ(r.exit_code, kExitBadInput) << r.output;
  EXPECT_NE(r.output.find("small.flo"), std::string::npos) << r.output;
}

TEST(CliFlow, DepthOfAMissingPairExitsTwoAndWritesNothing) {
  const fs::path dir = FreshTempDir("bad_depth");
  const fs::path out = dir / "out";
  Result r = RunFbn("depth " + (dir / "nope").string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, kExitBadInput) << r.output;
  EXPECT_NE(r.output.find("nope"), std::string::npos) << r.output;
  // A folder with images but no motion.json.
  fs::create_directories(dir / "half" / "before");
  fs::create_directories(dir / "half" / "after");
  WriteNoiseImage(dir / "half" / "before" / "image.png", 64, 48);
  WriteNoiseImage(dir / "half" / "after" / "image.png", 64, 48);
  r = RunFbn("depth " + (dir / "half").string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, kExitBadInput) << r.output;
  EXPECT_NE(r.output.find("pose.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
