// CBiRRT (planning/cbirrt.hpp) on the bimanual LWR4 + Allegro robot in the table scene:
// unconstrained planning around a box obstacle, a level-wrist orientation constraint,
// infeasible problems (goal in an obstacle, goal against the path constraint, a blocked
// one-dof problem that must time out), determinism, shortcutting. Every path is re-checked
// independently: limits, core::in_collision per waypoint, edge lengths, constraint distances
// re-evaluated by the evaluator and by plain FK.
#include "dexpbd/planning/cbirrt.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>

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

PoseConstraint world_constraint(PoseQuantity quantity, const std::string& frame,
                                const constraints::Region& region) {
  PoseConstraint c;
  c.quantity = quantity;
  c.a = FrameRef{FrameRef::Kind::kHand, "right", frame, Eigen::Isometry3d::Identity(), false};
  c.b = FrameRef{};  // world
  c.region = region;
  return c;
}

struct Fixture {
  std::shared_ptr<const core::KinematicModel> robot;
  std::shared_ptr<const core::CollisionModel> collision;
  std::unique_ptr<constraints::ConstraintEvaluator> evaluator;
  core::Scene scene;
  core::CollisionWorld world;          // table + objects
  core::CollisionWorld world_box;      // + a box across the unconstrained motion
  core::CollisionWorld world_blocker;  // + a box across the one-dof motion
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_start, q_goal, q_mid, q_blocked_goal;
  std::vector<int> arm, arm_hand;

  Eigen::Isometry3d fk(const Eigen::VectorXd& q, const std::string& frame) const {
    core::KinematicData k(*robot);
    k.X_WRoot = X_WB;
    core::forward_kinematics(*robot, k, q);
    return core::frame_pose(*robot, k, robot->frame_index(frame));
  }
};

