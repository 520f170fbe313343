#pragma once
/// @file
/// The simulated WAT-902A: an OSMesa (llvmpipe) offscreen renderer producing, per frame, the
/// 8-bit monochrome image, metric depth and per-pixel labels of a Scene seen from a camera pose.
///
/// Projection. The renderer reproduces nav::PinholeCamera (eq. 2.1) exactly: a point p_C in the
/// camera optical frame C (z forward, x right, y down) lands on pixel
/// (k, l) = (α_x·x/z + c_x, α_y·y/z + c_y), with (0, 0) the centre of the top-left pixel, and
/// pixel (k, l) shows what the ray through Normalized(k, l) meets first. Internally the image is
/// rasterised with row l at GL window row l (sample point l + ½), so GL's bottom-up read-back is
/// already top-down.
///
/// Geometry (frame W, the floor z = 0, the room centred on the origin): the floor, a rectangle
/// covering the room; the walls, if any, four boxes of the wall height standing inside the
/// room (their outer faces on x = ±size_x/2, y = ±size_y/2, as sim/scene_geometry.h and the
/// Bullet world have them); the obstacles. Obstacle frame O: origin at the shape's centre (box
/// centre, cylinder centre, sphere centre), z up at rest, x along the obstacle's yaw; a lying
/// cylinder's axis is O's x, an upright one's O's z. ObstacleInWorld() gives the rest pose from the
/// scene (resting on the floor: lowest point at z = 0); Render() takes current poses X_WO (e.g.
/// from Bullet, whose rigid bodies share this origin) so pushed obstacles can move.
///
/// Shading: Lambertian, monochrome, grey = 255·albedo·E clipped to 255, where the irradiance E
/// sums the scene's lights: ambient I; directional I·max(0, n·(−d̂)); point
/// I·max(0, n·l̂)/r² with r the distance in metres (so I is the irradiance at 1 m, normal
/// incidence). E is evaluated per vertex (the lights are compiled into the shader) and
/// interpolated perspective-correctly, which keeps it attached to the surface, so shading is
/// view-independent and brightness constancy holds between views; the floor is tessellated in
/// 0.5 m cells for this. No shadows. Albedo comes from sim/floor_texture.h: the floor texture, the
/// obstacles' surface patterns (mapped in metres along their faces), the walls' intensity.
/// Textures are mipmapped and sampled trilinearly, anisotropically where GL offers it.
///
/// Outputs (RenderedFrame): the image with seeded sensor noise, depth as Z along the optical
/// axis (not range) in metres, labels (kLabel*). No shading or noise reaches depth and labels.
///
/// One OSMesa context per Renderer, created once (70–350 ms) and reused; a Renderer is
/// move-only and must be used from one thread at a time (each call makes its context current).

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "sim/scene.h"

