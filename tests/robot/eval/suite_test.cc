// fbn suite: sharding, scene lists, expectation checks, reports, the process pool, and the
// command as a user runs it (bad input; with `fbn run` built, the must-show runs).
#include "robot/eval/suite.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "robot/common/input_error.h"
#include "robot/session/navigation_log.h"
#include "tests/robot/run_fbn.h"

namespace {

namespace fs = std::filesystem;
using fbn::robot::ComparisonMarkdown;
using fbn::robot::InputError;
using fbn::robot::Job;
using fbn::robot::JobEvents;
using fbn::robot::JobResult;
using fbn::robot::Shard;
using fbn::robot::SuiteRun;
using fbn::sim::Expectations;

constexpr int kExitOk = 0;
constexpr int kExitUnmet = 1;
constexpr int kExitBadInput = 2;
// Each sleeping job of the process-pool tests, and how much of a second job's time jobs 2 must
// save at least (scheduling on a loaded machine takes some).
constexpr double kSleep_s = 0.4;
constexpr double kMinSaving_s = 0.5 * kSleep_s;
// Bounds each real `fbn run` of the command tests, so that a hanging run fails instead of
// blocking the test (the paper's scene must take at most 5 s).
const std::string kRunTimeout = " --timeout 120";

const fs::path kSourceDir = FBN_SOURCE_DIR;
const fs::path kScenesDir = kSourceDir / "scenes";
const fs::path kFailingScene = kSourceDir / "tests/data/suite/impossible_expectation.yaml";

fs::path FreshTempDir() {
  const fs::path dir = fs::temp_directory_path() / ("fbn_suite_test_" + std::to_string(getpid())) /
                       ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<fs::path> Names(int count) {
  std::vector<fs::path> names;
  for (int i = 0; i < count; ++i) names.push_back("scene_" + std::to_string(100 + i) + ".yaml");
  return names;
}

using fbn::test::CountOccurrences;

// The values of attribute `name` in `xml`, entities decoded: a scan, enough for our writer.
std::vector<std::string> AttributeValues(const std::string& xml, const std::string& name) {
  std::vector<std::string> values;
  const std::string key = " " + name + "=\"";
  for (std::size_t at = xml.find(key); at != std::string::npos; at = xml.find(key, at + 1)) {
    const std::size_t begin = at + key.size();
    const std::string raw = xml.substr(begin, xml.find('"', begin) - begin);
    std::string value;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] != '&') {
        value += raw[i];
        continue;
      }
      const std::size_t semi = raw.find(';', i);
      const std::string entity = raw.substr(i, semi - i + 1);
      value += entity == "&amp;"    ? '&'
               : entity == "&lt;"   ? '<'
               : entity == "&gt;"   ? '>'
               : entity == "&quot;" ? '"'
               : entity == "&apos;" ? '\''
                                    : '#';
      i = semi;
    }
    values.push_back(value);
  }
  return values;
}

nlohmann::json Metrics(const std::string& text) { return nlohmann::json::parse(text); }

// A metrics.json as `fbn run` writes it for a run that reached the goal cleanly.
const char* const kGoodMetrics = R"({"scene": "paper_room", "planner": "df", "success": true,
  "goal_reached": true, "no_path_reported": false, "final_distance_to_goal_m": 0.12,
  "collisions": 0, "bumps": 0, "cycles": 7, "path_length_m": 5.3, "optimal_length_m": 5.0,
  "wall_time_s": 2.1})";

TEST(SuiteShard, ParsesValidAndRejectsMalformed) {
  const Shard s = fbn::robot::ParseShard("2/5");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_EQ(fbn::robot::ParseShard("1/1").count, 1);
  for (const char* bad : {"0/2", "3/2", "x/y", "1/0", "0/0", "-1/2", "1", "/2", "1/", "1/2/3",
                          " 1/2", "1/2 ", "+1/2", "99999999999/2", ""}) {
    try {
      fbn::robot::ParseShard(bad);
      ADD_FAILURE() << "accepted \"" << bad << "\"";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--shard"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(std::string("\"") + bad + "\""), std::string::npos)
          << e.what();
    }
  }
}

