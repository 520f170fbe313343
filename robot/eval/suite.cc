#include "robot/eval/suite.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "robot/common/input_error.h"
#include "robot/common/whole_number.h"
#include "robot/session/navigation_log.h"

namespace fbn::robot {
namespace fs = std::filesystem;
namespace {

// How long RunJobs() sleeps between looks at its children.
constexpr std::chrono::milliseconds kPollInterval(10);
// The longest excerpt of a child's stderr quoted in a failure.
constexpr std::size_t kMaxQuotedStderr = 300;
// Shown in a table cell that has no value.
constexpr const char* kNoValue = "–";

std::string Format(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, value);
  return buf;
}

std::string Quoted(std::string_view text) { return "\"" + std::string(text) + "\""; }

using IsType = bool (nlohmann::json::*)() const noexcept;

// The value of `key` in `object` when `object` is an object and `is` holds for the value.
template <typename T>
std::optional<T> Typed(const nlohmann::json& object, const char* key, IsType is) {
  if (!object.is_object()) return std::nullopt;
  const auto it = object.find(key);
  if (it == object.end() || !((*it).*is)()) return std::nullopt;
  return it->get<T>();
}

// Typed(), noting in `unmet` when the field is missing or of another type.
template <typename T>
std::optional<T> RequiredField(const nlohmann::json& metrics, const char* key, IsType is,
                               const char* type, std::vector<std::string>& unmet) {
  const std::optional<T> value = Typed<T>(metrics, key, is);
  if (!value) unmet.push_back(std::string("metrics.json: \"") + key + "\" missing or not " + type);
  return value;
}

std::optional<bool> BoolField(const nlohmann::json& metrics, const char* key,
                              std::vector<std::string>& unmet) {
  return RequiredField<bool>(metrics, key, &nlohmann::json::is_boolean, "true/false", unmet);
}

std::optional<double> NumberField(const nlohmann::json& metrics, const char* key,
                                  std::vector<std::string>& unmet) {
  return RequiredField<double>(metrics, key, &nlohmann::json::is_number, "a number", unmet);
}

// A metric of a run, if the run has metrics and the field is a number.
std::optional<double> Metric(const SuiteRun& run, const char* key) {
  if (!run.metrics) return std::nullopt;
  return Typed<double>(*run.metrics, key, &nlohmann::json::is_number);
}

std::optional<bool> BoolMetric(const SuiteRun& run, const char* key) {
  if (!run.metrics) return std::nullopt;
  return Typed<bool>(*run.metrics, key, &nlohmann::json::is_boolean);
}

// path_length_m / optimal_length_m of a run that reached the goal with a positive optimal length.
std::optional<double> PathRatio(const SuiteRun& run) {
  const std::optional<bool> reached = BoolMetric(run, "goal_reached");
  const std::optional<double> length = Metric(run, "path_length_m");
  const std::optional<double> optimal = Metric(run, "optimal_length_m");
  if (!reached.value_or(false) || !length || !optimal || !(*optimal > 0.0)) return std::nullopt;
  return *length / *optimal;
}

std::string Cell(const std::optional<double>& value, const char* format) {
  return value ? Format(format, *value) : std::string(kNoValue);
}

// Markdown table cells cannot hold '|' or line breaks.
std::string MarkdownCell(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

// The median (the mean of the middle two for an even count); nullopt when empty.
std::optional<double> MedianOrNone(std::vector<double> values) {
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  const std::size_t mid = values.size() / 2;
  return values.size() % 2 == 1 ? values[mid] : 0.5 * (values[mid - 1] + values[mid]);
}

// The first non-empty line of a file, shortened to kMaxQuotedStderr; empty if none.
std::string FirstLine(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (line.size() > kMaxQuotedStderr) line = line.substr(0, kMaxQuotedStderr) + "…";
    return line;
  }
  return {};
}

/// In the child between fork() and exec(): only async-signal-safe calls. Dies with the suite
/// (PR_SET_PDEATHSIG), so a suite killed by SIGKILL leaves no run behind; reports a failure to
/// start through `error_fd` (errno, then _exit).
[[noreturn]] void StartChild(const Job& job, char* const* argv, const sigset_t& old_mask,
                             pid_t parent, int error_fd) {
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  for (const int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaction(s, &default_action, nullptr);
  sigprocmask(SIG_SETMASK, &old_mask, nullptr);
  int error = 0;
  if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 || getppid() != parent) error = ECHILD;
  const int in = open("/dev/null", O_RDONLY);
  const int out = open(job.stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err = open(job.stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (error == 0 && (in < 0 || out < 0 || err < 0)) error = errno;
  if (error == 0 && (dup2(in, STDIN_FILENO) < 0 || dup2(out, STDOUT_FILENO) < 0 ||
                     dup2(err, STDERR_FILENO) < 0)) {
    error = errno;
  }
  if (error == 0) {
    execv(argv[0], argv);
    error = errno;
  }
  while (write(error_fd, &error, sizeof error) < 0 && errno == EINTR) {
  }
  _exit(127);
}

pid_t Spawn(const Job& job) {
  if (job.argv.empty()) throw std::invalid_argument("RunJobs: a job without argv");
  std::vector<char*> argv;
  for (const std::string& arg : job.argv) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  int error_pipe[2];
  if (pipe2(error_pipe, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("RunJobs: pipe: ") + std::strerror(errno));
  }
  // No signal handler may run in the child before it has reset them (this process's handlers
  // would clean this process's output).
  sigset_t all;
  sigset_t old_mask;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &old_mask);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) StartChild(job, argv.data(), old_mask, parent, error_pipe[1]);
  const int fork_errno = errno;
  pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
  close(error_pipe[1]);
  if (pid < 0) {
    close(error_pipe[0]);
    throw std::runtime_error(job.argv[0] + ": cannot start: fork: " + std::strerror(fork_errno));
  }
  int child_errno = 0;
  ssize_t n = 0;
  while ((n = read(error_pipe[0], &child_errno, sizeof child_errno)) < 0 && errno == EINTR) {
  }
  close(error_pipe[0]);
  if (n > 0) {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    throw std::runtime_error(job.argv[0] + ": cannot start (output to " + job.stderr_file.string() +
                             "): " + std::strerror(child_errno));
  }
  return pid;
}

}  // namespace

