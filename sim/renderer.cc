#include "sim/renderer.h"

#include <GL/osmesa.h>
// clang-format off
#include <GL/gl.h>
#include <GL/glext.h>
// clang-format on

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "sim/camera_mount.h"
#include "sim/floor_texture.h"
#include "sim/scene_geometry.h"

namespace fbn::sim {
namespace {

// Sensor noise: the integer distribution is tabulated out to kNoiseTailSigmas standard
// deviations; the 32-bit uniforms resolve probabilities down to 2⁻³² (beyond ≈6.2σ anyway).
constexpr double kNoiseTailSigmas = 6.5;
// Floor tessellation: cells no larger than this, so no triangle spans the whole room.
constexpr double kFloorCell_m = 0.5;

constexpr const char* kFragmentShader = R"(#version 330 core
in float v_irradiance;
in vec2 v_uv;
in float v_z_C;
uniform sampler2D u_albedo;
uniform uint u_label;
layout(location = 0) out float o_grey;
layout(location = 1) out float o_depth_m;
layout(location = 2) out uint o_label;
void main() {
  o_grey = texture(u_albedo, v_uv).r * v_irradiance;
  o_depth_m = v_z_C;
  o_label = u_label;
}
)";

/// The vertex shader, with the scene's lights baked in as constants. Irradiance E as in
/// renderer.h, evaluated per vertex and interpolated (perspective-correctly) across triangles.
std::string VertexShader(const std::vector<LightSpec>& lights) {
  auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.9g", v);
    return std::string(buf);
  };
  auto vec3 = [&](const Eigen::Vector3d& v) {
    return "vec3(" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + ")";
  };
  double ambient = 0.0;
  std::string terms;
  for (const LightSpec& light : lights) {
    switch (light.type) {
      case LightType::kAmbient:
        ambient += light.intensity;
        break;
      case LightType::kDirectional:
        terms += "  e += " + num(light.intensity) + " * max(0.0, dot(n, " +
                 vec3(-light.direction_W.normalized()) + "));\n";
        break;
      case LightType::kPoint:
        terms += "  d = " + vec3(light.position_W) +
                 " - p_W;\n  r2 = dot(d, d);\n  e += " + num(light.intensity) +
                 " * max(0.0, dot(n, d)) * inversesqrt(r2) / r2;\n";
        break;
    }
  }
  return R"(#version 330 core
layout(location = 0) in vec3 a_p_O;
layout(location = 1) in vec3 a_n_O;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_X_CO;
uniform mat4 u_X_WO;
uniform mat4 u_P;
uniform vec2 u_uv_scale;
out float v_irradiance;
out vec2 v_uv;
out float v_z_C;
void main() {
  vec4 p_C = u_X_CO * vec4(a_p_O, 1.0);
  vec3 p_W = (u_X_WO * vec4(a_p_O, 1.0)).xyz;
  vec3 n = normalize(mat3(u_X_WO) * a_n_O);
  vec3 d;
  float r2;
  float e = )" +
         num(ambient) + ";\n" + terms + R"(  v_irradiance = e;
  v_uv = a_uv * u_uv_scale;
  v_z_C = p_C.z;
  gl_Position = u_P * p_C;
}
)";
}

struct Vertex {
  float p[3];
  float n[3];
  float uv[2];
};

using Mesh = std::vector<Vertex>;

Vertex MakeVertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n, double u, double v) {
  return Vertex{{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())},
                {static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z())},
                {static_cast<float>(u), static_cast<float>(v)}};
}

/// Appends an axis-aligned box centred at c with full extents s; uv are the face's in-plane
/// coordinates in metres.
void AppendBox(Mesh& mesh, const Eigen::Vector3d& c, const Eigen::Vector3d& s) {
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3;
    const int b = (axis + 2) % 3;
    for (double sign : {-1.0, 1.0}) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      std::array<Eigen::Vector3d, 4> corners;
      const std::array<std::array<double, 2>, 4> ab = {{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}};
      for (int i = 0; i < 4; ++i) {
        corners[i] = c;
        corners[i][axis] += 0.5 * sign * s[axis];
        corners[i][a] += 0.5 * ab[i][0] * s[a];
        corners[i][b] += 0.5 * ab[i][1] * s[b];
      }
      // Counter-clockwise seen from outside: (a, b, axis) is right-handed, so the +axis face
      // takes the corners in order and the −axis face in reverse.
      const std::array<int, 6> order =
          sign > 0 ? std::array<int, 6>{0, 1, 2, 0, 2, 3} : std::array<int, 6>{0, 2, 1, 0, 3, 2};
      for (int i : order) {
        mesh.push_back(MakeVertex(corners[i], n, corners[i][a], corners[i][b]));
      }
    }
  }
}