class Cbirrt : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto f = std::make_unique<Fixture>();
    test::load_table_world(*f, f->world);
    f->arm = f->robot->dof_groups().at("right_arm");
    f->arm_hand = f->arm;
    for (const int d : f->robot->dof_groups().at("right_hand")) f->arm_hand.push_back(d);

    // Unconstrained problem: swing the right arm about its first joint; a box sits where the
    // wrist passes half-way.
    f->q_goal = f->q_start;
    f->q_goal[f->arm[0]] += kSwing;
    f->q_mid = f->q_start;
    f->q_mid[f->arm[0]] += kSwing / 2;
    fixture_ = std::move(f);
    Fixture& w = *fixture_;
    const Eigen::Vector3d p_mid = w.fk(w.q_mid, "right_wrist").translation();
    w.world_box = core::build_collision_world(w.scene, kDatasets / "objects");
    w.world_box.add_body(core::make_box_body("box", Eigen::Vector3d::Constant(kBox),
                                             Eigen::Isometry3d(Eigen::Translation3d(p_mid))));
    w.world_blocker = core::build_collision_world(w.scene, kDatasets / "objects");
    w.world_blocker.add_body(core::make_box_body("blocker", Eigen::Vector3d(0.1, 0.1, 1.0),
                                                 Eigen::Isometry3d(Eigen::Translation3d(p_mid))));
  }
  static void TearDownTestSuite() { fixture_.reset(); }

  static constexpr double kSwing = 1.0;  // [rad] of right arm joint 0
  static constexpr double kBox = 0.12;   // [m] edge of the box obstacle

  const Fixture& f() const { return *fixture_; }
  const core::KinematicModel& robot() const { return *fixture_->robot; }

  Eigen::Isometry3d fk(const Eigen::VectorXd& q, const std::string& frame) const {
    return fixture_->fk(q, frame);
  }
  bool collides(const core::CollisionWorld& world, const Eigen::VectorXd& q) const {
    core::CollisionData data(*f().collision, world);
    data.kinematics.X_WRoot = f().X_WB;
    return core::in_collision(*f().collision, world, data, q);
  }

  CbirrtProblem problem(const core::CollisionWorld& world, const std::vector<int>& dofs,
                        const Eigen::VectorXd& goal) const {
    CbirrtProblem p;
    p.evaluator = f().evaluator.get();
    p.start.robot = &robot();
    p.start.q = f().q_start;
    p.start.X_WRoot = f().X_WB;
    p.goals = {goal};
    p.dofs = dofs;
    p.collision_model = f().collision.get();
    p.collision_world = &world;
    return p;
  }

  // Independent checks of a solved path: endpoints, limits, collision, edge length, fixed dofs.
  void check_path(const CbirrtResult& r, const CbirrtProblem& p, const CbirrtOptions& o) const {
    ASSERT_EQ(r.status, CbirrtStatus::kSolved) << r.message;
    ASSERT_GE(r.path.size(), 2u);
    EXPECT_EQ(r.path.front(), p.start.q);
    EXPECT_EQ(r.path.back(), p.goals[r.goal_index]);
    std::vector<char> planned(robot().num_dofs(), 0);
    for (const int d : p.dofs) planned[d] = 1;
    for (std::size_t i = 0; i < r.path.size(); ++i) {
      const Eigen::VectorXd& q = r.path[i];
      EXPECT_TRUE(robot().within_limits(q)) << "waypoint " << i;
      EXPECT_FALSE(collides(*p.collision_world, q)) << "waypoint " << i;
      for (int d = 0; d < q.size(); ++d) {
        if (!planned[d]) {
          EXPECT_EQ(q[d], p.start.q[d]) << "unplanned dof " << d << " moved";
        }
      }
      if (i > 0) {
        EXPECT_LE(path_length({r.path[i - 1], q}), o.step_size * (1.0 + 1e-9)) << "edge " << i;
      }
    }
    EXPECT_NEAR(path_length(r.path), r.length, 1e-9);
  }

  // Evaluator and plain-FK distance of a world-relative right-wrist constraint.
  void check_constraint(const PoseConstraint& c, const CbirrtResult& r, double tolerance) const {
    constraints::EvaluationData data(robot());
    for (std::size_t i = 0; i < r.path.size(); ++i) {
      constraints::WorldState s;
      s.robot = &robot();
      s.q = r.path[i];
      s.X_WRoot = f().X_WB;
      EXPECT_LE(f().evaluator->evaluate(c, s, data, false).distance, tolerance) << "waypoint " << i;
      const Eigen::Isometry3d X = fk(r.path[i], "right_" + c.a.frame);
      const Eigen::Vector3d v = c.quantity == PoseQuantity::kPosition
                                    ? Eigen::Vector3d(X.translation())
                                    : core::rotation_vector(X.linear());
      EXPECT_LE(c.region.signed_distance(v), tolerance) << "waypoint " << i << " (FK)";
    }
  }

  // The level-wrist problem: orientation box +-0.05 rad about the start's, and a goal 25 cm
  // away (lateral) projected onto position + orientation.
  struct Level {
    PoseConstraint orientation, position;
    Eigen::VectorXd goal;
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  };
  Level level_problem() const {
    Level l;
    const Eigen::Isometry3d X = fk(f().q_start, "right_wrist");
    l.orientation = world_constraint(PoseQuantity::kOrientation, "wrist",
                                     BoxRegion(core::rotation_vector(X.linear()),
                                               Eigen::Matrix3d::Identity(), {0.05, 0.05, 0.05}));
    // The first of six axis directions whose goal projects (reachable, collision-free).
    const Eigen::Vector3d directions[] = {-Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY(),
                                          Eigen::Vector3d::UnitX(),  -Eigen::Vector3d::UnitX(),
                                          Eigen::Vector3d::UnitZ(),  -Eigen::Vector3d::UnitZ()};
    for (const Eigen::Vector3d& u : directions) {
      l.position = world_constraint(PoseQuantity::kPosition, "wrist",
                                    SphereRegion(X.translation() + kLevelDistance * u, 0.005));
      ProjectionOptions po;
      po.dofs = f().arm;
      po.restarts = 10;
      Projector projector(*f().evaluator, {&l.position, &l.orientation}, po);
      constraints::WorldState s;
      s.robot = &robot();
      s.q = f().q_start;
      s.X_WRoot = f().X_WB;
      constraints::EvaluationData data(robot());
      const ProjectionResult r = projector.project(s, data);
      if (!r.success || collides(f().world_box, r.q)) continue;
      l.goal = r.q;
      l.direction = u;
      return l;
    }
    ADD_FAILURE() << "no level-wrist goal projects";
    return l;
  }
  static constexpr double kLevelDistance = 0.25;  // [m]

  static std::unique_ptr<Fixture> fixture_;
};
std::unique_ptr<Fixture> Cbirrt::fixture_;

