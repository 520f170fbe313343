// fbn navigator: the navigator's settings as a file (defaults, check).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "robot/cli/cli.h"
#include "robot/cli/navigator_choice.h"
#include "robot/navigator/navigator_settings.h"

namespace fbn::robot {
namespace {

void PrintDefaults(const NavigatorChoice& choice) {
  std::fputs(NavigatorSettingsYaml(choice.Resolve()).c_str(), stdout);
  std::fflush(stdout);
}

void CheckFiles(const std::vector<std::string>& files) {
  bool bad = false;
  for (const std::string& file : files) {
    try {
      LoadNavigatorSettings(file);
      std::printf("%s: ok\n", file.c_str());
    } catch (const NavigatorSettingsError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      bad = true;
    }
  }
  std::fflush(stdout);
  if (bad) throw ExitStatus(kExitBadInput);
}

}  // namespace

void AddNavigatorCommand(CLI::App& app) {
  CLI::App* navigator = app.add_subcommand(
      "navigator", "The navigator's settings as a file: print the defaults, check a file");
  navigator->require_subcommand(1);

  auto choice = std::make_shared<NavigatorChoice>();
  CLI::App* defaults = navigator->add_subcommand(
      "defaults", "Print the settings file of the defaults (every key, documented where)");
  defaults->footer(
      "fbn navigator defaults > n.yaml; edit n.yaml; fbn run SCENE --navigator n.yaml. With "
      "--obstacle-map basic, the basic map's defaults (its margins). Keys and rules: "
      "docs/navigator-settings.md.");
  defaults->add_option("--obstacle-map", choice->obstacle_map,
                       "checked (default) or basic: whose defaults to print");
  defaults->callback([choice] { PrintDefaults(*choice); });

  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* check = navigator->add_subcommand("check", "Validate navigator settings files");
  check->footer(
      "Prints 'FILE: ok' for each good one; for bad ones every problem as FILE:LINE:COLUMN: KEY: "
      "what is wrong; exits 2 if any is bad.");
  check->add_option("files", *files, "Settings YAML files")->required();
  check->callback([files] { CheckFiles(*files); });
}

}  // namespace fbn::robot
