// The OMPL baseline (planning/ompl_baseline.hpp: ProjectedStateSpace + RRTConnect) on the toy
// problems of the CBiRRT tests, bimanual LWR4 + Allegro in the table scene: unconstrained
// around a box, level wrist, level wrist around a box, an infeasible (blocked) problem, goals
// that are invalid, determinism and input errors. Solved paths are re-checked independently:
// endpoints, limits, core::in_collision per waypoint, unplanned dofs, constraint distances
// re-evaluated by the evaluator.
#include "dexpbd/planning/ompl_baseline.hpp"

#include <gtest/gtest.h>
#include <ompl/util/Console.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/scene.hpp"
#include "dexpbd/core/se3.hpp"
#include "table_world.hpp"

namespace dexpbd::planning {
namespace {

namespace fs = std::filesystem;
using constraints::BoxRegion;
using constraints::FrameRef;
using constraints::PoseConstraint;
using constraints::PoseQuantity;
using constraints::SphereRegion;

const fs::path kDatasets = DEXPBD_DATASETS_DIR;
constexpr std::uint64_t kSeeds[] = {1, 2, 3, 4, 5};

// A constraint on a right-hand frame relative to the world.
PoseConstraint right_hand_in_world(PoseQuantity quantity, const std::string& frame,
                                   const constraints::Region& region) {
  PoseConstraint c;
  c.quantity = quantity;
  c.a = FrameRef{FrameRef::Kind::kHand, "right", frame, Eigen::Isometry3d::Identity(), false};
  c.b = FrameRef{};
  c.region = region;
  return c;
}

struct Scene {
  std::shared_ptr<const core::KinematicModel> robot;
  std::shared_ptr<const core::CollisionModel> collision;
  std::unique_ptr<constraints::ConstraintEvaluator> evaluator;
  core::Scene scene;
  core::CollisionWorld table;      // table + objects
  core::CollisionWorld box;        // + a 12 cm box across the swing of arm joint 0
  core::CollisionWorld blocker;    // + a tall box across it (one-dof problem infeasible)
  core::CollisionWorld level_box;  // + a 5 cm box on the level motion's half-way hand
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_start, q_swing, q_half_swing, q_level;
  std::vector<int> arm, arm_hand;
  PoseConstraint level;  // wrist orientation within +-0.05 rad of the start's

  Eigen::Isometry3d wrist(const Eigen::VectorXd& q) const {
    core::KinematicData k(*robot);
    k.X_WRoot = X_WB;
    core::forward_kinematics(*robot, k, q);
    return core::frame_pose(*robot, k, robot->frame_index("right_wrist"));
  }
  bool collides(const core::CollisionWorld& world, const Eigen::VectorXd& q) const {
    core::CollisionData data(*collision, world);
    data.kinematics.X_WRoot = X_WB;
    return core::in_collision(*collision, world, data, q);
  }
  core::CollisionWorld world_with_box(const std::string& name, const Eigen::Vector3d& size,
                                      const Eigen::Vector3d& p_W) const {
    core::CollisionWorld w = core::build_collision_world(scene, kDatasets / "objects");
    w.add_body(core::make_box_body(name, size, Eigen::Isometry3d(Eigen::Translation3d(p_W))));
    return w;
  }
};

class OmplBaseline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    auto s = std::make_unique<Scene>();
    test::load_table_world(*s, s->table);
    s->arm = s->robot->dof_groups().at("right_arm");
    s->arm_hand = s->arm;
    for (const int d : s->robot->dof_groups().at("right_hand")) s->arm_hand.push_back(d);

    // Swing of right arm joint 0 by 1 rad; boxes where the wrist passes half-way.
    s->q_swing = s->q_start;
    s->q_swing[s->arm[0]] += 1.0;
    s->q_half_swing = s->q_start;
    s->q_half_swing[s->arm[0]] += 0.5;
    const Eigen::Vector3d p_half = s->wrist(s->q_half_swing).translation();
    s->box = s->world_with_box("box", Eigen::Vector3d::Constant(0.12), p_half);
    s->blocker = s->world_with_box("blocker", Eigen::Vector3d(0.1, 0.1, 1.0), p_half);