/// A cylinder along z, centred at the origin; uv: side (arc length, z), caps (x, y), metres.
Mesh MakeCylinder(double radius_m, double length_m, int segments) {
  Mesh mesh;
  const double h = 0.5 * length_m;
  for (int i = 0; i < segments; ++i) {
    const double t0 = 2.0 * std::numbers::pi * i / segments;
    const double t1 = 2.0 * std::numbers::pi * (i + 1) / segments;
    const Eigen::Vector3d n0(std::cos(t0), std::sin(t0), 0.0);
    const Eigen::Vector3d n1(std::cos(t1), std::sin(t1), 0.0);
    const Eigen::Vector3d b0 = radius_m * n0 - h * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d b1 = radius_m * n1 - h * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d t0p = radius_m * n0 + h * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d t1p = radius_m * n1 + h * Eigen::Vector3d::UnitZ();
    const double u0 = radius_m * t0;
    const double u1 = radius_m * t1;
    mesh.push_back(MakeVertex(b0, n0, u0, -h));
    mesh.push_back(MakeVertex(b1, n1, u1, -h));
    mesh.push_back(MakeVertex(t1p, n1, u1, h));
    mesh.push_back(MakeVertex(b0, n0, u0, -h));
    mesh.push_back(MakeVertex(t1p, n1, u1, h));
    mesh.push_back(MakeVertex(t0p, n0, u0, h));
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Vector3d n(0.0, 0.0, sign);
      const Eigen::Vector3d centre = sign * h * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d p0 = sign > 0 ? t0p : b0;
      const Eigen::Vector3d p1 = sign > 0 ? t1p : b1;
      // Counter-clockwise seen from outside: (p0, p1) for the top cap, (p1, p0) for the bottom.
      const Eigen::Vector3d& first = sign > 0 ? p0 : p1;
      const Eigen::Vector3d& second = sign > 0 ? p1 : p0;
      mesh.push_back(MakeVertex(centre, n, 0.0, 0.0));
      mesh.push_back(MakeVertex(first, n, first.x(), first.y()));
      mesh.push_back(MakeVertex(second, n, second.x(), second.y()));
    }
  }
  return mesh;
}

/// A UV sphere centred at the origin; uv: (longitude, latitude) arc lengths in metres.
Mesh MakeSphere(double radius_m, int segments) {
  Mesh mesh;
  const int rings = std::max(2, segments / 2);
  auto point = [&](int i, int j) {
    const double lon = 2.0 * std::numbers::pi * i / segments;
    const double lat = std::numbers::pi * (static_cast<double>(j) / rings - 0.5);
    const Eigen::Vector3d n(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon),
                            std::sin(lat));
    return MakeVertex(radius_m * n, n, radius_m * lon, radius_m * lat);
  };
  for (int j = 0; j < rings; ++j) {
    for (int i = 0; i < segments; ++i) {
      const Vertex a = point(i, j);
      const Vertex b = point(i + 1, j);
      const Vertex c = point(i + 1, j + 1);
      const Vertex d = point(i, j + 1);
      for (const Vertex& v : {a, b, c, a, c, d}) mesh.push_back(v);
    }
  }
  return mesh;
}

/// The obstacle's mesh in its frame O (centred; see renderer.h).
Mesh ObstacleMesh(const ObstacleSpec& o, int segments) {
  switch (o.shape) {
    case ShapeType::kBox: {
      Mesh mesh;
      AppendBox(mesh, Eigen::Vector3d::Zero(), o.size_m);
      return mesh;
    }
    case ShapeType::kCylinder: {
      Mesh mesh = MakeCylinder(o.radius_m, o.length_m, segments);
      if (o.lying) {
        // Axis z → x: a rotation of +90° about y (x' = z, z' = −x).
        for (Vertex& v : mesh) {
          for (float* a : {v.p, v.n}) {
            const float x = a[0];
            a[0] = a[2];
            a[2] = -x;
          }
        }
      }
      return mesh;
    }
    case ShapeType::kSphere:
      return MakeSphere(o.radius_m, segments);
  }
  return {};
}

/// The floor rectangle [x0, x0+sx] × [y0, y0+sy] at z = 0, uv = texture coordinates of the
/// floor texture map covering it.
Mesh FloorMesh(const FloorTextureMap& map) {
  Mesh mesh;
  const double sx = map.size_x_m();
  const double sy = map.size_y_m();
  const int nx = std::max(1, static_cast<int>(std::ceil(sx / kFloorCell_m)));
  const int ny = std::max(1, static_cast<int>(std::ceil(sy / kFloorCell_m)));
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  auto vertex = [&](int i, int j) {
    const double u = static_cast<double>(i) / nx;
    const double v = static_cast<double>(j) / ny;
    return MakeVertex(Eigen::Vector3d(map.x_min_m + u * sx, map.y_min_m + v * sy, 0.0), n, u, v);
  };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const Vertex a = vertex(i, j);
      const Vertex b = vertex(i + 1, j);
      const Vertex c = vertex(i + 1, j + 1);
      const Vertex d = vertex(i, j + 1);
      for (const Vertex& v : {a, b, c, a, c, d}) mesh.push_back(v);
    }
  }
  return mesh;
}

