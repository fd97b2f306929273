// `dexpbd map`, `dexpbd correspond` end to end on a small graph and the vendored YCB meshes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "../test_util.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"
#include "dexpbd/mapping/graph_mapping.hpp"
#include "dexpbd/mapping/surface.hpp"

namespace fs = std::filesystem;

namespace dexpbd::mapping {
namespace {

using constraints::FrameRef;
using dexpbd::test::run_dexpbd;

FrameRef object_frame(const std::string& label) {
  FrameRef f;
  f.kind = FrameRef::Kind::kObject;
  f.model = "spoon";
  f.frame = label;
  return f;
}

constraints::TaskConstraint position(int id, const FrameRef& b) {
  constraints::PoseConstraint p;
  p.quantity = constraints::PoseQuantity::kPosition;
  p.a.kind = FrameRef::Kind::kHand;
  p.a.model = "right";
  p.a.frame = "index_tip";
  p.b = b;
  p.region = constraints::SphereRegion(Eigen::Vector3d(0, 0, 0.01), 0.005);
  p.samples = 10;
  constraints::TaskConstraint c;
  c.id = id;
  c.value = p;
  return c;
}

class MapCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dexpbd_map_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    core::ObjectLibrary objects(DEXPBD_DATASETS_DIR "/objects");
    const auto spoon = objects.get("031_spoon");
    bowl_ = spoon->frame("bowl").X_OF;
    constraints::StrategyGraph g;
    g.task = "spoon-lift";
    g.hands.push_back({"right", {}});
    g.objects.push_back({"spoon", "031_spoon", {Eigen::Isometry3d::Identity()}});
    g.nodes.push_back({"start", {0, 0}, {}});
    g.nodes.push_back({"subgoal_1", {0, 5}, {}});
    constraints::StrategyArc arc;
    arc.from = 0;
    arc.to = 1;
    arc.duration = {0, 5};
    FrameRef contact;
    contact.kind = FrameRef::Kind::kContact;
    contact.model = "spoon";
    contact.frame = "right.index_distal";
    contact.X_MF = Eigen::Isometry3d::Identity();
    contact.X_MF.translation() = bowl_.translation();
    arc.constraints.push_back(position(0, contact));
    arc.constraints.push_back(position(1, object_frame("com")));
    arc.constraints.push_back(position(2, object_frame("bowl")));
    g.arcs.push_back(arc);
    constraints::save_strategy_graph(g, dir_ / "graph.json");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static fs::path dir_;
  static Eigen::Isometry3d bowl_;
};
fs::path MapCli::dir_;
Eigen::Isometry3d MapCli::bowl_;

TEST_F(MapCli, MissingLabelIsAnErrorNamingIt) {
  const auto r = run_dexpbd("map " + path("graph.json") + " --object 031_spoon=033_spatula -o " +
                            path("mapped.json") + " --datasets " DEXPBD_DATASETS_DIR);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no frame labelled 'bowl'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("033_spatula"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "mapped.json"));
}

TEST_F(MapCli, SpoonToSpatulaMovesTheContactToTheBlade) {
  const auto r =
      run_dexpbd("map " + path("graph.json") +
                 " --object 031_spoon=033_spatula --drop-missing-labels -o " + path("mapped.json") +
                 " --report " + path("report.json") + " --datasets " DEXPBD_DATASETS_DIR);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const constraints::StrategyGraph g = constraints::load_strategy_graph(dir_ / "mapped.json");
  ASSERT_EQ(g.objects.size(), 1u);
  EXPECT_EQ(g.objects[0].object_id, "033_spatula");
  EXPECT_EQ(g.objects[0].name, "spoon");
  ASSERT_EQ(g.arcs[0].constraints.size(), 2u);  // the bowl constraint was dropped
  EXPECT_EQ(g.arcs[0].constraints[0].id, 0);
  EXPECT_EQ(g.arcs[0].constraints[1].id, 1);
  const auto& p = std::get<constraints::PoseConstraint>(g.arcs[0].constraints[0].value);
  core::ObjectLibrary objects(DEXPBD_DATASETS_DIR "/objects");
  const auto spatula = objects.get("033_spatula");
  const Eigen::Vector3d q = p.b.X_MF.translation();
  EXPECT_LT(closest_surface_point(*spatula->mesh, q).distance, 0.002);
  // The bowl is the spoon's working end: the contact lands on the spatula's blade (tip side).
  EXPECT_LT((q - spatula->frame("tip").X_OF.translation()).norm(),
            (q - spatula->frame("handle").X_OF.translation()).norm());
  const Eigen::Matrix3d R = p.b.X_MF.linear();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
  std::ifstream in(dir_ / "report.json");
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["status"], "ok");
  EXPECT_EQ(report["dropped_constraints"], 1);
  EXPECT_EQ(report["substitutions"][0]["missing_labels"][0], "bowl");
}