std::vector<fs::path> ResolveSceneFiles(const std::vector<std::string>& args,
                                        const fs::path& default_dir) {
  std::vector<std::string> sources = args;
  if (sources.empty()) sources.push_back(default_dir.string());
  std::vector<fs::path> files;
  for (const std::string& arg : sources) {
    const fs::path path(arg);
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) throw InputError(arg + ": no such scene file or folder");
    if (fs::is_regular_file(status)) {
      files.push_back(path.lexically_normal());
    } else if (fs::is_directory(status)) {
      const std::size_t before = files.size();
      fs::directory_iterator it(path, ec);
      if (ec) throw InputError(arg + ": cannot list the folder: " + ec.message());
      for (const fs::directory_entry& entry : it) {
        if (entry.is_regular_file(ec) && entry.path().extension() == ".yaml") {
          files.push_back(entry.path().lexically_normal());
        }
      }
      if (files.size() == before) throw InputError(arg + ": folder holds no *.yaml scene file");
    } else {
      throw InputError(arg + ": neither a scene file nor a folder");
    }
  }
  std::sort(files.begin(), files.end());
  std::set<fs::path> seen;
  std::vector<fs::path> unique;
  for (const fs::path& file : files) {
    if (seen.insert(fs::weakly_canonical(file)).second) unique.push_back(file);
  }
  return unique;
}

