// The fbn program: see `fbn --help` and docs/cli.md.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "robot/cli/cli.h"
#include "robot/output/exit_cleanup.h"
#include "robot/output/output_dir.h"
#include "sim/scene.h"

int main(int argc, char** argv) {
  using namespace fbn::robot;
  InstallSignalCleanup();
  CLI::App app{
      "fbn — the Field Based Navigator testbed: a simulated B12 robot with a WAT-902A camera,\n"
      "scene files, rendering and ground truth.\n"
      "Exit status: 0 success, 2 bad input, 1 internal failure."};
  app.set_version_flag("--version", "fbn 0.1.0");
  app.require_subcommand(1);
  AddSceneCommand(app);
  AddRenderCommand(app);
  AddSimulateCommand(app);
  AddDriveCommand(app);
  AddFlowCommands(app);
  AddPlanCommand(app);
  AddB12EmulatorCommand(app);
  AddRunCommand(app);
  AddNavigateCommand(app);
  AddServerCommands(app);
  AddSuiteCommand(app);
  AddNavigatorCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  } catch (const fbn::sim::SceneError& e) {
    std::fprintf(stderr, "fbn: bad scene:\n%s\n", e.what());
    return kExitBadInput;
  } catch (const InputError& e) {
    std::fprintf(stderr, "fbn: %s\n", e.what());
    return kExitBadInput;
  } catch (const ExitStatus& e) {
    return e.status();
  } catch (const OutputError& e) {
    std::fprintf(stderr, "fbn: cannot write the output: %s\n", e.what());
    return kExitInternal;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fbn: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitOk;
}
