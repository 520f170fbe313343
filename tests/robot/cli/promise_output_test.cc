// fbn's output promise (docs/cli.md, "Output guarantees"), item by item of the reproducers it
// once broke: nothing lost on a full disk, never two runs mixed in one folder, --out on another
// file system, no orphans or staging left after a signal. Each fbn process is held to
// kPromiseTime_s and kPromiseMemory_MB.
#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/video.hpp>

#include "tests/robot/fbn_process.h"

namespace {

namespace fs = std::filesystem;
using fbn::test::FbnProcess;
using fbn::test::FreshTestDir;
using fbn::test::kPromiseMemory_MB;
using fbn::test::kPromiseTime_s;
using fbn::test::ProcessEnd;
using fbn::test::RunFbnLimited;
using fbn::test::TreeListing;

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;
/// The shell's status of a command stopped by signal S is 128 + S (fbn suite exits so).
constexpr int kExitSignalBase = 128;
/// How often a test looks for a file or a process to appear or go.
constexpr std::chrono::milliseconds kPollInterval(5);

const std::string kSourceDir = FBN_SOURCE_DIR;
const std::string kEmptyRoom = kSourceDir + "/scenes/empty_room.yaml";
const std::string kPaperRoom = kSourceDir + "/scenes/paper_room.yaml";
/// The FBN cycle's sideways baseline move: fbn render writes a pair with it.
const std::string kBaselineMove = "rotate -90deg; translate 0.05; rotate 90deg";

/// Every file a before/after pair of fbn render holds, and the marker of an fbn result.
const std::set<std::string> kFrameFiles = {"image.png",  "depth_mm.png",     "depth_m.tiff",
                                           "labels.png", "labels_color.png", "pose.json"};
std::set<std::string> PairFiles() {
  std::set<std::string> files = {".fbn-output", "before",        "after",      "flow_gt.flo",
                                 "flow_gt.png", "occlusion.png", "motion.json"};
  for (const std::string& f : kFrameFiles) {
    files.insert("before/" + f);
    files.insert("after/" + f);
  }
  return files;
}

/// A tmpfs of `size` mounted at a fresh folder for the test's life (the full-disk and
/// other-file-system cases). nullopt where mounting is impossible (not root, no privilege).
class ScopedTmpfs {
 public:
  static std::optional<fs::path> Mount(const std::string& name, const std::string& size,
                                       std::vector<fs::path>& mounted) {
    const fs::path dir = FreshTestDir(name);
    if (mount("tmpfs", dir.c_str(), "tmpfs", 0, ("size=" + size).c_str()) != 0) return {};
    mounted.push_back(dir);
    return dir;
  }
};

class Promise : public ::testing::Test {
 protected:
  ~Promise() override {
    for (const fs::path& dir : mounted_) umount2(dir.c_str(), MNT_DETACH);
  }
  /// A tmpfs, or the test is skipped with a message.
  std::optional<fs::path> Tmpfs(const std::string& name, const std::string& size) {
    return ScopedTmpfs::Mount(name, size, mounted_);
  }
  std::vector<fs::path> mounted_;
};

#define TMPFS_OR_SKIP(var, name, size)                                                  \
  const std::optional<fs::path> var##_mount = Tmpfs(name, size);                        \
  if (!var##_mount) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << name; \
  const fs::path var = *var##_mount

void ExpectWithinBounds(const ProcessEnd& end, const std::string& what) {
  EXPECT_FALSE(end.timed_out) << what << ": " << end.Describe();
  EXPECT_LT(end.wall_time_s, kPromiseTime_s) << what << ": " << end.Describe();
  EXPECT_LT(end.peak_rss_MB, kPromiseMemory_MB) << what << ": " << end.Describe();
}

void ExpectExit(const ProcessEnd& end, int code, const std::string& what) {
  EXPECT_EQ(end.signal, 0) << what << ": " << end.Describe();
  EXPECT_EQ(end.exit_code, code) << what << ": " << end.Describe();
  ExpectWithinBounds(end, what);
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Whether every file of a render pair is there and readable in full: images decode, JSON
/// parses, the .flo has its header and every row.
::testing::AssertionResult IsCompletePair(const fs::path& dir) {
  if (TreeListing(dir) != PairFiles()) return ::testing::AssertionFailure() << "files differ";
  for (const std::string& f : PairFiles()) {
    const fs::path path = dir / f;
    if (fs::is_directory(path) || f == ".fbn-output") continue;
    if (fs::file_size(path) == 0) return ::testing::AssertionFailure() << f << " is empty";
    const std::string ext = path.extension().string();
    if ((ext == ".png" || ext == ".tiff") &&
        cv::imread(path.string(), cv::IMREAD_UNCHANGED).empty())
      return ::testing::AssertionFailure() << f << " does not decode";
    if (ext == ".json" && !nlohmann::json::accept(ReadText(path)))
      return ::testing::AssertionFailure() << f << " is not JSON";
  }
  const cv::Mat flow = cv::readOpticalFlow((dir / "flow_gt.flo").string());
  if (flow.empty()) return ::testing::AssertionFailure() << "flow_gt.flo does not read";
  return ::testing::AssertionSuccess();
}

/// Waits until `predicate` holds, at most `seconds`.
template <typename Predicate>
bool Eventually(Predicate predicate, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!predicate()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(kPollInterval);
  }
  return true;
}

/// Whether some entry of `dir` starts with `prefix`.
bool HasEntryStartingWith(const fs::path& dir, const std::string& prefix) {
  for (const std::string& entry : TreeListing(dir)) {
    if (entry.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

/// Processes whose command line mentions `needle` (the runs of one suite).
/// A process's command line from /proc, or "" when the process is gone: a process that ends
/// between the listing and the read makes the read fail (ESRCH), and that is no error here.
std::string ProcCmdline(const fs::path& path) {
  try {
    return ReadText(path);
  } catch (const std::ios_base::failure&) {
    return {};
  }
}

std::vector<pid_t> ProcessesMentioning(const std::string& needle) {
  std::vector<pid_t> pids;
  for (const fs::directory_entry& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = ProcCmdline(e.path() / "cmdline");
    for (char& c : cmdline) c = c == '\0' ? ' ' : c;
    if (cmdline.find(needle) != std::string::npos) pids.push_back(std::stoi(name));
  }
  return pids;
}

// Item 3: on a full disk every file is checked: the result is complete (exit 0) or absent (exit
// 1 naming the file and the reason); never exit 0 with empty files. The sizes run from too small
// for the first image to big enough for the whole pair.
TEST_F(Promise, Item03_FullDiskRenderIsCompleteOrAbsent) {
  int failed = 0;
  int written = 0;
  for (const std::string size : {"16k", "200k", "500k", "800k", "1200k", "8m"}) {
    TMPFS_OR_SKIP(disk, "full_disk_render_" + size, size);
    const ProcessEnd end =
        RunFbnLimited({"render", kEmptyRoom, "--motion", kBaselineMove, "--out", disk / "pair"});
    ExpectWithinBounds(end, "tmpfs of " + size);
    EXPECT_EQ(end.signal, 0) << end.Describe();
    if (end.exit_code == kExitOk) {
      ++written;
      EXPECT_TRUE(IsCompletePair(disk / "pair")) << "tmpfs of " << size;
    } else {
      ++failed;
      EXPECT_EQ(end.exit_code, kExitInternal) << end.Describe();
      EXPECT_NE(end.output.find("No space left on device"), std::string::npos) << end.Describe();
      EXPECT_TRUE(TreeListing(disk).empty())
          << "tmpfs of " << size << " left " << *TreeListing(disk).begin();
    }
  }
  EXPECT_GE(failed, 1) << "no size was too small: the test proves nothing";
  EXPECT_GE(written, 1) << "no size was big enough";
}

// Item 3: the suite on a full disk: exit 1 with a result that says what failed (its suite.json
// parses and names every run), or nothing at all; never exit 0, never a 0-byte suite.json.
TEST_F(Promise, Item03_FullDiskSuiteIsCompleteOrAbsent) {
  for (const std::string size : {"8k", "64k", "300k"}) {
    TMPFS_OR_SKIP(disk, "full_disk_suite_" + size, size);
    const ProcessEnd end = RunFbnLimited({"suite", kEmptyRoom, "--out", disk / "suite"});
    ExpectExit(end, kExitInternal, "suite on a tmpfs of " + size);
    if (fs::exists(disk / "suite")) {
      const nlohmann::json suite =
          nlohmann::json::parse(ReadText(disk / "suite/suite.json"), nullptr, false);
      ASSERT_FALSE(suite.is_discarded()) << "suite.json is not whole on a tmpfs of " << size;
      EXPECT_EQ(suite["runs"].size(), 1u);
      EXPECT_EQ(suite["runs_failed"], 1);
    }
    for (const std::string& entry : TreeListing(disk)) {
      EXPECT_EQ(entry.rfind("suite", 0), 0u) << "left beside the result: " << entry;
    }
  }
}

// Item 4: two runs into one folder at once: the second is refused at once naming the folder; the
// first one's result is its own whole (as many cycle folders as its metrics count).
TEST_F(Promise, Item04_TwoConcurrentRunsOneFolderTheSecondIsRefused) {
  const fs::path dir = FreshTestDir("concurrent_runs");
  const fs::path out = dir / "same";
  FbnProcess first({"run", kPaperRoom, "--quiet", "--out", out});
  ASSERT_TRUE(Eventually([&] { return fs::exists(dir / ".same.lock"); }, kPromiseTime_s))
      << "the first run never took its lock";
  const ProcessEnd second = RunFbnLimited({"run", kPaperRoom, "--quiet", "--out", out});
  const ProcessEnd winner = first.Wait(2 * kPromiseTime_s);
  ExpectExit(second, kExitBadInput, "the second run");
  EXPECT_NE(second.output.find(out.string()), std::string::npos) << second.output;
  EXPECT_NE(second.output.find("another fbn process"), std::string::npos) << second.output;
  ExpectExit(winner, kExitOk, "the first run");
  const nlohmann::json metrics = nlohmann::json::parse(ReadText(out / "metrics.json"));
  std::set<std::string> panel_folders;  // the cycles the metrics say have panels
  for (const nlohmann::json& c : metrics["cycle_metrics"]) {
    if (c.contains("panels")) panel_folders.insert(fs::path(c["panels"]).parent_path().filename());
  }
  std::set<std::string> cycle_folders;
  for (const fs::directory_entry& e : fs::directory_iterator(out / "cycles")) {
    cycle_folders.insert(e.path().filename());
  }
  EXPECT_FALSE(cycle_folders.empty());
  EXPECT_EQ(cycle_folders, panel_folders) << "cycle folders of another run";
  EXPECT_EQ(TreeListing(dir).count(".same.lock"), 0u);
}

// Item 4: a rerun into a used folder leaves only the new run's files (the old pair's before/ and
// after/ go).
TEST_F(Promise, Item04_ARerunLeavesOnlyTheNewRunsFiles) {
  const fs::path dir = FreshTestDir("rerun");
  ASSERT_EQ(RunFbnLimited({"render", kEmptyRoom, "--motion", kBaselineMove, "--out", dir / "x"})
                .exit_code,
            kExitOk);
  ASSERT_TRUE(IsCompletePair(dir / "x"));
  const ProcessEnd end = RunFbnLimited({"render", kEmptyRoom, "--out", dir / "x"});
  ExpectExit(end, kExitOk, "the rerun");
  std::set<std::string> expected = kFrameFiles;
  expected.insert(".fbn-output");
  EXPECT_EQ(TreeListing(dir / "x"), expected);
  EXPECT_EQ(TreeListing(dir).size(), expected.size() + 1) << "nothing beside x/";
}

// Item 5: --out on an empty mount point of another file system (a tmpfs) works for render and
// run, and a rerun there replaces the first result.
TEST_F(Promise, Item05_OutOnAnEmptyMountPointWorks) {
  TMPFS_OR_SKIP(mount_point, "mount_point", "64m");
  const ProcessEnd pair =
      RunFbnLimited({"render", kEmptyRoom, "--motion", kBaselineMove, "--out", mount_point});
  ExpectExit(pair, kExitOk, "render onto a mount point");
  EXPECT_TRUE(IsCompletePair(mount_point));
  const ProcessEnd run = RunFbnLimited({"run", kEmptyRoom, "--quiet", "--out", mount_point});
  ExpectExit(run, kExitOk, "run onto the same mount point");
  const std::set<std::string> files = TreeListing(mount_point);
  EXPECT_TRUE(files.count("metrics.json") == 1 && files.count("report.html") == 1);
  EXPECT_EQ(files.count("before"), 0u) << "the render's result was not replaced whole";
  for (const std::string& f : files) {
    EXPECT_TRUE(f.rfind(".fbn-", 0) != 0 || f == ".fbn-output") << "staging left: " << f;
  }
}

// Item 5: a --out that is a dangling symbolic link is refused before any work, the link left.
TEST_F(Promise, Item05_DanglingSymlinkOutIsBadInputBeforeTheWork) {
  const fs::path dir = FreshTestDir("dangling");
  fs::create_symlink(dir / "gone" / "away", dir / "link");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"run", kPaperRoom, "--quiet", "--out", (dir / "link").string()},
        std::vector<std::string>{"render", kEmptyRoom, "--out", (dir / "link").string()}}) {
    const ProcessEnd end = RunFbnLimited(args);
    ExpectExit(end, kExitBadInput, args[0]);
    EXPECT_NE(end.output.find("which does not exist"), std::string::npos) << end.output;
    EXPECT_LT(end.wall_time_s, 1.0 * fbn::test::kSanitizerSlack) << "refused only after the work";
    EXPECT_EQ(TreeListing(dir), (std::set<std::string>{"link"}));
  }
}

// Item 11: fbn flow --out naming an existing folder is bad input (exit 2, not 1), and leaves no
// DIR.partial beside it.
TEST_F(Promise, Item11_FlowOutOnAFolderIsBadInput) {
  const fs::path dir = FreshTestDir("flow_out_folder");
  ASSERT_EQ(RunFbnLimited({"render", kEmptyRoom, "--motion", kBaselineMove, "--out", dir / "pair"})
                .exit_code,
            kExitOk);
  fs::create_directories(dir / "existing");
  const std::set<std::string> before = TreeListing(dir);
  const ProcessEnd end = RunFbnLimited({"flow", (dir / "pair/before/image.png").string(),
                                        (dir / "pair/after/image.png").string(), "--no-prior",
                                        "--out", (dir / "existing").string()});
  ExpectExit(end, kExitBadInput, "flow --out DIR");
  EXPECT_NE(end.output.find("is a folder"), std::string::npos) << end.output;
  EXPECT_EQ(TreeListing(dir), before);
}

// Item 13: SIGKILL to fbn suite: its runs die with it (none left with ppid 1) and its staging,
// theirs included, is removed, within the promise's time.
TEST_F(Promise, Item13_SigkillToSuiteLeavesNoRunAndNoStaging) {
  const fs::path dir = FreshTestDir("sigkill_suite");
  FbnProcess suite({"suite", kPaperRoom, "--seed", "1-8", "--jobs", "2", "--out", dir / "s"});
  const std::string staging = ".s.partial-" + std::to_string(suite.pid());
  ASSERT_TRUE(Eventually([&] { return ProcessesMentioning(staging).size() >= 2; }, kPromiseTime_s))
      << "the suite's runs never started";
  suite.Signal(SIGKILL);
  const ProcessEnd end = suite.Wait(kPromiseTime_s);
  EXPECT_EQ(end.signal, SIGKILL);
  EXPECT_TRUE(Eventually([&] { return ProcessesMentioning(staging).empty(); }, kPromiseTime_s))
      << "runs outlived their suite";
  EXPECT_TRUE(Eventually([&] { return TreeListing(dir).empty(); }, kPromiseTime_s))
      << "left " << *TreeListing(dir).begin();
}

// Item 13: SIGINT or SIGTERM to fbn run, render, simulate (and suite) while they write: nothing
// is left. run, render and simulate end by the signal (as shells expect of an interrupted
// command); the suite stops its runs and exits 128 + S.
TEST_F(Promise, Item13_SigintOrSigtermLeavesNoStaging) {
  const fs::path dir = FreshTestDir("sigint");
  const std::vector<std::vector<std::string>> commands = {
      {"run", kPaperRoom, "--quiet", "--out"},
      {"render", kEmptyRoom, "--motion", "translate 1.5; rotate 180deg; translate 1.5", "--out"},
      {"simulate", kEmptyRoom, "--script", "translate 1; rotate 90deg; translate 1; rotate 90deg",
       "--out"},
      {"suite", kPaperRoom, "--seed", "1-4", "--out"}};
  for (const int sig : {SIGINT, SIGTERM}) {
    for (std::vector<std::string> args : commands) {
      const std::string what = args[0] + " signal " + std::to_string(sig);
      args.push_back((dir / "out").string());
      FbnProcess process(args);
      ASSERT_TRUE(
          Eventually([&] { return HasEntryStartingWith(dir, ".out.partial-"); }, kPromiseTime_s))
          << what << ": no staging appeared";
      if (args[0] == "suite") {  // its own stop handling is on while its runs go
        const std::string staging = ".out.partial-" + std::to_string(process.pid());
        ASSERT_TRUE(
            Eventually([&] { return !ProcessesMentioning(staging).empty(); }, kPromiseTime_s))
            << what << ": no run started";
      }
      process.Signal(sig);
      const ProcessEnd end = process.Wait(2 * kPromiseTime_s);
      if (args[0] == "suite") {
        EXPECT_EQ(end.exit_code, kExitSignalBase + sig) << what << ": " << end.Describe();
      } else {
        EXPECT_EQ(end.signal, sig) << what << ": " << end.Describe();
      }
      ExpectWithinBounds(end, what);
      EXPECT_TRUE(TreeListing(dir).empty()) << what << " left " << *TreeListing(dir).begin();
      fs::remove_all(dir);
      fs::create_directories(dir);
    }
  }
}

}  // namespace
