// fbn suite: scenes × planners through `fbn run` in parallel processes, checked against each
// scene's expectations (docs/suite.md).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "robot/cli/cli.h"
#include "robot/eval/artifacts.h"
#include "robot/eval/suite.h"
#include "robot/navigator/navigator_settings.h"
#include "robot/output/output_dir.h"
#include "sim/scene.h"

namespace fbn::robot {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The exit status when some run did not meet its scene's expectations.
constexpr int kExitExpectationsUnmet = 1;
// Stopped by signal S: exit status kExitSignalBase + S, as shells report it.
constexpr int kExitSignalBase = 128;
// The folder of the suite's output where the runs' logs are kept while they run.
constexpr const char* kLogFolder = ".logs";
// Width of the progress bar on a terminal, in characters.
constexpr int kBarWidth = 30;
// How often the progress bar is redrawn while no run finishes.
constexpr std::chrono::milliseconds kRedrawInterval(200);

struct SuiteArgs {
  std::vector<std::string> scenes;
  bool list = false;
  int jobs = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::string shard;
  std::string junit;
  std::vector<std::string> planners;
  std::vector<std::string> seeds;
  double timeout_s = 0.0;
  std::string obstacle_map = "checked";
  std::string navigator;  ///< --navigator FILE; empty: none
  std::optional<std::string> odometry_noise;
  std::string out;
};

// The signal (SIGINT, SIGTERM) that asked the suite to stop; 0 while none did.
volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void OnStopSignal(int signal) { g_stop_signal = signal; }

// Catches SIGINT and SIGTERM while it lives, so that the suite can stop its runs and leave no
// output folder behind; restores the previous handlers.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal = 0;
    struct sigaction action = {};
    action.sa_handler = OnStopSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &old_int_);
    sigaction(SIGTERM, &action, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ = {};
  struct sigaction old_term_ = {};
};

struct SceneEntry {
  fs::path file;
  sim::Scene scene;
};

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Loads every file (all problems of all files in one SceneError) and checks that the scene
// names can name distinct folders.
std::vector<SceneEntry> LoadScenes(const std::vector<fs::path>& files) {
  std::vector<SceneEntry> entries;
  std::vector<std::string> problems;
  std::map<std::string, fs::path> by_name;
  for (const fs::path& file : files) {
    try {
      entries.push_back({file, sim::LoadScene(file)});
    } catch (const sim::SceneError& e) {
      problems.insert(problems.end(), e.problems().begin(), e.problems().end());
      continue;
    }
    const std::string& name = entries.back().scene.name;
    if (name.find('/') != std::string::npos || name.front() == '.') {
      throw InputError(file.string() + ": scene name \"" + name +
                       "\" cannot name the run's folder (no '/', no leading '.')");
    }
    const auto [it, inserted] = by_name.emplace(name, file);
    if (!inserted) {
      throw InputError("scene name \"" + name + "\" is used by both " + it->second.string() +
                       " and " + file.string() + "; the suite needs distinct names");
    }
  }
  if (!problems.empty()) throw sim::SceneError(problems);
  return entries;
}

// Removes what a run killed by a signal may have left beside its folder `run_dir` (its staging
// and lock: a SIGKILL gives it no time to remove them), so the suite's result holds none.
void RemoveRunLeftovers(const fs::path& run_dir) {
  const std::string prefix = "." + run_dir.filename().string() + ".";
  std::error_code ec;
  for (auto it = fs::directory_iterator(run_dir.parent_path(), ec);
       !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix + "partial-", 0) == 0 || name == prefix + "lock") {
      RemoveTreeNow(it->path().c_str());
    }
  }
}

// Moves a finished run's logs from the suite's log folder into the run's own folder (made if
// the run left none), where the report says they are.
void FileRunLogs(const OutputDir& out, const SuiteRun& run, const Job& job) {
  for (const auto& [log, name] :
       {std::pair{job.stdout_file, "stdout.log"}, std::pair{job.stderr_file, "stderr.log"}}) {
    const fs::path destination = out.File(run.out_dir / name);
    if (std::rename(log.c_str(), destination.c_str()) != 0) {
      throw OutputError(destination.string() +
                        ": cannot move the run's log there: " + std::strerror(errno));
    }
  }
}

// Progress on stdout: on a terminal one line redrawn in place, otherwise one line per run.
class Progress {
 public:
  Progress(std::size_t total, bool terminal)
      : total_(total), terminal_(terminal), start_(Clock::now()) {}

  void Started() {
    ++running_;
    Redraw();
  }

