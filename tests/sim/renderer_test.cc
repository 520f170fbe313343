// Acceptance tests of the simulated WAT-902A: depth against eq. 2.3 and analytic ray casting,
// projection against nav::PinholeCamera, labels, determinism and sensor noise.

#include "sim/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <vector>

#include "nav/floor_plane.h"
#include "sim/camera_mount.h"
#include "tests/sim/test_scenes.h"

namespace fbn::sim {
namespace {

// Named tolerances (measured figures are printed by the tests and quoted in docs).
constexpr double kMaxFloorDepthRelError = 0.005;   // the acceptance bound (0.5 %)
constexpr double kMaxRayCastDepthRelError = 1e-4;  // box faces vs analytic ray casting
constexpr double kMaxProjectionErrorPx = 0.5;      // centroid vs Project(centre)
constexpr double kMaxCentroidVsRayCastPx = 0.1;    // centroid vs analytic-mask centroid
constexpr int kMaxLabelMismatchPixels = 4;         // pixels whose centre grazes an edge
constexpr double kMinFloorFraction = 0.4;          // the floor test must see enough floor
constexpr double kNoiseSigmaRelTol = 0.03;         // measured noise σ vs the scene's
constexpr double kNoiseMeanTol = 0.05;             // grey levels

using test::Box;
using test::PaperRoom;
using test::Sphere;

Eigen::Isometry3d StartPose(const Scene& scene) {
  return CameraInWorld(scene.robot.start, scene.camera);
}

/// A camera looking straight down from height_m above (x_W, y_W): z_C = −z_W, x_C = −y_W.
Eigen::Isometry3d LookingDown(double x_m, double y_m, double height_m) {
  Eigen::Matrix3d R_WC;
  R_WC.col(0) = Eigen::Vector3d(0.0, -1.0, 0.0);
  R_WC.col(1) = Eigen::Vector3d(-1.0, 0.0, 0.0);
  R_WC.col(2) = Eigen::Vector3d(0.0, 0.0, -1.0);
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = R_WC;
  X_WC.translation() = Eigen::Vector3d(x_m, y_m, height_m);
  return X_WC;
}

/// Ray of pixel (k, l) in W: origin and direction scaled so that the parameter t is Z in C.
struct Ray {
  Eigen::Vector3d origin_W;
  Eigen::Vector3d direction_W;
};

Ray PixelRay(const nav::PinholeCamera& camera, const Eigen::Isometry3d& X_WC, int k, int l) {
  return {X_WC.translation(), X_WC.rotation() * camera.Normalized(k, l)};
}

/// Z of the first hit of the ray with a sphere, if any.
std::optional<double> HitSphere(const Ray& ray, const Eigen::Vector3d& centre_W, double radius_m) {
  const Eigen::Vector3d oc = ray.origin_W - centre_W;
  const double a = ray.direction_W.squaredNorm();
  const double b = 2.0 * oc.dot(ray.direction_W);
  const double c = oc.squaredNorm() - radius_m * radius_m;
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return std::nullopt;
  const double t = (-b - std::sqrt(disc)) / (2.0 * a);
  if (t <= 0.0) return std::nullopt;
  return t;
}

/// Z of the first hit of the ray with an oriented box (slab method), if any.
std::optional<double> HitBox(const Ray& ray, const Eigen::Isometry3d& X_WO,
                             const Eigen::Vector3d& size_m) {
  const Eigen::Isometry3d X_OW = X_WO.inverse();
  const Eigen::Vector3d o = X_OW * ray.origin_W;
  const Eigen::Vector3d d = X_OW.rotation() * ray.direction_W;
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double h = 0.5 * size_m[i];
    if (d[i] == 0.0) {
      if (std::abs(o[i]) > h) return std::nullopt;
      continue;
    }
    double t0 = (-h - o[i]) / d[i];
    double t1 = (h - o[i]) / d[i];
    if (t0 > t1) std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1);
  }
  if (t_near > t_far || t_near <= 0.0) return std::nullopt;
  return t_near;
}

