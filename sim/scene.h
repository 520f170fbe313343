#pragma once
/// @file
/// A scene: the room, its lights and obstacles, the robot, its camera, the goal, noise and the
/// expectations a run must meet. Read from YAML (docs/scene-format.md) by LoadScene().
///
/// Frames: world W is REP-103 (x forward, y left, z up) with the floor the plane z = 0 and the
/// room centred on the origin: x ∈ [−size_x/2, size_x/2], y ∈ [−size_y/2, size_y/2].
/// Angles are stored in radians (the file says degrees, keys ending in _deg). Yaw is
/// counter-clockwise seen from above (REP-103).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nav/pose2.h"

namespace fbn::sim {

enum class FloorTexture { kCarpet, kTile };

/// The seeded procedural floor texture (sim/floor_texture.h makes it).
struct FloorSpec {
  FloorTexture texture = FloorTexture::kCarpet;
  std::uint64_t seed = 1;
  double tile_size_m = 0.30;     ///< tile edge (tile texture) or blob scale ×10 (carpet)
  double mean_intensity = 0.55;  ///< albedo in [0, 1]
  double contrast = 0.35;        ///< peak-to-peak albedo variation in [0, 1]
};

/// Walls stand on the room's edges, inside it: their outer faces lie on x = ±size_x/2 and
/// y = ±size_y/2, so the free floor is (size_x − 2·thickness) × (size_y − 2·thickness)
/// (sim/scene_geometry.h).
struct WallSpec {
  double height_m = 1.0;
  double thickness_m = 0.05;
  double intensity = 0.75;  ///< albedo in [0, 1]
};

struct RoomSpec {
  double size_x_m = 7.0;
  double size_y_m = 5.0;
  FloorSpec floor;
  std::optional<WallSpec> walls;  ///< absent: an open floor, nothing beyond its edge
};

enum class LightType { kAmbient, kDirectional, kPoint };

struct LightSpec {
  LightType type = LightType::kAmbient;
  double intensity = 1.0;
  /// Directional: where the light goes, a unit vector (the loader normalises it) with z < 0.
  Eigen::Vector3d direction_W = -Eigen::Vector3d::UnitZ();
  Eigen::Vector3d position_W = Eigen::Vector3d(0, 0, 2.5);  ///< point light
};

enum class ShapeType { kBox, kCylinder, kSphere };

/// Surface appearance of an obstacle.
enum class SurfacePattern { kUniform, kChecker, kNoise };

/// One obstacle. Every obstacle rests on the floor: its lowest point is at z = 0.
struct ObstacleSpec {
  int id = 0;        ///< 1-based index in the file; labels.png shows it as kLabelObstacle0+id−1
  std::string name;  ///< optional, for messages and reports
  ShapeType shape = ShapeType::kBox;
  Eigen::Vector2d position_W = Eigen::Vector2d::Zero();  ///< centre of the footprint, metres
  double yaw_rad = 0.0;
  Eigen::Vector3d size_m = Eigen::Vector3d(0.3, 0.3, 0.3);  ///< box: full extents x, y, z
  double radius_m = 0.1;                                    ///< cylinder, sphere
  double length_m = 0.3;   ///< cylinder: height if upright, length if lying
  bool lying = false;      ///< cylinder axis horizontal, along the obstacle's x (after yaw)
  double mass_kg = 0.0;    ///< 0: fixed (static body); > 0: Bullet moves it when pushed
  double intensity = 0.8;  ///< albedo in [0, 1]
  SurfacePattern pattern = SurfacePattern::kNoise;
  double pattern_scale_m = 0.03;
  std::uint64_t pattern_seed = 0;  ///< 0: derived from the scene seed and the id
  int line = 0;                    ///< 1-based line in the scene file, for messages
};

/// A planar pose in W (nav/pose2.h): position in metres, yaw in radians (CCW from +x).
using Pose2 = nav::Pose2;

/// Limits of the B12's two axes.
struct DriveLimits {
  double max_translate_velocity_mps = 0.40;
  double translate_acceleration_mps2 = 0.50;
  double max_rotate_velocity_radps = 1.50;
  double rotate_acceleration_radps2 = 3.00;
};

struct RobotSpec {
  Pose2 start;
  double radius_m = 0.17;  ///< the paper's B12
  double height_m = 0.46;
  double mass_kg = 18.0;
  DriveLimits limits;
};

/// The camera on the top plate; it turns with the steering (hardware notes §3).
struct CameraMountSpec {
  std::string model = "WAT-902A";
  int width_px = 320;
  int height_px = 240;
  double height_m = 0.50;                ///< optical centre above the floor
  double tilt_rad = 0.5235987755982988;  ///< down from horizontal (30°)
  double forward_m = 0.10;               ///< optical centre ahead of the robot's axis
};

struct OdometryNoiseSpec {
  /// Standard deviation of the translation error after 1 m driven, in metres; the error is a
  /// random walk, so its std grows as translation_sigma_m·sqrt(distance / 1 m).
  double translation_sigma_m = 0.0;
  /// Standard deviation of the heading error after 1 rad turned, in radians (random walk too).
  double rotation_sigma_rad = 0.0;
};

struct NoiseSpec {
  std::uint64_t seed = 1;
  double image_sigma = 2.0;  ///< additive Gaussian sensor noise, 8-bit grey levels
  OdometryNoiseSpec odometry;
};

/// What a run of this scene must achieve (checked by the scenario suite).
struct Expectations {
  bool goal_reachable = true;  ///< false: the run must end reporting no path
  double goal_radius_m = 0.25;
  int max_collisions = 0;
  int max_cycles = 20;
};

struct Scene {
  std::string name;
  std::string description;
  std::filesystem::path source;  ///< the file it came from (empty when parsed from text)
  RoomSpec room;
  std::vector<LightSpec> lights;
  std::vector<ObstacleSpec> obstacles;
  RobotSpec robot;
  CameraMountSpec camera;
  Eigen::Vector2d goal_W = Eigen::Vector2d::Zero();
  NoiseSpec noise;
  Expectations expect;
};

/// @name Limits of a scene (docs/scene-format.md, "Limits")
/// ParseScene() rejects a file outside them, naming FILE:LINE; the simulator (sim::World, the
/// renderer, the occupancy grid) relies on them, so every scene the parser accepts loads.
/// @{

/// A camera resolution the WAT-902A model and the renderer support (4:3, even).
struct Resolution {
  int width_px = 0;
  int height_px = 0;
};
/// The only resolutions a scene file's camera.resolution or a --resolution option may give.
inline constexpr Resolution kSupportedResolutions[] = {{160, 120}, {320, 240}, {640, 480}};
/// True when width_px × height_px is one of kSupportedResolutions.
bool IsSupportedResolution(int width_px, int height_px);
/// "160x120, 320x240, 640x480", for messages.
std::string SupportedResolutionsText();

/// The most obstacles a scene may hold: labels.png is 8-bit and obstacle id i is the label
/// 10 + i − 1 (sim/renderer.h), so ids run 1..246.
inline constexpr int kMaxObstacles = 246;
/// The most lights a scene may hold: each is compiled into the renderer's vertex shader and
/// evaluated per vertex (twice fixed-function OpenGL's eight).
inline constexpr int kMaxLights = 16;
/// The longest room side: up to 20.48 m the floor texture keeps its full 2.5 mm texels
/// (sim/floor_texture.h); a 1 cm occupancy grid of such a room is 2000 × 2000 cells.
inline constexpr double kMaxRoomSide_m = 20.0;
/// The longest length and the largest |coordinate| anywhere else in a scene (wall and obstacle
/// heights, radii, pattern scales, the camera's height, a point light's position, the goal
/// radius): a room's scale, far inside float range for the renderer's meshes.
inline constexpr double kMaxLength_m = 20.0;
/// The shortest length in a scene (sizes, radii, heights, thicknesses, tile and pattern scales):
/// a tenth of a millimetre, so 1 / length stays well inside float range.
inline constexpr double kMinLength_m = 1e-4;
/// The range of robot.radius_m (the B12 is 0.17 m). Below: the navigator's floor memory has
/// 4 cm cells and its enclosure test asks for a way a cell narrower than the robot, so a robot
/// must be wider than a cell (a 2 cm robot made fbn run fail). Above: the navigator grows
/// obstacles by the radius in its 1 cm-class maps, so a larger robot makes every cycle huge.
inline constexpr double kMinRobotRadius_m = 0.05;
inline constexpr double kMaxRobotRadius_m = 1.0;
/// The largest floor.tile_size_m: the carpet's coarsest noise lattice spans 8 blob scales
/// (tile_size_m / 10 each) and is padded by 6 lattice cells, so its scratch image grows with the
/// square of tile_size_m (1 m: 1920 texels of padding at 400 texels/m).
inline constexpr double kMaxFloorTileSize_m = 1.0;
/// The largest image noise sigma, grey levels: the 8-bit range itself.
inline constexpr double kMaxImageSigma = 255.0;
/// The range of a robot's or a movable obstacle's mass, kilograms (the B12 is 18 kg): a gram
/// up to a tonne, so Bullet's contact impulses stay finite.
inline constexpr double kMinMass_kg = 1e-3;
inline constexpr double kMaxMass_kg = 1000.0;
/// The largest odometry noise (noise.odometry.translation_sigma_m per √m, rotation_sigma_rad per
/// √rad): one metre or radian of error per metre or radian driven, far beyond any encoder.
inline constexpr double kMaxOdometrySigma = 1.0;
/// The largest drive limits a scene may give the robot (robot.limits): five times the B12's
/// defaults (0.40 m/s, 0.50 m/s², 1.5 rad/s, 3.0 rad/s²), so one 1/240 s physics step moves the
/// robot at most 8.3 mm, below the 2 cm of the thinnest library obstacle.
inline constexpr double kMaxTranslateVelocity_mps = 2.0;
inline constexpr double kMaxTranslateAcceleration_mps2 = 2.5;
inline constexpr double kMaxRotateVelocity_radps = 7.5;
inline constexpr double kMaxRotateAcceleration_radps2 = 15.0;
/// The most perceive–plan–move cycles a scene may allow (expect.max_cycles); a cycle of fbn run
/// takes about a second, so this bounds a run to minutes.
inline constexpr int kMaxCycles = 200;
/// @}

/// Bad scene input. what() holds every problem found in the file, one per line, each as
/// "FILE:LINE:COLUMN: KEY: expected …, found …".
class SceneError : public std::runtime_error {
 public:
  SceneError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

/// Reads and validates a scene file (format: docs/scene-format.md) and sets Scene::source.
/// Throws SceneError listing all of the file's problems, or naming the file when it cannot be
/// read: it must be a regular file (not a folder, FIFO or device) of at most
/// nav::kMaxTextFileBytes (nav/input_file.h). Writes nothing.
Scene LoadScene(const std::filesystem::path& path);

/// Same, from YAML text; source_name stands for the file name in messages. Scene::source stays
/// empty.
Scene ParseScene(const std::string& yaml_text, const std::string& source_name);

/// The camera block of a YAML file laid out as a scene file: a scene file, or a file holding only
/// `camera:` (docs/scene-format.md, "camera"); the other keys of a scene may stand beside it and
/// are not read. Checked as a scene's camera block; throws SceneError naming FILE:LINE.
CameraMountSpec ParseCameraBlock(const std::string& yaml_text, const std::string& source_name);
/// ParseCameraBlock of a file (read as LoadScene reads, nav/input_file.h).
CameraMountSpec LoadCameraBlock(const std::filesystem::path& path);

}  // namespace fbn::sim