TEST(SuiteShard, PartitionsExactly) {
  for (int size : {0, 1, 2, 3, 5, 7, 14, 31}) {
    const std::vector<fs::path> all = Names(size);
    for (int n = 1; n <= 5; ++n) {
      std::multiset<fs::path> together;
      std::size_t smallest = all.size(), largest = 0;
      for (int k = 1; k <= n; ++k) {
        const std::vector<fs::path> part = fbn::robot::SelectShard(all, {k, n});
        EXPECT_TRUE(std::is_sorted(part.begin(), part.end())) << k << "/" << n;
        together.insert(part.begin(), part.end());
        smallest = std::min(smallest, part.size());
        largest = std::max(largest, part.size());
      }
      // Every item exactly once (disjoint and complete), and the shards balanced.
      EXPECT_EQ(together, std::multiset<fs::path>(all.begin(), all.end()))
          << size << " items, " << n << " shards";
      EXPECT_LE(largest - std::min(smallest, largest), 1u) << size << " items, " << n;
    }
  }
}

TEST(SuiteScenes, ResolvesFilesAndFoldersSortedWithoutRepeats) {
  const fs::path dir = FreshTempDir();
  fs::create_directories(dir / "set");
  for (const char* name : {"b.yaml", "a.yaml", "notes.txt"}) std::ofstream(dir / "set" / name);
  std::ofstream(dir / "z.yaml");
  const std::vector<fs::path> files = fbn::robot::ResolveSceneFiles(
      {(dir / "z.yaml").string(), (dir / "set").string(), (dir / "set/a.yaml").string(),
       (dir / "set/../set/b.yaml").string()},
      kScenesDir);
  const std::vector<fs::path> expected = {dir / "set/a.yaml", dir / "set/b.yaml", dir / "z.yaml"};
  EXPECT_EQ(files, expected);

  const std::vector<fs::path> defaults = fbn::robot::ResolveSceneFiles({}, kScenesDir);
  std::vector<fs::path> listed;
  for (const auto& entry : fs::directory_iterator(kScenesDir)) {
    if (entry.path().extension() == ".yaml") listed.push_back(entry.path());
  }
  std::sort(listed.begin(), listed.end());
  EXPECT_EQ(defaults, listed);

  fs::create_directories(dir / "empty");
  for (const fs::path& bad : {dir / "missing.yaml", dir / "empty"}) {
    try {
      fbn::robot::ResolveSceneFiles({bad.string()}, kScenesDir);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
    }
  }
}

TEST(SuitePlanners, CommaListsRepeatsAndDefault) {
  EXPECT_EQ(fbn::robot::ParsePlanners({}), std::vector<std::string>{"df"});
  EXPECT_EQ(fbn::robot::ParsePlanners({"astar,df", "potential", "df"}),
            (std::vector<std::string>{"astar", "df", "potential"}));
  for (const char* bad : {"rrt", "df,", "df,,astar", "", "DF"}) {
    EXPECT_THROW(fbn::robot::ParsePlanners({bad}), InputError) << bad;
  }
}