/// Four wall boxes standing inside the room, outer faces on its edges (sim/scene_geometry.h):
/// the walls along y run the room's full width, those along x fit between them.
Mesh WallMesh(const RoomSpec& room, const WallSpec& wall) {
  Mesh mesh;
  const double hx = 0.5 * room.size_x_m;
  const double hy = 0.5 * room.size_y_m;
  const double t = wall.thickness_m;
  const double z = 0.5 * wall.height_m;
  for (double sign : {-1.0, 1.0}) {
    AppendBox(mesh, Eigen::Vector3d(sign * (hx - 0.5 * t), 0.0, z),
              Eigen::Vector3d(t, room.size_y_m, wall.height_m));
    AppendBox(mesh, Eigen::Vector3d(0.0, sign * (hy - 0.5 * t), z),
              Eigen::Vector3d(room.size_x_m - 2.0 * t, t, wall.height_m));
  }
  return mesh;
}

Eigen::Matrix4f ToGl(const Eigen::Isometry3d& X) { return X.matrix().cast<float>(); }

/// The projection from camera frame C to clip space that puts pixel (k, l) of eq. 2.1 at GL
/// window position (k + ½, l + ½) — row l at window row l — and maps Z ∈ [near, far] to NDC
/// depth [−1, 1].
Eigen::Matrix4f Projection(const nav::PinholeCamera& cam, double near_m, double far_m) {
  const double w = cam.width_px();
  const double h = cam.height_px();
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * cam.alpha_x_px() / w;
  P(0, 2) = 2.0 * (cam.c_x_px() + 0.5) / w - 1.0;
  P(1, 1) = 2.0 * cam.alpha_y_px() / h;
  P(1, 2) = 2.0 * (cam.c_y_px() + 0.5) / h - 1.0;
  P(2, 2) = (far_m + near_m) / (far_m - near_m);
  P(2, 3) = -2.0 * far_m * near_m / (far_m - near_m);
  P(3, 2) = 1.0;
  return P.cast<float>();
}

struct GpuMesh {
  GLuint vao = 0;
  GLuint vbo = 0;
  GLuint ibo = 0;
  GLsizei count = 0;  ///< indices
};

/// The triangle soup as shared vertices and indices (llvmpipe shades each distinct index once
/// per draw, so this cuts vertex work several-fold).
void Index(const Mesh& soup, std::vector<Vertex>& vertices, std::vector<GLuint>& indices) {
  std::unordered_map<std::string, GLuint> seen;
  for (const Vertex& v : soup) {
    const std::string key(reinterpret_cast<const char*>(&v), sizeof(Vertex));
    const auto [it, inserted] = seen.try_emplace(key, static_cast<GLuint>(vertices.size()));
    if (inserted) vertices.push_back(v);
    indices.push_back(it->second);
  }
}

struct DrawItem {
  GpuMesh mesh;
  GLuint texture = 0;
  Eigen::Vector2f uv_scale = Eigen::Vector2f::Ones();
  GLuint label = kLabelNone;
  int obstacle_index = -1;  ///< into the scene's obstacles; −1: fixed in W
};

/// The image size the renderer makes: the options' or, when they say 0, the scene's.
Resolution ImageSize(const Scene& scene, const RendererOptions& options) {
  if (options.width_px > 0 || options.height_px > 0) return {options.width_px, options.height_px};
  return {scene.camera.width_px, scene.camera.height_px};
}

/// The camera model at the image size; CheckRenderable() has vetted both.
nav::PinholeCamera MakeCamera(const Scene& scene, const RendererOptions& options) {
  const Resolution size = ImageSize(scene, options);
  return nav::PinholeCamera::FromModelName(scene.camera.model, size.width_px, size.height_px);
}