Shard ParseShard(const std::string& text) {
  const std::string expected =
      "--shard: expected K/N, whole numbers with 1 <= K <= N (e.g. 2/4), found " + Quoted(text);
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) throw InputError(expected);
  const std::optional<int> k = ParseWholeNumber<int>(std::string_view(text).substr(0, slash));
  const std::optional<int> n = ParseWholeNumber<int>(std::string_view(text).substr(slash + 1));
  if (!k || !n) throw InputError(expected);
  if (*n < 1) throw InputError(expected + ": N must be at least 1");
  if (*k < 1 || *k > *n) {
    throw InputError(expected + ": K must lie in 1.." + std::to_string(*n));
  }
  return {*k, *n};
}

bool InShard(std::size_t i, Shard shard) {
  return i % static_cast<std::size_t>(shard.count) == static_cast<std::size_t>(shard.index - 1);
}

std::vector<fs::path> SelectShard(const std::vector<fs::path>& items, Shard shard) {
  std::vector<fs::path> selected;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (InShard(i, shard)) selected.push_back(items[i]);
  }
  return selected;
}

std::vector<std::string> ParsePlanners(const std::vector<std::string>& values) {
  std::vector<std::string> planners;
  for (const std::string& value : values) {
    std::stringstream list(value);
    std::string name;
    bool any = false;
    while (std::getline(list, name, ',')) {
      any = true;
      if (std::find(std::begin(kSuitePlanners), std::end(kSuitePlanners), name) ==
          std::end(kSuitePlanners)) {
        throw InputError("--planner " + value + ": expected df, potential, harmonic or astar, " +
                         "found " + Quoted(name));
      }
      if (std::find(planners.begin(), planners.end(), name) == planners.end()) {
        planners.push_back(name);
      }
    }
    if (!any || value.back() == ',') {
      throw InputError("--planner " + Quoted(value) + ": an empty planner name");
    }
  }
  if (planners.empty()) planners.emplace_back(kDefaultSuitePlanner);
  return planners;
}

std::vector<std::uint64_t> ParseSeeds(const std::vector<std::string>& values) {
  std::vector<std::uint64_t> seeds;
  std::set<std::uint64_t> seen;
  for (const std::string& value : values) {
    const auto bad = [&](const std::string& what) {
      return InputError("--seed " + Quoted(value) + ": " + what);
    };
    std::stringstream list(value);
    std::string item;
    bool any = false;
    while (std::getline(list, item, ',')) {
      any = true;
      const std::size_t dash = item.find('-');
      const std::optional<std::uint64_t> first =
          ParseWholeNumber<std::uint64_t>(std::string_view(item).substr(0, dash));
      const std::optional<std::uint64_t> last =
          dash == std::string::npos
              ? first
              : ParseWholeNumber<std::uint64_t>(std::string_view(item).substr(dash + 1));
      if (!first || !last) {
        throw bad("expected whole numbers >= 0 or ranges A-B, found " + Quoted(item));
      }
      if (*last < *first) throw bad("the range " + Quoted(item) + " ends before it starts");
      if (*last - *first >= kMaxSuiteSeeds) {
        throw bad("more than " + std::to_string(kMaxSuiteSeeds) + " seeds");
      }
      for (std::uint64_t s = *first;; ++s) {
        if (seen.insert(s).second) seeds.push_back(s);
        if (seeds.size() > kMaxSuiteSeeds) {
          throw bad("more than " + std::to_string(kMaxSuiteSeeds) + " seeds");
        }
        if (s == *last) break;
      }
    }
    if (!any || value.back() == ',') throw bad("an empty seed");
  }
  return seeds;
}

