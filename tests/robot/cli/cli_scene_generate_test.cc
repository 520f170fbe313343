// fbn scene generate and the ground-truth test of fbn scene check, as a user runs them: a
// hundred-odd scenes of every kind written whole, checked ok, byte for byte the same on a rerun;
// bad arguments refused with nothing written; a scene whose expect.goal_reachable the ground
// truth contradicts refused unless --no-reachability.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/robot/run_fbn.h"

namespace {

namespace fs = std::filesystem;
using fbn::test::CountOccurrences;
using fbn::test::FbnRun;
using fbn::test::RunFbn;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
/// Scenes written and checked by the ctest: every kind several times (200 take about 3 s to
/// generate and 1.5 s to check on the 2-core machine; docs/scene-format.md, "Generated scenes").
constexpr int kCount = 200;
const std::vector<std::string> kKinds = {"clutter",   "corridor", "office", "maze", "detour",
                                         "enclosure", "slalom",   "aisles", "dim"};

fs::path FreshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("fbn_scene_generate_test_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  return dir;
}

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<fs::path> YamlFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(SceneGenerate, WritesScenesOfEveryKindThatAllCheckOkAndRepeatByteForByte) {
  const fs::path out = FreshDir("gen");
  const std::string args =
      "scene generate --count " + std::to_string(kCount) + " --seed 1 --out " + out.string();
  const FbnRun gen = RunFbn(args);
  ASSERT_EQ(gen.exit_code, kExitOk) << gen.output;
  const std::vector<fs::path> files = YamlFiles(out);
  ASSERT_EQ(files.size(), static_cast<std::size_t>(kCount));
  std::map<std::string, int> per_kind;
  for (const fs::path& f : files)
    ++per_kind[f.stem().string().substr(0, f.stem().string().find('_'))];
  for (const std::string& kind : kKinds) EXPECT_GE(per_kind[kind], kCount / 10) << kind;
  EXPECT_EQ(per_kind.size(), kKinds.size());
  EXPECT_TRUE(fs::exists(out / "maze_1_0003.yaml")) << "scene i is the i-th kind, cycling";

  std::string check = "scene check";
  for (const fs::path& f : files) check += " " + f.string();
  const FbnRun checked = RunFbn(check);
  ASSERT_EQ(checked.exit_code, kExitOk) << checked.output;
  EXPECT_EQ(CountOccurrences(checked.output, ": ok (scene '"), static_cast<std::size_t>(kCount));
  EXPECT_EQ(CountOccurrences(checked.output, "goal reachable on the ground truth") +
                CountOccurrences(checked.output, "goal unreachable on the ground truth"),
            static_cast<std::size_t>(kCount));

  // A rerun replaces the folder whole with the same bytes.
  std::map<std::string, std::string> first;
  for (const fs::path& f : files) first[f.filename().string()] = Read(f);
  const FbnRun again = RunFbn(args);
  ASSERT_EQ(again.exit_code, kExitOk) << again.output;
  for (const fs::path& f : YamlFiles(out)) EXPECT_EQ(Read(f), first[f.filename().string()]) << f;
  fs::remove_all(out.parent_path());
}

TEST(SceneGenerate, KindListsCycleAndDefaultToOneOfEach) {
  const fs::path out = FreshDir("kinds");
  const FbnRun r = RunFbn("scene generate --kind maze,dim --seed 5 --out " + out.string());
  ASSERT_EQ(r.exit_code, kExitOk) << r.output;
  std::set<std::string> names;
  for (const fs::path& f : YamlFiles(out)) names.insert(f.filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"maze_5_0000.yaml", "dim_5_0001.yaml"}));
  fs::remove_all(out.parent_path());
}

TEST(SceneGenerate, BadArgumentsExitTwoAndWriteNothing) {
  const fs::path out = FreshDir("bad");
  struct Case {
    std::string args;
    std::vector<std::string> said;
  };
  const std::vector<Case> cases = {
      {"--kind mazes", {"--kind", "'mazes'", "known kinds: clutter, corridor", "dim"}},
      {"--kind maze,,dim", {"--kind", "''"}},
      {"--count 0", {"--count 0", "[1, 10000]"}},
      {"--count -3", {"--count -3"}},
      {"--count 10001", {"--count 10001"}},
      {"--seed -1", {"--seed -1", "whole number"}},
      {"--seed 1.5", {"--seed 1.5"}},
  };
  for (const Case& c : cases) {
    const FbnRun r = RunFbn("scene generate " + c.args + " --out " + out.string());
    EXPECT_EQ(r.exit_code, kExitBadInput) << c.args << "\n" << r.output;
    for (const std::string& s : c.said) {
      EXPECT_NE(r.output.find(s), std::string::npos) << c.args << ": no '" << s << "'\n"
                                                     << r.output;
    }
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  const FbnRun no_out = RunFbn("scene generate --count 3");
  EXPECT_EQ(no_out.exit_code, kExitBadInput) << no_out.output;
  EXPECT_NE(no_out.output.find("--out"), std::string::npos) << no_out.output;
  EXPECT_TRUE(fs::is_empty(out.parent_path())) << "nothing beside the target either";
  fs::remove_all(out.parent_path());
}

TEST(SceneCheck, AnExpectationTheGroundTruthContradictsExitsTwoUnlessTurnedOff) {
  const fs::path dir = FreshDir("wrong");
  fs::create_directories(dir);
  // The library's enclosed goal, claimed reachable; the open room, claimed unreachable.
  const auto write_claim = [&](const std::string& scene, const std::string& from,
                               const std::string& to, const std::string& file) {
    std::string text = Read(fs::path(FBN_SOURCE_DIR) / "scenes" / scene);
    ASSERT_EQ(CountOccurrences(text, from), 1u) << scene;
    text.replace(text.find(from), from.size(), to);
    std::ofstream(dir / file) << text;
  };
  write_claim("unreachable.yaml", "goal_reachable: false", "goal_reachable: true",
              "claims_reachable.yaml");
  write_claim("empty_room.yaml", "goal_reachable: true", "goal_reachable: false",
              "claims_unreachable.yaml");

  const std::string files =
      (dir / "claims_reachable.yaml").string() + " " + (dir / "claims_unreachable.yaml").string();
  const FbnRun r = RunFbn("scene check " + files);
  EXPECT_EQ(r.exit_code, kExitBadInput) << r.output;
  EXPECT_NE(r.output.find("claims_reachable.yaml: expect.goal_reachable is true but the goal is "
                          "unreachable on the ground truth (no path"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("claims_unreachable.yaml: expect.goal_reachable is false but the goal "
                          "is reachable on the ground truth (shortest path 5.00 m"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("robot radius 0.17 m, grid 0.02 m"), std::string::npos) << r.output;

  const FbnRun off = RunFbn("scene check --no-reachability " + files);
  EXPECT_EQ(off.exit_code, kExitOk) << off.output;
  EXPECT_EQ(CountOccurrences(off.output, ": ok (scene '"), 2u) << off.output;
  EXPECT_EQ(off.output.find("ground truth"), std::string::npos) << off.output;
  fs::remove_all(dir.parent_path());
}

}  // namespace