/// Z of the ray's hit with the floor rectangle of the room (no walls), if any.
std::optional<double> HitFloor(const Ray& ray, const RoomSpec& room) {
  if (!(ray.direction_W.z() < 0.0)) return std::nullopt;
  const double t = -ray.origin_W.z() / ray.direction_W.z();
  const Eigen::Vector3d p = ray.origin_W + t * ray.direction_W;
  if (std::abs(p.x()) > 0.5 * room.size_x_m || std::abs(p.y()) > 0.5 * room.size_y_m) {
    return std::nullopt;
  }
  return t;
}

struct Centroid {
  double k = 0.0;
  double l = 0.0;
  int count = 0;
};

template <typename Predicate>
Centroid CentroidOf(int width, int height, Predicate inside) {
  Centroid c;
  for (int l = 0; l < height; ++l) {
    for (int k = 0; k < width; ++k) {
      if (!inside(k, l)) continue;
      c.k += k;
      c.l += l;
      ++c.count;
    }
  }
  if (c.count > 0) {
    c.k /= c.count;
    c.l /= c.count;
  }
  return c;
}

// --- Depth -------------------------------------------------------------------------------------

class FloorDepth : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(FloorDepth, EveryFloorPixelMatchesEq23) {
  const auto [width, height] = GetParam();
  const Scene scene = PaperRoom();
  Renderer renderer(scene, {.width_px = width, .height_px = height});
  const nav::PinholeCamera& camera = renderer.camera();
  ASSERT_EQ(camera.width_px(), width);
  // The start pose and two others (turned, moved) so the floor is seen at many slopes.
  const std::vector<Pose2> poses = {scene.robot.start, {-1.0, 1.2, -0.7}, {1.0, -1.0, 2.5}};
  double max_rel_error = 0.0;
  for (const Pose2& pose : poses) {
    const Eigen::Isometry3d X_WC = CameraInWorld(pose, scene.camera);
    const RenderedFrame frame = renderer.Render(X_WC, {}, 1);
    const nav::FloorPlane floor = nav::FloorPlane::FromCameraPose(X_WC);
    int floor_pixels = 0;
    for (int l = 0; l < height; ++l) {
      for (int k = 0; k < width; ++k) {
        const float depth_m = frame.depth_m.at<float>(l, k);
        const std::uint8_t label = frame.labels.at<std::uint8_t>(l, k);
        ASSERT_EQ(depth_m == nav::kInvalidDepth_m, label == kLabelNone)
            << "depth and label disagree on a return at (" << k << ", " << l << ")";
        if (label != kLabelFloor) continue;
        ++floor_pixels;
        const double expected_m = floor.Depth(camera.Normalized(k, l));
        ASSERT_GT(expected_m, 0.0) << "floor label above the horizon at (" << k << ", " << l << ")";
        const double rel_error = std::abs(depth_m - expected_m) / expected_m;
        max_rel_error = std::max(max_rel_error, rel_error);
        ASSERT_LE(rel_error, kMaxFloorDepthRelError)
            << "at (" << k << ", " << l << "): " << depth_m << " m, eq. 2.3 " << expected_m << " m";
      }
    }
    EXPECT_GE(floor_pixels, kMinFloorFraction * width * height);
  }
  std::printf("[ figures  ] %dx%d: max relative floor depth error %.3g\n", width, height,
              max_rel_error);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, FloorDepth,
                         ::testing::Values(std::pair{320, 240}, std::pair{640, 480}));

/// A floor and one yawed box, no walls: every pixel's label and depth follow from ray casting.
TEST(Renderer, LabelsAndDepthMatchRayCasting) {
  Scene scene = PaperRoom();
  scene.room.walls.reset();
  scene.obstacles = {Box(3, {-1.2, 0.2}, 0.6, {0.35, 0.25, 0.30})};
  Renderer renderer(scene);
  const nav::PinholeCamera& camera = renderer.camera();
  const Eigen::Isometry3d X_WC = StartPose(scene);
  const RenderedFrame frame = renderer.Render(X_WC, {}, 1);
  const Eigen::Isometry3d X_WO = ObstacleInWorld(scene.obstacles[0]);
  int mismatches = 0;
  int box_pixels = 0;
  double max_box_rel_error = 0.0;
  for (int l = 0; l < camera.height_px(); ++l) {
    for (int k = 0; k < camera.width_px(); ++k) {
      const Ray ray = PixelRay(camera, X_WC, k, l);
      const std::optional<double> box = HitBox(ray, X_WO, scene.obstacles[0].size_m);
      const std::optional<double> floor = HitFloor(ray, scene.room);
      const std::uint8_t expected = box ? ObstacleLabel(3) : floor ? kLabelFloor : kLabelNone;
      const std::uint8_t label = frame.labels.at<std::uint8_t>(l, k);
      if (label != expected) {
        ++mismatches;
        continue;
      }
      if (box) {
        ++box_pixels;
        const double rel = std::abs(frame.depth_m.at<float>(l, k) - *box) / *box;
        max_box_rel_error = std::max(max_box_rel_error, rel);
        EXPECT_LE(rel, kMaxRayCastDepthRelError) << "box depth at (" << k << ", " << l << ")";
      }
    }
  }
  std::printf("[ figures  ] box: %d pixels, %d label mismatches, max depth error %.3g\n",
              box_pixels, mismatches, max_box_rel_error);
  EXPECT_GT(box_pixels, 500);
  EXPECT_LE(mismatches, kMaxLabelMismatchPixels);
}

