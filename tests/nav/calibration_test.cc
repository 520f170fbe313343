#include "nav/calibration.h"

#include <cmath>

#include <gtest/gtest.h>

#include "nav/floor_plane.h"

namespace fbn::nav {
namespace {

constexpr double kTightTol = 1e-9;

TEST(Calibration, Wat902aDefaultsMatchTheDataSheetDerivation) {
  const PinholeCamera cam = PinholeCamera::Wat902a();
  EXPECT_EQ(cam.width_px(), 320);
  EXPECT_EQ(cam.height_px(), 240);
  EXPECT_NEAR(cam.alpha_x_px(), 180.0, kTightTol);  // f·W/w = 3.6 mm · 320 / 6.4 mm
  EXPECT_NEAR(cam.alpha_y_px(), 180.0, kTightTol);
  EXPECT_NEAR(cam.c_x_px(), 159.5, kTightTol);
  EXPECT_NEAR(cam.c_y_px(), 119.5, kTightTol);
  EXPECT_NEAR(cam.hfov_rad(), 2.0 * std::atan(3.2 / 3.6), kTightTol);
  const PinholeCamera vga = PinholeCamera::Wat902a(640, 480);
  EXPECT_NEAR(vga.alpha_x_px(), 360.0, kTightTol);
  EXPECT_NEAR(vga.c_x_px(), 319.5, kTightTol);
}

TEST(Calibration, ProjectInvertsNormalized) {
  const PinholeCamera cam = PinholeCamera::Wat902a();
  for (double k : {0.0, 17.25, 159.5, 319.0}) {
    for (double l : {0.0, 60.5, 239.0}) {
      const Eigen::Vector3d p = cam.Normalized(k, l);
      EXPECT_DOUBLE_EQ(p.z(), 1.0);
      const Eigen::Vector2d back = cam.Project(2.7 * p);
      EXPECT_NEAR(back.x(), k, kTightTol);
      EXPECT_NEAR(back.y(), l, kTightTol);
    }
  }
  EXPECT_TRUE((cam.K() * cam.K_inv()).isIdentity(kTightTol));
}

TEST(Calibration, ResizedKeepsTheFieldOfView) {
  const PinholeCamera a = PinholeCamera::Wat902a(320, 240);
  const PinholeCamera b = a.Resized(640, 480);
  EXPECT_NEAR(a.hfov_rad(), b.hfov_rad(), kTightTol);
  EXPECT_NEAR(b.c_x_px(), 319.5, kTightTol);
}

TEST(Calibration, RejectsBadParametersAndUnknownModels) {
  EXPECT_THROW(PinholeCamera(0, 240, 180, 180, 0, 0), std::invalid_argument);
  EXPECT_THROW(PinholeCamera(320, 240, -1, 180, 0, 0), std::invalid_argument);
  EXPECT_THROW(PinholeCamera::FromModelName("XYZ-1", 320, 240), std::invalid_argument);
}

TEST(FloorPlane, DepthOfTheOpticalAxisRayMatchesTrigonometry) {
  // Camera 0.5 m above the floor, tilted 30° down: the optical axis meets the floor at
  // slant range h / sin(tilt); its depth Z is that range (the ray is the optical axis).
  const double h = 0.5;
  const double tilt = M_PI / 6.0;
  Eigen::Matrix3d R_WC;
  // Columns: x_C, y_C, z_C expressed in W (camera looks along +x of W, pitched down).
  R_WC.col(0) = Eigen::Vector3d(0, -1, 0);
  R_WC.col(1) = Eigen::Vector3d(-std::sin(tilt), 0, -std::cos(tilt));
  R_WC.col(2) = Eigen::Vector3d(std::cos(tilt), 0, -std::sin(tilt));
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = R_WC;
  X_WC.translation() = Eigen::Vector3d(1.0, 2.0, h);
  const FloorPlane floor = FloorPlane::FromCameraPose(X_WC);
  EXPECT_NEAR(floor.n_dot_p_floor_m(), -h, kTightTol);
  EXPECT_NEAR(floor.Depth(Eigen::Vector3d(0, 0, 1)), h / std::sin(tilt), kTightTol);
  // A ray pointing up never meets the floor.
  EXPECT_EQ(floor.Depth(Eigen::Vector3d(0, -1, 1)), kInvalidDepth_m);
}

}  // namespace
}  // namespace fbn::nav
