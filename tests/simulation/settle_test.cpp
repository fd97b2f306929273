// settle_objects (docs/simulation.md, "Settling"): a tilted cube above the table ends at rest on a
// face, a sunk object is lifted out of the table first,
// the substituted spatula of the spoon-lift scene comes to rest on the table, bad input is an
// InputError naming the object.
#include "dexpbd/simulation/settle.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../test_util.hpp"
#include "dexpbd/core/scene.hpp"
#include "dexpbd/mapping/graph_mapping.hpp"
#include "sim_objects.hpp"

namespace dexpbd::simulation {
namespace {

using testing::cube_object;

core::SceneTable test_table() {
  core::SceneTable table;
  table.X_WT.translation() = Eigen::Vector3d(0.9, 0.0, 0.73);
  table.size = Eigen::Vector3d(0.8, 1.4, 0.04);
  return table;
}

// Lowest vertex height of a cube of side s at X above the table top z = 0.73.
double lowest(const Eigen::Isometry3d& X, double s) {
  double h = 1e9;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p((i & 1 ? 0.5 : -0.5) * s, (i & 2 ? 0.5 : -0.5) * s,
                            (i & 4 ? 0.5 : -0.5) * s);
    h = std::min(h, (X * p).z() - 0.73);
  }
  return h;
}

TEST(Settle, TiltedCubeEndsAtRestOnAFace) {
  const double s = 0.05;
  WorldDescription d;
  d.table = test_table();
  WorldObject tilted{"tilted", cube_object(s, 0.2), Eigen::Isometry3d::Identity(), true};
  tilted.X_WO.translation() = Eigen::Vector3d(0.9, 0.1, 0.80);
  tilted.X_WO.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()) *
                          Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()))
                             .toRotationMatrix();
  WorldObject other{"other", cube_object(s, 0.2), Eigen::Isometry3d::Identity(), true};
  other.X_WO.translation() = Eigen::Vector3d(0.9, -0.3, 0.80);  // in the air, not settled
  d.objects = {tilted, other};
  const SettleResult r = settle_objects(d, {"tilted"});
  ASSERT_EQ(r.objects.size(), 1u);
  const SettledObject& o = r.objects[0];
  EXPECT_TRUE(r.all_at_rest);
  EXPECT_TRUE(o.at_rest);
  EXPECT_TRUE(o.on_table);
  EXPECT_LT(r.simulated_time, 5.0);
  // Moved down to 1 mm above the top before the drop.
  EXPECT_NEAR(lowest(o.X_WO_dropped, s), 1e-3, 1e-9);
  EXPECT_NEAR(o.lift, 1e-3 - lowest(tilted.X_WO, s), 1e-9);
  EXPECT_LT(o.lift, 0.0);
  // At rest on a face: one cube axis vertical, the lowest vertex on the top (collision margins:
  // 0.5 mm each), the centre half a side above it.
  double vertical = 0.0;
  for (int k = 0; k < 3; ++k) vertical = std::max(vertical, std::abs(o.X_WO.linear()(2, k)));
  EXPECT_GT(vertical, std::cos(1.0 * M_PI / 180.0));
  EXPECT_NEAR(lowest(o.X_WO, s), 0.0, 1.5e-3);
  EXPECT_NEAR(o.X_WO.translation().z(), 0.73 + 0.5 * s, 1.5e-3);
  EXPECT_GT(o.rotation, 0.2);  // it turned onto the face
  EXPECT_EQ(o.X_WO_given.matrix(), tilted.X_WO.matrix());
}

TEST(Settle, ASunkObjectIsLiftedOutOfTheTableFirst) {
  const double s = 0.04;
  WorldDescription d;
  d.table = test_table();
  WorldObject cube{"cube", cube_object(s, 0.1), Eigen::Isometry3d::Identity(), true};
  cube.X_WO.translation() = Eigen::Vector3d(0.8, 0.0, 0.73);  // half inside the table
  d.objects = {cube};
  const SettleResult r = settle_objects(d, {"cube"});
  ASSERT_TRUE(r.all_at_rest);
  EXPECT_NEAR(r.objects[0].lift, 0.5 * s + 1e-3, 1e-9);
  EXPECT_NEAR(r.objects[0].X_WO.translation().z(), 0.73 + 0.5 * s, 1.5e-3);
  EXPECT_NEAR(r.objects[0].X_WO.translation().x(), 0.8, 1e-3);
  EXPECT_LT(r.objects[0].rotation, 0.01);
}

TEST(Settle, BadInputNamesTheProblem) {
  WorldDescription d;
  d.table = test_table();
  WorldObject cube{"cube", cube_object(0.04, 0.1), Eigen::Isometry3d::Identity(), true};
  cube.X_WO.translation() = Eigen::Vector3d(2.0, 0.0, 0.8);  // beside the table
  d.objects = {cube};
  EXPECT_NE(test::error_of([&] { settle_objects(d, {"cube"}); }).find("not above the table"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] { settle_objects(d, {"mug"}); }).find("no object named 'mug'"),
            std::string::npos);
  d.table.reset();
  EXPECT_NE(test::error_of([&] { settle_objects(d, {"cube"}); }).find("no table"),
            std::string::npos);
}

// The spoon-lift scene with the spoon replaced by the spatula (mapping::map_scene: its com frame
// where the spoon's was) sinks 12 mm into the table; settled, it rests on it: upside down like the
// spoon, on its blade's neck and the handle, within a few degrees of the substituted pose.
TEST(Settle, TheSubstitutedSpatulaRestsOnTheTable) {
  core::ObjectLibrary library(DEXPBD_DATASETS_DIR "/objects");
  const core::Scene scene = core::load_scene(DEXPBD_DATASETS_DIR "/scenes/spoon_lift_synth.json");
  const mapping::SceneMappingResult mapped =
      mapping::map_scene(scene, {{"031_spoon", "033_spatula"}}, library, "test");
  ASSERT_EQ(mapped.substituted, std::vector<std::string>{"spoon"});
  const WorldDescription d = describe_scene(mapped.scene, library);
  const SettleResult r = settle_objects(d, mapped.substituted);
  ASSERT_TRUE(r.all_at_rest);
  const SettledObject& o = r.objects[0];
  EXPECT_GT(o.lift, 0.005);  // it was placed inside the table
  EXPECT_LT(o.rotation, 0.15);
  EXPECT_LT(o.translation, 0.01);
  const auto spatula = library.get("033_spatula");
  // z of its com frame points down, as the spoon's did (the spoon lies upside down).
  EXPECT_LT((o.X_WO * spatula->frame("com").X_OF).linear()(2, 2), -0.9);
}

}  // namespace
}  // namespace dexpbd::simulation