    // Level wrist: orientation box about the start's; goal 25 cm away along the first axis
    // direction whose (position + orientation) projection succeeds collision-free.
    const Eigen::Isometry3d X0 = s->wrist(s->q_start);
    s->level = right_hand_in_world(PoseQuantity::kOrientation, "wrist",
                                   BoxRegion(core::rotation_vector(X0.linear()),
                                             Eigen::Matrix3d::Identity(), {0.05, 0.05, 0.05}));
    constraints::WorldState ws;
    ws.robot = s->robot.get();
    ws.q = s->q_start;
    ws.X_WRoot = s->X_WB;
    constraints::EvaluationData data(*s->robot);
    for (const Eigen::Vector3d& u :
         {Eigen::Vector3d(-Eigen::Vector3d::UnitY()), Eigen::Vector3d(Eigen::Vector3d::UnitY()),
          Eigen::Vector3d(Eigen::Vector3d::UnitX()), Eigen::Vector3d(-Eigen::Vector3d::UnitX())}) {
      const PoseConstraint target = right_hand_in_world(
          PoseQuantity::kPosition, "wrist", SphereRegion(X0.translation() + 0.25 * u, 0.005));
      ProjectionOptions po;
      po.dofs = s->arm;
      po.restarts = 10;
      Projector projector(*s->evaluator, {&target, &s->level}, po);
      const ProjectionResult r = projector.project(ws, data);
      if (r.success && !s->collides(s->box, r.q)) {
        s->q_level = r.q;
        break;
      }
    }
    if (s->q_level.size() > 0) {
      // A 5 cm box on the half-way (joint-space midpoint) hand that leaves start and goal free.
      const Eigen::VectorXd q_mid = 0.5 * (s->q_start + s->q_level);
      const Eigen::Isometry3d X_mid = s->wrist(q_mid);
      bool placed = false;
      for (const double x : {0.1, 0.06, 0.14, 0.02}) {
        for (const double z : {-0.03, 0.0, -0.06}) {
          if (placed) break;
          s->level_box = s->world_with_box("box", Eigen::Vector3d::Constant(0.05),
                                           X_mid * Eigen::Vector3d(x, 0.0, z));
          placed = !s->collides(s->level_box, s->q_start) &&
                   !s->collides(s->level_box, s->q_level) && s->collides(s->level_box, q_mid);
        }
      }
      if (!placed) s->q_level.resize(0);
    }
    scene_ = std::move(s);
  }
  static void TearDownTestSuite() { scene_.reset(); }

  const Scene& s() const { return *scene_; }
  const core::KinematicModel& robot() const { return *scene_->robot; }

  CbirrtProblem problem(const core::CollisionWorld& world, const std::vector<int>& dofs,
                        const Eigen::VectorXd& goal) const {
    CbirrtProblem p;
    p.evaluator = s().evaluator.get();
    p.start.robot = &robot();
    p.start.q = s().q_start;
    p.start.X_WRoot = s().X_WB;
    p.goals = {goal};
    p.dofs = dofs;
    p.collision_model = s().collision.get();
    p.collision_world = &world;
    return p;
  }

  // Independent checks of a solved path; constraint distances within `tolerance`.
  void check_path(const CbirrtResult& r, const CbirrtProblem& p, double tolerance) const {
    ASSERT_EQ(r.status, CbirrtStatus::kSolved) << r.message;
    ASSERT_GE(r.path.size(), 2u);
    EXPECT_EQ(r.path.front(), p.start.q);
    ASSERT_EQ(r.goal_index, 0);
    EXPECT_EQ(r.path.back(), p.goals[0]);
    std::vector<char> planned(robot().num_dofs(), 0);
    for (const int d : p.dofs) planned[d] = 1;
    constraints::EvaluationData data(robot());
    for (std::size_t i = 0; i < r.path.size(); ++i) {
      const Eigen::VectorXd& q = r.path[i];
      EXPECT_TRUE(robot().within_limits(q)) << "waypoint " << i;
      EXPECT_FALSE(s().collides(*p.collision_world, q)) << "waypoint " << i;
      for (int d = 0; d < q.size(); ++d) {
        if (!planned[d]) {
          EXPECT_EQ(q[d], p.start.q[d]) << "unplanned dof " << d;
        }
      }
      constraints::WorldState ws = p.start;
      ws.q = q;
      for (const ProjectionConstraint& c : p.path_constraints) {
        const double d = std::visit(
            [&](const auto* pc) { return s().evaluator->evaluate(*pc, ws, data, false).distance; },
            c);
        EXPECT_LE(d, tolerance) << "waypoint " << i;
      }
    }
    EXPECT_NEAR(path_length(r.path), r.length, 1e-9);
  }