std::vector<std::string> UnmetExpectations(const sim::Expectations& expect,
                                           const nlohmann::json& metrics) {
  if (!metrics.is_object()) {
    return {std::string("metrics.json: expected a JSON object, found ") + metrics.type_name()};
  }
  std::vector<std::string> unmet;
  if (expect.goal_reachable) {
    const std::optional<bool> reached = BoolField(metrics, "goal_reached", unmet);
    const std::optional<double> distance = NumberField(metrics, "final_distance_to_goal_m", unmet);
    if (reached && distance && (!*reached || !(*distance <= expect.goal_radius_m))) {
      unmet.push_back("goal: expected reached within " + Format("%.2f", expect.goal_radius_m) +
                      " m, measured goal_reached " + (*reached ? "true" : "false") +
                      " at a final distance of " + Format("%.2f", *distance) + " m");
    }
  } else {
    const std::optional<bool> no_path = BoolField(metrics, "no_path_reported", unmet);
    if (no_path && !*no_path) {
      unmet.push_back(
          "no path: expected the run to report that there is no path (goal_reachable false), "
          "measured no_path_reported false");
    }
  }
  if (const std::optional<double> collisions = NumberField(metrics, "collisions", unmet);
      collisions && !(*collisions <= expect.max_collisions)) {
    unmet.push_back("collisions: expected at most " + std::to_string(expect.max_collisions) +
                    ", measured " + Format("%g", *collisions));
  }
  if (const std::optional<double> cycles = NumberField(metrics, "cycles", unmet);
      cycles && !(*cycles <= expect.max_cycles)) {
    unmet.push_back("cycles: expected at most " + std::to_string(expect.max_cycles) +
                    ", measured " + Format("%g", *cycles));
  }
  return unmet;
}

std::string DescribeWaitStatus(int wait_status) {
  if (WIFEXITED(wait_status))
    return "exited with status " + std::to_string(WEXITSTATUS(wait_status));
  if (WIFSIGNALED(wait_status)) {
    const int sig = WTERMSIG(wait_status);
    const char* name = strsignal(sig);
    return "killed by signal " + std::to_string(sig) + (name ? std::string(" (") + name + ")" : "");
  }
  return "ended with wait status " + std::to_string(wait_status);
}

void CheckRun(const sim::Expectations& expect, const JobResult& result,
              const fs::path& metrics_file, const fs::path& stderr_file, SuiteRun& run) {
  run.wall_time_s = result.wall_time_s;
  run.metrics.reset();
  run.unmet.clear();
  const int status = result.wait_status;
  if (result.timed_out) {
    run.unmet.push_back("fbn run exceeded the time limit (--timeout) and was killed after " +
                        Format("%.1f", result.wall_time_s) + " s");
    return;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != kExitOk) {
    std::string message = "fbn run " + DescribeWaitStatus(status);
    const std::string first = FirstLine(stderr_file);
    message += first.empty() ? " (its stderr is empty)" : ": " + first;
    run.unmet.push_back(message);
    return;
  }
  std::ifstream in(metrics_file);
  if (!in) {
    run.unmet.push_back("metrics.json: missing (" + metrics_file.string() + " cannot be read)");
    return;
  }
  try {
    run.metrics = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    run.unmet.push_back("metrics.json: not valid JSON: " + std::string(e.what()));
    return;
  }
  run.unmet = UnmetExpectations(expect, *run.metrics);
}

std::string RunLabel(const SuiteRun& run) {
  return run.seed ? run.planner + " seed " + std::to_string(*run.seed) : run.planner;
}

std::string JunitXml(const std::vector<SuiteRun>& runs, const std::string& suite_name,
                     double total_time_s) {
  const auto failures =
      std::count_if(runs.begin(), runs.end(), [](const SuiteRun& r) { return !r.ok(); });
  std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  xml += "<testsuite name=\"" + XmlEscape(suite_name) + "\" tests=\"" +
         std::to_string(runs.size()) + "\" failures=\"" + std::to_string(failures) +
         "\" errors=\"0\" skipped=\"0\" time=\"" + Format("%.3f", total_time_s) + "\">\n";
  for (const SuiteRun& run : runs) {
    xml += "  <testcase classname=\"" + XmlEscape(run.scene) + "\" name=\"" +
           XmlEscape(RunLabel(run)) + "\" file=\"" + XmlEscape(run.scene_file.string()) +
           "\" time=\"" + Format("%.3f", run.wall_time_s) + "\"";
    if (run.ok()) {
      xml += "/>\n";
      continue;
    }
    xml += ">\n    <failure type=\"unmet expectation\" message=\"" + XmlEscape(run.unmet.front()) +
           "\">";
    for (const std::string& line : run.unmet) xml += XmlEscape(line) + "\n";
    xml += "output: " + XmlEscape(run.out_dir.string()) + "</failure>\n  </testcase>\n";
  }
  xml += "</testsuite>\n";
  return xml;
}

