// `dexpbd run` end to end (docs/run.md): every stage into one work folder, the summary, keeping
// stages whose inputs did not change, --from, an edited input, bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "../test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using dexpbd::test::CommandRun;
CommandRun run(const std::string& args) { return dexpbd::test::run_dexpbd(args); }
json read(const fs::path& p) { return json::parse(std::ifstream(p)); }
std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
std::map<std::string, std::string> statuses(const fs::path& work) {
  std::map<std::string, std::string> out;
  const json summary = read(work / "run_summary.json");  // kept alive for the loop
  for (const json& s : summary["stages"])
    out[s["name"].get<std::string>()] = s["status"].get<std::string>();
  return out;
}

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

// The pipeline without the (long) generalisation: one folder, run three times.
TEST(RunCli, RunsEveryStageKeepsUnchangedOnesAndRedoesFromAStage) {
  TempDir dir("dexpbd_run_cli");
  const fs::path w = dir.path / "spoon";
  const std::string base = "run --task spoon-lift -o " + w.string() +
                           " --seed 1 --train 1 --holdout 1 --no-generalize --datasets " +
                           DEXPBD_DATASETS_DIR;
  const CommandRun first = run(base + " --report " + (dir.path / "run.json").string());
  // Execution may fail validation in physics (exit 1); planning must not.
  ASSERT_TRUE(first.exit_code == 0 || first.exit_code == 1) << first.output;
  std::map<std::string, std::string> s = statuses(w);
  for (const char* stage : {"synth", "import", "learn", "relax", "problems", "plan", "report"})
    EXPECT_EQ(s[stage], "ran") << stage << "\n" << first.output;
  EXPECT_TRUE(s["execute"] == "ran" || s["execute"] == "failed") << s["execute"];
  EXPECT_EQ(s["generalize"], "unavailable");
  EXPECT_EQ(s["map"], "unavailable");
  const json summary = read(w / "run_summary.json");
  EXPECT_EQ(summary["format"], "dexpbd.run_summary");
  EXPECT_EQ(summary["task"], "spoon-lift");
  ASSERT_EQ(summary["stages"].size(), 10u);
  EXPECT_EQ(summary["stages"][0]["name"], "synth");
  EXPECT_EQ(summary["stages"][9]["name"], "report");
  EXPECT_EQ(summary["stages"][0]["figures"]["demonstrations"], 6);
  EXPECT_GT(summary["stages"][2]["figures"]["constraints"].get<int>(), 100);
  EXPECT_EQ(summary["stages"][7]["figures"]["success"], true);
  EXPECT_EQ(read(dir.path / "run.json")["command"], "run");
  for (const char* f : {"raw", "demos", "strategy.json", "relaxed.json", "train.json", "held.json",
                        "plan.json", "run", "execute_report.json", "report.html", "run_state.json"})
    EXPECT_TRUE(fs::exists(w / f)) << f;
  // The table: one line per stage with its status.
  EXPECT_NE(first.output.find("stage       status"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("learn       ran"), std::string::npos) << first.output;

  // Again: every pipeline stage kept, outputs untouched.
  const std::string plan_before = bytes(w / "plan.json");
  const std::string demo_before = bytes(w / "demos" / "spoon-lift_000.json");
  const CommandRun second = run(base);
  ASSERT_EQ(second.exit_code, first.exit_code) << second.output;
  s = statuses(w);
  for (const char* stage : {"synth", "import", "learn", "relax", "problems", "plan"})
    EXPECT_EQ(s[stage], "cached") << stage << "\n" << second.output;
  EXPECT_TRUE(s["execute"] == "cached" || s["execute"] == "cached-failed") << s["execute"];
  EXPECT_EQ(bytes(w / "plan.json"), plan_before);
  EXPECT_EQ(bytes(w / "demos" / "spoon-lift_000.json"), demo_before);

  // --from plan: plan and execute redone, the rest kept; the same seed plans the same path.
  const CommandRun third = run(base + " --from plan");
  ASSERT_EQ(third.exit_code, first.exit_code) << third.output;
  s = statuses(w);
  for (const char* stage : {"synth", "import", "learn", "relax", "problems"})
    EXPECT_EQ(s[stage], "cached") << stage;
  EXPECT_EQ(s["plan"], "ran");
  EXPECT_TRUE(s["execute"] == "ran" || s["execute"] == "failed") << s["execute"];
  const json replanned = read(w / "plan.json"), planned = json::parse(plan_before);
  ASSERT_EQ(replanned["segments"].size(), planned["segments"].size());
  for (std::size_t i = 0; i < planned["segments"].size(); ++i)  // times differ, paths do not
    EXPECT_EQ(replanned["segments"][i]["waypoints"], planned["segments"][i]["waypoints"]) << i;

  // An edited input redoes what reads it: the relaxed graph (a provenance note added) is read
  // by plan and execute, not by problems.
  json relaxed = read(w / "relaxed.json");
  relaxed["provenance"]["edited_by"] = "run_cli_test";
  std::ofstream(w / "relaxed.json") << relaxed.dump(1);
  const CommandRun fourth = run(base);
  ASSERT_EQ(fourth.exit_code, first.exit_code) << fourth.output;
  s = statuses(w);
  for (const char* stage : {"synth", "import", "learn", "relax", "problems"})
    EXPECT_EQ(s[stage], "cached") << stage;
  EXPECT_EQ(s["plan"], "ran");

  // --map: the strategy mapped to the spatula (its missing 'bowl' label's constraints dropped),
  // the planning scene with the spatula settled where the spoon was; planned with the hand
  // frames relative to the transferred contact frame; validation skips the constraints that
  // describe the spoon's geometry.
  const CommandRun fifth = run(base + " --map 031_spoon=033_spatula --map-drop-missing-labels");
  ASSERT_TRUE(fifth.exit_code == 0 || fifth.exit_code == 1) << fifth.output;
  s = statuses(w);
  for (const char* stage : {"synth", "import", "learn", "relax", "problems"})
    EXPECT_EQ(s[stage], "cached") << stage;
  EXPECT_EQ(s["map"], "ran") << fifth.output;
  EXPECT_EQ(s["plan"], "ran") << fifth.output;
  EXPECT_TRUE(s["execute"] == "ran" || s["execute"] == "failed") << s["execute"];
  const json scene = read(w / "scene_mapped.json");
  EXPECT_EQ(scene["objects"][0]["object"], "033_spatula");
  EXPECT_NE(fifth.output.find("spoon<>right\\.index_distal"), std::string::npos) << fifth.output;
  const json executed = read(w / "execute_report.json");
  EXPECT_GT(executed["attempts"][0]["skipped"].get<int>(), 100);
  EXPECT_GT(executed["attempts"][0]["object_constraints"].get<int>(), 0);
}

TEST(RunCli, BadInputNamesTheOptionOrFile) {
  TempDir dir("dexpbd_run_cli_bad");
  const std::string ds = std::string(" --datasets ") + DEXPBD_DATASETS_DIR;
  CommandRun r = run("run --task pour-tea -o " + (dir.path / "w").string() + ds);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--task pour-tea: unknown task"), std::string::npos) << r.output;
  r = run("run --task spoon-lift --from lern -o " + (dir.path / "w").string() + ds);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--from lern: unknown stage"), std::string::npos) << r.output;
  r = run("run --task spoon-lift --demos " + (dir.path / "nowhere").string() + " -o " +
          (dir.path / "w").string() + ds);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("nowhere"), std::string::npos) << r.output;
  r = run("run --task spoon-lift --map 031_spoon -o " + (dir.path / "w").string() + ds);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("expected OLD=NEW"), std::string::npos) << r.output;
  fs::create_directories(dir.path / "w2");
  std::ofstream(dir.path / "w2" / "run_state.json") << "{\"format\": \"something else\"}";
  r = run("run --task spoon-lift -o " + (dir.path / "w2").string() + ds);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("run_state.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("dexpbd.run_state"), std::string::npos) << r.output;
}

}  // namespace