TEST_F(Cbirrt, ProblemSetUp) {
  EXPECT_FALSE(collides(f().world_box, f().q_start));
  EXPECT_FALSE(collides(f().world_box, f().q_goal));
  EXPECT_TRUE(collides(f().world_box, f().q_mid)) << "the box must block the straight motion";
  EXPECT_TRUE(collides(f().world_blocker, f().q_mid));
}

// Plain bidirectional RRT (no path constraints) around the box, arm + hand planned (23 dofs).
TEST_F(Cbirrt, UnconstrainedAroundBox) {
  const CbirrtProblem p = problem(f().world_box, f().arm_hand, f().q_goal);
  int solved = 0;
  for (const std::uint64_t seed : kSeeds) {
    CbirrtOptions o;
    o.seed = seed;
    o.time_limit = 5.0;
    const CbirrtResult r = plan_cbirrt(p, o);
    std::printf(
        "unconstrained seed %llu: %s in %.3f s + shortcut %.3f s, %d iterations, trees "
        "%d/%d, %zu waypoints, length %.3f -> %.3f (%d shortcuts), %d checks\n",
        static_cast<unsigned long long>(seed), to_string(r.status).c_str(), r.planning_time,
        r.shortcut_time, r.iterations, r.start_tree_size, r.goal_tree_size, r.path.size(),
        r.length_before_shortcut, r.length, r.shortcuts_accepted, r.validity_checks);
    check_path(r, p, o);
    EXPECT_TRUE(r.projection_statistics.empty());
    EXPECT_EQ(r.projections, 0);
    solved += r.status == CbirrtStatus::kSolved;
  }
  EXPECT_EQ(solved, 5);
}

// Level wrist: orientation within +-0.05 rad of the start's along a 25 cm lateral motion.
TEST_F(Cbirrt, LevelWristOrientation) {
  const Level l = level_problem();
  CbirrtProblem p = problem(f().world, f().arm, l.goal);
  p.path_constraints = {&l.orientation};
  ASSERT_FALSE(collides(f().world, l.goal));
  std::printf("level wrist goal: %.2f m along (%.0f, %.0f, %.0f)\n", kLevelDistance,
              l.direction.x(), l.direction.y(), l.direction.z());
  int solved = 0;
  for (const std::uint64_t seed : kSeeds) {
    CbirrtOptions o;
    o.seed = seed;
    o.time_limit = 5.0;
    const CbirrtResult r = plan_cbirrt(p, o);
    std::printf(
        "level wrist seed %llu: %s in %.3f s + shortcut %.3f s, %d iterations, trees "
        "%d/%d, %zu waypoints, length %.3f -> %.3f (%d shortcuts), projections %d "
        "(failed %d), rejected %d\n",
        static_cast<unsigned long long>(seed), to_string(r.status).c_str(), r.planning_time,
        r.shortcut_time, r.iterations, r.start_tree_size, r.goal_tree_size, r.path.size(),
        r.length_before_shortcut, r.length, r.shortcuts_accepted, r.projections,
        r.projection_failures, r.rejected_steps);
    check_path(r, p, o);
    check_constraint(l.orientation, r, o.projection.tolerance);
    ASSERT_EQ(r.projection_statistics.size(), 1u);
    EXPECT_GT(r.projection_statistics[0].attempts, 0);
    EXPECT_EQ(r.projection_statistics[0].attempts, r.projections);
    EXPECT_EQ(r.projection_statistics[0].failures, r.projection_failures);
    solved += r.status == CbirrtStatus::kSolved;
  }
  EXPECT_EQ(solved, 5);
}