/// Collects what is out of range, as "field: expected …, found …".
class Problems {
 public:
  void Add(const std::string& field, const std::string& expected, double found) {
    char value[32];
    std::snprintf(value, sizeof value, "%g", found);
    text_ += "\n  " + field + ": expected " + expected + ", found " + value;
  }
  /// value ∈ [lo, hi] (false for NaN).
  void Within(const std::string& field, double value, double lo, double hi) {
    if (!(value >= lo && value <= hi)) {
      char range[64];
      std::snprintf(range, sizeof range, "a number in [%g, %g]", lo, hi);
      Add(field, range, value);
    }
  }
  void Length(const std::string& field, double value, double hi = kMaxLength_m) {
    Within(field, value, kMinLength_m, hi);
  }
  void Note(const std::string& text) { text_ += "\n  " + text; }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

void CheckOptions(const RendererOptions& options, Problems& p) {
  if (!(options.near_m > 0.0) || !(options.far_m > options.near_m) ||
      !std::isfinite(options.far_m)) {
    p.Note("options: need 0 < near_m < far_m, both finite (got near_m " +
           std::to_string(options.near_m) + ", far_m " + std::to_string(options.far_m) + ")");
  }
  if (options.segments_per_turn < 3) {
    p.Add("options.segments_per_turn", "at least 3", options.segments_per_turn);
  }
  if (!(options.max_anisotropy >= 1.0)) {
    p.Add("options.max_anisotropy", "at least 1", options.max_anisotropy);
  }
  if (!(options.floor_texels_per_m >= 0.0 && std::isfinite(options.floor_texels_per_m))) {
    p.Add("options.floor_texels_per_m", "0 or a positive number", options.floor_texels_per_m);
  }
  if (options.width_px < 0 || options.height_px < 0 ||
      (options.width_px == 0) != (options.height_px == 0)) {
    p.Note("options: width_px and height_px must both be 0 or both positive, got " +
           std::to_string(options.width_px) + "x" + std::to_string(options.height_px));
  }
}

void CheckObstacle(const ObstacleSpec& o, std::size_t index, Problems& p) {
  const std::string prefix = "obstacles[" + std::to_string(index) + "].";
  if (o.id < 1 || o.id > kMaxLabelledObstacleId) {
    p.Add(prefix + "id", "an id in 1.." + std::to_string(kMaxLabelledObstacleId), o.id);
  }
  p.Within(prefix + "position_m.x", o.position_W.x(), -kMaxLength_m, kMaxLength_m);
  p.Within(prefix + "position_m.y", o.position_W.y(), -kMaxLength_m, kMaxLength_m);
  if (!std::isfinite(o.yaw_rad)) p.Add(prefix + "yaw", "a finite angle", o.yaw_rad);
  for (int k = 0; k < 3; ++k) p.Length(prefix + "size_m[" + std::to_string(k) + "]", o.size_m[k]);
  p.Length(prefix + "radius_m", o.radius_m);
  p.Length(prefix + "length_m", o.length_m);
  p.Length(prefix + "pattern_scale_m", o.pattern_scale_m);
  p.Within(prefix + "intensity", o.intensity, 0.0, 1.0);
}

/// Any intensity that stays a float in the shader: a point light's is its irradiance at 1 m, so
/// code may give more than a scene file's 1.
constexpr double kMaxLightIntensity = 1e6;

void CheckLights(const std::vector<LightSpec>& lights, Problems& p) {
  if (lights.size() > static_cast<std::size_t>(kMaxLights)) {
    p.Add("lights", "at most " + std::to_string(kMaxLights) + " lights",
          static_cast<double>(lights.size()));
  }
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const std::string prefix = "lights[" + std::to_string(i) + "].";
    p.Within(prefix + "intensity", lights[i].intensity, 0.0, kMaxLightIntensity);
    for (int k = 0; k < 3; ++k) {
      p.Within(prefix + "position_m[" + std::to_string(k) + "]", lights[i].position_W[k],
               -kMaxLength_m, kMaxLength_m);
      p.Within(prefix + "direction[" + std::to_string(k) + "]", lights[i].direction_W[k], -1.0,
               1.0);
    }
  }
}

}  // namespace

void CheckRenderable(const Scene& scene, const RendererOptions& options) {
  Problems p;
  CheckOptions(options, p);
  const Resolution size = ImageSize(scene, options);
  if (!IsSupportedResolution(size.width_px, size.height_px)) {
    p.Note("image size: expected one of " + SupportedResolutionsText() + ", found " +
           std::to_string(size.width_px) + "x" + std::to_string(size.height_px));
  } else {
    try {
      nav::PinholeCamera::FromModelName(scene.camera.model, size.width_px, size.height_px);
    } catch (const std::invalid_argument& e) {
      p.Note(std::string("camera.model: ") + e.what());
    }
  }
  p.Length("room.size_m[0]", scene.room.size_x_m, kMaxRoomSide_m);
  p.Length("room.size_m[1]", scene.room.size_y_m, kMaxRoomSide_m);
  p.Length("room.floor.tile_size_m", scene.room.floor.tile_size_m, kMaxFloorTileSize_m);
  if (scene.room.walls) p.Length("room.walls.height_m", scene.room.walls->height_m);
  p.Within("noise.image_sigma", scene.noise.image_sigma, 0.0, kMaxImageSigma);
  CheckLights(scene.lights, p);
  if (scene.obstacles.size() > static_cast<std::size_t>(kMaxObstacles)) {
    p.Add("obstacles", "at most " + std::to_string(kMaxObstacles) + " obstacles",
          static_cast<double>(scene.obstacles.size()));
  }
  for (std::size_t i = 0; i < scene.obstacles.size(); ++i) CheckObstacle(scene.obstacles[i], i, p);
  if (!p.text().empty()) throw std::invalid_argument("Renderer: scene not renderable:" + p.text());
}

namespace {

std::runtime_error GlError(const std::string& step) {
  return std::runtime_error("Renderer: " + step + " failed");
}

void CheckGl(const char* step) {
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) {
    char code[32];
    std::snprintf(code, sizeof(code), " (GL error 0x%04x)", err);
    throw GlError(std::string(step) + code);
  }
}

GLuint CompileShader(GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    std::array<char, 4096> log{};
    glGetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
    glDeleteShader(shader);
    throw GlError(std::string("shader compilation: ") + log.data());
  }
  return shader;
}

bool HasExtension(const char* name) {
  GLint count = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &count);
  for (GLint i = 0; i < count; ++i) {
    const auto* ext = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i));
    if (ext != nullptr && std::string(ext) == name) return true;
  }
  return false;
}