namespace fbn::sim {

/// Label values (CV_8UC1). An obstacle with id i (1-based) is kLabelObstacle0 + i − 1.
inline constexpr std::uint8_t kLabelNone = 0;  ///< no return (nothing within the far plane)
inline constexpr std::uint8_t kLabelFloor = 1;
inline constexpr std::uint8_t kLabelWall = 2;
inline constexpr std::uint8_t kLabelObstacle0 = 10;
/// The largest obstacle id a label can carry: a scene's kMaxObstacles (sim/scene.h).
inline constexpr int kMaxLabelledObstacleId = kMaxObstacles;
static_assert(kLabelObstacle0 + kMaxLabelledObstacleId - 1 == 255,
              "obstacle labels must fill the 8-bit label range exactly");

/// The label of obstacle id (1 ≤ id ≤ kMaxLabelledObstacleId).
constexpr std::uint8_t ObstacleLabel(int id) {
  return static_cast<std::uint8_t>(kLabelObstacle0 + id - 1);
}

/// The rest pose X_WO of an obstacle as the scene places it: footprint centre position_W, yaw
/// about z, centre at half its height (box size_z/2, upright cylinder length/2, lying cylinder
/// and sphere radius).
Eigen::Isometry3d ObstacleInWorld(const ObstacleSpec& obstacle);

struct RendererOptions {
  /// Image size; 0 takes the scene's camera resolution. The camera model is the scene's
  /// (PinholeCamera::FromModelName) at this size.
  int width_px = 0;
  int height_px = 0;
  /// Clip planes along the optical axis, metres. Depth is written as eye-space Z into a float
  /// attachment, so its accuracy does not depend on them; the far plane bounds "no return".
  double near_m = 0.01;
  double far_m = 100.0;
  /// Floor texture density (sim/floor_texture.h).
  double floor_texels_per_m = 0.0;  ///< 0: kDefaultFloorTexelsPerMetre
  /// Anisotropic filtering cap; 1 disables it. Ignored where GL lacks the extension. Off by
  /// default: llvmpipe's anisotropic path costs ≈4.5× the frame time for any cap > 1.
  double max_anisotropy = 1.0;
  /// Sphere and cylinder tessellation: segments around a full turn.
  int segments_per_turn = 32;
  /// Print GL_RENDERER and GL_VERSION to stderr once when the context is created.
  bool log_gl_renderer = false;
};

/// The renderer's own checks of a scene and options, made before any OpenGL call, so they can
/// be run (e.g. by the scene fuzzer) without a context: the options (near/far planes,
/// tessellation, anisotropy, texel density), the image size one of kSupportedResolutions, the
/// camera model known, at most kMaxLights lights and kMaxObstacles obstacles with ids
/// 1..kMaxLabelledObstacleId, the image noise, the floor tile, the patterns and every length
/// and position within the scene limits of sim/scene.h (which ParseScene guarantees). Throws
/// std::invalid_argument naming every problem.
void CheckRenderable(const Scene& scene, const RendererOptions& options);

struct RenderedFrame {
  cv::Mat image;    ///< CV_8UC1, sensor noise included when image_sigma > 0
  cv::Mat depth_m;  ///< CV_32FC1, Z along the optical axis; nav::kInvalidDepth_m for no return
  cv::Mat labels;   ///< CV_8UC1, kLabel* values
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
};

class Renderer {
 public:
  /// Builds the context, meshes and textures for scene. Throws std::invalid_argument for what
  /// CheckRenderable() rejects (before touching OSMesa), std::runtime_error when OSMesa or GL
  /// fails (naming the step); a failure part-way releases what was made and throws, never
  /// aborts.
  explicit Renderer(const Scene& scene, RendererOptions options = {});
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders the scene from camera pose X_WC. X_WO holds the obstacles' current poses in the
  /// scene's order (empty: their rest poses, ObstacleInWorld); any other size throws
  /// std::invalid_argument. Sensor noise: additive Gaussian of σ = scene.noise.image_sigma grey
  /// levels from a local SplitMix64 generator seeded with noise_seed, rounded and clamped to 0..255
  /// (sampled as the rounded Gaussian's exact integer distribution by inverse CDF, since the
  /// noise-free grey level is an integer). Same inputs → byte-identical outputs.
  RenderedFrame Render(const Eigen::Isometry3d& X_WC, std::span<const Eigen::Isometry3d> X_WO,
                       std::uint64_t noise_seed);

  const nav::PinholeCamera& camera() const;
  /// GL_RENDERER of the context (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
  const std::string& gl_renderer() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Adds the camera's sensor noise to an 8-bit image in place: I ← clamp(round(I + n), 0, 255),
/// n ~ N(0, sigma²), from a SplitMix64 generator seeded with seed. sigma ≤ 0 leaves the image
/// unchanged.
void AddSensorNoise(cv::Mat& image, double sigma, std::uint64_t seed);

/// The sensor-noise seed of frame `frame_index` of a run seeded with `scene_seed`: a SplitMix64
/// mix, so neighbouring frames get unrelated noise and the same run gets the same bytes.
std::uint64_t FrameNoiseSeed(std::uint64_t scene_seed, std::uint64_t frame_index);

/// Frame `frame_index` of a run of `scene` as its camera sees it riding on the robot at robot_W:
/// rendered from CameraInWorld(robot_W, scene.camera) (sim/camera_mount.h) with the obstacles at
/// X_WO and the sensor noise seeded FrameNoiseSeed(scene.noise.seed, frame_index). `renderer`
/// must have been built for `scene`.
RenderedFrame RenderFromRobot(Renderer& renderer, const Scene& scene, const Pose2& robot_W,
                              std::span<const Eigen::Isometry3d> X_WO, std::uint64_t frame_index);

}  // namespace fbn::sim
