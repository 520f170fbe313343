#include "robot/cli/navigator_choice.h"

#include "robot/cli/cli.h"
#include "robot/navigator/navigator_settings.h"

namespace fbn::robot {

void NavigatorChoice::AddOptions(CLI::App& command, bool with_planner) {
  CLI::Option* settings =
      command.add_option("--navigator", file,
                         "Navigator settings file (YAML; `fbn navigator defaults` writes one; "
                         "docs/navigator-settings.md)");
  command
      .add_option("--obstacle-map", obstacle_map,
                  "checked (default): plan on the obstacle map checked against the images; basic: "
                  "on the basic map, with the margins it was tuned with (docs/run.md)")
      ->excludes(settings);
  if (with_planner) {
    command.add_option("--planner", planner,
                       "df, potential, harmonic or astar (default: the settings' planner, df)");
  }
}

NavigatorOptions NavigatorChoice::Resolve() const {
  NavigatorOptions options;
  if (!file.empty()) {
    try {
      options = LoadNavigatorSettings(file);
    } catch (const NavigatorSettingsError& e) {
      throw InputError(std::string("--navigator: ") + e.what());
    }
  } else if (obstacle_map && !PlanOnCheckedObstacles(*obstacle_map)) {
    options = NavigatorOptions::ForBasicObstacleMap();
  }
  if (planner) {
    if (!MakePlannerByName(*planner)) {
      throw InputError("--planner: expected df, potential, harmonic or astar, found \"" + *planner +
                       "\"");
    }
    options.planner = *planner;
  }
  return options;
}

}  // namespace fbn::robot
