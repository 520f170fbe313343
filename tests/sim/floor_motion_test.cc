// The floor-homography motion refinement on a rendered sideways pair of the paper's room: from an
// odometry motion that is wrong by a known amount back to the simulator's true motion.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>

#include "nav/floor_motion.h"
#include "nav/flow_prior.h"
#include "nav/lk_hs_flow.h"
#include "sim/camera_mount.h"
#include "sim/ground_truth.h"
#include "sim/motion_script.h"
#include "sim/renderer.h"
#include "sim/world.h"

namespace fbn::sim {
namespace {

constexpr char kSidewaysMotion[] = "rotate 90deg; translate 0.05; rotate -90deg";
/// The odometry's error put into the motion: a heading error of this size (about what two 90°
/// turns give with the paper room's odometry noise) and this translation error.
constexpr double kHeadingError_rad = 0.02;
constexpr double kTranslationError_m = 0.006;
/// With the exact flow the fit must land on the true motion to rounding.
constexpr double kExactRotationTol_rad = 1e-6;
constexpr double kExactTranslationTol_m = 1e-6;
/// With the exact flow of floor and obstacles: obstacle pixels just above the floor move almost
/// like it and pass as inliers, biasing the fit slightly.
constexpr double kObstacleBiasRotationTol_rad = 5e-4;
constexpr double kObstacleBiasTranslationTol_m = 5e-4;
/// With our estimated flow: a tenth of the heading error put in, and 1 mm (2 % of the baseline).
constexpr double kEstimatedRotationTol_rad = 2e-3;
constexpr double kEstimatedTranslationTol_m = 1e-3;

double RotationAngle(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return Eigen::AngleAxisd(A.rotation().transpose() * B.rotation()).angle();
}

class FloorMotionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const Scene scene = LoadScene(FBN_SOURCE_DIR "/scenes/paper_room.yaml");
    Renderer renderer(scene);
    World world(scene);
    camera_ = new nav::PinholeCamera(renderer.camera());
    const RenderedFrame before =
        renderer.Render(CameraInWorld(world.ground_truth_pose(), scene.camera), {}, 1);
    RunMotionScript(world, ParseMotionScript(kSidewaysMotion));
    const RenderedFrame after =
        renderer.Render(CameraInWorld(world.ground_truth_pose(), scene.camera), {}, 2);
    truth_ = new Eigen::Isometry3d(after.X_WC.inverse() * before.X_WC);
    floor_ = new nav::FloorPlane(nav::FloorPlane::FromCameraPose(before.X_WC));
    Eigen::Isometry3d wrong = *truth_;
    wrong.prerotate(Eigen::AngleAxisd(kHeadingError_rad, Eigen::Vector3d::UnitY()));
    wrong.pretranslate(Eigen::Vector3d(kTranslationError_m, 0.0, 0.0));
    odometry_ = new Eigen::Isometry3d(wrong);
    exact_flow_ = new cv::Mat(FlowFromDepth(before.depth_m, *camera_, before.X_WC, after.X_WC));
    floor_flow_ = new cv::Mat(exact_flow_->clone());
    floor_flow_->setTo(cv::Scalar(NAN, NAN), before.labels != kLabelFloor);
    const cv::Mat prior = nav::FloorPriorFlow(*camera_, *floor_, wrong);
    nav::LkHsFlow flow;
    estimated_flow_ = new cv::Mat(flow.Compute(before.image, after.image, &prior));
  }
  static void TearDownTestSuite() {
    delete camera_;
    delete truth_;
    delete floor_;
    delete odometry_;
    delete exact_flow_;
    delete floor_flow_;
    delete estimated_flow_;
  }
  static nav::PinholeCamera* camera_;
  static Eigen::Isometry3d* truth_;
  static Eigen::Isometry3d* odometry_;
  static nav::FloorPlane* floor_;
  static cv::Mat* exact_flow_;
  static cv::Mat* floor_flow_;  ///< exact flow on floor pixels only, NaN elsewhere
  static cv::Mat* estimated_flow_;
};
nav::PinholeCamera* FloorMotionTest::camera_ = nullptr;
Eigen::Isometry3d* FloorMotionTest::truth_ = nullptr;
Eigen::Isometry3d* FloorMotionTest::odometry_ = nullptr;
nav::FloorPlane* FloorMotionTest::floor_ = nullptr;
cv::Mat* FloorMotionTest::exact_flow_ = nullptr;
cv::Mat* FloorMotionTest::floor_flow_ = nullptr;
cv::Mat* FloorMotionTest::estimated_flow_ = nullptr;

TEST_F(FloorMotionTest, ExactFloorFlowGivesTheTrueMotion) {
  ASSERT_GT(RotationAngle(*odometry_, *truth_), 0.9 * kHeadingError_rad);
  const nav::FloorMotion fit =
      nav::RefineMotionOnFloor(*floor_flow_, *camera_, *floor_, *odometry_);
  ASSERT_TRUE(fit.refined) << fit.inliers << " inliers of " << fit.samples;
  EXPECT_LT(RotationAngle(fit.X_C2C1, *truth_), kExactRotationTol_rad);
  EXPECT_LT((fit.X_C2C1.translation() - truth_->translation()).norm(), kExactTranslationTol_m);
}