  void Finished(const SuiteRun& run) {
    --running_;
    ++done_;
    if (!run.ok()) ++failures_;
    const std::string line = "[" + std::to_string(done_) + "/" + std::to_string(total_) + "] " +
                             run.scene + " " + RunLabel(run) + " " + (run.ok() ? "ok" : "FAIL") +
                             " " + FormatSeconds(run.wall_time_s) +
                             (run.ok() ? "" : ": " + run.unmet.front());
    if (terminal_) {
      if (!run.ok()) std::printf("\r\033[K%s\n", line.c_str());
      Redraw();
    } else {
      std::printf("%s\n", line.c_str());
    }
    std::fflush(stdout);
  }

  void Redraw() {
    if (!terminal_) return;
    const int filled = total_ == 0 ? kBarWidth : static_cast<int>(kBarWidth * done_ / total_);
    std::printf("\r\033[K[%s%s] %zu/%zu  running %zu  failures %zu  %s",
                std::string(filled, '#').c_str(), std::string(kBarWidth - filled, '.').c_str(),
                done_, total_, running_, failures_, FormatSeconds(Seconds(start_)).c_str());
    std::fflush(stdout);
  }

  void Done() {
    if (terminal_) std::printf("\n");
    std::fflush(stdout);
  }

 private:
  static std::string FormatSeconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f s", s);
    return buf;
  }

  std::size_t total_;
  bool terminal_;
  Clock::time_point start_;
  std::size_t done_ = 0, running_ = 0, failures_ = 0;
};

nlohmann::json RunsJson(const std::vector<SuiteRun>& runs) {
  nlohmann::json j = nlohmann::json::array();
  for (const SuiteRun& run : runs) {
    j.push_back({{"scene", run.scene},
                 {"planner", run.planner},
                 {"seed", run.seed ? nlohmann::json(*run.seed) : nlohmann::json(nullptr)},
                 {"scene_file", run.scene_file.string()},
                 {"out_dir", run.out_dir.string()},
                 {"ok", run.ok()},
                 {"unmet", run.unmet},
                 {"wall_time_s", run.wall_time_s}});
  }
  return j;
}

