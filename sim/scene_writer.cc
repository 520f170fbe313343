#include "sim/scene_writer.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>
#include <string>
#include <system_error>

namespace fbn::sim {
namespace {

/// Degrees are written rounded to 1 / kStepsPerDegree, so a whole number of degrees survives the
/// radian round trip.
constexpr double kStepsPerDegree = 1e9;

std::string Num(double value) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  if (ec != std::errc()) return "0";
  std::string s(text, end);
  return s == "-0" ? "0" : s;
}

std::string Deg(double radians) {
  const double degrees = radians * 180.0 / std::numbers::pi;
  return Num(std::round(degrees * kStepsPerDegree) / kStepsPerDegree);
}

std::string Int(std::uint64_t value) { return std::to_string(value); }

std::string Bool(bool value) { return value ? "true" : "false"; }

/// Whether `text` reads as the same string unquoted: a letter, then letters, digits and '_',
/// and none of the words YAML gives another meaning.
bool IsPlainWord(std::string_view text) {
  const auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  const auto digit = [](char c) { return c >= '0' && c <= '9'; };
  if (text.empty() || !letter(text.front())) return false;
  for (const char c : text) {
    if (!letter(c) && !digit(c) && c != '_') return false;
  }
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  for (const std::string_view word :
       {"true", "false", "yes", "no", "on", "off", "y", "n", "null", "nan", "inf"}) {
    if (lower == word) return false;
  }
  return true;
}

/// A YAML string: plain when IsPlainWord(), else double-quoted with backslash, quote and control
/// characters escaped.
std::string Quoted(std::string_view text) {
  if (IsPlainWord(text)) return std::string(text);
  std::string out = "\"";
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (byte < 0x20 || byte == 0x7f) {
      constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    } else {
      out += c;
    }
  }
  return out + "\"";
}

template <typename Vector>
std::string List(const Vector& v) {
  std::string out = "[";
  for (int i = 0; i < v.size(); ++i) out += (i == 0 ? "" : ", ") + Num(v[i]);
  return out + "]";
}

std::string_view TextureName(FloorTexture texture) {
  return texture == FloorTexture::kTile ? "tile" : "carpet";
}

std::string_view PatternName(SurfacePattern pattern) {
  switch (pattern) {
    case SurfacePattern::kUniform:
      return "uniform";
    case SurfacePattern::kChecker:
      return "checker";
    case SurfacePattern::kNoise:
      return "noise";
  }
  return "noise";
}

std::string Light(const LightSpec& light) {
  switch (light.type) {
    case LightType::kAmbient:
      return "{type: ambient, intensity: " + Num(light.intensity) + "}";
    case LightType::kDirectional:
      return "{type: directional, direction: " + List(light.direction_W) +
             ", intensity: " + Num(light.intensity) + "}";
    case LightType::kPoint:
      return "{type: point, position_m: " + List(light.position_W) +
             ", intensity: " + Num(light.intensity) + "}";
  }
  return "{}";
}

std::string Obstacle(const ObstacleSpec& o) {
  std::string out = "{shape: ";
  out += o.shape == ShapeType::kBox        ? "box"
         : o.shape == ShapeType::kCylinder ? "cylinder"
                                           : "sphere";
  if (!o.name.empty()) out += ", name: " + Quoted(o.name);
  out += ", position_m: " + List(o.position_W) + ", yaw_deg: " + Deg(o.yaw_rad);
  switch (o.shape) {
    case ShapeType::kBox:
      out += ", size_m: " + List(o.size_m);
      break;
    case ShapeType::kCylinder:
      out += ", radius_m: " + Num(o.radius_m) + ", length_m: " + Num(o.length_m) +
             ", lying: " + Bool(o.lying);
      break;
    case ShapeType::kSphere:
      out += ", radius_m: " + Num(o.radius_m);
      break;
  }
  out += ", intensity: " + Num(o.intensity) + ", pattern: " + std::string(PatternName(o.pattern)) +
         ", pattern_scale_m: " + Num(o.pattern_scale_m) + ", pattern_seed: " + Int(o.pattern_seed) +
         ", mass_kg: " + Num(o.mass_kg) + "}";
  return out;
}

}  // namespace