TEST_F(MapCli, BadSubstitutionsAreErrors) {
  auto r = run_dexpbd("map " + path("graph.json") + " --object 999_nothing=033_spatula -o " +
                      path("x.json") + " --datasets " DEXPBD_DATASETS_DIR);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no instance of object '999_nothing'"), std::string::npos) << r.output;
  r = run_dexpbd("map " + path("graph.json") + " --object spoon -o " + path("x.json") +
                 " --datasets " DEXPBD_DATASETS_DIR);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("OLD=NEW"), std::string::npos) << r.output;
  r = run_dexpbd("map " + path("graph.json") + " --object 031_spoon=no_such_object -o " +
                 path("x.json") + " --datasets " DEXPBD_DATASETS_DIR);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no_such_object"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
}

// map_scene: the spoon instance becomes the spatula with its com frame where the spoon's was;
// `dexpbd map --scene` writes that scene settled on the table (loadable from its new folder).
TEST_F(MapCli, TheMappedSceneHasTheNewObjectWhereTheOldOneWas) {
  core::ObjectLibrary objects(DEXPBD_DATASETS_DIR "/objects");
  const core::Scene scene = core::load_scene(DEXPBD_DATASETS_DIR "/scenes/spoon_lift_synth.json");
  const SceneMappingResult m = map_scene(scene, {{"031_spoon", "033_spatula"}}, objects, "here");
  ASSERT_EQ(m.substituted.size(), 1u);
  const core::SceneObject* o = m.scene.find_object("spoon");
  ASSERT_NE(o, nullptr);
  EXPECT_EQ(o->object, "033_spatula");
  const Eigen::Isometry3d com_old =
      scene.find_object("spoon")->X_WO * objects.get("031_spoon")->frame("com").X_OF;
  const Eigen::Isometry3d com_new = o->X_WO * objects.get("033_spatula")->frame("com").X_OF;
  EXPECT_TRUE(com_new.isApprox(com_old, 1e-12));
  EXPECT_NE(test::error_of([&] {
              map_scene(scene, {{"030_fork", "033_spatula"}}, objects, "here");
            }).find("no instance of object '030_fork'"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] {
              map_scene(scene, {{"031_spoon", "no_such"}}, objects, "here");
            }).find("no_such"),
            std::string::npos);

  const std::string scene_path = DEXPBD_DATASETS_DIR "/scenes/spoon_lift_synth.json";
  auto r = run_dexpbd(
      "map " + path("graph.json") + " --object 031_spoon=033_spatula --drop-missing-labels -o " +
      path("m.json") + " --scene " + scene_path + " --scene-output " + path("scene.json") +
      " --report " + path("scene_report.json") + " --datasets " DEXPBD_DATASETS_DIR);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const core::Scene out = core::load_scene(dir_ / "scene.json");
  ASSERT_TRUE(out.robot.has_value());
  EXPECT_TRUE(fs::exists(out.resolve(out.robot->model))) << out.robot->model;
  EXPECT_EQ(out.find_object("spoon")->object, "033_spatula");
  std::ifstream in(dir_ / "scene_report.json");
  const auto report = nlohmann::json::parse(in);
  ASSERT_EQ(report["scene"]["objects"].size(), 1u);
  EXPECT_GT(report["scene"]["objects"][0]["lift_m"].get<double>(), 0.005);  // it was sunk
  EXPECT_LT(report["scene"]["objects"][0]["settle_rotation_rad"].get<double>(), 0.15);
  // --scene without --scene-output is an error.
  r = run_dexpbd("map " + path("graph.json") +
                 " --object 031_spoon=033_spatula --drop-missing-labels -o " + path("m2.json") +
                 " --scene " + scene_path + " --datasets " DEXPBD_DATASETS_DIR);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("go together"), std::string::npos) << r.output;
}

TEST_F(MapCli, CorrespondWritesAMapAndRejectsBadInput) {
  const std::string a = DEXPBD_DATASETS_DIR "/objects/065-a_cups/mesh.ply";
  const std::string b = DEXPBD_DATASETS_DIR "/objects/065-j_cups/mesh.ply";
  auto r = run_dexpbd("correspond " + a + " " + b + " -o " + path("map.json") + " --report " +
                      path("c_report.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir_ / "map.json");
  const auto map = nlohmann::json::parse(in);
  EXPECT_EQ(map["format"], "dexpbd-surface-map");
  EXPECT_EQ(map["target_vertex"].size(), map["source_vertices"].get<std::size_t>());
  r = run_dexpbd("correspond " + a + " " + b + " -o " + path("m2.json") + " --require-genus-zero");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("genus"), std::string::npos) << r.output;
  r = run_dexpbd("correspond " + a + " " + b + " -o " + path("m2.json") + " --method magic");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run_dexpbd("correspond " + path("missing.ply") + " " + b + " -o " + path("m2.json"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("missing.ply"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "m2.json"));
}

}  // namespace
}  // namespace dexpbd::mapping