std::string SummaryMarkdown(const std::vector<SuiteRun>& runs) {
  const bool seeds =
      std::any_of(runs.begin(), runs.end(), [](const SuiteRun& r) { return r.seed.has_value(); });
  std::string md = std::string("| scene | planner | ") + (seeds ? "seed | " : "") +
                   "result | goal reached | final distance m | collisions | cycles | "
                   "path m | optimal m | time s |\n"
                   "|---|---|" +
                   (seeds ? "---:|" : "") + "---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const SuiteRun& run : runs) {
    const std::optional<bool> reached = BoolMetric(run, "goal_reached");
    md += "| " + MarkdownCell(run.scene) + " | " + MarkdownCell(run.planner) + " | " +
          (seeds ? (run.seed ? std::to_string(*run.seed) : std::string(kNoValue)) + " | " : "") +
          (run.ok() ? "ok" : "**FAIL**") + " | " +
          (reached ? (*reached ? "yes" : "no") : std::string(kNoValue)) + " | " +
          Cell(Metric(run, "final_distance_to_goal_m"), "%.2f") + " | " +
          Cell(Metric(run, "collisions"), "%g") + " | " + Cell(Metric(run, "cycles"), "%g") +
          " | " + Cell(Metric(run, "path_length_m"), "%.2f") + " | " +
          Cell(Metric(run, "optimal_length_m"), "%.2f") + " | " + Format("%.1f", run.wall_time_s) +
          " |\n";
  }
  bool header = false;
  for (const SuiteRun& run : runs) {
    for (const std::string& unmet : run.unmet) {
      if (!header) md += "\nUnmet expectations:\n\n";
      header = true;
      md += "- " + run.scene + " (" + RunLabel(run) + "): " + unmet + "\n";
    }
  }
  return md;
}

std::string SeedsMarkdown(const std::vector<SuiteRun>& runs,
                          const std::vector<std::string>& planners) {
  std::vector<std::string> scenes;
  for (const SuiteRun& run : runs) {
    if (std::find(scenes.begin(), scenes.end(), run.scene) == scenes.end()) {
      scenes.push_back(run.scene);
    }
  }
  std::string md = "| scene |";
  std::string rule = "|---|";
  for (const std::string& planner : planners) {
    md += " " + MarkdownCell(planner) + " met |";
    rule += "---:|";
  }
  md += "\n" + rule + "\n";
  std::vector<int> total_met(planners.size(), 0), total_runs(planners.size(), 0);
  const auto row = [&](const std::string& name, const std::vector<int>& met,
                       const std::vector<int>& count) {
    md += "| " + name + " |";
    for (std::size_t p = 0; p < planners.size(); ++p) {
      md += " " + std::to_string(met[p]) + "/" + std::to_string(count[p]) + " |";
    }
    md += "\n";
  };
  for (const std::string& scene : scenes) {
    std::vector<int> met(planners.size(), 0), count(planners.size(), 0);
    for (const SuiteRun& run : runs) {
      const auto p = std::find(planners.begin(), planners.end(), run.planner) - planners.begin();
      if (run.scene != scene || p == static_cast<std::ptrdiff_t>(planners.size())) continue;
      ++count[p];
      ++total_runs[p];
      if (run.ok()) {
        ++met[p];
        ++total_met[p];
      }
    }
    row(MarkdownCell(scene), met, count);
  }
  row("**all**", total_met, total_runs);
  return md;
}

