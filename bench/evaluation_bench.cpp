// Constraint evaluation on the robot (constraints/evaluation.hpp): one call of the distance (and
// its gradient w.r.t. the 46 dofs through FK Jacobians) of a position constraint and of contact
// constraints, on the bimanual LWR4 + Allegro robot. Planning's projection calls these in its
// inner loop. The no-gradient call with cached FK is the baseline the others are read against.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/se3.hpp"

namespace fs = std::filesystem;
using namespace dexpbd;
using namespace dexpbd::constraints;

namespace {

struct World {
  std::shared_ptr<const core::KinematicModel> robot;
  std::shared_ptr<const core::CollisionModel> collision;
  std::shared_ptr<const core::ObjectModel> spoon;
  std::unique_ptr<ConstraintEvaluator> full_mesh, convex_pieces;
  WorldState state;
};

const World& world() {
  static const World w = [] {
    World out;
    const fs::path datasets = DEXPBD_DATASETS_DIR;
    out.robot = core::load_robot(datasets / "robots/bimanual_lwr4_allegro.json");
    out.collision = std::make_shared<const core::CollisionModel>(out.robot);
    core::ObjectLibrary library(datasets / "objects");
    out.spoon = library.get("031_spoon");
    const core::HandMap map =
        core::load_hand_map(datasets / "robots/bimanual_lwr4_allegro_hand_map.json");
    const std::map<std::string, std::shared_ptr<const core::ObjectModel>> objects = {
        {"spoon", out.spoon}};
    ConstraintEvaluatorOptions options;
    options.collision = out.collision;
    out.full_mesh = std::make_unique<ConstraintEvaluator>(out.robot, map, objects, options);
    options.object_full_mesh = false;
    out.convex_pieces = std::make_unique<ConstraintEvaluator>(out.robot, map, objects, options);
    std::mt19937_64 rng(1);
    out.state.robot = out.robot.get();
    out.state.q = out.robot->random_configuration(rng);
    core::SceneTable table;
    table.X_WT = core::pose_from_xyz_rpy({0.7, 0.0, 0.75}, {0.0, 0.0, 0.0});
    out.state.table = table;
    // The spoon 4 cm below the right index fingertip.
    core::KinematicData k(*out.robot);
    core::forward_kinematics(*out.robot, k, out.state.q);
    const Eigen::Vector3d tip =
        core::frame_pose(*out.robot, k, out.robot->frame_index("right_index_tip")).translation();
    out.state.X_WO["spoon"] =
        Eigen::Isometry3d(Eigen::Translation3d(tip - Eigen::Vector3d(0, 0, 0.04)));
    return out;
  }();
  return w;
}

PoseConstraint tip_in_spoon() {
  PoseConstraint c;
  c.a = FrameRef{FrameRef::Kind::kHand, "right", "index_tip", Eigen::Isometry3d::Identity(), false};
  c.b = FrameRef{FrameRef::Kind::kObject, "spoon", "com", Eigen::Isometry3d::Identity(), false};
  c.region = BoxRegion(Eigen::Vector3d(0.1, 0, 0), Eigen::Matrix3d::Identity(),
                       Eigen::Vector3d(0.02, 0.03, 0.04));
  return c;
}

void pose(benchmark::State& s, bool gradient, bool new_q) {
  const World& w = world();
  EvaluationData data(*w.robot);
  WorldState state = w.state;
  const PoseConstraint c = tip_in_spoon();
  const double q0 = state.q[0];
  int i = 0;
  for (auto _ : s) {
    if (new_q) state.q[0] = q0 + 1e-6 * (++i % 2);
    benchmark::DoNotOptimize(w.full_mesh->evaluate(c, state, data, gradient).distance);
  }
}

void contact(benchmark::State& s, const std::string& b, bool full_mesh) {
  const World& w = world();
  EvaluationData data(*w.robot);
  WorldState state = w.state;
  ContactConstraint c;
  c.a = "right.index_distal";
  c.b = b;
  const ConstraintEvaluator& e = full_mesh ? *w.full_mesh : *w.convex_pieces;
  const double q0 = state.q[0];
  int i = 0;
  for (auto _ : s) {
    state.q[0] = q0 + 1e-6 * (++i % 2);
    benchmark::DoNotOptimize(e.evaluate(c, state, data, true).distance);
  }
}

void BM_Pose_CachedFk_NoGradient(benchmark::State& s) { pose(s, false, false); }
void BM_Pose_CachedFk_Gradient(benchmark::State& s) { pose(s, true, false); }
void BM_Pose_NewQ_Gradient(benchmark::State& s) { pose(s, true, true); }
void BM_Contact_FingertipTable_NewQ_Gradient(benchmark::State& s) { contact(s, "table", true); }
void BM_Contact_FingertipSpoonConvexPieces_NewQ_Gradient(benchmark::State& s) {
  contact(s, "spoon", false);
}
void BM_Contact_FingertipSpoonFullMesh_NewQ_Gradient(benchmark::State& s) {
  contact(s, "spoon", true);
}

BENCHMARK(BM_Pose_CachedFk_NoGradient);
BENCHMARK(BM_Pose_CachedFk_Gradient);
BENCHMARK(BM_Pose_NewQ_Gradient);
BENCHMARK(BM_Contact_FingertipTable_NewQ_Gradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Contact_FingertipSpoonConvexPieces_NewQ_Gradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Contact_FingertipSpoonFullMesh_NewQ_Gradient)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