// --- Projection --------------------------------------------------------------------------------

/// Bright spheres on a dark uniform floor under ambient light only; each sphere's image
/// centroid must sit where the camera model projects its centre, and its pixel set must be
/// what analytic ray casting gives.
class Projection : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(Projection, SphereCentroidsLandWhereTheCameraModelSays) {
  const auto [width, height] = GetParam();
  constexpr double kRadius_m = 0.04;
  constexpr double kCameraHeight_m = 2.0;
  Scene scene = PaperRoom();
  scene.room.walls.reset();
  scene.room.floor.contrast = 0.0;
  scene.room.floor.mean_intensity = 0.1;
  scene.lights.resize(1);
  scene.lights[0].type = LightType::kAmbient;
  scene.lights[0].intensity = 1.0;
  scene.noise.image_sigma = 0.0;
  scene.obstacles.clear();
  // A 5 × 4 grid spanning the image (the camera sees ±1.8 m × ±1.3 m of floor).
  int id = 1;
  for (double x : {-1.05, -0.35, 0.35, 1.05}) {
    for (double y : {-1.4, -0.7, 0.0, 0.7, 1.4}) {
      scene.obstacles.push_back(Sphere(id++, {x, y}, kRadius_m));
      scene.obstacles.back().pattern = SurfacePattern::kUniform;
      scene.obstacles.back().intensity = 1.0;
    }
  }
  Renderer renderer(scene, {.width_px = width, .height_px = height, .segments_per_turn = 64});
  const nav::PinholeCamera& camera = renderer.camera();
  const Eigen::Isometry3d X_WC = LookingDown(0.0, 0.0, kCameraHeight_m);
  const RenderedFrame frame = renderer.Render(X_WC, {}, 1);
  const int window_px = static_cast<int>(std::ceil(2.0 * camera.alpha_x_px() * kRadius_m));
  double max_error_px = 0.0;
  double max_image_error_px = 0.0;
  double max_vs_raycast_px = 0.0;
  for (const ObstacleSpec& o : scene.obstacles) {
    const Eigen::Vector3d centre_W = ObstacleInWorld(o).translation();
    const Eigen::Vector2d expected = camera.Project(X_WC.inverse() * centre_W);
    const int k0 = static_cast<int>(std::lround(expected.x()));
    const int l0 = static_cast<int>(std::lround(expected.y()));
    auto in_window = [&](int k, int l) {
      return std::abs(k - k0) <= window_px && std::abs(l - l0) <= window_px && k >= 0 && l >= 0 &&
             k < width && l < height;
    };
    const Centroid label = CentroidOf(width, height, [&](int k, int l) {
      return in_window(k, l) && frame.labels.at<std::uint8_t>(l, k) == ObstacleLabel(o.id);
    });
    const Centroid bright = CentroidOf(width, height, [&](int k, int l) {
      return in_window(k, l) && frame.image.at<std::uint8_t>(l, k) > 128;
    });
    const Centroid raycast = CentroidOf(width, height, [&](int k, int l) {
      return in_window(k, l) && HitSphere(PixelRay(camera, X_WC, k, l), centre_W, kRadius_m);
    });
    ASSERT_GT(label.count, 10) << "sphere " << o.id << " not seen near " << expected.transpose();
    const double error = std::hypot(label.k - expected.x(), label.l - expected.y());
    const double image_error = std::hypot(bright.k - expected.x(), bright.l - expected.y());
    const double vs_raycast = std::hypot(label.k - raycast.k, label.l - raycast.l);
    EXPECT_LE(error, kMaxProjectionErrorPx) << "sphere " << o.id;
    EXPECT_LE(image_error, kMaxProjectionErrorPx) << "sphere " << o.id;
    EXPECT_LE(vs_raycast, kMaxCentroidVsRayCastPx) << "sphere " << o.id;
    max_error_px = std::max(max_error_px, error);
    max_image_error_px = std::max(max_image_error_px, image_error);
    max_vs_raycast_px = std::max(max_vs_raycast_px, vs_raycast);
  }
  std::printf(
      "[ figures  ] %dx%d: centroid vs Project(centre) max %.3f px (labels), %.3f px (image); "
      "vs ray-cast mask %.3f px\n",
      width, height, max_error_px, max_image_error_px, max_vs_raycast_px);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, Projection,
                         ::testing::Values(std::pair{320, 240}, std::pair{640, 480}));

