#include "robot/b12/b12_config.h"

#include <cmath>
#include <functional>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "nav/input_file.h"

namespace fbn::robot {
namespace {

bool SupportedBaud(int baud) {
  for (int b : {300, 600, 1200, 2400, 4800, 9600, 19200, 38400}) {
    if (b == baud) return true;
  }
  return false;
}

/// The file's keys, each with a setter that parses the scalar into the field.
using Setter = std::function<void(B12Config&, const YAML::Node&)>;

std::map<std::string, Setter> Setters() {
  auto number = [](double B12Config::*field) {
    return [field](B12Config& c, const YAML::Node& n) { c.*field = n.as<double>(); };
  };
  return {
      {"baud", [](B12Config& c, const YAML::Node& n) { c.baud = n.as<int>(); }},
      {"translate_counts_per_m", number(&B12Config::translate_counts_per_m)},
      {"rotate_counts_per_rev", number(&B12Config::rotate_counts_per_rev)},
      {"watchdog_period_s", number(&B12Config::watchdog_period_s)},
      {"report_period_s", number(&B12Config::report_period_s)},
      {"max_translate_velocity_mps", number(&B12Config::max_translate_velocity_mps)},
      {"max_translate_acceleration_mps2", number(&B12Config::max_translate_acceleration_mps2)},
      {"max_rotate_velocity_radps", number(&B12Config::max_rotate_velocity_radps)},
      {"max_rotate_acceleration_radps2", number(&B12Config::max_rotate_acceleration_radps2)},
      {"reply_timeout_s", number(&B12Config::reply_timeout_s)},
      {"reconnect_backoff_initial_s", number(&B12Config::reconnect_backoff_initial_s)},
      {"reconnect_backoff_max_s", number(&B12Config::reconnect_backoff_max_s)},
  };
}

/// The base's time unit is 1/256 s and SP/WD take 16 bits.
constexpr double kTicksPerSecond = 256.0;
constexpr double kMaxTicks16 = 65535.0;

}  // namespace

std::string ValidateB12Config(const B12Config& c) {
  std::ostringstream out;
  auto positive = [&](const char* key, double value) {
    if (!(std::isfinite(value) && value > 0.0)) {
      out << key << ": " << value << ": must be a positive finite number\n";
    }
  };
  if (!SupportedBaud(c.baud)) {
    out << "baud: " << c.baud << ": must be one of 300 600 1200 2400 4800 9600 19200 38400\n";
  }
  positive("translate_counts_per_m", c.translate_counts_per_m);
  positive("rotate_counts_per_rev", c.rotate_counts_per_rev);
  positive("watchdog_period_s", c.watchdog_period_s);
  positive("report_period_s", c.report_period_s);
  positive("max_translate_velocity_mps", c.max_translate_velocity_mps);
  positive("max_translate_acceleration_mps2", c.max_translate_acceleration_mps2);
  positive("max_rotate_velocity_radps", c.max_rotate_velocity_radps);
  positive("max_rotate_acceleration_radps2", c.max_rotate_acceleration_radps2);
  positive("reply_timeout_s", c.reply_timeout_s);
  positive("reconnect_backoff_initial_s", c.reconnect_backoff_initial_s);
  positive("reconnect_backoff_max_s", c.reconnect_backoff_max_s);
  for (auto [key, period_s] : {std::pair{"watchdog_period_s", c.watchdog_period_s},
                               std::pair{"report_period_s", c.report_period_s}}) {
    const double ticks = std::round(period_s * kTicksPerSecond);
    if (std::isfinite(period_s) && period_s > 0.0 && (ticks < 1.0 || ticks > kMaxTicks16)) {
      out << key << ": " << period_s << ": must be 1/256 s … 255 s (16 bits of 1/256 s)\n";
    }
  }
  std::string text = out.str();
  if (!text.empty()) text.pop_back();
  return text;
}

B12Config LoadB12Config(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::Load(nav::ReadInputFile(path, nav::kMaxTextFileBytes));
  } catch (const nav::InputFileError& e) {
    throw B12ConfigError(path + ": cannot read the B12 configuration file: " + e.reason());
  } catch (const YAML::Exception& e) {
    throw B12ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  B12Config config;
  if (root.IsNull()) return config;
  if (!root.IsMap()) {
    throw B12ConfigError(path + ":" + std::to_string(root.Mark().line + 1) +
                         ": expected a map of B12 settings");
  }
  const std::map<std::string, Setter> setters = Setters();
  std::map<std::string, int> line_of;
  for (const auto& entry : root) {
    const int line = entry.first.Mark().line + 1;
    if (!entry.first.IsScalar()) {
      throw B12ConfigError(path + ":" + std::to_string(line) + ": expected a key name");
    }
    const std::string key = entry.first.Scalar();
    const std::string where = path + ":" + std::to_string(line) + ": " + key;
    const auto setter = setters.find(key);
    if (setter == setters.end()) throw B12ConfigError(where + ": unknown key");
    try {
      setter->second(config, entry.second);
    } catch (const YAML::Exception&) {
      throw B12ConfigError(where + ": expected a number");
    }
    line_of[key] = line;
  }
  const std::string problems = ValidateB12Config(config);
  if (!problems.empty()) {
    std::istringstream lines(problems);
    std::string first;
    std::getline(lines, first);
    const std::string key = first.substr(0, first.find(':'));
    const auto line = line_of.find(key);
    const std::string at = line == line_of.end() ? "" : ":" + std::to_string(line->second);
    throw B12ConfigError(path + at + ": " + problems);
  }
  return config;
}

}  // namespace fbn::robot
