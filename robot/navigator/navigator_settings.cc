#include "robot/navigator/navigator_settings.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "nav/input_file.h"

namespace fbn::robot {
namespace {

/// An options struct with a field visitor (VisitFields): a nested map in the file.
template <typename T>
concept HasFields = requires(T& t) {
  T::VisitFields(t, [](const char*, auto&) {});
};

constexpr std::array<std::pair<nav::ClgPreconditioner, const char*>, 2> kPreconditionerNames = {{
    {nav::ClgPreconditioner::kBlockJacobi, "block_jacobi"},
    {nav::ClgPreconditioner::kMultigrid, "multigrid"},
}};

const char* PreconditionerName(nav::ClgPreconditioner p) {
  for (const auto& [value, name] : kPreconditionerNames) {
    if (value == p) return name;
  }
  return "?";
}

/// Where each stage's keys are documented, for the file's comments.
const std::map<std::string, std::string>& StageDocs() {
  static const std::map<std::string, std::string> docs = {
      {"floor_memory", "FloorMemoryOptions, robot/navigator/floor_memory.h"},
      {"contacts", "ContactOptions, robot/navigator/navigator.h"},
      {"pose_correction", "PoseCorrectionOptions, robot/navigator/pose_estimate.h"},
      {"view_quality", "ViewQualityOptions, nav/view_quality.h"},
      {"flow", "nav::LkHsFlowOptions, nav/lk_hs_flow.h"},
      {"floor_motion", "nav::FloorMotionOptions, nav/floor_motion.h"},
      {"depth", "nav::DepthOptions, nav/depth.h"},
      {"obstacles", "nav::ObstacleMapOptions, nav/obstacle_map.h"},
      {"floor_layer", "nav::FloorLayerCheckOptions, nav/floor_layer_check.h"},
      {"enlargement", "nav::EnlargementOptions, nav/obstacle_enlargement.h"},
      {"rcm", "nav::RcmOptions, nav/rcm.h"},
  };
  return docs;
}

std::string NumberText(double value) {
  std::array<char, 64> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), ec == std::errc() ? end : buffer.data());
}

/// A string as a plain scalar where it is a simple word, else double-quoted with escapes.
std::string StringText(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  if (plain && s != "true" && s != "false" && s != "null") return s;
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

template <typename T>
std::string ScalarText(const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    return value ? "true" : "false";
  } else if constexpr (std::is_same_v<T, int>) {
    return std::to_string(value);
  } else if constexpr (std::is_same_v<T, double>) {
    return NumberText(value);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return StringText(value);
  } else {
    static_assert(std::is_same_v<T, nav::ClgPreconditioner>, "a field of a kind not written");
    return PreconditionerName(value);
  }
}

struct YamlWriter {
  std::ostringstream& out;
  int indent = 0;

  template <typename T>
  void operator()(const char* key, const T& value) const {
    const std::string pad(indent, ' ');
    if constexpr (HasFields<T>) {
      const auto doc = StageDocs().find(key);
      if (indent == 0 && doc != StageDocs().end())
        out << "\n# " << key << ": " << doc->second << "\n";
      out << pad << key << ":\n";
      T::VisitFields(value, YamlWriter{out, indent + 2});
    } else {
      out << pad << key << ": " << ScalarText(value) << "\n";
    }
  }
};

struct JsonWriter {
  nlohmann::json& out;

  template <typename T>
  void operator()(const char* key, const T& value) const {
    if constexpr (HasFields<T>) {
      nlohmann::json nested = nlohmann::json::object();
      T::VisitFields(value, JsonWriter{nested});
      out[key] = std::move(nested);
    } else if constexpr (std::is_same_v<T, nav::ClgPreconditioner>) {
      out[key] = PreconditionerName(value);
    } else {
      out[key] = value;
    }
  }
};

/// What reading a file found: its problems, and the line of every key given.
struct ReadContext {
  std::string name;
  std::vector<std::string> problems;
  std::map<std::string, std::string> where_of;  ///< dotted key → "FILE:LINE:COLUMN"

  std::string Where(const YAML::Mark& mark) const {
    return name + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
  }
  void Problem(const YAML::Mark& mark, const std::string& key, const std::string& what) {
    problems.push_back(Where(mark) + ": " + key + ": " + what);
  }
};

std::string Found(const YAML::Node& node) {
  if (node.IsMap()) return "a map";
  if (node.IsSequence()) return "a list";
  if (node.IsNull()) return "nothing";
  return (node.Tag() == "?" ? "'" : "the quoted '") + node.Scalar() + "'";
}

/// Parses a plain scalar into `field`; nullopt-like false with a message otherwise.
template <typename T>
std::optional<std::string> ParseScalar(const YAML::Node& node, T& field) {
  const bool plain = node.IsScalar() && node.Tag() == "?";
  const std::string text = node.IsScalar() ? node.Scalar() : "";
  if constexpr (std::is_same_v<T, bool>) {
    static const std::set<std::string> kTrue = {"true", "True", "TRUE"};
    static const std::set<std::string> kFalse = {"false", "False", "FALSE"};
    if (plain && (kTrue.count(text) || kFalse.count(text))) {
      field = kTrue.count(text) > 0;
      return std::nullopt;
    }
    return "expected true or false, found " + Found(node);
  } else if constexpr (std::is_same_v<T, int> || std::is_same_v<T, double>) {
    const std::string_view digits =
        !text.empty() && text[0] == '+' ? std::string_view(text).substr(1) : std::string_view(text);
    T value{};
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    const bool whole =
        plain && !digits.empty() && ec == std::errc() && end == digits.data() + digits.size();
    if constexpr (std::is_same_v<T, double>) {
      if (whole && std::isfinite(value)) {
        field = value;
        return std::nullopt;
      }
      return "expected a finite number, found " + Found(node);
    } else {
      if (whole) {
        field = value;
        return std::nullopt;
      }
      return "expected a whole number, found " + Found(node);
    }
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (node.IsScalar()) {
      field = text;
      return std::nullopt;
    }
    return "expected a string, found " + Found(node);
  } else {
    static_assert(std::is_same_v<T, nav::ClgPreconditioner>, "a field of a kind not read");
    for (const auto& [value, name] : kPreconditionerNames) {
      if (plain && text == name) {
        field = value;
        return std::nullopt;
      }
    }
    return "expected block_jacobi or multigrid, found " + Found(node);
  }
}