// --- Labels ------------------------------------------------------------------------------------

TEST(Renderer, ObstaclesAndWallsCarryTheirLabels) {
  Scene scene = PaperRoom();
  Renderer renderer(scene);
  const nav::PinholeCamera& camera = renderer.camera();
  auto label_at = [&](const RenderedFrame& frame, const Eigen::Vector3d& p_W) {
    const Eigen::Vector2d pixel = camera.Project(frame.X_WC.inverse() * p_W);
    EXPECT_TRUE(camera.Contains(pixel)) << p_W.transpose();
    return frame.labels.at<std::uint8_t>(static_cast<int>(std::lround(pixel.y())),
                                         static_cast<int>(std::lround(pixel.x())));
  };
  const RenderedFrame frame = renderer.Render(StartPose(scene), {}, 1);
  // The ray to a convex obstacle's centre meets that obstacle first unless another is in
  // front: obstacles 1, 2 and 4 are unobstructed from the start.
  for (int id : {1, 2, 4}) {
    EXPECT_EQ(label_at(frame, ObstacleInWorld(scene.obstacles[id - 1]).translation()),
              ObstacleLabel(id))
        << "obstacle " << id;
  }
  EXPECT_EQ(label_at(frame, {-1.8, -0.2, 0.0}), kLabelFloor);
  // A level camera sees the far wall above the obstacles.
  CameraMountSpec level = scene.camera;
  level.tilt_rad = 0.0;
  const RenderedFrame level_frame = renderer.Render(CameraInWorld(scene.robot.start, level), {}, 1);
  EXPECT_EQ(label_at(level_frame, {3.5, 2.0, 0.9}), kLabelWall);
  // Every label in the frame is one the scene can produce.
  for (int l = 0; l < frame.labels.rows; ++l) {
    for (int k = 0; k < frame.labels.cols; ++k) {
      const int label = frame.labels.at<std::uint8_t>(l, k);
      const bool obstacle = label >= kLabelObstacle0 &&
                            label < kLabelObstacle0 + static_cast<int>(scene.obstacles.size());
      ASSERT_TRUE(label == kLabelNone || label == kLabelFloor || label == kLabelWall || obstacle)
          << label;
    }
  }
}

TEST(Renderer, MovedObstaclesAreDrawnAtTheirCurrentPoses) {
  Scene scene = PaperRoom();
  Renderer renderer(scene);
  const nav::PinholeCamera& camera = renderer.camera();
  const Eigen::Isometry3d X_WC = StartPose(scene);
  std::vector<Eigen::Isometry3d> X_WO;
  for (const ObstacleSpec& o : scene.obstacles) X_WO.push_back(ObstacleInWorld(o));
  const Eigen::Vector3d old_centre_W = X_WO[0].translation();
  X_WO[0].translation() += Eigen::Vector3d(0.0, -0.7, 0.0);  // box 1 pushed to the right
  const RenderedFrame frame = renderer.Render(X_WC, X_WO, 1);
  auto label_at = [&](const Eigen::Vector3d& p_W) {
    const Eigen::Vector2d pixel = camera.Project(X_WC.inverse() * p_W);
    return frame.labels.at<std::uint8_t>(static_cast<int>(std::lround(pixel.y())),
                                         static_cast<int>(std::lround(pixel.x())));
  };
  EXPECT_EQ(label_at(X_WO[0].translation()), ObstacleLabel(1));
  EXPECT_NE(label_at(old_centre_W), ObstacleLabel(1));
  EXPECT_THROW(renderer.Render(X_WC, std::span(X_WO).first(2), 1), std::invalid_argument);
}