std::string ComparisonMarkdown(const std::vector<SuiteRun>& runs,
                               const std::vector<std::string>& planners) {
  std::string md =
      "| planner | runs | success | expectations met | goal reached | collisions | "
      "path / optimal (median) | run time s (median) |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& planner : planners) {
    int count = 0, success = 0, met = 0, reached = 0;
    double collisions = 0.0;
    std::vector<double> ratios, times;
    for (const SuiteRun& run : runs) {
      if (run.planner != planner) continue;
      ++count;
      success += BoolMetric(run, "success").value_or(false) ? 1 : 0;
      met += run.ok() ? 1 : 0;
      reached += BoolMetric(run, "goal_reached").value_or(false) ? 1 : 0;
      collisions += Metric(run, "collisions").value_or(0.0);
      if (const std::optional<double> ratio = PathRatio(run)) ratios.push_back(*ratio);
      if (const std::optional<double> time = Metric(run, "wall_time_s")) times.push_back(*time);
    }
    md += "| " + MarkdownCell(planner) + " | " + std::to_string(count) + " | " +
          std::to_string(success) + " | " + std::to_string(met) + " | " + std::to_string(reached) +
          " | " + Format("%g", collisions) + " | " + Cell(MedianOrNone(ratios), "%.3f") + " | " +
          Cell(MedianOrNone(times), "%.1f") + " |\n";
  }
  return md;
}

std::vector<JobResult> RunJobs(const std::vector<Job>& jobs, int max_parallel,
                               const JobEvents& events, std::chrono::milliseconds tick) {
  if (max_parallel < 1) throw std::invalid_argument("RunJobs: max_parallel must be >= 1");
  using Clock = std::chrono::steady_clock;
  struct Running {
    pid_t pid;
    std::size_t job;
    Clock::time_point start;
    bool killed = false;  // for its timeout: sent SIGTERM, then SIGKILL after its grace
    Clock::time_point killed_at;
  };
  // Leaves no child behind when an exception ends the loop.
  struct Reaper {
    std::vector<Running> running;
    ~Reaper() {
      for (const Running& r : running) kill(r.pid, SIGTERM);
      for (const Running& r : running) {
        int status = 0;
        while (waitpid(r.pid, &status, 0) < 0 && errno == EINTR) {
        }
      }
    }
  } reaper;
  std::vector<Running>& running = reaper.running;
  std::vector<JobResult> results(jobs.size());
  std::size_t next = 0;
  Clock::time_point last_tick = Clock::now();
  const auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  while (!running.empty() || next < jobs.size()) {
    if (events.stop && events.stop()) {
      throw JobsStopped("stopped with " + std::to_string(running.size()) + " job(s) running and " +
                        std::to_string(jobs.size() - next) + " not started");
    }
    while (next < jobs.size() && running.size() < static_cast<std::size_t>(max_parallel)) {
      running.push_back({Spawn(jobs[next]), next, Clock::now(), false, {}});
      if (events.on_start) events.on_start(next);
      ++next;
    }
    bool finished = false;
    for (auto it = running.begin(); it != running.end();) {
      const double timeout_s = jobs[it->job].timeout_s;
      if (timeout_s > 0.0 && !it->killed && seconds_since(it->start) > timeout_s) {
        kill(it->pid, SIGTERM);  // fbn run removes its staging and ends
        it->killed = true;
        it->killed_at = Clock::now();
      }
      if (it->killed && seconds_since(it->killed_at) > jobs[it->job].kill_grace_s) {
        kill(it->pid, SIGKILL);
      }
      int status = 0;
      const pid_t r = waitpid(it->pid, &status, WNOHANG);
      if (r == 0 || (r < 0 && errno == EINTR)) {
        ++it;
        continue;
      }
      if (r < 0) {
        throw std::runtime_error("waitpid(" + std::to_string(it->pid) +
                                 "): " + std::strerror(errno));
      }
      const std::size_t job = it->job;
      results[job] = {status, seconds_since(it->start), it->killed};
      it = running.erase(it);
      finished = true;
      if (events.on_finish) events.on_finish(job, results[job]);
    }
    if (finished || running.empty()) continue;
    if (Clock::now() - last_tick >= tick) {
      last_tick = Clock::now();
      if (events.on_tick) events.on_tick();
    }
    std::this_thread::sleep_for(kPollInterval);
  }
  return results;
}

}  // namespace fbn::robot