void Suite(const SuiteArgs& args) {
  const Clock::time_point start = Clock::now();
  if (args.jobs < 1) {
    throw InputError("--jobs: expected a whole number >= 1, found " + std::to_string(args.jobs));
  }
  if (!std::isfinite(args.timeout_s) || args.timeout_s < 0.0) {
    throw InputError("--timeout: expected seconds >= 0 (0: no limit), found " +
                     std::to_string(args.timeout_s));
  }
  std::optional<NavigatorOptions> settings;
  if (!args.navigator.empty()) {
    try {
      settings = LoadNavigatorSettings(args.navigator);
    } catch (const NavigatorSettingsError& e) {
      throw InputError(std::string("--navigator: ") + e.what());
    }
  }
  if (args.odometry_noise) ParseOdometryNoise(*args.odometry_noise);  // throws on a bad value
  // Without --planner the settings file's planner (ParsePlanners: df).
  const std::vector<std::string> planners =
      ParsePlanners(args.planners.empty() && settings ? std::vector<std::string>{settings->planner}
                                                      : args.planners);
  const std::vector<std::uint64_t> seed_list = ParseSeeds(args.seeds);
  // No --seed: one run per scene and planner, with the scene's own seed.
  std::vector<std::optional<std::uint64_t>> seeds(seed_list.begin(), seed_list.end());
  if (seeds.empty()) seeds.emplace_back();
  const Shard shard = args.shard.empty() ? Shard{} : ParseShard(args.shard);
  const std::vector<fs::path> files = ResolveSceneFiles(args.scenes, FBN_SCENES_DIR);
  const std::vector<SceneEntry> scenes = LoadScenes(files);
  if (!args.junit.empty()) {
    const fs::path parent = fs::absolute(args.junit).parent_path();
    if (fs::is_directory(args.junit)) throw InputError("--junit " + args.junit + ": is a folder");
    if (!fs::is_directory(parent)) {
      throw InputError("--junit " + args.junit + ": folder " + parent.string() + " does not exist");
    }
  }
  PlanOnCheckedObstacles(args.obstacle_map);  // throws on a bad value
  if (args.out.empty() && !args.list) throw InputError("--out is required (unless --list)");
  if (fs::exists(args.out) && !fs::is_directory(args.out)) {
    throw InputError("--out " + args.out + ": exists and is not a folder");
  }
  const fs::path executable = fs::read_symlink("/proc/self/exe");

  std::vector<SuiteRun> runs;
  std::vector<const sim::Expectations*> expectations;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    if (!InShard(i, shard)) continue;
    for (const std::string& planner : planners) {
      for (const std::optional<std::uint64_t>& seed : seeds) {
        SuiteRun run;
        run.scene = scenes[i].scene.name;
        run.planner = planner;
        run.seed = seed;
        run.scene_file = scenes[i].file;
        run.out_dir = fs::path(run.scene) / planner;
        if (seed) run.out_dir /= "seed_" + std::to_string(*seed);
        runs.push_back(run);
        expectations.push_back(&scenes[i].scene.expect);
      }
    }
  }

  if (args.list) {
    for (const SuiteRun& run : runs) {
      std::printf("%s %s%s\n", run.scene_file.string().c_str(), run.planner.c_str(),
                  run.seed ? (" " + std::to_string(*run.seed)).c_str() : "");
    }
    return;
  }
  OutputDir out(args.out);
  std::optional<OutputFile> junit_out;
  if (!args.junit.empty()) junit_out.emplace(args.junit);
  std::vector<Job> jobs;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const SuiteRun& run = runs[i];
    const fs::path dir = out.staging_folder() / run.out_dir;
    const fs::path logs = out.File(fs::path(kLogFolder) / std::to_string(i)).parent_path();
    std::vector<std::string> argv = {executable.string(), "run",       run.scene_file.string(),
                                     "--planner",         run.planner, "--out",
                                     dir.string(),        "--quiet"};
    if (run.seed) {
      argv.push_back("--seed");
      argv.push_back(std::to_string(*run.seed));
    }
    if (settings) {
      argv.push_back("--navigator");
      argv.push_back(fs::absolute(args.navigator).string());
    } else {
      argv.push_back("--obstacle-map");
      argv.push_back(args.obstacle_map);
    }
    if (args.odometry_noise) {
      argv.push_back("--odometry-noise");
      argv.push_back(*args.odometry_noise);
    }
    jobs.push_back({argv, logs / (std::to_string(i) + ".stdout.log"),
                    logs / (std::to_string(i) + ".stderr.log"), args.timeout_s});
  }

  std::printf("fbn suite: %zu scene(s) x %zu planner(s)%s = %zu run(s)%s, %d at a time\n",
              runs.size() / planners.size() / seeds.size(), planners.size(),
              seed_list.empty() ? "" : (" x " + std::to_string(seeds.size()) + " seed(s)").c_str(),
              runs.size(), args.shard.empty() ? "" : (" (shard " + args.shard + ")").c_str(),
              args.jobs);
  std::fflush(stdout);
  Progress progress(runs.size(), isatty(STDOUT_FILENO) == 1);
  JobEvents events;
  events.on_start = [&](std::size_t) { progress.Started(); };
  events.on_tick = [&] { progress.Redraw(); };
  events.on_finish = [&](std::size_t i, const JobResult& result) {
    const fs::path dir = out.staging_folder() / runs[i].out_dir;
    if (WIFSIGNALED(result.wait_status)) RemoveRunLeftovers(dir);
    FileRunLogs(out, runs[i], jobs[i]);
    CheckRun(*expectations[i], result, dir / "metrics.json", dir / "stderr.log", runs[i]);
    progress.Finished(runs[i]);
  };
  events.stop = [] { return g_stop_signal != 0; };
  try {
    const StopSignals stop_signals;
    RunJobs(jobs, args.jobs, events, kRedrawInterval);
  } catch (const JobsStopped& e) {
    progress.Done();
    std::fprintf(stderr, "fbn suite: %s (%s); %s is not written\n", strsignal(g_stop_signal),
                 e.what(), args.out.c_str());
    throw ExitStatus(kExitSignalBase + g_stop_signal);
  }
  progress.Done();
  const double total_time_s = Seconds(start);
  RemoveTreeNow(out.File(kLogFolder).c_str());  // every log is in its run's folder now

  const std::string suite_name = args.shard.empty() ? "fbn suite" : "fbn suite " + args.shard;
  const std::string junit = JunitXml(runs, suite_name, total_time_s);
  std::string summary = "# " + suite_name + "\n\n" + SummaryMarkdown(runs);
  if (planners.size() > 1) {
    const std::string comparison = ComparisonMarkdown(runs, planners);
    WriteText(out, "comparison.md", comparison);
    summary += "\n## Planners compared\n\n" + comparison;
  }
  if (!seed_list.empty()) {
    const std::string by_seed = SeedsMarkdown(runs, planners);
    WriteText(out, "seeds.md", by_seed);
    summary += "\n## Expectations met over the seeds\n\n" + by_seed;
  }
  WriteText(out, "summary.md", summary);
  WriteText(out, "junit.xml", junit);
  const auto failed =
      std::count_if(runs.begin(), runs.end(), [](const SuiteRun& r) { return !r.ok(); });
  WriteJson(out, "suite.json",
            {{"shard", args.shard.empty() ? "1/1" : args.shard},
             {"planners", planners},
             {"seeds", seed_list},
             {"obstacle_map", settings ? (settings->plan_on_checked_obstacles ? "checked" : "basic")
                                       : args.obstacle_map},
             {"navigator", settings ? nlohmann::json(fs::absolute(args.navigator).string())
                                    : nlohmann::json(nullptr)},
             {"odometry_noise",
              args.odometry_noise ? nlohmann::json(*args.odometry_noise) : nlohmann::json(nullptr)},
             {"jobs", args.jobs},
             {"wall_time_s", total_time_s},
             {"runs_failed", failed},
             {"runs", RunsJson(runs)}});
  out.Commit();
  if (junit_out) junit_out->Commit(junit);

  std::printf("\n%s\n", summary.c_str());
  std::printf("fbn suite: %zu of %zu run(s) met their expectations, %.1f s; into %s\n",
              runs.size() - static_cast<std::size_t>(failed), runs.size(), total_time_s,
              out.target().c_str());
  std::fflush(stdout);
  if (failed > 0) {
    for (const SuiteRun& run : runs) {
      for (const std::string& unmet : run.unmet) {
        std::fprintf(stderr, "fbn suite: FAIL %s (%s, %s): %s\n", run.scene.c_str(),
                     RunLabel(run).c_str(), run.scene_file.c_str(), unmet.c_str());
      }
    }
    throw ExitStatus(kExitExpectationsUnmet);
  }
}

}  // namespace

