// The fbn program. Subcommands are added as the modules land (docs/cli.md).
#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
  CLI::App app{"fbn — the Field Based Navigator testbed"};
  app.set_version_flag("--version", "fbn 0.1.0");
  CLI11_PARSE(app, argc, argv);
  return 0;
}