// The level wrist with a box across the wrist's straight motion: the trees must go around it
// on the constraint manifold.
TEST_F(Cbirrt, LevelWristAroundBox) {
  const Level l = level_problem();
  // The first placement on the hand half-way (joint-space midpoint) that leaves the start and
  // goal free: it blocks the straight joint-space motion.
  core::CollisionWorld world;
  const Eigen::VectorXd q_half = 0.5 * (f().q_start + l.goal);
  const Eigen::Isometry3d X_half = fk(q_half, "right_wrist");
  bool placed = false;
  for (const double x : {0.1, 0.06, 0.14, 0.02}) {
    for (const double z : {-0.03, 0.0, -0.06}) {
      if (placed) break;
      world = core::build_collision_world(f().scene, kDatasets / "objects");
      world.add_body(core::make_box_body(
          "box", Eigen::Vector3d::Constant(0.05),
          Eigen::Isometry3d(Eigen::Translation3d(X_half * Eigen::Vector3d(x, 0.0, z)))));
      placed = !collides(world, f().q_start) && !collides(world, l.goal) && collides(world, q_half);
      if (placed) std::printf("box on the half-way hand at (%.2f, 0, %.2f) in right_wrist\n", x, z);
    }
  }
  ASSERT_TRUE(placed) << "no box placement blocks the level motion";
  CbirrtProblem p = problem(world, f().arm, l.goal);
  p.path_constraints = {&l.orientation};
  ASSERT_FALSE(collides(world, f().q_start));
  ASSERT_FALSE(collides(world, l.goal));
  int solved = 0;
  for (const std::uint64_t seed : kSeeds) {
    CbirrtOptions o;
    o.seed = seed;
    o.time_limit = 5.0;
    const CbirrtResult r = plan_cbirrt(p, o);
    std::printf(
        "level wrist around box seed %llu: %s in %.3f s + shortcut %.3f s, %d "
        "iterations, trees %d/%d, length %.3f -> %.3f, projections %d (failed %d)\n",
        static_cast<unsigned long long>(seed), to_string(r.status).c_str(), r.planning_time,
        r.shortcut_time, r.iterations, r.start_tree_size, r.goal_tree_size,
        r.length_before_shortcut, r.length, r.projections, r.projection_failures);
    check_path(r, p, o);
    check_constraint(l.orientation, r, o.projection.tolerance);
    solved += r.status == CbirrtStatus::kSolved;
  }
  EXPECT_EQ(solved, 5);
}

TEST_F(Cbirrt, GoalInObstacleHasNoPlan) {
  const CbirrtProblem p = problem(f().world_box, f().arm_hand, f().q_mid);
  CbirrtOptions o;
  o.time_limit = 2.0;
  const auto t0 = std::chrono::steady_clock::now();
  const CbirrtResult r = plan_cbirrt(p, o);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("goal in obstacle: %s: %s\n", to_string(r.status).c_str(), r.message.c_str());
  EXPECT_EQ(r.status, CbirrtStatus::kNoPlan);
  EXPECT_NE(r.message.find("goal 0 dropped: in collision"), std::string::npos) << r.message;
  EXPECT_TRUE(r.path.empty());
  EXPECT_EQ(r.goal_tree_size, 0);
  EXPECT_LT(elapsed, 2.0 + 5.0);
}