TEST_F(FloorMotionTest, ObstaclesAreOutliers) {
  const nav::FloorMotion fit =
      nav::RefineMotionOnFloor(*exact_flow_, *camera_, *floor_, *odometry_);
  ASSERT_TRUE(fit.refined) << fit.inliers << " inliers of " << fit.samples;
  EXPECT_LT(RotationAngle(fit.X_C2C1, *truth_), kObstacleBiasRotationTol_rad);
  EXPECT_LT((fit.X_C2C1.translation() - truth_->translation()).norm(),
            kObstacleBiasTranslationTol_m);
  // The paper room's boxes stand in the sampled floor area: they must be the outliers.
  EXPECT_LT(fit.inliers, fit.samples);
}

TEST_F(FloorMotionTest, EstimatedFlowBringsTheMotionCloseToTheTruth) {
  const nav::FloorMotion fit =
      nav::RefineMotionOnFloor(*estimated_flow_, *camera_, *floor_, *odometry_);
  ASSERT_TRUE(fit.refined) << fit.inliers << " inliers of " << fit.samples;
  std::printf(
      "rotation error %.2e rad (odometry %.2e), translation error %.2e m, %d/%d inliers, "
      "RMS %.3f px\n",
      RotationAngle(fit.X_C2C1, *truth_), RotationAngle(*odometry_, *truth_),
      (fit.X_C2C1.translation() - truth_->translation()).norm(), fit.inliers, fit.samples,
      fit.inlier_rms_px);
  EXPECT_LT(RotationAngle(fit.X_C2C1, *truth_), kEstimatedRotationTol_rad);
  EXPECT_LT((fit.X_C2C1.translation() - truth_->translation()).norm(), kEstimatedTranslationTol_m);
}

TEST_F(FloorMotionTest, AnyThreadCountGivesTheSameBits) {
  // The samples' blocks go to different threads and their sums are added in block order.
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const nav::FloorMotion one =
      nav::RefineMotionOnFloor(*estimated_flow_, *camera_, *floor_, *odometry_);
  cv::setNumThreads(2);
  const nav::FloorMotion two =
      nav::RefineMotionOnFloor(*estimated_flow_, *camera_, *floor_, *odometry_);
  cv::setNumThreads(threads);
  ASSERT_TRUE(one.refined);
  EXPECT_EQ(two.refined, one.refined);
  EXPECT_EQ(two.samples, one.samples);
  EXPECT_EQ(two.inliers, one.inliers);
  EXPECT_EQ(std::memcmp(&two.inlier_rms_px, &one.inlier_rms_px, sizeof(double)), 0);
  EXPECT_EQ(
      std::memcmp(two.X_C2C1.matrix().data(), one.X_C2C1.matrix().data(), sizeof(double) * 16), 0);
}

// Stopping the weighted iterations at convergence_tolerance changes the motion by far less than
// the fit's own error: it lands within kEarlyStop*Tol of iterating them all (tolerance 0).
TEST_F(FloorMotionTest, StoppingAtTheToleranceChangesTheMotionNegligibly) {
  constexpr double kEarlyStopRotationTol_rad = 1e-5;
  constexpr double kEarlyStopTranslationTol_m = 1e-5;
  nav::FloorMotionOptions every;
  every.convergence_tolerance = 0.0;
  const nav::FloorMotion full =
      nav::RefineMotionOnFloor(*estimated_flow_, *camera_, *floor_, *odometry_, every);
  const nav::FloorMotion early =
      nav::RefineMotionOnFloor(*estimated_flow_, *camera_, *floor_, *odometry_);
  ASSERT_TRUE(full.refined);
  ASSERT_TRUE(early.refined);
  std::printf("stopped early: %.2e rad and %.2e m from the fit with every iteration\n",
              RotationAngle(early.X_C2C1, full.X_C2C1),
              (early.X_C2C1.translation() - full.X_C2C1.translation()).norm());
  EXPECT_LT(RotationAngle(early.X_C2C1, full.X_C2C1), kEarlyStopRotationTol_rad);
  EXPECT_LT((early.X_C2C1.translation() - full.X_C2C1.translation()).norm(),
            kEarlyStopTranslationTol_m);
}

TEST_F(FloorMotionTest, TooFewFloorPixelsKeepTheOdometry) {
  cv::Mat unknown(exact_flow_->size(), CV_32FC2, cv::Scalar(NAN, NAN));
  const nav::FloorMotion fit = nav::RefineMotionOnFloor(unknown, *camera_, *floor_, *odometry_);
  EXPECT_FALSE(fit.refined);
  EXPECT_TRUE(fit.X_C2C1.isApprox(*odometry_));
}

TEST_F(FloorMotionTest, WrongFlowTypeIsRejected) {
  cv::Mat wrong(exact_flow_->size(), CV_64FC2, cv::Scalar(0, 0));
  EXPECT_THROW(nav::RefineMotionOnFloor(wrong, *camera_, *floor_, *odometry_),
               std::invalid_argument);
  nav::FloorMotionOptions bad;
  bad.iterations = 0;
  EXPECT_THROW(nav::RefineMotionOnFloor(*exact_flow_, *camera_, *floor_, *odometry_, bad),
               std::invalid_argument);
  bad = {};
  bad.convergence_tolerance = -1e-6;
  EXPECT_THROW(nav::RefineMotionOnFloor(*exact_flow_, *camera_, *floor_, *odometry_, bad),
               std::invalid_argument);
}

}  // namespace
}  // namespace fbn::sim