  // Runs the five seeds, checks every solved path, prints one line per seed; returns #solved.
  int run_seeds(const char* name, const CbirrtProblem& p, OmplBaselineOptions o) const {
    int solved = 0;
    for (const std::uint64_t seed : kSeeds) {
      o.seed = seed;
      const CbirrtResult r = plan_ompl_baseline(p, o);
      std::printf(
          "%s seed %llu: %s in %.3f s, trees %d/%d, %zu waypoints, length %.3f, projections %d "
          "(failed %d), %d checks%s%s\n",
          name, static_cast<unsigned long long>(seed), to_string(r.status).c_str(), r.planning_time,
          r.start_tree_size, r.goal_tree_size, r.path.size(), r.length, r.projections,
          r.projection_failures, r.validity_checks, r.message.empty() ? "" : ": ",
          r.message.c_str());
      if (r.status == CbirrtStatus::kSolved) {
        ++solved;
        check_path(r, p, o.tolerance);
      } else {
        EXPECT_EQ(r.status, CbirrtStatus::kTimeout) << r.message;
        EXPECT_TRUE(r.path.empty());
      }
    }
    std::printf("%s: %d/5 solved\n", name, solved);
    return solved;
  }

  static std::unique_ptr<Scene> scene_;
};
std::unique_ptr<Scene> OmplBaseline::scene_;

TEST_F(OmplBaseline, ProblemSetUp) {
  EXPECT_FALSE(s().collides(s().box, s().q_start));
  EXPECT_FALSE(s().collides(s().box, s().q_swing));
  EXPECT_TRUE(s().collides(s().box, s().q_half_swing));
  EXPECT_TRUE(s().collides(s().blocker, s().q_half_swing));
  ASSERT_GT(s().q_level.size(), 0) << "no level-wrist goal or box placement";
}

// Plain RRTConnect (no path constraints), arm + hand (23 dofs), around the box.
TEST_F(OmplBaseline, UnconstrainedAroundBox) {
  const CbirrtProblem p = problem(s().box, s().arm_hand, s().q_swing);
  OmplBaselineOptions o;
  o.time_limit = 5.0;
  const int solved = run_seeds("unconstrained", p, o);
  EXPECT_GE(solved, 4);
}

// ProjectedStateSpace: wrist orientation within +-0.05 rad along a 25 cm motion.
TEST_F(OmplBaseline, LevelWristOrientation) {
  ASSERT_GT(s().q_level.size(), 0);
  CbirrtProblem p = problem(s().table, s().arm, s().q_level);
  p.path_constraints = {&s().level};
  OmplBaselineOptions o;
  o.time_limit = 5.0;
  const int solved = run_seeds("level wrist", p, o);
  EXPECT_GE(solved, 3);
}

// The same with a box blocking the straight joint-space motion.
TEST_F(OmplBaseline, LevelWristAroundBox) {
  ASSERT_GT(s().q_level.size(), 0);
  CbirrtProblem p = problem(s().level_box, s().arm, s().q_level);
  p.path_constraints = {&s().level};
  OmplBaselineOptions o;
  o.time_limit = 3.0;
  const int solved = run_seeds("level wrist around box", p, o);
  EXPECT_GE(solved, 1);
}

// Interpolated (geodesic) paths keep the constraint and collision-freedom.
TEST_F(OmplBaseline, InterpolatedPathKeepsConstraint) {
  ASSERT_GT(s().q_level.size(), 0);
  CbirrtProblem p = problem(s().table, s().arm, s().q_level);
  p.path_constraints = {&s().level};
  OmplBaselineOptions o;
  o.interpolate = true;
  const CbirrtResult r = plan_ompl_baseline(p, o);
  check_path(r, p, o.tolerance);
  std::printf("interpolated: %zu waypoints, length %.3f (tree path %.3f)\n", r.path.size(),
              r.length, r.length_before_shortcut);
  for (std::size_t i = 1; i < r.path.size(); ++i)
    EXPECT_LE(path_length({r.path[i - 1], r.path[i]}), o.lambda * o.delta + 1e-9) << "edge " << i;
}

// Arm joint 0 with a tall box between start and goal: no path exists; the loose position
// constraint makes it a constrained (projected) problem. Must end at the time limit.
TEST_F(OmplBaseline, BlockedSwingTimesOut) {
  const PoseConstraint loose = right_hand_in_world(
      PoseQuantity::kPosition, "wrist",
      BoxRegion(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), {5.0, 5.0, 5.0}));
  // Joint 0 and the hand roll (which does not move the wrist): still blocked. One constraint
  // on two dofs is folded into one row (the manifold dimension must stay positive).
  CbirrtProblem p = problem(s().blocker, {s().arm[0], s().arm[6]}, s().q_swing);
  p.path_constraints = {&loose, &loose};
  OmplBaselineOptions o;
  o.time_limit = 1.0;
  const auto t0 = std::chrono::steady_clock::now();
  const CbirrtResult r = plan_ompl_baseline(p, o);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("blocked: %s after %.3f s, trees %d/%d: %s\n", to_string(r.status).c_str(), elapsed,
              r.start_tree_size, r.goal_tree_size, r.message.c_str());
  EXPECT_EQ(r.status, CbirrtStatus::kTimeout);
  EXPECT_TRUE(r.path.empty());
  EXPECT_GT(r.start_tree_size, 1);
  EXPECT_LT(elapsed, o.time_limit + 3.0);

  p.path_constraints.clear();  // the plain-space fallback too
  const CbirrtResult plain = plan_ompl_baseline(p, o);
  EXPECT_EQ(plain.status, CbirrtStatus::kTimeout) << plain.message;
}