TEST_F(Cbirrt, GoalAgainstPathConstraintHasNoPlan) {
  // The start's wrist height as a path constraint; the goal is 10 cm lower.
  const Eigen::Vector3d p_start = fk(f().q_start, "right_wrist").translation();
  const PoseConstraint height =
      world_constraint(PoseQuantity::kPosition, "wrist",
                       BoxRegion(p_start, Eigen::Matrix3d::Identity(), {2.0, 2.0, 0.01}));
  const PoseConstraint low = world_constraint(
      PoseQuantity::kPosition, "wrist", SphereRegion(p_start - Eigen::Vector3d(0, 0, 0.1), 0.005));
  ProjectionOptions po;
  po.dofs = f().arm;
  po.restarts = 10;
  Projector projector(*f().evaluator, {&low}, po);
  constraints::WorldState s = problem(f().world, f().arm, f().q_start).start;
  constraints::EvaluationData data(robot());
  const ProjectionResult goal = projector.project(s, data);
  ASSERT_TRUE(goal.success) << goal.message;
  CbirrtProblem p = problem(f().world, f().arm, goal.q);
  p.path_constraints = {&height};
  const CbirrtResult r = plan_cbirrt(p);
  std::printf("goal against path constraint: %s: %s\n", to_string(r.status).c_str(),
              r.message.c_str());
  EXPECT_EQ(r.status, CbirrtStatus::kNoPlan);
  EXPECT_NE(r.message.find("goal 0 dropped: violates path constraint position"), std::string::npos)
      << r.message;
  EXPECT_TRUE(r.path.empty());
}

// One planned dof (right arm joint 0) with a tall box between start and goal: the only path
// is blocked, the search must end at the time limit (and at the iteration limit), with its
// statistics. A loose position constraint makes every step go through the Projector.
TEST_F(Cbirrt, BlockedOneDofTimesOut) {
  const PoseConstraint loose = world_constraint(
      PoseQuantity::kPosition, "wrist",
      BoxRegion(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), {5.0, 5.0, 5.0}));
  CbirrtProblem p = problem(f().world_blocker, {f().arm[0]}, f().q_goal);
  p.path_constraints = {&loose};
  ASSERT_FALSE(collides(f().world_blocker, f().q_start));
  ASSERT_FALSE(collides(f().world_blocker, f().q_goal));
  CbirrtOptions o;
  o.time_limit = 2.0;
  const auto t0 = std::chrono::steady_clock::now();
  const CbirrtResult r = plan_cbirrt(p, o);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("blocked: %s after %.3f s (%d iterations, trees %d/%d, projections %d): %s\n",
              to_string(r.status).c_str(), elapsed, r.iterations, r.start_tree_size,
              r.goal_tree_size, r.projections, r.message.c_str());
  EXPECT_EQ(r.status, CbirrtStatus::kTimeout);
  EXPECT_TRUE(r.path.empty());
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(r.start_tree_size, 1);
  EXPECT_GT(r.goal_tree_size, 1);
  EXPECT_GT(r.rejected_steps, 0);
  ASSERT_EQ(r.projection_statistics.size(), 1u);
  EXPECT_GT(r.projection_statistics[0].attempts, 0);
  EXPECT_LT(elapsed, o.time_limit + 5.0);

  o.max_iterations = 50;
  const CbirrtResult limited = plan_cbirrt(p, o);
  EXPECT_EQ(limited.status, CbirrtStatus::kNoPlan);
  EXPECT_EQ(limited.iterations, 50);
  EXPECT_NE(limited.message.find("iteration limit"), std::string::npos) << limited.message;
}

// Same seed, same path; GNAT and linear nearest neighbours (both exact) agree too.
TEST_F(Cbirrt, Deterministic) {
  const Level l = level_problem();
  CbirrtProblem p = problem(f().world, f().arm, l.goal);
  p.path_constraints = {&l.orientation};
  CbirrtOptions o;
  o.seed = 7;
  const CbirrtResult a = plan_cbirrt(p, o);
  const CbirrtResult b = plan_cbirrt(p, o);
  o.nearest_neighbors = CbirrtOptions::NearestNeighbors::kLinear;
  const CbirrtResult c = plan_cbirrt(p, o);
  ASSERT_EQ(a.status, CbirrtStatus::kSolved) << a.message;
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.path, c.path);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.start_tree_size, b.start_tree_size);
  o.nearest_neighbors = CbirrtOptions::NearestNeighbors::kGnat;
  o.seed = 8;
  const CbirrtResult d = plan_cbirrt(p, o);
  ASSERT_EQ(d.status, CbirrtStatus::kSolved) << d.message;
  EXPECT_NE(a.path, d.path) << "another seed should give another path";
}