// --- Determinism and noise ---------------------------------------------------------------------

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         std::equal(a.datastart, a.dataend, b.datastart, b.dataend);
}

TEST(Renderer, SameInputsGiveByteIdenticalFrames) {
  const Scene scene = PaperRoom();
  ASSERT_GT(scene.noise.image_sigma, 0.0);
  Renderer first(scene);
  Renderer second(scene);
  const Eigen::Isometry3d X_WC = StartPose(scene);
  const RenderedFrame a = first.Render(X_WC, {}, 42);
  const RenderedFrame b = first.Render(X_WC, {}, 42);
  const RenderedFrame c = second.Render(X_WC, {}, 42);
  for (const RenderedFrame* other : {&b, &c}) {
    EXPECT_TRUE(Identical(a.image, other->image));
    EXPECT_TRUE(Identical(a.depth_m, other->depth_m));
    EXPECT_TRUE(Identical(a.labels, other->labels));
  }
  const RenderedFrame d = first.Render(X_WC, {}, 43);
  EXPECT_FALSE(Identical(a.image, d.image));
  EXPECT_TRUE(Identical(a.depth_m, d.depth_m));
  EXPECT_TRUE(Identical(a.labels, d.labels));
  // A moved-into renderer keeps its context and scene.
  Renderer moved(std::move(first));
  EXPECT_TRUE(Identical(a.image, moved.Render(X_WC, {}, 42).image));
}

TEST(Renderer, SensorNoiseHasTheScenesSigma) {
  Scene noisy = PaperRoom();
  Scene clean = noisy;
  clean.noise.image_sigma = 0.0;
  Renderer noisy_renderer(noisy);
  Renderer clean_renderer(clean);
  const Eigen::Isometry3d X_WC = StartPose(noisy);
  const cv::Mat clean_image = clean_renderer.Render(X_WC, {}, 5).image;
  EXPECT_TRUE(Identical(clean_image, clean_renderer.Render(X_WC, {}, 6).image));
  const cv::Mat noisy_image = noisy_renderer.Render(X_WC, {}, 5).image;
  double sum = 0.0;
  double sum_sq = 0.0;
  int n = 0;
  for (int l = 0; l < clean_image.rows; ++l) {
    for (int k = 0; k < clean_image.cols; ++k) {
      const int c = clean_image.at<std::uint8_t>(l, k);
      if (c < 20 || c > 235) continue;  // away from clamping
      const double diff = noisy_image.at<std::uint8_t>(l, k) - c;
      sum += diff;
      sum_sq += diff * diff;
      ++n;
    }
  }
  ASSERT_GT(n, clean_image.total() / 2);
  const double mean = sum / n;
  // The rounded Gaussian's variance is σ² + 1/12 (Sheppard).
  const double sigma = std::sqrt(sum_sq / n - mean * mean - 1.0 / 12.0);
  std::printf("[ figures  ] noise: mean %.4f, sigma %.4f (scene %.2f)\n", mean, sigma,
              noisy.noise.image_sigma);
  EXPECT_LE(std::abs(mean), kNoiseMeanTol);
  EXPECT_NEAR(sigma, noisy.noise.image_sigma, kNoiseSigmaRelTol * noisy.noise.image_sigma);
}

TEST(Renderer, ReportsItsGlRendererAndRejectsBadOptions) {
  const Scene scene = PaperRoom();
  Renderer renderer(scene);
  std::printf("[ figures  ] GL_RENDERER: %s\n", renderer.gl_renderer().c_str());
  EXPECT_FALSE(renderer.gl_renderer().empty());
  EXPECT_THROW(Renderer(scene, {.width_px = 320}), std::invalid_argument);
  EXPECT_THROW(Renderer(scene, {.near_m = 0.0}), std::invalid_argument);
  Scene bad = scene;
  bad.obstacles[0].id = 0;
  EXPECT_THROW(Renderer{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace fbn::sim