TEST(SuiteSeeds, ListsRangesRepeatsAndNone) {
  using Seeds = std::vector<std::uint64_t>;
  EXPECT_EQ(fbn::robot::ParseSeeds({}), Seeds{});
  EXPECT_EQ(fbn::robot::ParseSeeds({"3,1-2", "2", "0"}), (Seeds{3, 1, 2, 0}));
  EXPECT_EQ(fbn::robot::ParseSeeds({"7-7"}), Seeds{7});
  EXPECT_EQ(fbn::robot::ParseSeeds({"18446744073709551615"}), Seeds{18446744073709551615u});
  EXPECT_EQ(fbn::robot::ParseSeeds({"1-1000"}).size(), fbn::robot::kMaxSuiteSeeds);
  for (const char* bad : {"", "x", "1,", ",1", "1,,2", "-1", "1-", "3-1", "1-2-3", "+1", " 1",
                          "1.5", "18446744073709551616", "0-1000", "1-600,601-1001"}) {
    try {
      fbn::robot::ParseSeeds({bad});
      ADD_FAILURE() << "accepted \"" << bad << "\"";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("--seed \"") + bad + "\""),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(SuiteExpectations, GoodRunMeetsAll) {
  EXPECT_TRUE(fbn::robot::UnmetExpectations(Expectations{}, Metrics(kGoodMetrics)).empty());
}

TEST(SuiteExpectations, GoalNotReachedOrTooFar) {
  nlohmann::json m = Metrics(kGoodMetrics);
  m["goal_reached"] = false;
  std::vector<std::string> unmet = fbn::robot::UnmetExpectations(Expectations{}, m);
  ASSERT_EQ(unmet.size(), 1u);
  EXPECT_NE(unmet[0].find("goal: expected reached within 0.25 m"), std::string::npos) << unmet[0];
  EXPECT_NE(unmet[0].find("goal_reached false"), std::string::npos) << unmet[0];

  m = Metrics(kGoodMetrics);
  m["final_distance_to_goal_m"] = 0.31;
  unmet = fbn::robot::UnmetExpectations(Expectations{}, m);
  ASSERT_EQ(unmet.size(), 1u);
  EXPECT_NE(unmet[0].find("0.31 m"), std::string::npos) << unmet[0];

  Expectations wide;
  wide.goal_radius_m = 0.35;
  EXPECT_TRUE(fbn::robot::UnmetExpectations(wide, m).empty());
}

TEST(SuiteExpectations, UnreachableGoalNeedsNoPathReport) {
  Expectations unreachable;
  unreachable.goal_reachable = false;
  const nlohmann::json reported = Metrics(R"({"goal_reached": false, "no_path_reported": true,
      "final_distance_to_goal_m": 4.5, "collisions": 0, "cycles": 2})");
  EXPECT_TRUE(fbn::robot::UnmetExpectations(unreachable, reported).empty());
  const std::vector<std::string> unmet =
      fbn::robot::UnmetExpectations(unreachable, Metrics(kGoodMetrics));
  ASSERT_EQ(unmet.size(), 1u);
  EXPECT_NE(unmet[0].find("no path"), std::string::npos) << unmet[0];
  EXPECT_NE(unmet[0].find("no_path_reported false"), std::string::npos) << unmet[0];
}

TEST(SuiteExpectations, CollisionsAndCyclesBounds) {
  Expectations expect;
  expect.max_collisions = 1;
  expect.max_cycles = 7;
  nlohmann::json m = Metrics(kGoodMetrics);
  m["collisions"] = 1;
  EXPECT_TRUE(fbn::robot::UnmetExpectations(expect, m).empty());  // both at their bound
  m["collisions"] = 2;
  m["cycles"] = 8;
  const std::vector<std::string> unmet = fbn::robot::UnmetExpectations(expect, m);
  ASSERT_EQ(unmet.size(), 2u);
  EXPECT_EQ(unmet[0], "collisions: expected at most 1, measured 2");
  EXPECT_EQ(unmet[1], "cycles: expected at most 7, measured 8");
}

TEST(SuiteExpectations, MissingOrMistypedFieldsAreUnmet) {
  const std::vector<std::string> unmet = fbn::robot::UnmetExpectations(
      Expectations{}, Metrics(R"({"goal_reached": "yes", "collisions": null, "cycles": 3})"));
  ASSERT_EQ(unmet.size(), 3u);
  EXPECT_NE(unmet[0].find("\"goal_reached\" missing or not true/false"), std::string::npos);
  EXPECT_NE(unmet[1].find("\"final_distance_to_goal_m\" missing"), std::string::npos);
  EXPECT_NE(unmet[2].find("\"collisions\" missing or not a number"), std::string::npos);
  const std::vector<std::string> not_object =
      fbn::robot::UnmetExpectations(Expectations{}, Metrics("[1, 2]"));
  ASSERT_EQ(not_object.size(), 1u);
  EXPECT_NE(not_object[0].find("expected a JSON object, found array"), std::string::npos);
}

TEST(SuiteCheckRun, ChildFailuresAndBadMetricsFiles) {
  const fs::path dir = FreshTempDir();
  const fs::path metrics = dir / "metrics.json";
  const fs::path err = dir / "stderr.log";
  std::ofstream(err) << "\n  \nfbn: bad scene: something\nsecond line\n";
  SuiteRun run;
  const int exited_2 = 2 << 8;  // the waitpid status of exit(2)
  fbn::robot::CheckRun(Expectations{}, {exited_2, 1.5}, metrics, err, run);
  EXPECT_EQ(run.wall_time_s, 1.5);
  ASSERT_EQ(run.unmet.size(), 1u);
  EXPECT_EQ(run.unmet[0], "fbn run exited with status 2: fbn: bad scene: something");

  const int killed = SIGKILL;  // the waitpid status of a SIGKILL
  fbn::robot::CheckRun(Expectations{}, {killed}, metrics, err, run);
  ASSERT_EQ(run.unmet.size(), 1u);
  EXPECT_NE(run.unmet[0].find("killed by signal 9"), std::string::npos) << run.unmet[0];

  fbn::robot::CheckRun(Expectations{}, {killed, 3.0, true}, metrics, err, run);
  ASSERT_EQ(run.unmet.size(), 1u);
  EXPECT_NE(run.unmet[0].find("time limit (--timeout) and was killed after 3.0 s"),
            std::string::npos)
      << run.unmet[0];

  fbn::robot::CheckRun(Expectations{}, {}, metrics, err, run);
  ASSERT_EQ(run.unmet.size(), 1u);
  EXPECT_NE(run.unmet[0].find("metrics.json: missing"), std::string::npos) << run.unmet[0];

  std::ofstream(metrics) << R"({"goal_reached": tru)";
  fbn::robot::CheckRun(Expectations{}, {}, metrics, err, run);
  ASSERT_EQ(run.unmet.size(), 1u);
  EXPECT_NE(run.unmet[0].find("metrics.json: not valid JSON"), std::string::npos) << run.unmet[0];

  std::ofstream(metrics) << kGoodMetrics;
  fbn::robot::CheckRun(Expectations{}, {}, metrics, err, run);
  EXPECT_TRUE(run.ok()) << run.unmet.front();
  ASSERT_TRUE(run.metrics.has_value());
  EXPECT_EQ((*run.metrics)["cycles"], 7);
}

std::vector<SuiteRun> SampleRuns() {
  SuiteRun good;
  good.scene = "paper_room";
  good.planner = "df";
  good.wall_time_s = 2.0;
  good.metrics = Metrics(kGoodMetrics);
  SuiteRun bad = good;
  bad.scene = "trap <\"&'>";
  bad.planner = "potential";
  bad.wall_time_s = 4.0;
  bad.metrics = Metrics(
      R"({"success": false, "goal_reached": false, "final_distance_to_goal_m": 2.0,
          "collisions": 3, "cycles": 20, "path_length_m": 9.0, "optimal_length_m": 5.0,
          "wall_time_s": 3.5})");
  bad.unmet = {"goal: expected <0.25 m & \"reached\"",
               "collisions: expected at most 0, measured 3"};
  SuiteRun astar = good;
  astar.planner = "astar";
  astar.wall_time_s = 1.0;
  astar.metrics->at("path_length_m") = 5.0;
  astar.metrics->at("wall_time_s") = 0.7;
  astar.metrics->at("success") = false;
  return {good, bad, astar};
}