// Shortcutting keeps the constraint and collision-freedom and never lengthens the path; the
// tree search before it is the same as without shortcutting.
TEST_F(Cbirrt, ShortcuttingKeepsConstraints) {
  const Level l = level_problem();
  CbirrtProblem p = problem(f().world_box, f().arm, l.goal);
  p.path_constraints = {&l.orientation};
  int shortened = 0;
  for (const std::uint64_t seed : kSeeds) {
    CbirrtOptions o;
    o.seed = seed;
    o.shortcut_iterations = 0;
    const CbirrtResult raw = plan_cbirrt(p, o);
    o.shortcut_iterations = 200;
    o.shortcut_time_limit = 2.0;
    const CbirrtResult r = plan_cbirrt(p, o);
    ASSERT_EQ(raw.status, CbirrtStatus::kSolved) << raw.message;
    check_path(r, p, o);
    check_constraint(l.orientation, r, o.projection.tolerance);
    EXPECT_NEAR(r.length_before_shortcut, raw.length, 1e-12);
    EXPECT_LE(r.length, raw.length + 1e-12);
    shortened += r.length < raw.length;
    std::printf("shortcut seed %llu: length %.3f -> %.3f, %zu -> %zu waypoints, %d accepted\n",
                static_cast<unsigned long long>(seed), raw.length, r.length, raw.path.size(),
                r.path.size(), r.shortcuts_accepted);
  }
  EXPECT_GE(shortened, 1);
}

// A held object moves with its link. An object gripped by the hand, left in the world as a
// static body, puts the start in collision; attached to the wrist link (the hand's links
// allowed to touch it) it is carried around the box: every waypoint re-checked with the
// object posed at the link.
TEST_F(Cbirrt, HeldObjectMovesWithTheHand) {
  const int link = robot().link_index("right_hand_wrist");
  std::vector<int> hand_links;
  for (int l = 0; l < robot().num_links(); ++l) {
    if (robot().links()[l].name.rfind("right_hand", 0) == 0) hand_links.push_back(l);
  }
  ASSERT_GT(hand_links.size(), 10u);
  auto link_pose = [&](const Eigen::VectorXd& q) {
    core::KinematicData k(robot());
    k.X_WRoot = f().X_WB;
    core::forward_kinematics(robot(), k, q);
    return k.X_WL[link];
  };
  // 8 cm towards the fingers and 3 cm out of the palm, in the right_wrist frame.
  const core::Frame& wrist = robot().frames()[robot().frame_index("right_wrist")];
  ASSERT_EQ(wrist.link, link);
  const Eigen::Isometry3d X_LO = wrist.X_LF * Eigen::Translation3d(0.08, 0.0, -0.03);

  core::CollisionWorld world = core::build_collision_world(f().scene, kDatasets / "objects");
  world.add_body(core::make_box_body(
      "box", Eigen::Vector3d::Constant(kBox),
      Eigen::Isometry3d(Eigen::Translation3d(fk(f().q_mid, "right_wrist").translation()))));
  const int held = world.add_body(
      core::make_box_body("held", Eigen::Vector3d::Constant(0.08), link_pose(f().q_start) * X_LO));
  CbirrtProblem p = problem(world, f().arm_hand, f().q_goal);
  CbirrtOptions o;
  o.time_limit = 5.0;
  const CbirrtResult static_object = plan_cbirrt(p, o);
  EXPECT_EQ(static_object.status, CbirrtStatus::kNoPlan);
  EXPECT_NE(static_object.message.find("start in collision"), std::string::npos)
      << static_object.message;

  p.start.attached["held"] = constraints::Attachment{link, X_LO};
  p.attached_touch_links = hand_links;
  const CbirrtResult r = plan_cbirrt(p, o);
  ASSERT_EQ(r.status, CbirrtStatus::kSolved) << r.message;
  core::CollisionData data(*f().collision, world);
  data.kinematics.X_WRoot = f().X_WB;
  for (const int l : hand_links) core::set_link_body_allowed(*f().collision, data, l, held, true);
  for (std::size_t i = 0; i < r.path.size(); ++i) {
    core::update_poses(*f().collision, data, r.path[i]);
    core::set_body_pose(world, data, held, link_pose(r.path[i]) * X_LO);
    EXPECT_FALSE(core::in_collision(*f().collision, world, data)) << "waypoint " << i;
  }
  std::printf("held object: %zu waypoints, length %.3f\n", r.path.size(), r.length);
}