void AddSuiteCommand(CLI::App& app) {
  auto args = std::make_shared<SuiteArgs>();
  CLI::App* cmd = app.add_subcommand(
      "suite", "Run scenes x planners through `fbn run` in parallel and check expectations");
  cmd->footer(
      "SCENES are scene files or folders (every *.yaml in them); none: every scene of " +
      std::string(FBN_SCENES_DIR) +
      ". Each scene x planner runs as `fbn run SCENE --planner P --out DIR/SCENE/P --quiet` "
      "(stderr in DIR/SCENE/P/stderr.log) and is checked against the scene's expect block; with "
      "--seed, once per seed S as `fbn run ... --seed S --out DIR/SCENE/P/seed_S`. "
      "Writes DIR/summary.md, DIR/junit.xml, DIR/suite.json, with several planners "
      "DIR/comparison.md, and with --seed DIR/seeds.md (expectations met per scene over the "
      "seeds). --shard K/N runs the scenes i (0-based, sorted by path) with i % N == K - 1.\n"
      "Exit status: 0 every run met its expectations, 1 some did not (each named on stderr) or an "
      "internal failure, 2 bad input (nothing is written), 128 + S stopped by signal S (nothing is "
      "written). Details: docs/suite.md.");
  cmd->add_option("scenes", args->scenes, "Scene files or folders (default: the scenes folder)");
  cmd->add_option("--jobs,-j", args->jobs, "Runs at a time (default: the number of CPUs)");
  cmd->add_option("--shard", args->shard, "K/N: run only shard K of N (1 <= K <= N)");
  cmd->add_option("--junit", args->junit, "Also write the JUnit XML to FILE");
  cmd->add_option("--timeout", args->timeout_s,
                  "Seconds a run may take before it is killed and fails (default 0: no limit)");
  cmd->add_option("--planner", args->planners,
                  "df (default), potential, harmonic, astar; comma-separated or repeated")
      ->allow_extra_args(false);
  cmd->add_option("--seed", args->seeds,
                  "Noise seeds to run every scene with: S, A-B or comma-separated (default: each "
                  "scene's noise.seed)")
      ->allow_extra_args(false);
  cmd->add_option("--out", args->out, std::string(kOutFolderHelp) + "; required unless --list");
  CLI::Option* navigator = cmd->add_option(
      "--navigator", args->navigator,
      "Navigator settings file every run uses (fbn run --navigator; its planner unless --planner "
      "is given)");
  cmd->add_option("--obstacle-map", args->obstacle_map,
                  "checked (default) or basic: the map every run plans on (fbn run "
                  "--obstacle-map)")
      ->excludes(navigator);
  cmd->add_option("--odometry-noise", args->odometry_noise,
                  "T,R: the odometry noise of every scene (fbn run --odometry-noise; default: "
                  "each scene's noise.odometry)");
  cmd->add_flag("--list", args->list,
                "Print the runs the other options select (scene file, planner), run nothing");
  cmd->callback([args] { Suite(*args); });
}

}  // namespace fbn::robot