TEST(SuiteReports, JunitXmlParsesBack) {
  const std::vector<SuiteRun> runs = SampleRuns();
  const std::string xml = fbn::robot::JunitXml(runs, "fbn suite 1/2", 7.25);
  EXPECT_EQ(xml.rfind("<?xml", 0), 0u);
  EXPECT_EQ(CountOccurrences(xml, "<testsuite "), 1u);
  EXPECT_EQ(CountOccurrences(xml, "</testsuite>"), 1u);
  EXPECT_EQ(CountOccurrences(xml, "<testcase "), runs.size());
  EXPECT_EQ(CountOccurrences(xml, "<failure "), 1u);
  EXPECT_EQ(AttributeValues(xml, "tests"), std::vector<std::string>{"3"});
  EXPECT_EQ(AttributeValues(xml, "failures"), std::vector<std::string>{"1"});
  EXPECT_EQ(AttributeValues(xml, "classname"),
            (std::vector<std::string>{"paper_room", "trap <\"&'>", "paper_room"}));
  EXPECT_EQ(AttributeValues(xml, "message"), std::vector<std::string>{runs[1].unmet[0]});
  EXPECT_EQ(AttributeValues(xml, "time"),
            (std::vector<std::string>{"7.250", "2.000", "4.000", "1.000"}));
  // No raw markup characters from the data: every '<' opens one of our elements.
  for (std::size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
    const std::string tag = xml.substr(at, std::string("</testsuite").size());
    EXPECT_TRUE(tag.rfind("<?xml", 0) == 0 || tag.rfind("<testsuite", 0) == 0 ||
                tag.rfind("</testsuite", 0) == 0 || tag.rfind("<testcase", 0) == 0 ||
                tag.rfind("</testcase", 0) == 0 || tag.rfind("<failure", 0) == 0 ||
                tag.rfind("</failure", 0) == 0)
        << tag;
  }
  EXPECT_NE(xml.find("collisions: expected at most 0, measured 3\n"), std::string::npos);
  EXPECT_EQ(fbn::robot::XmlEscape(std::string("a\x01"
                                              "b\tc")),
            "a?b\tc");
}

