// The navigator's settings file: every field written and read back bit for bit, and every kind
// of bad file refused naming file, line, column and key.
#include <cmath>
#include <string>
#include <type_traits>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "robot/navigator/navigator_settings.h"

namespace fbn::robot {
namespace {

constexpr const char* kName = "n.yaml";

/// The message of the NavigatorSettingsError that parsing `text` throws ("" if none).
std::string ErrorOf(const std::string& text) {
  try {
    ParseNavigatorSettings(text, kName);
  } catch (const NavigatorSettingsError& e) {
    return e.what();
  }
  return "";
}

/// Counts the leaves of a JSON object tree.
int Leaves(const nlohmann::json& j) {
  if (!j.is_object()) return 1;
  int n = 0;
  for (const auto& [key, value] : j.items()) n += Leaves(value);
  return n;
}

/// Moves every double one step toward zero (away from it when zero): every digit of the
/// shortest form matters then.
struct Nudge {
  template <typename T>
  void operator()(const char*, T& field) const {
    if constexpr (std::is_same_v<T, double>) {
      field = field == 0.0 ? 1e-300 : std::nextafter(field, 0.0);
    } else if constexpr (requires { T::VisitFields(field, *this); }) {
      T::VisitFields(field, *this);
    }
  }
};

TEST(NavigatorSettings, TheDefaultsReadBackAsTheDefaults) {
  const NavigatorOptions defaults;
  const NavigatorOptions read = ParseNavigatorSettings(NavigatorSettingsYaml(defaults), kName);
  EXPECT_EQ(NavigatorSettingsJson(read), NavigatorSettingsJson(defaults));
  EXPECT_EQ(NavigatorSettingsYaml(read), NavigatorSettingsYaml(defaults));
}

TEST(NavigatorSettings, EveryNumberReadsBackBitForBit) {
  NavigatorOptions nudged = NavigatorOptions::ForBasicObstacleMap();
  NavigatorOptions::VisitFields(nudged, Nudge{});
  ASSERT_NE(NavigatorSettingsJson(nudged), NavigatorSettingsJson(NavigatorOptions{}));
  const NavigatorOptions read = ParseNavigatorSettings(NavigatorSettingsYaml(nudged), kName);
  EXPECT_EQ(NavigatorSettingsJson(read), NavigatorSettingsJson(nudged));
  EXPECT_EQ(read.clearance_margin_m, nudged.clearance_margin_m);
  EXPECT_EQ(read.depth.min_texture_eigenvalue, nudged.depth.min_texture_eigenvalue);
}

TEST(NavigatorSettings, TheFileHoldsOneLinePerSettingAndTheStagesNested) {
  const NavigatorOptions defaults;
  const std::string yaml = NavigatorSettingsYaml(defaults);
  int value_lines = 0;
  for (std::size_t at = 0; at < yaml.size();) {
    const std::size_t end = yaml.find('\n', at);
    const std::string line = yaml.substr(at, end - at);
    if (!line.empty() && line[0] != '#' && line.back() != ':') ++value_lines;
    at = end == std::string::npos ? yaml.size() : end + 1;
  }
  EXPECT_EQ(value_lines, Leaves(NavigatorSettingsJson(defaults)));
  EXPECT_GT(value_lines, 100) << "the navigator has about 110 settings";
  EXPECT_NE(yaml.find("\nflow:\n  pyramid_levels: 5\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("  cg_preconditioner: multigrid\n"), std::string::npos);
  EXPECT_NE(yaml.find("# depth: nav::DepthOptions, nav/depth.h"), std::string::npos);
}

TEST(NavigatorSettings, AMissingKeyKeepsTheBasesValue) {
  const NavigatorOptions base = NavigatorOptions::ForBasicObstacleMap();
  const NavigatorOptions read =
      ParseNavigatorSettings("planner: astar\ndepth: {max_depth_m: 7.5}\n", kName, base);
  EXPECT_EQ(read.planner, "astar");
  EXPECT_EQ(read.depth.max_depth_m, 7.5);
  EXPECT_EQ(read.clearance_margin_m, base.clearance_margin_m);
  EXPECT_FALSE(read.plan_on_checked_obstacles);
  EXPECT_EQ(NavigatorSettingsJson(ParseNavigatorSettings("# nothing\n", kName, base)),
            NavigatorSettingsJson(base));
}

TEST(NavigatorSettings, AnUnknownKeyIsNamedWithItsLineAndANearMiss) {
  EXPECT_EQ(ErrorOf("baseline_m: 0.05\nflow:\n  pyramid_level: 4\n"),
            "n.yaml:3:3: flow.pyramid_level: unknown key (did you mean flow.pyramid_levels?)");
  EXPECT_EQ(ErrorOf("warp_speed: 9\n"), "n.yaml:1:1: warp_speed: unknown key");
}

TEST(NavigatorSettings, AValueOfTheWrongKindIsNamed) {
  EXPECT_EQ(ErrorOf("baseline_m: fast\n"),
            "n.yaml:1:13: baseline_m: expected a finite number, found 'fast'");
  EXPECT_EQ(ErrorOf("baseline_m: \"0.05\"\n"),
            "n.yaml:1:13: baseline_m: expected a finite number, found the quoted '0.05'");
  EXPECT_EQ(ErrorOf("baseline_m: .inf\n"),
            "n.yaml:1:13: baseline_m: expected a finite number, found '.inf'");
  EXPECT_EQ(ErrorOf("max_cycles: 2.5\n"),
            "n.yaml:1:13: max_cycles: expected a whole number, found '2.5'");
  EXPECT_EQ(ErrorOf("use_floor_memory: yes\n"),
            "n.yaml:1:19: use_floor_memory: expected true or false, found 'yes'");
  EXPECT_EQ(ErrorOf("flow: 3\n"), "n.yaml:1:7: flow: expected a map of its settings, found '3'");
  EXPECT_EQ(ErrorOf("flow: {cg_preconditioner: ilu}\n"),
            "n.yaml:1:27: flow.cg_preconditioner: expected block_jacobi or multigrid, found 'ilu'");
  EXPECT_EQ(ErrorOf("planner: [df]\n"), "n.yaml:1:10: planner: expected a string, found a list");
}

TEST(NavigatorSettings, AnOutOfRangeValueIsNamedAtItsLine) {
  EXPECT_EQ(ErrorOf("planner: df\nmotion_timeout_s: -1\n"),
            "n.yaml:2:1: motion_timeout_s: must be finite and > 0, is -1");
  // One value may break two rules: each is named.
  EXPECT_EQ(ErrorOf("baseline_m: -1\n"),
            "n.yaml:1:1: baseline_m: must be finite and > 0, is -1\n"
            "n.yaml: min_baseline_m: must lie in (0, baseline_m], is 0.02");
  EXPECT_EQ(ErrorOf("planner: rrt\n"),
            "n.yaml:1:1: planner: must be df, potential, harmonic or astar, is \"rrt\"");
  EXPECT_EQ(ErrorOf("depth:\n  min_parallax_px: -2\n"),
            "n.yaml:2:3: depth.min_parallax_px: must be finite and >= 0, is -2");
  // A default the file's value contradicts: the key named is not in the file.
  EXPECT_EQ(ErrorOf("look_ahead_m: 5\n"),
            "n.yaml: plan_range_m: must be finite and >= look_ahead_m, is 3");
}

TEST(NavigatorSettings, EveryProblemIsReportedAndARepeatedKeyIsOne) {
  const std::string error = ErrorOf("retreat_m: 0.1\nretreat_m: 0.2\nbogus: 1\nrcm: {x: 1}\n");
  EXPECT_NE(error.find("n.yaml:2:1: retreat_m: given twice"), std::string::npos) << error;
  EXPECT_NE(error.find("n.yaml:3:1: bogus: unknown key"), std::string::npos) << error;
  EXPECT_NE(error.find("n.yaml:4:7: rcm.x: unknown key"), std::string::npos) << error;
}

TEST(NavigatorSettings, TextThatIsNoMapOrNoYamlIsRefused) {
  EXPECT_EQ(ErrorOf("- 1\n- 2\n"),
            "n.yaml:1:1: expected a map of navigator settings, found a list");
  EXPECT_NE(ErrorOf("a: [1, 2\n").find("n.yaml:2:"), std::string::npos);
  EXPECT_EQ(NavigatorSettingsJson(ParseNavigatorSettings("", kName)),
            NavigatorSettingsJson(NavigatorOptions{}));
}

TEST(NavigatorSettings, AnUnreadableFileIsNamed) {
  try {
    LoadNavigatorSettings("/nonexistent/n.yaml");
    FAIL() << "no error";
  } catch (const NavigatorSettingsError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/nonexistent/n.yaml: cannot read the navigator settings: no such file");
  }
}

}  // namespace
}  // namespace fbn::robot