TEST_F(OmplBaseline, InvalidGoalsAndStart) {
  CbirrtProblem p = problem(s().box, s().arm_hand, s().q_half_swing);
  CbirrtResult r = plan_ompl_baseline(p);
  EXPECT_EQ(r.status, CbirrtStatus::kNoPlan);
  EXPECT_NE(r.message.find("goal 0 dropped: in collision"), std::string::npos) << r.message;

  // Goal violating the path constraint (the swing tilts the wrist far beyond 0.05 rad).
  p = problem(s().table, s().arm, s().q_swing);
  p.path_constraints = {&s().level};
  r = plan_ompl_baseline(p);
  EXPECT_EQ(r.status, CbirrtStatus::kNoPlan);
  EXPECT_NE(r.message.find("goal 0 dropped: violates path constraint"), std::string::npos)
      << r.message;

  p = problem(s().box, s().arm_hand, s().q_swing);
  p.start.q = s().q_half_swing;
  r = plan_ompl_baseline(p);
  EXPECT_EQ(r.status, CbirrtStatus::kNoPlan);
  EXPECT_NE(r.message.find("start in collision"), std::string::npos) << r.message;
}

// Samplers are seeded locally: same seed, same path.
TEST_F(OmplBaseline, Deterministic) {
  ASSERT_GT(s().q_level.size(), 0);
  CbirrtProblem p = problem(s().table, s().arm, s().q_level);
  p.path_constraints = {&s().level};
  OmplBaselineOptions o;
  o.seed = 7;
  const CbirrtResult a = plan_ompl_baseline(p, o);
  const CbirrtResult b = plan_ompl_baseline(p, o);
  ASSERT_EQ(a.status, CbirrtStatus::kSolved) << a.message;
  ASSERT_EQ(b.status, CbirrtStatus::kSolved) << b.message;
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.start_tree_size, b.start_tree_size);
  o.seed = 8;
  const CbirrtResult c = plan_ompl_baseline(p, o);
  if (c.status == CbirrtStatus::kSolved) {
    EXPECT_NE(a.path, c.path);
  }

  const CbirrtProblem u = problem(s().box, s().arm_hand, s().q_swing);
  o.seed = 3;
  const CbirrtResult d = plan_ompl_baseline(u, o);
  const CbirrtResult e = plan_ompl_baseline(u, o);
  ASSERT_EQ(d.status, CbirrtStatus::kSolved) << d.message;
  EXPECT_EQ(d.path, e.path);
}

TEST_F(OmplBaseline, InputErrors) {
  const CbirrtProblem p = problem(s().table, s().arm, s().q_swing);
  CbirrtProblem bad = p;
  bad.evaluator = nullptr;
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  bad = p;
  bad.goals.clear();
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  bad = p;
  bad.goals[0] = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  bad = p;
  bad.dofs = {0, 0};
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  bad = p;
  bad.dofs = {-1};
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  bad = p;
  bad.collision_world = nullptr;
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  bad = p;
  bad.path_constraints = {static_cast<const PoseConstraint*>(nullptr)};
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  bad = p;
  bad.start.attached["nothing"] = constraints::Attachment{0, Eigen::Isometry3d::Identity()};
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  bad = p;
  bad.dofs = {0};
  bad.path_constraints = {&s().level};
  EXPECT_THROW(plan_ompl_baseline(bad), InputError);
  OmplBaselineOptions o;
  o.time_limit = 0.0;
  EXPECT_THROW(plan_ompl_baseline(p, o), InputError);
  o = {};
  o.lambda = 1.0;
  EXPECT_THROW(plan_ompl_baseline(p, o), InputError);
  o = {};
  o.delta = 0.0;
  EXPECT_THROW(plan_ompl_baseline(p, o), InputError);
  o = {};
  o.tolerance = 0.0;
  EXPECT_THROW(plan_ompl_baseline(p, o), InputError);
  o = {};
  o.projection_iterations = 0;
  EXPECT_THROW(plan_ompl_baseline(p, o), InputError);
  o = {};
  o.range = -1.0;
  EXPECT_THROW(plan_ompl_baseline(p, o), InputError);
}

}  // namespace
}  // namespace dexpbd::planning