// core's certified continuous check instead of the discrete motion validator.
TEST_F(Cbirrt, ContinuousMotionCheck) {
  const CbirrtProblem p = problem(f().world_box, f().arm_hand, f().q_goal);
  for (const std::uint64_t seed : {1, 2}) {
    CbirrtOptions o;
    o.seed = seed;
    o.motion_check = CbirrtOptions::MotionCheck::kContinuous;
    const CbirrtResult r = plan_cbirrt(p, o);
    std::printf("continuous seed %llu: %s in %.3f s + shortcut %.3f s, length %.3f -> %.3f\n",
                static_cast<unsigned long long>(seed), to_string(r.status).c_str(), r.planning_time,
                r.shortcut_time, r.length_before_shortcut, r.length);
    check_path(r, p, o);
    // Every edge certified: re-check it independently.
    core::CollisionData data(*f().collision, f().world_box);
    data.kinematics.X_WRoot = f().X_WB;
    for (std::size_t i = 1; i < r.path.size(); ++i) {
      EXPECT_EQ(
          core::check_motion(*f().collision, f().world_box, data, r.path[i - 1], r.path[i]).status,
          core::MotionStatus::kFree)
          << "edge " << i;
    }
  }
}

TEST_F(Cbirrt, InputErrors) {
  CbirrtProblem p = problem(f().world, f().arm, f().q_goal);
  CbirrtProblem bad = p;
  bad.evaluator = nullptr;
  EXPECT_THROW(plan_cbirrt(bad), InputError);
  bad = p;
  bad.goals.clear();
  EXPECT_THROW(plan_cbirrt(bad), InputError);
  bad = p;
  bad.goals[0] = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(plan_cbirrt(bad), InputError);
  bad = p;
  bad.dofs = {0, 0};
  EXPECT_THROW(plan_cbirrt(bad), InputError);
  bad = p;
  bad.dofs = {robot().num_dofs()};
  EXPECT_THROW(plan_cbirrt(bad), InputError);
  bad = p;
  bad.start.attached["nothing"] = constraints::Attachment{0, Eigen::Isometry3d::Identity()};
  EXPECT_THROW(plan_cbirrt(bad), InputError);
  bad = p;
  bad.collision_world = nullptr;
  EXPECT_THROW(plan_cbirrt(bad), InputError);
  CbirrtOptions o;
  o.step_size = 0.0;
  EXPECT_THROW(plan_cbirrt(p, o), InputError);
  o = {};
  o.time_limit = -1.0;
  EXPECT_THROW(plan_cbirrt(p, o), InputError);
  o = {};
  o.motion_check = CbirrtOptions::MotionCheck::kContinuous;
  bad = problem(f().world_box, f().arm, f().q_goal);  // "box" is a body of this world
  bad.start.attached["box"] = constraints::Attachment{0, Eigen::Isometry3d::Identity()};
  EXPECT_THROW(plan_cbirrt(bad, o), InputError);
}

}  // namespace
}  // namespace dexpbd::planning
