#include "sim/scene_writer.h"

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/scene.h"

namespace fbn::sim {
namespace {

/// Radians come back through degrees rounded to 1e-9 degree.
constexpr double kAngleTol_rad = 1e-10;
constexpr double kTightTol = 1e-12;

std::vector<std::filesystem::path> LibraryScenes() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(FBN_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

void ExpectSameScene(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.room.size_x_m, b.room.size_x_m);
  EXPECT_EQ(a.room.size_y_m, b.room.size_y_m);
  EXPECT_EQ(a.room.floor.texture, b.room.floor.texture);
  EXPECT_EQ(a.room.floor.seed, b.room.floor.seed);
  EXPECT_EQ(a.room.floor.tile_size_m, b.room.floor.tile_size_m);
  EXPECT_EQ(a.room.floor.mean_intensity, b.room.floor.mean_intensity);
  EXPECT_EQ(a.room.floor.contrast, b.room.floor.contrast);
  ASSERT_EQ(a.room.walls.has_value(), b.room.walls.has_value());
  if (a.room.walls) {
    EXPECT_EQ(a.room.walls->height_m, b.room.walls->height_m);
    EXPECT_EQ(a.room.walls->thickness_m, b.room.walls->thickness_m);
    EXPECT_EQ(a.room.walls->intensity, b.room.walls->intensity);
  }
  ASSERT_EQ(a.lights.size(), b.lights.size());
  for (std::size_t i = 0; i < a.lights.size(); ++i) {
    EXPECT_EQ(a.lights[i].type, b.lights[i].type);
    EXPECT_EQ(a.lights[i].intensity, b.lights[i].intensity);
    EXPECT_TRUE(a.lights[i].direction_W.isApprox(b.lights[i].direction_W, kTightTol));
    EXPECT_EQ(a.lights[i].position_W, b.lights[i].position_W);
  }
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    const ObstacleSpec& p = a.obstacles[i];
    const ObstacleSpec& q = b.obstacles[i];
    SCOPED_TRACE("obstacle " + std::to_string(i));
    EXPECT_EQ(p.id, q.id);
    EXPECT_EQ(p.name, q.name);
    EXPECT_EQ(p.shape, q.shape);
    EXPECT_EQ(p.position_W, q.position_W);
    EXPECT_NEAR(p.yaw_rad, q.yaw_rad, kAngleTol_rad);
    if (p.shape == ShapeType::kBox) {
      EXPECT_EQ(p.size_m, q.size_m);
    } else {
      EXPECT_EQ(p.radius_m, q.radius_m);
    }
    if (p.shape == ShapeType::kCylinder) {
      EXPECT_EQ(p.length_m, q.length_m);
      EXPECT_EQ(p.lying, q.lying);
    }
    EXPECT_EQ(p.mass_kg, q.mass_kg);
    EXPECT_EQ(p.intensity, q.intensity);
    EXPECT_EQ(p.pattern, q.pattern);
    EXPECT_EQ(p.pattern_scale_m, q.pattern_scale_m);
    EXPECT_EQ(p.pattern_seed, q.pattern_seed);
  }
  EXPECT_EQ(a.robot.start.x_m, b.robot.start.x_m);
  EXPECT_EQ(a.robot.start.y_m, b.robot.start.y_m);
  EXPECT_NEAR(a.robot.start.yaw_rad, b.robot.start.yaw_rad, kAngleTol_rad);
  EXPECT_EQ(a.robot.radius_m, b.robot.radius_m);
  EXPECT_EQ(a.robot.height_m, b.robot.height_m);
  EXPECT_EQ(a.robot.mass_kg, b.robot.mass_kg);
  EXPECT_EQ(a.robot.limits.max_translate_velocity_mps, b.robot.limits.max_translate_velocity_mps);
  EXPECT_EQ(a.robot.limits.rotate_acceleration_radps2, b.robot.limits.rotate_acceleration_radps2);
  EXPECT_EQ(a.camera.model, b.camera.model);
  EXPECT_EQ(a.camera.width_px, b.camera.width_px);
  EXPECT_EQ(a.camera.height_px, b.camera.height_px);
  EXPECT_EQ(a.camera.height_m, b.camera.height_m);
  EXPECT_NEAR(a.camera.tilt_rad, b.camera.tilt_rad, kAngleTol_rad);
  EXPECT_EQ(a.camera.forward_m, b.camera.forward_m);
  EXPECT_EQ(a.goal_W, b.goal_W);
  EXPECT_EQ(a.noise.seed, b.noise.seed);
  EXPECT_EQ(a.noise.image_sigma, b.noise.image_sigma);
  EXPECT_EQ(a.noise.odometry.translation_sigma_m, b.noise.odometry.translation_sigma_m);
  EXPECT_EQ(a.noise.odometry.rotation_sigma_rad, b.noise.odometry.rotation_sigma_rad);
  EXPECT_EQ(a.expect.goal_reachable, b.expect.goal_reachable);
  EXPECT_EQ(a.expect.goal_radius_m, b.expect.goal_radius_m);
  EXPECT_EQ(a.expect.max_collisions, b.expect.max_collisions);
  EXPECT_EQ(a.expect.max_cycles, b.expect.max_cycles);
}

TEST(SceneWriter, EveryLibrarySceneReadsBackAsItself) {
  const auto files = LibraryScenes();
  ASSERT_GE(files.size(), 14u);
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const Scene original = LoadScene(file);
    const std::string text = FormatSceneYaml(original);
    const Scene again = ParseScene(text, "written.yaml");
    ExpectSameScene(original, again);
    EXPECT_EQ(FormatSceneYaml(again), text) << "writing is a fixed point";
  }
}

TEST(SceneWriter, WholeDegreesStayWholeAndNumbersAreShort) {
  const Scene scene = LoadScene(std::filesystem::path(FBN_SOURCE_DIR) / "scenes/clutter.yaml");
  const std::string text = FormatSceneYaml(scene);
  EXPECT_NE(text.find("yaw_deg: 30,"), std::string::npos) << text;
  EXPECT_NE(text.find("tilt_deg: 30,"), std::string::npos) << text;
  EXPECT_NE(text.find("position_m: [1.4, 1.43]"), std::string::npos) << text;
  EXPECT_EQ(text.find("0000000"), std::string::npos) << "no rounding noise\n" << text;
}

TEST(SceneWriter, StringsAreQuotedAndEscaped) {
  Scene scene = LoadScene(std::filesystem::path(FBN_SOURCE_DIR) / "scenes/single_box.yaml");
  scene.name = "a \"quoted\" name: with # and \\";
  scene.description = "two\nlines\tand a tab";
  scene.obstacles[0].name = "crate: 1 # one";
  const Scene again = ParseScene(FormatSceneYaml(scene, "a header\n\nof two paragraphs"), "s");
  EXPECT_EQ(again.name, scene.name);
  EXPECT_EQ(again.description, scene.description);
  EXPECT_EQ(again.obstacles[0].name, scene.obstacles[0].name);
}

TEST(SceneWriter, TheHeaderIsAComment) {
  const Scene scene = LoadScene(std::filesystem::path(FBN_SOURCE_DIR) / "scenes/empty_room.yaml");
  const std::string text = FormatSceneYaml(scene, "first\n\nthird");
  EXPECT_EQ(text.rfind("# first\n#\n# third\nname: ", 0), 0u) << text;
}

}  // namespace
}  // namespace fbn::sim