/// The rounded N(0, σ²) as an integer distribution sampled by inverse CDF from 32-bit
/// uniforms u: the sample is the smallest m with u < thresholds_[m + K], thresholds_[i] =
/// ⌊2³²·P(round(n) ≤ i − K)⌋. direct_[u >> 16] holds the sample when the whole 16-bit bin of u
/// maps to one value (almost always), else kStraddles, and the thresholds decide.
class RoundedGaussian {
 public:
  explicit RoundedGaussian(double sigma) {
    half_width_ = static_cast<int>(std::ceil(kNoiseTailSigmas * sigma));
    const int n = 2 * half_width_ + 1;
    thresholds_.resize(n);
    for (int i = 0; i < n; ++i) {
      const double x = (i - half_width_ + 0.5) / sigma;
      const double cdf = 0.5 * std::erfc(-x / std::numbers::sqrt2);
      thresholds_[i] = i == n - 1 ? kTop : static_cast<std::uint64_t>(std::floor(cdf * kTop));
    }
    direct_.resize(kBins);
    first_.resize(kBins);
    int i = 0;
    for (std::uint64_t bin = 0; bin < kBins; ++bin) {
      const std::uint64_t lo = bin << kBinShift;
      const std::uint64_t hi = lo + (std::uint64_t{1} << kBinShift) - 1;
      while (thresholds_[i] <= lo) ++i;
      first_[bin] = i;
      const bool single = thresholds_[i] > hi && std::abs(i - half_width_) <= kMaxDirect;
      direct_[bin] = single ? static_cast<std::int8_t>(i - half_width_) : kStraddles;
    }
  }
  int Sample(std::uint32_t u) const {
    const std::uint32_t bin = u >> kBinShift;
    const std::int8_t direct = direct_[bin];
    if (direct != kStraddles) return direct;
    int i = first_[bin];
    while (thresholds_[i] <= u) ++i;
    return i - half_width_;
  }

 private:
  static constexpr std::uint64_t kTop = std::uint64_t{1} << 32;
  static constexpr int kBinShift = 16;
  static constexpr std::uint64_t kBins = std::uint64_t{1} << (32 - kBinShift);
  // Bins whose whole range maps to one value hold it (|value| ≤ kMaxDirect); the others hold
  // kStraddles and are resolved by a short search from first_.
  static constexpr std::int8_t kStraddles = std::numeric_limits<std::int8_t>::min();
  static constexpr int kMaxDirect = std::numeric_limits<std::int8_t>::max();
  int half_width_ = 0;
  std::vector<std::uint64_t> thresholds_;
  std::vector<std::int8_t> direct_;
  std::vector<std::int32_t> first_;
};

}  // namespace