template <typename T>
void ReadFields(const YAML::Node& map, const std::string& prefix, T& options, ReadContext& ctx);

/// Reads one entry of a map into the field of `options` named by its key.
template <typename T>
void ReadEntry(const YAML::Node& key_node, const YAML::Node& value, const std::string& prefix,
               T& options, ReadContext& ctx) {
  const std::string key = key_node.Scalar();
  const std::string path = prefix + key;
  bool found = false;
  std::vector<std::string> names;
  T::VisitFields(options, [&](const char* name, auto& field) {
    names.emplace_back(name);
    if (key != name) return;
    found = true;
    using F = std::remove_cvref_t<decltype(field)>;
    if constexpr (HasFields<F>) {
      if (!value.IsMap()) {
        ctx.Problem(value.Mark(), path, "expected a map of its settings, found " + Found(value));
      } else {
        ReadFields(value, path + ".", field, ctx);
      }
    } else if (const std::optional<std::string> error = ParseScalar(value, field)) {
      ctx.Problem(value.Mark(), path, *error);
    }
  });
  if (found) return;
  std::string hint;
  std::size_t best = 3;  // suggest only near misses: at most two edits
  for (const std::string& name : names) {
    const std::size_t d = nav::EditDistance(key, name);
    if (d < best) {
      best = d;
      hint = " (did you mean " + prefix + name + "?)";
    }
  }
  ctx.Problem(key_node.Mark(), path, "unknown key" + hint);
}

template <typename T>
void ReadFields(const YAML::Node& map, const std::string& prefix, T& options, ReadContext& ctx) {
  std::set<std::string> seen;
  for (const auto& entry : map) {
    if (!entry.first.IsScalar()) {
      ctx.Problem(entry.first.Mark(), prefix.empty() ? "(top level)" : prefix,
                  "expected a key name");
      continue;
    }
    const std::string path = prefix + entry.first.Scalar();
    if (!seen.insert(path).second) {
      ctx.Problem(entry.first.Mark(), path, "given twice");
      continue;
    }
    ctx.where_of[path] = ctx.Where(entry.first.Mark());
    ReadEntry(entry.first, entry.second, prefix, options, ctx);
  }
}

/// The problems NavigatorOptions::Problems() finds, each at the line of the key it names (its
/// first word) when the file gives that key.
void AddRangeProblems(const NavigatorOptions& options, ReadContext& ctx) {
  std::istringstream lines(options.Problems());
  for (std::string line; std::getline(lines, line);) {
    const std::string key = line.substr(0, line.find(' '));
    const auto where = ctx.where_of.find(key);
    const std::string what = line.substr(std::min(line.size(), key.size() + 1));
    ctx.problems.push_back((where == ctx.where_of.end() ? ctx.name : where->second) + ": " + key +
                           ": " + what);
  }
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += (text.empty() ? "" : "\n") + line;
  return text;
}

}  // namespace

std::string NavigatorSettingsYaml(const NavigatorOptions& options) {
  std::ostringstream out;
  out << "# FBN navigator settings: fbn run|suite|navigate --navigator FILE "
         "(docs/navigator-settings.md).\n"
         "# Keys are the fields of fbn::robot::NavigatorOptions (robot/navigator/navigator.h), "
         "where each is\n"
         "# documented with its unit; a missing key keeps its default.\n";
  NavigatorOptions::VisitFields(options, YamlWriter{out, 0});
  return out.str();
}

NavigatorOptions ParseNavigatorSettings(const std::string& text, const std::string& name,
                                        const NavigatorOptions& base) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw NavigatorSettingsError(name + ":" + std::to_string(e.mark.line + 1) + ":" +
                                 std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  NavigatorOptions options = base;
  if (root.IsNull()) return options;
  ReadContext ctx{name, {}, {}};
  if (!root.IsMap()) {
    throw NavigatorSettingsError(ctx.Where(root.Mark()) +
                                 ": expected a map of navigator settings, found " + Found(root));
  }
  ReadFields(root, "", options, ctx);
  if (ctx.problems.empty()) AddRangeProblems(options, ctx);
  if (!ctx.problems.empty()) throw NavigatorSettingsError(Joined(ctx.problems));
  return options;
}

NavigatorOptions LoadNavigatorSettings(const std::string& path, const NavigatorOptions& base) {
  std::string text;
  try {
    text = nav::ReadInputFile(path, nav::kMaxTextFileBytes);
  } catch (const nav::InputFileError& e) {
    throw NavigatorSettingsError(path + ": cannot read the navigator settings: " + e.reason());
  }
  return ParseNavigatorSettings(text, path, base);
}

nlohmann::json NavigatorSettingsJson(const NavigatorOptions& options) {
  nlohmann::json out = nlohmann::json::object();
  NavigatorOptions::VisitFields(options, JsonWriter{out});
  return out;
}

}  // namespace fbn::robot