std::string FormatSceneYaml(const Scene& scene, std::string_view header_comment) {
  std::ostringstream out;
  if (!header_comment.empty()) {
    std::istringstream lines{std::string(header_comment)};
    for (std::string line; std::getline(lines, line);) {
      out << (line.empty() ? "#" : "# " + line) << "\n";
    }
  }
  out << "name: " << Quoted(scene.name) << "\n";
  out << "description: " << Quoted(scene.description) << "\n";

  const RoomSpec& room = scene.room;
  const FloorSpec& floor = room.floor;
  out << "room:\n";
  out << "  size_m: [" << Num(room.size_x_m) << ", " << Num(room.size_y_m) << "]\n";
  out << "  floor: {texture: " << TextureName(floor.texture) << ", seed: " << Int(floor.seed)
      << ", tile_size_m: " << Num(floor.tile_size_m)
      << ", mean_intensity: " << Num(floor.mean_intensity) << ", contrast: " << Num(floor.contrast)
      << "}\n";
  if (room.walls) {
    out << "  walls: {height_m: " << Num(room.walls->height_m)
        << ", thickness_m: " << Num(room.walls->thickness_m)
        << ", intensity: " << Num(room.walls->intensity) << "}\n";
  }

  out << "lights:\n";
  for (const LightSpec& light : scene.lights) out << "  - " << Light(light) << "\n";

  if (!scene.obstacles.empty()) {
    out << "obstacles:\n";
    for (const ObstacleSpec& o : scene.obstacles) out << "  - " << Obstacle(o) << "\n";
  }

  const RobotSpec& robot = scene.robot;
  out << "robot:\n";
  out << "  start: {x_m: " << Num(robot.start.x_m) << ", y_m: " << Num(robot.start.y_m)
      << ", yaw_deg: " << Deg(robot.start.yaw_rad) << "}\n";
  out << "  radius_m: " << Num(robot.radius_m) << "\n";
  out << "  height_m: " << Num(robot.height_m) << "\n";
  out << "  mass_kg: " << Num(robot.mass_kg) << "\n";
  out << "  limits: {max_translate_velocity_mps: " << Num(robot.limits.max_translate_velocity_mps)
      << ", translate_acceleration_mps2: " << Num(robot.limits.translate_acceleration_mps2)
      << ", max_rotate_velocity_radps: " << Num(robot.limits.max_rotate_velocity_radps)
      << ", rotate_acceleration_radps2: " << Num(robot.limits.rotate_acceleration_radps2) << "}\n";

  const CameraMountSpec& camera = scene.camera;
  out << "camera: {model: " << Quoted(camera.model) << ", resolution: [" << camera.width_px << ", "
      << camera.height_px << "], height_m: " << Num(camera.height_m)
      << ", tilt_deg: " << Deg(camera.tilt_rad) << ", forward_m: " << Num(camera.forward_m)
      << "}\n";

  out << "goal: {x_m: " << Num(scene.goal_W.x()) << ", y_m: " << Num(scene.goal_W.y()) << "}\n";

  const NoiseSpec& noise = scene.noise;
  out << "noise: {seed: " << Int(noise.seed) << ", image_sigma: " << Num(noise.image_sigma)
      << ", odometry: {translation_sigma_m: " << Num(noise.odometry.translation_sigma_m)
      << ", rotation_sigma_rad: " << Num(noise.odometry.rotation_sigma_rad) << "}}\n";

  const Expectations& expect = scene.expect;
  out << "expect: {goal_reachable: " << Bool(expect.goal_reachable)
      << ", goal_radius_m: " << Num(expect.goal_radius_m)
      << ", max_collisions: " << expect.max_collisions << ", max_cycles: " << expect.max_cycles
      << "}\n";
  return out.str();
}

}  // namespace fbn::sim
