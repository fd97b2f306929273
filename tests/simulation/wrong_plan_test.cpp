// Issue 6: a deliberately wrong plan fails validation in physics, naming the violated
// constraint. The learned spoon-lift strategy is planned by `dexpbd run` (reach and press);
// the wrong plan keeps the robot where the approach left it (the hand above the table, the
// fingers never reach the spoon), so the press contact of the right index with the spoon
// and the spoon's tipping (an object constraint) cannot hold.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json read(const fs::path& p) { return json::parse(std::ifstream(p)); }

TEST(WrongPlan, FingersMissingTheSpoonFailValidationNamingTheConstraint) {
  const fs::path dir =
      fs::temp_directory_path() / ("dexpbd_wrong_plan_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path w = dir / "spoon";
  const auto planned = dexpbd::test::run_dexpbd(
      "run --task spoon-lift -o " + w.string() +
      " --seed 1 --train 1 --holdout 0 --no-generalize --datasets " DEXPBD_DATASETS_DIR);
  ASSERT_TRUE(planned.exit_code == 0 || planned.exit_code == 1) << planned.output;
  ASSERT_TRUE(fs::exists(w / "plan.json")) << planned.output;
  json plan = read(w / "plan.json");
  ASSERT_GE(plan["segments"].size(), 2u);

  // Every arc segment stays at the first waypoint of the plan: nothing moves towards the spoon.
  const json q0 = plan["segments"][0]["waypoints"][0];
  int arcs = 0;
  for (json& s : plan["segments"]) {
    for (json& q : s["waypoints"]) q = q0;
    if (s["kind"] == "arc") ++arcs;
  }
  ASSERT_GE(arcs, 1);
  std::ofstream(dir / "wrong_plan.json") << plan.dump(1);

  const auto executed = dexpbd::test::run_dexpbd(
      "execute " + (dir / "wrong_plan.json").string() + " --graph " +
      (w / "relaxed.json").string() +
      " --scene " DEXPBD_DATASETS_DIR "/scenes/spoon_lift_synth.json --max-attempts 1 -o " +
      (dir / "run").string() + " --report " + (dir / "r.json").string() +
      " --datasets " DEXPBD_DATASETS_DIR);
  EXPECT_EQ(executed.exit_code, 1) << executed.output;
  EXPECT_NE(executed.output.find("FAILED"), std::string::npos) << executed.output;
  const json r = read(dir / "r.json");
  EXPECT_EQ(r["success"], false);
  ASSERT_EQ(r["attempts"].size(), 1u);
  EXPECT_GT(r["attempts"][0]["object_violated"].get<int>(), 0);
  // The violated constraints are named, with the arc and by how much: in the full validation
  // table, the right index's contact with the spoon (the press) is violated by centimetres,
  // where the planned run (dexpbd run's execute stage) kept it.
  const auto press_contact = [](const json& validation) -> const json* {
    for (const json& c : validation["checks"]) {
      const std::string name = c["name"];
      if (name.rfind("contact(", 0) == 0 && name.find("right.index_distal") != std::string::npos &&
          name.find("spoon") != std::string::npos && c["where"] == "node")
        return &c;
    }
    return nullptr;
  };
  const json wrong = read(dir / "run" / "attempt_0_validation.json");
  const json* miss = press_contact(wrong);
  ASSERT_NE(miss, nullptr) << "no right index - spoon contact at a node in the validation";
  EXPECT_FALSE((*miss)["held"].get<bool>()) << miss->dump();
  EXPECT_GT((*miss)["distance"].get<double>(), 0.01) << miss->dump();
  EXPECT_GE((*miss)["arc"].get<int>(), 0);
  const json planned_run = read(w / "run" / "attempt_0_validation.json");
  const json* hit = press_contact(planned_run);
  ASSERT_NE(hit, nullptr);
  EXPECT_LT((*hit)["distance"].get<double>(), (*miss)["distance"].get<double>() - 0.01)
      << hit->dump() << "\n"
      << miss->dump();
  // The printed validation table names the violated object constraints.
  EXPECT_NE(executed.output.find("violated object/force constraint"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
