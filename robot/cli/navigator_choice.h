#pragma once
/// @file
/// The navigator settings a command runs with: `--navigator FILE`, `--obstacle-map` and
/// `--planner`, shared by fbn run, fbn suite, fbn navigate and fbn navigator defaults.

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "robot/navigator/navigator.h"

namespace fbn::robot {

struct NavigatorChoice {
  /// --navigator: a settings file (robot/navigator/navigator_settings.h); empty: none.
  std::string file;
  /// --obstacle-map: "checked" (NavigatorOptions{}) or "basic" (ForBasicObstacleMap()); absent:
  /// the file's, or checked. Excludes --navigator (the file says which map).
  std::optional<std::string> obstacle_map;
  /// --planner: replaces the settings' planner when given.
  std::optional<std::string> planner;

  /// Registers --navigator and --obstacle-map on `command` (and --planner with `with_planner`).
  void AddOptions(CLI::App& command, bool with_planner = true);
  /// The settings: the file's read over the defaults, else the defaults of the obstacle map,
  /// with the planner given. Throws InputError for a bad file (its NavigatorSettingsError
  /// message: file, line and key), a bad --obstacle-map or an unknown planner.
  NavigatorOptions Resolve() const;
};

}  // namespace fbn::robot
