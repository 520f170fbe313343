#pragma once
/// @file
/// The pieces of `fbn suite` (docs/suite.md): which scene files to run, the shard of them this
/// process runs, the planners, the child processes, the check of each run's metrics.json against
/// its scene's expectations, and the reports (markdown tables, JUnit XML).
///
/// Everything here but RunJobs() is a pure function of its arguments; bad user input throws
/// InputError (robot/cli/cli.h) with a message naming the option or file.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/scene.h"

namespace fbn::robot {

/// The planners `fbn run --planner` accepts, in the order the reports list them.
inline constexpr std::string_view kSuitePlanners[] = {"df", "potential", "harmonic", "astar"};
inline constexpr std::string_view kDefaultSuitePlanner = "df";

/// The scene files named by `args`, sorted by path and without repeats (compared as canonical
/// paths). An argument is a scene file or a folder, which stands for every `*.yaml` directly in
/// it. No arguments stands for `default_dir`. Throws InputError naming an argument that does not
/// exist, is neither a file nor a folder, or is a folder without `*.yaml`.
std::vector<std::filesystem::path> ResolveSceneFiles(const std::vector<std::string>& args,
                                                     const std::filesystem::path& default_dir);

/// Shard K of N (1 ≤ K ≤ N): item i (0-based) of the sorted list belongs to it iff i % N == K − 1.
/// The N shards of a list are pairwise disjoint and together hold every item.
struct Shard {
  int index = 1;  ///< K, 1-based
  int count = 1;  ///< N
};

/// Parses "K/N" (decimal integers, 1 ≤ K ≤ N); throws InputError naming --shard and the text.
Shard ParseShard(const std::string& text);

/// Whether item i (0-based) of a sorted list belongs to `shard`.
bool InShard(std::size_t i, Shard shard);

/// The items of `items` that belong to `shard`, in their order.
std::vector<std::filesystem::path> SelectShard(const std::vector<std::filesystem::path>& items,
                                               Shard shard);

/// The planners of the --planner values: each value one name or a comma-separated list; repeats
/// dropped, first mention kept; no values gives {kDefaultSuitePlanner}. Throws InputError naming
/// an unknown or empty name.
std::vector<std::string> ParsePlanners(const std::vector<std::string>& values);

/// The most seeds one suite takes (a guard against a mistyped range).
inline constexpr std::size_t kMaxSuiteSeeds = 1000;

/// The noise seeds of the --seed values: each value a whole number, a range A-B (A ≤ B, both
/// included) or a comma-separated list of these; repeats dropped, first mention kept. No values
/// gives none: every run keeps its scene's noise.seed. Throws InputError naming --seed and the
/// text for anything else, or for more than kMaxSuiteSeeds seeds.
std::vector<std::uint64_t> ParseSeeds(const std::vector<std::string>& values);

/// The expectations of `expect` that the metrics of one `fbn run` (its metrics.json, docs/suite.md)
/// do not meet, each a sentence naming what was expected and what was measured:
///  - goal_reachable true: goal_reached and final_distance_to_goal_m ≤ goal_radius_m;
///  - goal_reachable false: no_path_reported;
///  - collisions ≤ max_collisions; cycles ≤ max_cycles.
/// A field that these rules need and that is missing or of the wrong type is itself an unmet
/// expectation naming the field. Empty: every expectation met.
std::vector<std::string> UnmetExpectations(const sim::Expectations& expect,
                                           const nlohmann::json& metrics);

/// Describes a waitpid() status for people: "exited with status 2", "killed by signal 9 (Killed)".
std::string DescribeWaitStatus(int wait_status);

/// The outcome of one scene × planner run of the suite.
struct SuiteRun {
  std::string scene;    ///< the scene's name (its `name:` field)
  std::string planner;  ///< as passed to `fbn run --planner`
  /// As passed to `fbn run --seed`; none: the scene's own noise.seed.
  std::optional<std::uint64_t> seed;
  std::filesystem::path scene_file;
  /// Relative to the suite's output folder: SCENE/PLANNER, or SCENE/PLANNER/seed_S with a seed.
  std::filesystem::path out_dir;
  double wall_time_s = 0.0;               ///< of the child process, measured by the suite
  std::optional<nlohmann::json> metrics;  ///< metrics.json, when it was read and parsed
  std::vector<std::string> unmet;         ///< empty: the run met every expectation
  bool ok() const { return unmet.empty(); }
};

/// The planner, and the seed when the run has one: "df", "df seed 3".
std::string RunLabel(const SuiteRun& run);

/// JUnit XML: one <testsuite name="suite_name"> with one <testcase classname="SCENE"
/// name="RunLabel()" time="S"> per run; a run with unmet expectations holds one <failure
/// message="first unmet expectation"> whose text lists all of them.
std::string JunitXml(const std::vector<SuiteRun>& runs, const std::string& suite_name,
                     double total_time_s);

/// A markdown table, one row per run (scene, planner, seed when any run has one, result, goal
/// reached, final distance, collisions, cycles, path length / optimal length, time), then one
/// line per unmet expectation.
std::string SummaryMarkdown(const std::vector<SuiteRun>& runs);

/// A markdown table, one row per planner of `planners`: its runs, runs whose metrics say
/// `success`, runs that met every expectation, runs that reached the goal, total collisions,
/// median of path_length_m / optimal_length_m over the runs that reached the goal with a positive
/// optimal length, median of the runs' own wall_time_s (process start-up not included).
std::string ComparisonMarkdown(const std::vector<SuiteRun>& runs,
                               const std::vector<std::string>& planners);

/// A markdown table of how robust each scene's result is: one row per scene (in the order the
/// runs first name them), one column per planner of `planners` holding "k/n", the runs of that
/// scene and planner (one a seed) that met every expectation; a last row totals each column.
std::string SeedsMarkdown(const std::vector<SuiteRun>& runs,
                          const std::vector<std::string>& planners);

/// One child process: argv[0] is the executable's path (not searched in PATH); stdin is
/// /dev/null, stdout and stderr go to the files (created or truncated). The child is sent
/// SIGTERM when the process that started it dies (PR_SET_PDEATHSIG), however it dies.
struct Job {
  std::vector<std::string> argv;
  std::filesystem::path stdout_file;
  std::filesystem::path stderr_file;
  /// > 0: when it runs longer it is sent SIGTERM (fbn run then removes its staging and ends),
  /// and SIGKILL kill_grace_s later if it still runs; 0: no limit.
  double timeout_s = 0.0;
  double kill_grace_s = 5.0;
};

struct JobResult {
  int wait_status = 0;  ///< as waitpid() reports it
  double wall_time_s = 0.0;
  bool timed_out = false;  ///< killed for running longer than Job::timeout_s
};

/// Callbacks of RunJobs(), each optional; called on the calling thread.
struct JobEvents {
  std::function<void(std::size_t job)> on_start;
  std::function<void(std::size_t job, const JobResult& result)> on_finish;
  std::function<void()> on_tick;  ///< about every `tick` while jobs run and none finished
  /// Asked between looks at the children; true stops RunJobs (JobsStopped).
  std::function<bool()> stop;
};

/// Checks a finished child `fbn run`: one that was killed for its timeout, exited non-zero or
/// died of a signal has an unmet expectation naming that (with the first line of `stderr_file`,
/// if any); so has a missing or unparsable `metrics_file`; else UnmetExpectations(). Sets
/// `run.wall_time_s`, `run.metrics` and `run.unmet`.
void CheckRun(const sim::Expectations& expect, const JobResult& result,
              const std::filesystem::path& metrics_file, const std::filesystem::path& stderr_file,
              SuiteRun& run);

/// RunJobs() was stopped by JobEvents::stop.
class JobsStopped : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs the jobs, in their order, at most `max_parallel` (≥ 1) at a time, and returns their
/// results by index. Throws JobsStopped when JobEvents::stop says so, std::runtime_error when a
/// process cannot be started or waited for, and passes on what a callback throws; in every such
/// case the children still running are sent SIGTERM and waited for before the exception leaves.
std::vector<JobResult> RunJobs(const std::vector<Job>& jobs, int max_parallel,
                               const JobEvents& events,
                               std::chrono::milliseconds tick = std::chrono::milliseconds(100));

}  // namespace fbn::robot