// Runs of two scenes with seeds 1 and 2 under df, one of which fails.
std::vector<SuiteRun> SeededRuns() {
  std::vector<SuiteRun> runs;
  for (const char* scene : {"paper_room", "u_trap"}) {
    for (std::uint64_t seed : {1, 2}) {
      SuiteRun run;
      run.scene = scene;
      run.planner = "df";
      run.seed = seed;
      run.wall_time_s = 1.0;
      run.metrics = Metrics(kGoodMetrics);
      runs.push_back(run);
    }
  }
  runs[3].unmet = {"collisions: expected at most 0, measured 1"};
  return runs;
}

TEST(SuiteReports, SeedsNameTheRunsAndAreTabled) {
  const std::vector<SuiteRun> runs = SeededRuns();
  EXPECT_EQ(fbn::robot::RunLabel(runs[1]), "df seed 2");
  EXPECT_EQ(fbn::robot::RunLabel(SampleRuns()[0]), "df");
  const std::string xml = fbn::robot::JunitXml(runs, "fbn suite", 4.0);
  EXPECT_EQ(
      AttributeValues(xml, "name"),
      (std::vector<std::string>{"fbn suite", "df seed 1", "df seed 2", "df seed 1", "df seed 2"}));
  const std::string summary = fbn::robot::SummaryMarkdown(runs);
  EXPECT_NE(summary.find("| scene | planner | seed | result |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("| u_trap | df | 2 | **FAIL** | yes |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("- u_trap (df seed 2): collisions"), std::string::npos) << summary;
  // Without seeds there is no seed column.
  EXPECT_EQ(fbn::robot::SummaryMarkdown(SampleRuns()).find("seed"), std::string::npos);

  const std::string table = fbn::robot::SeedsMarkdown(runs, {"df", "astar"});
  EXPECT_NE(table.find("| scene | df met | astar met |"), std::string::npos) << table;
  EXPECT_NE(table.find("| paper_room | 2/2 | 0/0 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| u_trap | 1/2 | 0/0 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| **all** | 3/4 | 0/0 |"), std::string::npos) << table;
}

TEST(SuiteReports, SummaryAndComparisonTables) {
  const std::vector<SuiteRun> runs = SampleRuns();
  const std::string summary = fbn::robot::SummaryMarkdown(runs);
  EXPECT_EQ(CountOccurrences(summary, "\n| "),
            runs.size());  // one row per run after the header row
  EXPECT_NE(summary.find("| paper_room | df | ok | yes | 0.12 | 0 | 7 | 5.30 | 5.00 | 2.0 |"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("| trap <\"&'> | potential | **FAIL** | no |"), std::string::npos);
  EXPECT_NE(summary.find("- trap <\"&'> (potential): collisions: expected at most 0"),
            std::string::npos);

  const std::string table = ComparisonMarkdown(runs, {"df", "potential", "astar", "harmonic"});
  // df: 5.3 / 5.0; potential never reached the goal, so it has no ratio; astar's metrics say no
  // success while its expectations hold; harmonic had no run. Times are the metrics' own.
  EXPECT_NE(table.find("| df | 1 | 1 | 1 | 1 | 0 | 1.060 | 2.1 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| potential | 1 | 0 | 0 | 0 | 3 | – | 3.5 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| astar | 1 | 0 | 1 | 1 | 0 | 1.000 | 0.7 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| harmonic | 0 | 0 | 0 | 0 | 0 | – | – |"), std::string::npos) << table;
}

Job Shell(const fs::path& dir, int i, const std::string& script) {
  return {{"/bin/sh", "-c", script},
          dir / ("out_" + std::to_string(i)),
          dir / ("err_" + std::to_string(i))};
}

TEST(SuiteJobs, AtMostNAtOnceOutputsCapturedStatusesKept) {
  const fs::path dir = FreshTempDir();
  std::vector<Job> jobs;
  for (int i = 0; i < 5; ++i) {
    jobs.push_back(Shell(dir, i,
                         "sleep 0.1; echo out" + std::to_string(i) + "; echo err" +
                             std::to_string(i) + " >&2; exit " + std::to_string(i)));
  }
  int running = 0, most = 0;
  std::vector<std::size_t> finished;
  JobEvents events;
  events.on_start = [&](std::size_t) { most = std::max(most, ++running); };
  events.on_finish = [&](std::size_t i, const JobResult&) {
    --running;
    finished.push_back(i);
  };
  const std::vector<JobResult> results = fbn::robot::RunJobs(jobs, 2, events);
  EXPECT_EQ(most, 2);
  EXPECT_EQ(finished.size(), jobs.size());
  ASSERT_EQ(results.size(), jobs.size());
  for (int i = 0; i < 5; ++i) {
    EXPECT_TRUE(WIFEXITED(results[i].wait_status));
    EXPECT_EQ(WEXITSTATUS(results[i].wait_status), i);
    EXPECT_GE(results[i].wall_time_s, 0.1);
    std::ifstream out(jobs[i].stdout_file), err(jobs[i].stderr_file);
    std::string out_line, err_line;
    std::getline(out, out_line);
    std::getline(err, err_line);
    EXPECT_EQ(out_line, "out" + std::to_string(i));
    EXPECT_EQ(err_line, "err" + std::to_string(i));
  }
  EXPECT_EQ(fbn::robot::DescribeWaitStatus(results[3].wait_status), "exited with status 3");
}

TEST(SuiteJobs, TwoAtOnceIsFasterThanOne) {
  const fs::path dir = FreshTempDir();
  std::vector<Job> jobs;
  for (int i = 0; i < 4; ++i) jobs.push_back(Shell(dir, i, "sleep " + std::to_string(kSleep_s)));
  const auto timed = [&](int parallel) {
    const auto t0 = std::chrono::steady_clock::now();
    fbn::robot::RunJobs(jobs, parallel, {});
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const double one = timed(1);
  const double two = timed(2);
  EXPECT_GE(one, 4 * kSleep_s);
  EXPECT_LT(two, one - 2 * kMinSaving_s) << "jobs 1: " << one << " s, jobs 2: " << two << " s";
}

TEST(SuiteJobs, TimeoutKillsTheJob) {
  const fs::path dir = FreshTempDir();
  std::vector<Job> jobs = {Shell(dir, 0, "sleep 30"), Shell(dir, 1, "exit 0")};
  jobs[0].timeout_s = kSleep_s;
  jobs[1].timeout_s = kSleep_s;
  const std::vector<JobResult> results = fbn::robot::RunJobs(jobs, 2, {});
  EXPECT_TRUE(results[0].timed_out);
  EXPECT_TRUE(WIFSIGNALED(results[0].wait_status) && WTERMSIG(results[0].wait_status) == SIGTERM)
      << "first SIGTERM, so that fbn run can remove its staging";
  EXPECT_GE(results[0].wall_time_s, kSleep_s);
  EXPECT_LT(results[0].wall_time_s, 10 * kSleep_s);
  EXPECT_FALSE(results[1].timed_out);
  EXPECT_EQ(results[1].wait_status, 0);
}

TEST(SuiteJobs, AJobThatIgnoresSigtermGetsSigkillAfterItsGrace) {
  const fs::path dir = FreshTempDir();
  std::vector<Job> jobs = {Shell(dir, 0, "trap '' TERM; exec sleep 30")};
  jobs[0].timeout_s = kSleep_s;
  jobs[0].kill_grace_s = kSleep_s;
  const std::vector<JobResult> results = fbn::robot::RunJobs(jobs, 1, {});
  EXPECT_TRUE(results[0].timed_out);
  EXPECT_TRUE(WIFSIGNALED(results[0].wait_status) && WTERMSIG(results[0].wait_status) == SIGKILL);
  EXPECT_GE(results[0].wall_time_s, 2 * kSleep_s);
  EXPECT_LT(results[0].wall_time_s, 10 * kSleep_s);
}

TEST(SuiteJobs, StopTerminatesRunningJobsAndStartsNoMore) {
  const fs::path dir = FreshTempDir();
  std::vector<Job> jobs;
  for (int i = 0; i < 3; ++i) {
    jobs.push_back(
        Shell(dir, i, "sleep " + std::to_string(kSleep_s) + "; touch " + (dir / "done").string()));
  }
  std::size_t started = 0;
  JobEvents events;
  events.on_start = [&](std::size_t) { ++started; };
  events.stop = [&] { return started == 2; };
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(fbn::robot::RunJobs(jobs, 2, events), fbn::robot::JobsStopped);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), kSleep_s);
  EXPECT_EQ(started, 2u);
  std::this_thread::sleep_for(std::chrono::duration<double>(2 * kSleep_s));
  EXPECT_FALSE(fs::exists(dir / "done")) << "a stopped job ran to its end";
}

TEST(SuiteJobs, UnstartableProgramThrows) {
  const fs::path dir = FreshTempDir();
  const std::vector<Job> jobs = {{{(dir / "no_such_program").string()}, dir / "o", dir / "e"}};
  EXPECT_THROW(fbn::robot::RunJobs(jobs, 1, {}), std::runtime_error);
}

// --- fbn suite as a user runs it -------------------------------------------------------------

TEST(SuiteCli, HelpNamesTheOptions) {
  const fbn::test::FbnRun r = fbn::test::RunFbn("suite --help");
  EXPECT_EQ(r.exit_code, kExitOk) << r.output;
  for (const char* option : {"--jobs", "--shard", "--junit", "--planner", "--seed", "--timeout",
                             "--obstacle-map", "--out"}) {
    EXPECT_NE(r.output.find(option), std::string::npos) << option << "\n" << r.output;
  }
}

TEST(SuiteCli, BadInputExitsTwoNamingItAndWritesNothing) {
  const fs::path dir = FreshTempDir();
  std::ofstream(dir / "a_file") << "x";
  const std::string scene = (kScenesDir / "empty_room.yaml").string();
  const std::string bad_scene = (kSourceDir / "tests/data/bad_scenes/bad_bool.yaml").string();
  const std::pair<std::string, std::string> cases[] = {
      {scene + " --shard 0/2", "--shard"},
      {scene + " --shard 3/2", "\"3/2\""},
      {scene + " --shard x/y", "\"x/y\""},
      {scene + " --planner rrt", "\"rrt\""},
      {scene + " --planner df,", "--planner"},
      {scene + " --jobs 0", "--jobs"},
      {scene + " --jobs two", "--jobs"},
      {scene + " --timeout -1", "--timeout"},
      {scene + " --obstacle-map exact", "--obstacle-map: expected checked or basic"},
      {scene + " --seed 3-1", "--seed \"3-1\""},
      {scene + " --seed x", "--seed \"x\""},
      {scene + " --seed 1,", "--seed \"1,\""},
      {(dir / "missing.yaml").string(), "missing.yaml: no such scene file"},
      {bad_scene, "bad_bool.yaml"},
      {scene + " --junit " + (dir / "no_dir/junit.xml").string(), "no_dir"},
  };
  for (const auto& [args, expected] : cases) {
    const fs::path out = dir / "out";
    const fbn::test::FbnRun r = fbn::test::RunFbn("suite " + args + " --out " + out.string());
    EXPECT_EQ(r.exit_code, kExitBadInput) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const fbn::test::FbnRun r =
      fbn::test::RunFbn("suite " + scene + " --out " + (dir / "a_file").string());
  EXPECT_EQ(r.exit_code, kExitBadInput) << r.output;
  EXPECT_NE(r.output.find("not a folder"), std::string::npos) << r.output;
}

// Runs the whole default suite, in shards; the check holds whatever each run's outcome.
TEST(SuiteCli, ShardsPartitionTheDefaultSuite) {
  constexpr int kShards = 3;
  std::multiset<fs::path> together;
  for (int k = 1; k <= kShards; ++k) {
    const fbn::test::FbnRun r = fbn::test::RunFbn("suite --list --shard " + std::to_string(k) +
                                                  "/" + std::to_string(kShards));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    std::istringstream lines(r.output);
    for (std::string file, planner; lines >> file >> planner;) {
      EXPECT_EQ(planner, "df");
      together.insert(fs::path(file));
    }
  }
  const std::vector<fs::path> all = fbn::robot::ResolveSceneFiles({}, kScenesDir);
  EXPECT_EQ(together, std::multiset<fs::path>(all.begin(), all.end()));
}

}  // namespace