Eigen::Isometry3d ObstacleInWorld(const ObstacleSpec& o) {
  const double centre_z_m = 0.5 * ObstacleHeight_m(o);  // resting on the floor
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = Eigen::AngleAxisd(o.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WO.translation() = Eigen::Vector3d(o.position_W.x(), o.position_W.y(), centre_z_m);
  return X_WO;
}

namespace {

/// SplitMix64 (Steele, Lea, Flood 2014) as a generator: a Weyl sequence through a 64-bit
/// finaliser. It passes BigCrush and costs about a nanosecond a draw here, against ~9 ns for
/// std::mt19937_64 — the sensor noise of a 320×240 frame is 38 400 draws.
class SplitMix64Generator {
 public:
  explicit SplitMix64Generator(std::uint64_t seed) : state_(seed) {}
  std::uint64_t operator()() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t state_;
};

/// Draws the frame's noise, pixel by pixel in row-major order, into offsets (CV_16SC1): two
/// samples per 64-bit draw of a SplitMix64Generator seeded with `seed`, low half first.
void SampleNoise(cv::Mat& offsets, int rows, int cols, const RoundedGaussian& noise,
                 std::uint64_t seed) {
  offsets.create(rows, cols, CV_16SC1);
  SplitMix64Generator rng(seed);
  for (int l = 0; l < rows; ++l) {
    std::int16_t* row = offsets.ptr<std::int16_t>(l);
    int k = 0;
    for (; k + 1 < cols; k += 2) {
      const std::uint64_t bits = rng();
      row[k] = static_cast<std::int16_t>(noise.Sample(static_cast<std::uint32_t>(bits)));
      row[k + 1] = static_cast<std::int16_t>(noise.Sample(static_cast<std::uint32_t>(bits >> 32)));
    }
    if (k < cols)
      row[k] = static_cast<std::int16_t>(noise.Sample(static_cast<std::uint32_t>(rng())));
  }
}

/// image ← clamp(image + offsets, 0, 255); the offsets are integers, so this is the rounding
/// and clamping of renderer.h.
void ApplyNoise(cv::Mat& image, const cv::Mat& offsets) {
  cv::Mat noisy;
  cv::add(image, offsets, noisy, cv::noArray(), CV_8U);
  noisy.copyTo(image);
}

}  // namespace

std::uint64_t FrameNoiseSeed(std::uint64_t scene_seed, std::uint64_t frame_index) {
  std::uint64_t z = scene_seed + 0x9E3779B97F4A7C15ULL * (frame_index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

void AddSensorNoise(cv::Mat& image, double sigma, std::uint64_t seed) {
  if (!(sigma > 0.0)) return;
  if (image.type() != CV_8UC1) {
    throw std::invalid_argument("AddSensorNoise: image must be CV_8UC1");
  }
  cv::Mat offsets;
  SampleNoise(offsets, image.rows, image.cols, RoundedGaussian(sigma), seed);
  ApplyNoise(image, offsets);
}

struct Renderer::Impl {
  Impl(const Scene& scene_in, const RendererOptions& options_in)
      : scene(scene_in), options(options_in), camera(MakeCamera(scene_in, options_in)) {
    if (scene.noise.image_sigma > 0.0) noise.emplace(scene.noise.image_sigma);
  }

  /// Never throws: it also runs when the constructor failed part-way (a context that could not
  /// be made current, e.g. for a size beyond OSMesa's limits), and an exception leaving a
  /// destructor would end the program. Without a current context the GL objects go with it.
  ~Impl() {
    if (context == nullptr) return;
    if (OSMesaGetCurrentContext() == context ||
        OSMesaMakeCurrent(context, default_buffer.data(), GL_UNSIGNED_BYTE, camera.width_px(),
                          camera.height_px())) {
      DeleteGlObjects();
    }
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(context);
  }

  void DeleteGlObjects() {
    for (const DrawItem& item : items) {
      glDeleteBuffers(1, &item.mesh.vbo);
      glDeleteBuffers(1, &item.mesh.ibo);
      glDeleteVertexArrays(1, &item.mesh.vao);
    }
    glDeleteTextures(static_cast<GLsizei>(textures.size()), textures.data());
    glDeleteRenderbuffers(static_cast<GLsizei>(renderbuffers.size()), renderbuffers.data());
    glDeleteFramebuffers(1, &fbo);
    glDeleteProgram(program);
  }

  void MakeCurrent() {
    if (OSMesaGetCurrentContext() == context) return;
    if (!OSMesaMakeCurrent(context, default_buffer.data(), GL_UNSIGNED_BYTE, camera.width_px(),
                           camera.height_px())) {
      throw GlError("OSMesaMakeCurrent");
    }
  }

  void CreateContext() {
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           3,
                           0};
    context = OSMesaCreateContextAttribs(attribs, nullptr);
    if (context == nullptr) throw GlError("OSMesaCreateContextAttribs (3.3 core)");
    default_buffer.assign(static_cast<std::size_t>(camera.width_px()) * camera.height_px() * 4, 0);
    MakeCurrent();
    const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    gl_renderer = renderer != nullptr ? renderer : "unknown";
    if (options.log_gl_renderer) {
      std::fprintf(stderr, "fbn renderer: GL_RENDERER = %s, GL_VERSION = %s\n", gl_renderer.c_str(),
                   version != nullptr ? version : "unknown");
    }
  }

  void CreateProgram() {
    const std::string vertex_shader = VertexShader(scene.lights);
    const GLuint vs = CompileShader(GL_VERTEX_SHADER, vertex_shader.c_str());
    const GLuint fs = CompileShader(GL_FRAGMENT_SHADER, kFragmentShader);
    program = glCreateProgram();
    glAttachShader(program, vs);
    glAttachShader(program, fs);
    glLinkProgram(program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = GL_FALSE;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) {
      std::array<char, 4096> log{};
      glGetProgramInfoLog(program, static_cast<GLsizei>(log.size()), nullptr, log.data());
      throw GlError(std::string("shader link: ") + log.data());
    }
    glUseProgram(program);
    loc_X_CO = glGetUniformLocation(program, "u_X_CO");
    loc_X_WO = glGetUniformLocation(program, "u_X_WO");
    loc_uv_scale = glGetUniformLocation(program, "u_uv_scale");
    loc_label = glGetUniformLocation(program, "u_label");
    const Eigen::Matrix4f P = Projection(camera, options.near_m, options.far_m);
    glUniformMatrix4fv(glGetUniformLocation(program, "u_P"), 1, GL_FALSE, P.data());
    glUniform1i(glGetUniformLocation(program, "u_albedo"), 0);
    CheckGl("shader program");
  }

  void CreateFramebuffer() {
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    const std::array<GLenum, 4> formats = {GL_R8, GL_R32F, GL_R8UI, GL_DEPTH_COMPONENT32F};
    const std::array<GLenum, 4> attachments = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1,
                                               GL_COLOR_ATTACHMENT2, GL_DEPTH_ATTACHMENT};
    renderbuffers.resize(formats.size());
    glGenRenderbuffers(static_cast<GLsizei>(renderbuffers.size()), renderbuffers.data());
    for (std::size_t i = 0; i < formats.size(); ++i) {
      glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers[i]);
      glRenderbufferStorage(GL_RENDERBUFFER, formats[i], camera.width_px(), camera.height_px());
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachments[i], GL_RENDERBUFFER, renderbuffers[i]);
    }
    const GLenum draw_buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1,
                                   GL_COLOR_ATTACHMENT2};
    glDrawBuffers(3, draw_buffers);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw GlError("framebuffer (R8 + R32F + R8UI + depth32F) completeness");
    }
    glViewport(0, 0, camera.width_px(), camera.height_px());
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    // Meshes are wound counter-clockwise seen from outside; with image rows on GL window rows
    // (the y flip of Projection) they appear clockwise in window coordinates.
    glEnable(GL_CULL_FACE);
    glFrontFace(GL_CW);
    glCullFace(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    CheckGl("framebuffer");
  }

  GLuint UploadTexture(const cv::Mat& albedo, bool repeat) {
    GLuint tex = 0;
    glGenTextures(1, &tex);
    textures.push_back(tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    const cv::Mat data = albedo.isContinuous() ? albedo : albedo.clone();
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, data.cols, data.rows, 0, GL_RED, GL_UNSIGNED_BYTE,
                 data.data);
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    const GLint wrap = repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
    if (anisotropy > 1.0f) {
      glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY_EXT, anisotropy);
    }
    CheckGl("texture upload");
    return tex;
  }

  GpuMesh UploadMesh(const Mesh& soup) {
    std::vector<Vertex> vertices;
    std::vector<GLuint> indices;
    Index(soup, vertices, indices);
    GpuMesh gpu;
    glGenVertexArrays(1, &gpu.vao);
    glBindVertexArray(gpu.vao);
    glGenBuffers(1, &gpu.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, gpu.vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(Vertex)),
                 vertices.data(), GL_STATIC_DRAW);
    glGenBuffers(1, &gpu.ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gpu.ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(GLuint)),
                 indices.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                          reinterpret_cast<const void*>(offsetof(Vertex, p)));
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                          reinterpret_cast<const void*>(offsetof(Vertex, n)));
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                          reinterpret_cast<const void*>(offsetof(Vertex, uv)));
    glBindVertexArray(0);
    gpu.count = static_cast<GLsizei>(indices.size());
    CheckGl("mesh upload");
    return gpu;
  }

  void CreateScene() {
    if (HasExtension("GL_EXT_texture_filter_anisotropic") ||
        HasExtension("GL_ARB_texture_filter_anisotropic")) {
      GLfloat max_aniso = 1.0f;
      glGetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY_EXT, &max_aniso);
      anisotropy = std::min(static_cast<float>(options.max_anisotropy), max_aniso);
    }
    const RoomSpec& room = scene.room;
    const FloorTextureMap floor = MakeFloorTexture(
        room.floor, -0.5 * room.size_x_m, -0.5 * room.size_y_m, room.size_x_m, room.size_y_m,
        options.floor_texels_per_m > 0.0 ? options.floor_texels_per_m
                                         : kDefaultFloorTexelsPerMetre);
    DrawItem floor_item;
    floor_item.mesh = UploadMesh(FloorMesh(floor));
    floor_item.texture = UploadTexture(floor.albedo, false);
    floor_item.label = kLabelFloor;
    items.push_back(floor_item);
    if (room.walls) {
      DrawItem wall;
      wall.mesh = UploadMesh(WallMesh(room, *room.walls));
      ObstacleSpec plain;
      plain.pattern = SurfacePattern::kUniform;
      plain.intensity = room.walls->intensity;
      wall.texture = UploadTexture(MakeObstaclePattern(plain, 0).albedo, true);
      wall.label = kLabelWall;
      items.push_back(wall);
    }
    for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
      const ObstacleSpec& o = scene.obstacles[i];
      const SurfacePatternMap pattern =
          MakeObstaclePattern(o, ObstaclePatternSeed(o, scene.room.floor.seed));
      DrawItem item;
      item.mesh = UploadMesh(ObstacleMesh(o, options.segments_per_turn));
      item.texture = UploadTexture(pattern.albedo, true);
      item.uv_scale = Eigen::Vector2f::Constant(static_cast<float>(1.0 / pattern.period_m));
      item.label = ObstacleLabel(o.id);
      item.obstacle_index = static_cast<int>(i);
      items.push_back(item);
      rest_poses.push_back(ObstacleInWorld(o));
    }
  }

  RenderedFrame Render(const Eigen::Isometry3d& X_WC, std::span<const Eigen::Isometry3d> X_WO,
                       std::uint64_t noise_seed) {
    if (!X_WO.empty() && X_WO.size() != scene.obstacles.size()) {
      throw std::invalid_argument("Renderer::Render: " + std::to_string(X_WO.size()) +
                                  " obstacle poses for " + std::to_string(scene.obstacles.size()) +
                                  " obstacles");
    }
    const std::span<const Eigen::Isometry3d> poses =
        X_WO.empty() ? std::span<const Eigen::Isometry3d>(rest_poses) : X_WO;
    MakeCurrent();
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    const GLfloat zero[] = {0.0f, 0.0f, 0.0f, 0.0f};
    const GLuint zero_u[] = {0, 0, 0, 0};
    const GLfloat far_depth = 1.0f;
    glClearBufferfv(GL_COLOR, 0, zero);
    glClearBufferfv(GL_COLOR, 1, zero);
    glClearBufferuiv(GL_COLOR, 2, zero_u);
    glClearBufferfv(GL_DEPTH, 0, &far_depth);
    glUseProgram(program);
    glActiveTexture(GL_TEXTURE0);
    const Eigen::Isometry3d X_CW = X_WC.inverse();
    // Front to back: obstacles by distance, then the walls, then the floor, so the depth test
    // rejects hidden fragments before they are shaded.
    draw_order.clear();
    for (std::size_t i = 0; i < items.size(); ++i) {
      const int o = items[i].obstacle_index;
      const double distance_m = o < 0 ? std::numeric_limits<double>::infinity()
                                      : (poses[o].translation() - X_WC.translation()).norm();
      draw_order.emplace_back(o < 0 ? 1.0 + (items[i].label == kLabelFloor) : 0.0, distance_m, i);
    }
    std::sort(draw_order.begin(), draw_order.end());
    for (const auto& [rank, distance_m, index] : draw_order) {
      const DrawItem& item = items[index];
      const Eigen::Isometry3d X_WO_i =
          item.obstacle_index < 0 ? Eigen::Isometry3d::Identity() : poses[item.obstacle_index];
      const Eigen::Matrix4f X_CO = ToGl(X_CW * X_WO_i);
      const Eigen::Matrix4f X_WO_f = ToGl(X_WO_i);
      glUniformMatrix4fv(loc_X_CO, 1, GL_FALSE, X_CO.data());
      glUniformMatrix4fv(loc_X_WO, 1, GL_FALSE, X_WO_f.data());
      glUniform2f(loc_uv_scale, item.uv_scale.x(), item.uv_scale.y());
      glUniform1ui(loc_label, item.label);
      glBindTexture(GL_TEXTURE_2D, item.texture);
      glBindVertexArray(item.mesh.vao);
      glDrawElements(GL_TRIANGLES, item.mesh.count, GL_UNSIGNED_INT, nullptr);
    }
    // llvmpipe rasterises in its own threads once flushed: draw this frame's noise meanwhile.
    glFlush();
    const int w = camera.width_px();
    const int h = camera.height_px();
    if (noise) SampleNoise(noise_offsets, h, w, *noise, noise_seed);
    RenderedFrame frame;
    frame.X_WC = X_WC;
    frame.image.create(h, w, CV_8UC1);
    frame.depth_m.create(h, w, CV_32FC1);
    frame.labels.create(h, w, CV_8UC1);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, w, h, GL_RED, GL_UNSIGNED_BYTE, frame.image.data);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, frame.depth_m.data);
    glReadBuffer(GL_COLOR_ATTACHMENT2);
    glReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_BYTE, frame.labels.data);
    CheckGl("render and read-back");
    if (noise) ApplyNoise(frame.image, noise_offsets);
    return frame;
  }

  Scene scene;
  RendererOptions options;
  nav::PinholeCamera camera;
  std::string gl_renderer;
  OSMesaContext context = nullptr;
  std::vector<unsigned char> default_buffer;
  GLuint program = 0;
  GLint loc_X_CO = -1;
  GLint loc_X_WO = -1;
  GLint loc_uv_scale = -1;
  GLint loc_label = -1;
  GLuint fbo = 0;
  std::vector<GLuint> renderbuffers;
  std::vector<GLuint> textures;
  std::vector<DrawItem> items;
  std::vector<Eigen::Isometry3d> rest_poses;
  std::vector<std::tuple<double, double, std::size_t>> draw_order;
  float anisotropy = 1.0f;
  std::optional<RoundedGaussian> noise;
  cv::Mat noise_offsets;
};

Renderer::Renderer(const Scene& scene, RendererOptions options) {
  CheckRenderable(scene, options);
  impl_ = std::make_unique<Impl>(scene, options);
  impl_->CreateContext();
  impl_->CreateProgram();
  impl_->CreateFramebuffer();
  impl_->CreateScene();
}

Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

RenderedFrame Renderer::Render(const Eigen::Isometry3d& X_WC,
                               std::span<const Eigen::Isometry3d> X_WO, std::uint64_t noise_seed) {
  return impl_->Render(X_WC, X_WO, noise_seed);
}

const nav::PinholeCamera& Renderer::camera() const { return impl_->camera; }
const std::string& Renderer::gl_renderer() const { return impl_->gl_renderer; }

RenderedFrame RenderFromRobot(Renderer& renderer, const Scene& scene, const Pose2& robot_W,
                              std::span<const Eigen::Isometry3d> X_WO, std::uint64_t frame_index) {
  return renderer.Render(CameraInWorld(robot_W, scene.camera), X_WO,
                         FrameNoiseSeed(scene.noise.seed, frame_index));
}

}  // namespace fbn::sim
