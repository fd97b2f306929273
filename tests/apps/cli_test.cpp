// End-to-end tests of the dexpbd command: exit codes, messages naming file and element,
// reports, determinism.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kDatasets = DEXPBD_DATASETS_DIR;
const fs::path kScene = kDatasets / "scenes" / "table_three_objects.json";

using dexpbd::test::CommandRun;
CommandRun run(const std::string& args) { return dexpbd::test::run_dexpbd(args); }

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dexpbd_cli_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  static json read(const fs::path& p) { return json::parse(std::ifstream(p)); }
  // A copy of the default scene in the temporary folder, edited by `edit`.
  template <typename F>
  fs::path scene_copy(F edit) {
    json j = read(kScene);
    j["robot"]["model"] = (kDatasets / "robots" / "bimanual_lwr4_allegro.json").string();
    edit(j);
    return write("scene.json", j.dump(2));
  }
  fs::path dir_;
};

}  // namespace

TEST_F(Cli, InfoListsTheDefaultRobotsDofs) {
  const fs::path report = dir_ / "info.json";
  const CommandRun r = run("info " + (kDatasets / "robots/bimanual_lwr4_allegro.json").string() +
                           " --report " + report.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("46 actuated DoF"), std::string::npos) << r.output;
  const json j = read(report);
  EXPECT_EQ(j.at("command"), "info");
  EXPECT_NE(j.dump().find("\"num_dofs\":46"), std::string::npos) << j.dump().substr(0, 400);
}

TEST_F(Cli, UnknownObjectNamesSceneAndElement) {
  const fs::path scene = scene_copy([](json& j) { j["objects"][1]["object"] = "999_teapot"; });
  const CommandRun r = run("check " + scene.string() + " --datasets " + kDatasets.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(scene.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("objects[1].object"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("999_teapot"), std::string::npos) << r.output;
}

TEST_F(Cli, MalformedSceneNamesFileAndLine) {
  const fs::path scene = write("broken.json", "{\n  \"schema_version\": 1,\n  \"objects\": [\n");
  const CommandRun r = run("check " + scene.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("broken.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("line"), std::string::npos) << r.output;
}

TEST_F(Cli, ConfigurationWithUnknownJointNamesFileAndJoint) {
  const fs::path q = write("q.json", R"({"q": {"left_arm_kuka_arm_1_joint": 0.5, "elbow_9": 1}})");
  const CommandRun r = run("check " + kScene.string() + " --config " + q.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("q.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("elbow_9"), std::string::npos) << r.output;
}

TEST_F(Cli, CollisionFreePregraspIsDeterministicAndChecksFree) {
  const fs::path targets = kDatasets / "scenes" / "pregrasp_targets.json";
  const fs::path q1 = dir_ / "q1.json", q2 = dir_ / "q2.json", report = dir_ / "ik.json";
  const std::string base =
      "ik " + kScene.string() + " --targets " + targets.string() + " --collision-free --seed 7 -o ";
  const CommandRun a = run(base + q1.string() + " --report " + report.string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const CommandRun b = run(base + q2.string());
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(read(q1), read(q2)) << "same seed, same output";
  const json rep = read(report);
  EXPECT_EQ(rep.at("status"), "converged");
  EXPECT_FALSE(rep.at("in_collision").get<bool>());
  EXPECT_LT(rep.at("max_position_error").get<double>(), 1e-4);
  // Checked independently of the IK command.
  const CommandRun c =
      run("check " + kScene.string() + " --config " + q1.string() + " --fail-on-collision");
  EXPECT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find("in collision: no"), std::string::npos) << c.output;
}

TEST_F(Cli, UnreachableTargetExitsWithFailureNotCrash) {
  const fs::path targets = write("far.json", R"({"schema_version": 1, "dofs": ["right_arm"],
    "targets": [{"frame": "right_palm", "position": [3.0, 0.0, 1.0]}]})");
  const CommandRun r = run("ik " + kScene.string() + " --targets " + targets.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output.find("dexpbd: error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("max_iterations"), std::string::npos) << r.output;
}

TEST_F(Cli, TargetWithUnknownFrameNamesIt) {
  const fs::path targets = write("bad.json", R"({"schema_version": 1,
    "targets": [{"frame": "right_pinky_tip", "position": [0.8, 0.0, 1.0]}]})");
  const CommandRun r = run("ik " + kScene.string() + " --targets " + targets.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("right_pinky_tip"), std::string::npos) << r.output;
}
