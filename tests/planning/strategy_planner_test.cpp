// Strategy planning (planning/strategy_planner.hpp) on hand-written strategy graphs with known
// solutions, in the bundled table scene (bimanual LWR4 + Allegro): targets are computed by
// forward kinematics at collision-free configurations of the robot, so each feasible graph has
// a solution by construction. Reach graph (two arcs), one inconsistent node constraint (no plan,
// failure statistics, then planned with the constraint deactivated), a constraint relative to
// an object with a contact, a held spoon, an unreachable target, determinism, input errors.
// Every successful plan is re-checked independently: check_plan, a fresh evaluator built from
// the scene, segment continuity, the plan file round trip.
#include "dexpbd/planning/strategy_planner.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/scene.hpp"
#include "dexpbd/core/se3.hpp"
#include "graph_builders.hpp"

namespace dexpbd::planning {
namespace {

namespace fs = std::filesystem;
using constraints::BoxRegion;
using constraints::ContactConstraint;
using constraints::FrameRef;
using constraints::PoseConstraint;
using constraints::PoseQuantity;
using constraints::SphereRegion;
using constraints::StrategyGraph;
using constraints::TaskConstraint;
using Clock = std::chrono::steady_clock;

const fs::path kDatasets = DEXPBD_DATASETS_DIR;
using testing::cube;
using testing::pose_tc;

FrameRef hand_frame(const std::string& frame) {
  return FrameRef{FrameRef::Kind::kHand, "right", frame, Eigen::Isometry3d::Identity(), false};
}
FrameRef object_frame(const std::string& object, const std::string& label) {
  return FrameRef{FrameRef::Kind::kObject, object, label, Eigen::Isometry3d::Identity(), false};
}

TaskConstraint contact_tc(int id, const std::string& a, const std::string& b) {
  ContactConstraint c;
  c.a = a;
  c.b = b;
  c.threshold = 0.005;
  c.normal_region = SphereRegion(Eigen::Vector3d::UnitZ(), 2.0);  // every unit normal
  TaskConstraint t;
  t.id = id;
  t.value = c;
  return t;
}

const PoseConstraint& pose_of(const StrategyGraph& g, int id) {
  for (const TaskConstraint* c : g.all_constraints())
    if (c->id == id) return std::get<PoseConstraint>(c->value);
  throw std::runtime_error("no constraint " + std::to_string(id));
}

struct Fixture {
  core::Scene scene;
  std::unique_ptr<core::ObjectLibrary> objects;
  core::HandMap hand_map;
  std::shared_ptr<const core::KinematicModel> robot;
  std::unique_ptr<PlanningWorld> world;
  StrategyGraph base;  // hands, objects, embodiment, node 0
  std::vector<int> right_arm, right_hand;
  Eigen::VectorXd q_start, q_a, q_b;
  double table_top = 0.0;

  Eigen::Isometry3d fk(const Eigen::VectorXd& q, const std::string& frame) const {
    core::KinematicData k(*robot);
    k.X_WRoot = scene.robot->X_WB;
    core::forward_kinematics(*robot, k, q);
    return core::frame_pose(*robot, k, robot->frame_index(frame));
  }
  Eigen::Isometry3d link_pose(const Eigen::VectorXd& q, const std::string& link) const {
    core::KinematicData k(*robot);
    k.X_WRoot = scene.robot->X_WB;
    core::forward_kinematics(*robot, k, q);
    return k.X_WL[robot->link_index(link)];
  }
  bool collides(const Eigen::VectorXd& q) const {
    core::CollisionData d(world->collision_model(), world->collision_world());
    d.kinematics.X_WRoot = scene.robot->X_WB;
    return core::in_collision(world->collision_model(), world->collision_world(), d, q);
  }
};

class StrategyPlanner : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto f = std::make_unique<Fixture>();
    f->scene = core::load_scene(kDatasets / "scenes/table_three_objects.json");
    f->objects = std::make_unique<core::ObjectLibrary>(kDatasets / "objects");
    f->hand_map = core::load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json");
    f->robot = core::load_robot(f->scene.resolve(f->scene.robot->model));
    StrategyGraph& g = f->base;
    g.task = "strategy_planner_test";
    g.hands = {constraints::GraphHand{"left", {}}, constraints::GraphHand{"right", {}}};
    for (const core::SceneObject& o : f->scene.objects)
      g.objects.push_back(constraints::GraphObject{o.name, o.object, {o.X_WO}});
    g.table = f->scene.table;
    g.nodes.push_back(constraints::StrategyNode{"start", {0.0, 0.0}, {}});
    g.embodiment.kind = "robot";
    g.embodiment.robot = f->robot->name();
    g.embodiment.hand_map = f->hand_map;
    f->world = std::make_unique<PlanningWorld>(g, f->scene, *f->objects);
    f->right_arm = f->robot->dof_groups().at("right_arm");
    f->right_hand = f->robot->dof_groups().at("right_hand");
    f->q_start = f->world->q_start();
    f->table_top = f->scene.table->X_WT.translation().z();

    // Two known collision-free configurations: the right arm's joints moved from the scene's
    // start (a) and from a (b), accepted when nothing collides, the wrist stays 10 cm above
    // the table top and its rotation angle below 2.5 rad (away from the rotation-vector jump).
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-0.35, 0.35);
    const auto draw = [&](const Eigen::VectorXd& from) {
      for (int tries = 0; tries < 2000; ++tries) {
        Eigen::VectorXd q = from;
        for (const int d : f->right_arm) q[d] += u(rng);
        if (!f->robot->within_limits(q)) continue;
        const Eigen::Isometry3d X = f->fk(q, "right_wrist");
        if (X.translation().z() < f->table_top + 0.10) continue;
        if (core::rotation_vector(X.linear()).norm() > 2.5) continue;
        if ((X.translation() - f->fk(from, "right_wrist").translation()).norm() < 0.08) continue;
        if (f->collides(q)) continue;
        return q;
      }
      throw std::runtime_error("no collision-free configuration drawn");
    };
    ASSERT_FALSE(f->collides(f->q_start));
    f->q_a = draw(f->q_start);
    f->q_b = draw(f->q_a);
    fixture_ = std::move(f);
  }
  static void TearDownTestSuite() { fixture_.reset(); }

  static const Fixture& f() { return *fixture_; }

  // Path constraint of every arc: the right wrist above the table top (+5 cm) in a 6 m box.
  static TaskConstraint above_table(int id) {
    const double z0 = f().table_top + 0.05, z1 = 3.0;
    return pose_tc(id, PoseQuantity::kPosition, hand_frame("wrist"), FrameRef{},
                   BoxRegion(Eigen::Vector3d(0, 0, 0.5 * (z0 + z1)), Eigen::Matrix3d::Identity(),
                             Eigen::Vector3d(3.0, 3.0, 0.5 * (z1 - z0))));
  }

  static void add_step(StrategyGraph& g, std::vector<TaskConstraint> arc,
                       std::vector<TaskConstraint> node) {
    const int to = static_cast<int>(g.nodes.size());
    g.nodes.push_back(
        constraints::StrategyNode{"subgoal_" + std::to_string(to), {0.0, 100.0}, std::move(node)});
    constraints::StrategyArc a;
    a.from = to - 1;
    a.to = to;
    a.duration = {0.0, 100.0};
    a.constraints = std::move(arc);
    g.arcs.push_back(std::move(a));
  }

  // Ids: 1 = wrist position at q_a, 2 = wrist orientation at q_a, 3 = index tip at q_b,
  // 10/11 = the arcs' above-table path constraints.
  static StrategyGraph reach_graph() {
    StrategyGraph g = f().base;
    const Eigen::Isometry3d Xa = f().fk(f().q_a, "right_wrist");
    add_step(g, {above_table(10)},
             {pose_tc(1, PoseQuantity::kPosition, hand_frame("wrist"), FrameRef{},
                      cube(Xa.translation(), 0.02)),
              pose_tc(2, PoseQuantity::kOrientation, hand_frame("wrist"), FrameRef{},
                      cube(core::rotation_vector(Xa.linear()), 0.1))});
    add_step(g, {above_table(11)},
             {pose_tc(3, PoseQuantity::kPosition, hand_frame("index_tip"), FrameRef{},
                      SphereRegion(f().fk(f().q_b, "right_index_tip").translation(), 0.01))});
    constraints::validate(g, "reach graph");
    return g;
  }

  // Arc 0 to node 1: the right index tip within 6 cm of a point 6 cm from the bottle's centre
  // of mass towards the robot (horizontally), and the right index distal link touching the
  // bottle. Optionally the bottle's com frame and the horizontal unit vector towards the robot.
  static StrategyGraph bottle_touch_graph(Eigen::Isometry3d* X_WF_out = nullptr,
                                          Eigen::Vector3d* towards_out = nullptr) {
    const core::SceneObject& bottle = *f().scene.find_object("mustard_bottle");
    const auto model = f().objects->get(bottle.object);
    const Eigen::Isometry3d X_WF = bottle.X_WO * model->frame("com").X_OF;
    Eigen::Vector3d towards = f().scene.robot->X_WB.translation() - X_WF.translation();
    towards.z() = 0.0;
    towards.normalize();
    const Eigen::Vector3d p_W = X_WF.translation() + 0.06 * towards;
    StrategyGraph g = f().base;
    add_step(
        g, {above_table(10)},
        {pose_tc(1, PoseQuantity::kPosition, hand_frame("index_tip"),
                 object_frame("mustard_bottle", "com"), SphereRegion(X_WF.inverse() * p_W, 0.06)),
         contact_tc(2, "right.index_distal", "mustard_bottle")});
    if (X_WF_out != nullptr) *X_WF_out = X_WF;
    if (towards_out != nullptr) *towards_out = towards;
    return g;
  }

  static StrategyPlanningOptions options(std::uint64_t seed, double time_limit = 20.0) {
    StrategyPlanningOptions o;
    o.seed = seed;
    o.time_limit = time_limit;
    o.arc_time_limit = 5.0;
    return o;
  }

  // Independent checks of a successful plan: check_plan, every waypoint's planned constraints
  // re-evaluated with a fresh evaluator from the scene, limits, continuity.
  static void verify_plan(const StrategyPlan& plan, const StrategyGraph& g) {
    ASSERT_TRUE(plan.success) << plan.message;
    const PlanCheck check = check_plan(plan, g, *f().world);
    EXPECT_TRUE(check.ok) << (check.problems.empty() ? "" : check.problems.front());
    EXPECT_EQ(check.collisions, 0);
    EXPECT_GT(check.constraint_evaluations, 0);

    auto robot = core::load_robot(f().scene.resolve(f().scene.robot->model));
    constraints::ConstraintEvaluatorOptions eo;
    eo.collision = std::make_shared<const core::CollisionModel>(robot);
    eo.object_full_mesh = false;  // as the PlanningWorld (default full_mesh_contacts = false)
    core::ObjectLibrary library(kDatasets / "objects");
    const auto ev =
        constraints::ConstraintEvaluator::from_scene(robot, f().hand_map, f().scene, library, eo);
    constraints::EvaluationData data(*robot);
    std::map<int, const TaskConstraint*> by_id;
    for (const TaskConstraint* c : g.all_constraints()) by_id[c->id] = c;
    const auto distance = [&](int id, const constraints::WorldState& s) {
      data.fk_valid = false;
      const TaskConstraint* c = by_id.at(id);
      if (const auto* p = std::get_if<PoseConstraint>(&c->value))
        return ev.evaluate(*p, s, data, false).distance;
      return ev.evaluate(std::get<ContactConstraint>(c->value), s, data, false).distance;
    };
    for (std::size_t si = 0; si < plan.segments.size(); ++si) {
      const PlanSegment& seg = plan.segments[si];
      ASSERT_FALSE(seg.waypoints.empty()) << "segment " << si;
      if (si > 0) {
        EXPECT_EQ(plan.segments[si - 1].waypoints.back(), seg.waypoints.front())
            << "segment " << si << " does not start where the previous one ends";
      } else {
        EXPECT_EQ(seg.waypoints.front(), f().q_start) << "the plan does not start at the scene";
      }
      constraints::WorldState s;
      s.robot = robot.get();
      s.X_WRoot = f().scene.robot->X_WB;
      s.table = f().scene.table;
      s.X_WO = seg.X_WO;
      s.X_WF_start = seg.X_WF_start;
      for (const HeldObject& h : seg.held)
        s.attached[h.object] = {robot->link_index(h.link_name), h.X_LO};
      for (std::size_t k = 0; k < seg.waypoints.size(); ++k) {
        s.q = seg.waypoints[k];
        EXPECT_TRUE(robot->within_limits(s.q, 1e-9)) << "segment " << si << " waypoint " << k;
        for (const int id : seg.path_constraints)
          EXPECT_LE(distance(id, s), 1e-3) << "segment " << si << " waypoint " << k << " id " << id;
      }
      constraints::WorldState e = s;
      for (const auto& [name, X] : seg.X_WO_after)
        if (!e.attached.count(name)) e.X_WO[name] = X;
      for (const int id : seg.goal_constraints)
        EXPECT_LE(distance(id, e), 1e-3) << "segment " << si << " goal id " << id;
    }
  }

  static double rate(const StrategyPlan& p, int id) {
    for (const ConstraintPlanningStatistics& s : p.statistics)
      if (s.id == id) return s.failure_rate();
    return -1.0;
  }

  static inline std::unique_ptr<Fixture> fixture_;
};

TEST_F(StrategyPlanner, TwoArcReachGraphPlansAndRoundTrips) {
  const StrategyGraph g = reach_graph();
  const StrategyPlan plan = plan_strategy(g, *f().world, options(1));
  ASSERT_TRUE(plan.success) << plan.message;
  EXPECT_EQ(plan.subgoals_reached, 2);
  ASSERT_EQ(plan.subgoals.size(), 2u);
  EXPECT_TRUE(plan.subgoals[0].reached && plan.subgoals[1].reached);
  // The scene's configuration satisfies the above-table path constraint: no approach.
  ASSERT_EQ(plan.segments.size(), 2u);
  EXPECT_EQ(plan.segments[0].kind, "arc");
  EXPECT_EQ(plan.segments[0].arc, 0);
  EXPECT_EQ(plan.segments[1].arc, 1);
  // Node 1's constraints and arc 1's (start-independent) path constraint are planned at node 1
  // (arc 0's path constraint is a path constraint, checked at every waypoint, the last too).
  const std::vector<int>& goal0 = plan.segments[0].goal_constraints;
  for (const int id : {1, 2, 11})
    EXPECT_NE(std::find(goal0.begin(), goal0.end(), id), goal0.end()) << id;
  EXPECT_EQ(plan.segments[0].path_constraints, std::vector<int>{10});
  EXPECT_EQ(plan.segments[1].path_constraints, std::vector<int>{11});
  EXPECT_EQ(plan.segments[1].goal_constraints, std::vector<int>{3});
  EXPECT_TRUE(plan.segments[1].object_constraints.empty());
  verify_plan(plan, g);
  for (const PlanSegment& s : plan.segments) {
    ASSERT_EQ(s.max_distance.size(), s.waypoints.size());
    for (const double d : s.max_distance) EXPECT_LE(d, 1e-3);
  }

  const fs::path file = fs::temp_directory_path() / "dexpbd_strategy_planner_test_plan.json";
  save_plan(plan, file);
  EXPECT_EQ(core::read_json_file(file).at("format"), "dexpbd.plan");
  const StrategyPlan back = load_plan(file);
  fs::remove(file);
  EXPECT_EQ(back.success, plan.success);
  EXPECT_EQ(back.dof_names, plan.dof_names);
  ASSERT_EQ(back.segments.size(), plan.segments.size());
  for (std::size_t i = 0; i < plan.segments.size(); ++i) {
    ASSERT_EQ(back.segments[i].waypoints.size(), plan.segments[i].waypoints.size());
    for (std::size_t k = 0; k < plan.segments[i].waypoints.size(); ++k)
      EXPECT_LE((back.segments[i].waypoints[k] - plan.segments[i].waypoints[k]).norm(), 1e-12);
    EXPECT_EQ(back.segments[i].goal_constraints, plan.segments[i].goal_constraints);
  }
  EXPECT_TRUE(check_plan(back, g, *f().world).ok);
}

TEST_F(StrategyPlanner, InconsistentConstraintFailsAndIsBlamed) {
  StrategyGraph g = reach_graph();
  // Constraint 20: the right wrist 1 m above the box of constraint 1 (a 2 cm sphere): no
  // configuration satisfies both.
  const Eigen::Vector3d p1 = std::get<BoxRegion>(pose_of(g, 1).region.variant()).center();
  g.nodes[1].constraints.push_back(pose_tc(20, PoseQuantity::kPosition, hand_frame("wrist"),
                                           FrameRef{},
                                           SphereRegion(p1 + Eigen::Vector3d(0, 0, 1.0), 0.02)));
  constraints::validate(g, "inconsistent graph");
  StrategyPlanningOptions o = options(2, 15.0);
  o.goal_rounds = 2;
  o.goal_sampling.max_attempts = 20;
  const auto t0 = Clock::now();
  const StrategyPlan plan = plan_strategy(g, *f().world, o);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_FALSE(plan.success);
  EXPECT_FALSE(plan.message.empty());
  EXPECT_EQ(plan.subgoals_reached, 0);
  EXPECT_LE(seconds, o.time_limit + 2.0);
  ASSERT_FALSE(plan.statistics.empty());
  // A projection onto {1, 2, 20} ends at a compromise between the two position regions 1 m
  // apart, violating 20 and 1, and with the arm stretched towards both also the orientation
  // box 2 of the same wrist: measured 40/40 failures for each of 1, 2 and 20 (seed 2), 0/40
  // for the satisfiable above-table path constraints 10 and 11. So 20's failure rate is the
  // highest, tied with the constraint it conflicts with (1) and with 2 (same frame); the
  // statistics cannot single out the inconsistent constraint among them.
  const double r20 = rate(plan, 20), r1 = rate(plan, 1);
  EXPECT_GT(r20, 0.0);
  for (const ConstraintPlanningStatistics& s : plan.statistics)
    EXPECT_LE(s.failure_rate(), r20) << s.name << " is blamed more than the inconsistent one";
  EXPECT_DOUBLE_EQ(r1, r20);
  EXPECT_LT(rate(plan, 10), r20);
  EXPECT_LT(rate(plan, 11), r20);

  // Without constraint 20 the graph is the reach graph: it plans.
  o.active_constraints = std::set<int>{1, 2, 3, 10, 11};
  o.goal_rounds = 3;
  o.goal_sampling.max_attempts = 100;
  const StrategyPlan without = plan_strategy(g, *f().world, o);
  ASSERT_TRUE(without.success) << without.message;
  EXPECT_EQ(without.subgoals_reached, 2);
  for (const ConstraintPlanningStatistics& s : without.statistics) EXPECT_NE(s.id, 20);
  verify_plan(without, g);
}

TEST_F(StrategyPlanner, RelativeToObjectWithContact) {
  StrategyGraph g = bottle_touch_graph();
  constraints::validate(g, "contact graph");
  StrategyPlanningOptions o = options(3, 25.0);
  o.goal_sampling.random_radius = 1.0;
  const StrategyPlan plan = plan_strategy(g, *f().world, o);
  ASSERT_TRUE(plan.success) << plan.message;
  verify_plan(plan, g);
  const PlanSegment& s = plan.segments.back();
  // prepare() allows the links of the arc's and the target node's hand-object contacts to
  // touch the object: here at most (the index distal link's robot link, the bottle).
  for (const auto& [link, object] : s.allowed_contacts) {
    EXPECT_EQ(link, f().hand_map.find("right")->links.at("index_distal"));
    EXPECT_EQ(object, "mustard_bottle");
  }
  EXPECT_NE(std::find(s.goal_constraints.begin(), s.goal_constraints.end(), 2),
            s.goal_constraints.end());
  constraints::EvaluationData data(*f().robot);
  constraints::WorldState st;
  st.q = s.waypoints.back();
  st.X_WRoot = f().scene.robot->X_WB;
  st.X_WO = s.X_WO_after;
  st.table = f().scene.table;
  const auto e = f().world->evaluator().evaluate(
      std::get<ContactConstraint>(g.nodes[1].constraints[1].value), st, data, false);
  EXPECT_LE(e.contact_distance, 0.005);
  EXPECT_LE(e.distance, 1e-3);
  EXPECT_FALSE(f().collides(st.q));
}

// A reach that touches the bottle, then a push of 1 cm away from the robot (the target node's
// bottle pose relative to its start): the reach stops touch_clearance short of the bottle, the
// push is planned as a press riding with it (closing, then the hand follows the bottle's
// predicted motion), its waypoints pass the independent checks, the pushing link moves with
// the bottle and ends at press_depth from it at its predicted pose; with the press path off the
// same push is planned by goal sampling and tree search.
TEST_F(StrategyPlanner, PushIsPlannedAsAPressThatRidesWithTheObject) {
  Eigen::Isometry3d X_WF;
  Eigen::Vector3d towards;
  StrategyGraph g = bottle_touch_graph(&X_WF, &towards);
  FrameRef start = object_frame("mustard_bottle", "com");
  start.start = true;
  const Eigen::Vector3d push_F = X_WF.linear().transpose() * (-0.01 * towards);
  add_step(g, {above_table(11), contact_tc(20, "right.index_distal", "mustard_bottle")},
           {contact_tc(21, "right.index_distal", "mustard_bottle"),
            pose_tc(22, PoseQuantity::kPosition, object_frame("mustard_bottle", "com"), start,
                    cube(push_F, 0.002)),
            pose_tc(23, PoseQuantity::kOrientation, object_frame("mustard_bottle", "com"), start,
                    cube(Eigen::Vector3d::Zero(), 0.02))});
  constraints::validate(g, "push graph");
  StrategyPlanningOptions o = options(3, 40.0);
  o.goal_sampling.random_radius = 1.0;
  const StrategyPlan plan = plan_strategy(g, *f().world, o);
  ASSERT_TRUE(plan.success) << plan.message;
  verify_plan(plan, g);
  ASSERT_EQ(plan.segments.size(), 2u);  // the scene's start satisfies arc 0: no approach
  const PlanSegment& reach = plan.segments[0];
  const PlanSegment& push = plan.segments[1];
  EXPECT_FALSE(reach.press);
  EXPECT_TRUE(push.press);
  // The bottle's predicted motion: 1 cm away from the robot.
  const Eigen::Vector3d moved = push.X_WO_after.at("mustard_bottle").translation() -
                                push.X_WO.at("mustard_bottle").translation();
  EXPECT_NEAR(moved.dot(-towards), 0.01, 1e-3);

  constraints::EvaluationData data(*f().robot);
  const ContactConstraint& touch = std::get<ContactConstraint>(g.nodes[1].constraints[1].value);
  const auto gap = [&](const PlanSegment& s, const Eigen::VectorXd& q, bool after) {
    constraints::WorldState st;
    st.q = q;
    st.X_WRoot = f().scene.robot->X_WB;
    st.X_WO = after ? s.X_WO_after : s.X_WO;
    st.table = f().scene.table;
    data.fk_valid = false;
    return f().world->evaluator().evaluate(touch, st, data, false).contact_distance;
  };
  // The reach stops short of the bottle (touch_clearance 2 mm, within the 5 mm threshold).
  EXPECT_GE(gap(reach, reach.waypoints.back(), false), 0.9 * o.touch_clearance);
  EXPECT_LE(gap(reach, reach.waypoints.back(), false), 0.005);
  // The press ends press_depth from the bottle at its predicted pose (1 mm short by default).
  EXPECT_NEAR(gap(push, push.waypoints.back(), true), -o.press_depth, 5e-4);
  // Waypoints at most press_step apart (pushing link), and the link moves with the bottle: its
  // motion away from the robot over the press is the closing plus the bottle's 1 cm.
  const std::string link = f().hand_map.find("right")->links.at("index_distal");
  for (std::size_t k = 1; k < push.waypoints.size(); ++k) {
    const double step = (f().link_pose(push.waypoints[k], link).translation() -
                         f().link_pose(push.waypoints[k - 1], link).translation())
                            .norm();
    EXPECT_LE(step, 1.5 * o.press_step) << "waypoint " << k;
  }
  const Eigen::Vector3d d_link = f().link_pose(push.waypoints.back(), link).translation() -
                                 f().link_pose(push.waypoints.front(), link).translation();
  const double closing = gap(push, push.waypoints.front(), false) + o.press_depth;
  EXPECT_GT(d_link.dot(-towards), 0.01 - 1e-3);
  EXPECT_LT(d_link.norm(), 0.01 + std::max(closing, 0.0) + 1e-3);

  // The press path off: goal sampling and the tree search plan the same push.
  StrategyPlanningOptions off = o;
  off.press_rides_object = false;
  const StrategyPlan searched = plan_strategy(g, *f().world, off);
  ASSERT_TRUE(searched.success) << searched.message;
  EXPECT_FALSE(searched.segments.back().press);
  EXPECT_TRUE(searched.segments.back().press_note.empty());  // not tried
  EXPECT_TRUE(push.press_note.empty());

  // A press stopping 3 cm short of the bottle misses the push contact: the press path fails
  // for every palm mode, the plan says why, and the tree search plans the push instead.
  StrategyPlanningOptions short_press = o;
  short_press.press_depth = -0.03;
  const StrategyPlan fallback = plan_strategy(g, *f().world, short_press);
  ASSERT_TRUE(fallback.success) << fallback.message;
  const PlanSegment& fell = fallback.segments.back();
  EXPECT_FALSE(fell.press);
  for (const char* palm : {"palm held: ", "palm riding: ", "palm free: "}) {
    EXPECT_NE(fell.press_note.find(palm), std::string::npos) << fell.press_note;
  }
  EXPECT_NE(fell.press_note.find("goal constraint contact("), std::string::npos) << fell.press_note;
}

// The reach before a press slides the fingertip over the point where the demonstrations touched
// the object (the contact frame on it, learned on the press's arc), keeping its clearance.
TEST_F(StrategyPlanner, ReachPutsTheFingertipOverTheDemonstratedContactPoint) {
  Eigen::Isometry3d X_WF;
  Eigen::Vector3d towards;
  const StrategyGraph base = bottle_touch_graph(&X_WF, &towards);
  const auto press_graph = [&](const std::optional<Eigen::Vector3d>& p_O) {
    StrategyGraph g = base;
    FrameRef start = object_frame("mustard_bottle", "com");
    start.start = true;
    const Eigen::Vector3d push_F = X_WF.linear().transpose() * (-0.01 * towards);
    std::vector<TaskConstraint> arc = {above_table(11),
                                       contact_tc(20, "right.index_distal", "mustard_bottle")};
    if (p_O) {  // a loose constraint on the contact frame on the bottle (as learned)
      FrameRef touch;
      touch.kind = FrameRef::Kind::kContact;
      touch.model = "mustard_bottle";
      touch.frame = "right.index_distal";
      touch.X_MF.translation() = *p_O;
      FrameRef touch_start = touch;
      touch_start.start = true;
      arc.push_back(pose_tc(24, PoseQuantity::kPosition, touch, touch_start,
                            cube(Eigen::Vector3d::Zero(), 0.05)));
    }
    add_step(g, std::move(arc),
             {contact_tc(21, "right.index_distal", "mustard_bottle"),
              pose_tc(22, PoseQuantity::kPosition, object_frame("mustard_bottle", "com"), start,
                      cube(push_F, 0.002))});
    constraints::validate(g, "push graph");
    return g;
  };
  StrategyPlanningOptions o = options(3, 40.0);
  o.goal_sampling.random_radius = 1.0;
  constraints::EvaluationData data(*f().robot);
  const ContactConstraint touch = std::get<ContactConstraint>(base.nodes[1].constraints[1].value);
  // The bottle-side closest point of the reach's end (bottle frame O) and the gap.
  const auto reach_end = [&](const StrategyPlan& plan) {
    const PlanSegment& reach = plan.segments.at(0);
    constraints::WorldState st;
    st.q = reach.waypoints.back();
    st.X_WRoot = f().scene.robot->X_WB;
    st.X_WO = reach.X_WO;
    st.table = f().scene.table;
    data.fk_valid = false;
    const auto e = f().world->evaluator().evaluate(touch, st, data, false);
    return std::make_pair(Eigen::Vector3d(reach.X_WO.at("mustard_bottle").inverse() * e.p_WB),
                          e.contact_distance);
  };
  const StrategyPlan plain = plan_strategy(press_graph(std::nullopt), *f().world, o);
  ASSERT_TRUE(plain.success) << plain.message;
  const auto [p0, gap0] = reach_end(plain);
  // The demonstrated point: 2 cm up the bottle's side from where the plain reach touches.
  const Eigen::Vector3d up_O =
      plain.segments[0].X_WO.at("mustard_bottle").linear().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d p_O = p0 + 0.02 * up_O;
  const StrategyGraph g = press_graph(p_O);
  const StrategyPlan placed = plan_strategy(g, *f().world, o);
  ASSERT_TRUE(placed.success) << placed.message;
  verify_plan(placed, g);
  const auto [p1, gap1] = reach_end(placed);
  // The slide stops within 3 mm along the surface; the clearance step then moves the link
  // straight off it, and the bottle's side is not quite vertical.
  EXPECT_LT((p1 - p_O).norm(), 0.005) << "closest point " << p1.transpose();
  EXPECT_GE(gap1, 0.9 * o.touch_clearance);
  EXPECT_LE(gap1, 0.005);
  // Off: the reach ends where it would without the learned point, about 2 cm from it.
  StrategyPlanningOptions off = o;
  off.place_touch_contacts = false;
  const StrategyPlan unplaced = plan_strategy(g, *f().world, off);
  ASSERT_TRUE(unplaced.success) << unplaced.message;
  EXPECT_GT((reach_end(unplaced).first - p_O).norm(), 0.015);
}

TEST_F(StrategyPlanner, HeldSpoonMovesWithTheHand) {
  // The spoon is put in the right hand: its handle-tip axis through the thumb and index tips
  // (both links touch it) and the hand lifted 15+ cm above the table; the scene's robot
  // configuration is that grasp. Arc 0 (not planned: first_arc = 1) reaches; arc 1 holds the
  // spoon (two contacts of the right hand with it, one a thumb link; no spoon-table contact)
  // and lifts the wrist to a known pose (q_grasp with an arm joint moved).
  const Fixture& w = f();
  const auto spoon = w.objects->get("031_spoon");
  const Eigen::Vector3d p_handle = spoon->frame("handle").X_OF.translation();
  const Eigen::Vector3d p_tip = spoon->frame("tip").X_OF.translation();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  core::Scene scene = w.scene;
  Eigen::VectorXd q_grasp, q_lift;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  bool found = false;
  const std::string palm = w.hand_map.find("right")->links.at("palm");
  // Colliding pairs with the spoon at X_WS and the right hand's mapped links allowed to touch
  // it (as the planner and check_plan treat a held object).
  const auto held_collisions = [&](const Eigen::VectorXd& q, const Eigen::Isometry3d& X) {
    const core::CollisionModel& cm = w.world->collision_model();
    const core::CollisionWorld& cw = w.world->collision_world();
    core::CollisionData cd(cm, cw);
    cd.kinematics.X_WRoot = w.scene.robot->X_WB;
    const int body = *cw.find_body("spoon");
    for (const auto& [human, link] : w.hand_map.find("right")->links)
      core::set_link_body_allowed(cm, cd, w.robot->link_index(link), body, true);
    core::update_poses(cm, cd, q);
    core::set_body_pose(cw, cd, body, X);
    std::vector<std::string> out;
    for (const core::CollidingPair& c : core::collide_all(cm, cw, cd).pairs)
      out.push_back(c.name_a + "/" + c.name_b);
    return out;
  };
  // Contact distances of the thumb and index distal links with the spoon at X.
  const auto touching = [&](const Eigen::VectorXd& q, const Eigen::Isometry3d& X) {
    constraints::EvaluationData data(*w.robot);
    constraints::WorldState st;
    st.q = q;
    st.X_WRoot = w.scene.robot->X_WB;
    for (const core::SceneObject& o : w.scene.objects) st.X_WO[o.name] = o.X_WO;
    st.X_WO["spoon"] = X;
    st.table = w.scene.table;
    for (const char* link : {"right.thumb_distal", "right.index_distal"}) {
      const TaskConstraint c = contact_tc(0, link, "spoon");
      data.fk_valid = false;
      if (w.world->evaluator()
              .evaluate(std::get<ContactConstraint>(c.value), st, data, false)
              .distance > 0.0)
        return false;
    }
    return true;
  };
  // Candidates: q_a's right arm redrawn; the spoon's axis through the thumb and index tip
  // frames, shifted 0..3 cm away from the palm (the Allegro's distal phalanges, links x.0
  // before the mapped "_tip" links, are not in the hand map: the spoon must touch only the
  // tips).
  for (int tries = 0; tries < 300 && !found; ++tries) {
    Eigen::VectorXd q = w.q_a;
    if (tries > 0)
      for (const int d : w.right_arm) q[d] += u(rng);
    if (!w.robot->within_limits(q)) continue;
    if (w.fk(q, "right_wrist").translation().z() < w.table_top + 0.2) continue;
    Eigen::VectorXd lift = q;
    lift[w.right_arm[1]] -= 0.25;
    if (!w.robot->within_limits(lift)) continue;
    const Eigen::Vector3d t0 = w.fk(q, "right_thumb_tip").translation();
    const Eigen::Vector3d i0 = w.fk(q, "right_index_tip").translation();
    // Each end pushed out along its finger (from the distal phalanx's link origin to the tip).
    const Eigen::Vector3d dt =
        (t0 - w.link_pose(q, "right_hand_link_15.0").translation()).normalized();
    const Eigen::Vector3d di =
        (i0 - w.link_pose(q, "right_hand_link_3.0").translation()).normalized();
    for (int combo = 0; combo < 25 && !found; ++combo) {
      const Eigen::Vector3d t = t0 + 0.005 * (combo / 5) * dt;
      const Eigen::Vector3d i = i0 + 0.005 * (combo % 5) * di;
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = Eigen::Quaterniond::FromTwoVectors(p_tip - p_handle, i - t).matrix();
      X.translation() = 0.5 * (t + i) - X.linear() * (0.5 * (p_handle + p_tip));
      const Eigen::Isometry3d X_PS = w.link_pose(q, palm).inverse() * X;
      if (!touching(q, X) || !held_collisions(q, X).empty() ||
          !held_collisions(lift, w.link_pose(lift, palm) * X_PS).empty())
        continue;
      X_WS = X;
      scene = w.scene;
      for (core::SceneObject& o : scene.objects)
        if (o.name == "spoon") o.X_WO = X_WS;
      scene.robot->configuration.clear();
      for (int d = 0; d < w.robot->num_dofs(); ++d)
        scene.robot->configuration.emplace_back(w.robot->dof_name(d), q[d]);
      q_grasp = q;
      q_lift = lift;
      found = true;
    }
  }
  ASSERT_TRUE(found);
  core::ObjectLibrary library(kDatasets / "objects");
  StrategyGraph g = w.base;
  add_step(g, {above_table(10)},
           {pose_tc(1, PoseQuantity::kPosition, hand_frame("wrist"), FrameRef{},
                    cube(w.fk(q_grasp, "right_wrist").translation(), 0.02))});
  const Eigen::Isometry3d X_lift = w.fk(q_lift, "right_wrist");
  add_step(g,
           {above_table(11), contact_tc(12, "right.thumb_distal", "spoon"),
            contact_tc(13, "right.index_distal", "spoon")},
           {pose_tc(3, PoseQuantity::kPosition, hand_frame("wrist"), FrameRef{},
                    cube(X_lift.translation(), 0.02)),
            pose_tc(4, PoseQuantity::kOrientation, hand_frame("wrist"), FrameRef{},
                    cube(core::rotation_vector(X_lift.linear()), 0.1))});
  constraints::validate(g, "held graph");
  const PlanningWorld world(g, scene, library);
  ASSERT_EQ(world.q_start(), q_grasp);
  StrategyPlanningOptions o = options(4, 25.0);
  o.first_arc = 1;
  const StrategyPlan plan = plan_strategy(g, world, o);
  // The segment classification holds whether or not it plans; a failed plan lists no arc
  // segment, so the classification is checked on the successful plan.
  ASSERT_TRUE(plan.success) << plan.message;
  ASSERT_FALSE(plan.segments.empty());
  const PlanSegment& s = plan.segments.back();
  EXPECT_EQ(s.kind, "arc");
  EXPECT_EQ(s.arc, 1);
  ASSERT_EQ(s.held.size(), 1u);
  EXPECT_EQ(s.held[0].object, "spoon");
  EXPECT_EQ(s.held[0].hand, "right");
  EXPECT_EQ(s.held[0].link_name, w.hand_map.find("right")->links.at("palm"));
  EXPECT_EQ(s.X_WO.count("spoon"), 0u);  // held, not free
  for (const int id : {12, 13})
    EXPECT_NE(std::find(s.path_constraints.begin(), s.path_constraints.end(), id),
              s.path_constraints.end())
        << id;
  const PlanCheck check = check_plan(plan, g, world);
  EXPECT_TRUE(check.ok) << (check.problems.empty() ? "" : check.problems.front());
  EXPECT_EQ(check.collisions, 0);
  // The spoon moved with the palm: X_WO_after = X_WL(end) X_WL(start)^-1 X_WO(start).
  const Eigen::Isometry3d expected = w.link_pose(s.waypoints.back(), palm) *
                                     w.link_pose(s.waypoints.front(), palm).inverse() * X_WS;
  ASSERT_EQ(s.X_WO_after.count("spoon"), 1u);
  const Eigen::Isometry3d& after = s.X_WO_after.at("spoon");
  EXPECT_LE((after.translation() - expected.translation()).norm(), 1e-9);
  EXPECT_LE((after.linear() - expected.linear()).norm(), 1e-9);
  EXPECT_GT((after.translation() - X_WS.translation()).norm(), 0.02) << "the spoon did not move";
}

TEST_F(StrategyPlanner, InfeasibleTargetEndsWithinTheTimeLimit) {
  StrategyGraph g = f().base;
  const Eigen::Vector3d far =
      f().fk(f().q_start, "right_index_tip").translation() + Eigen::Vector3d(3.0, 0.0, 0.0);
  add_step(g, {above_table(10)},
           {pose_tc(1, PoseQuantity::kPosition, hand_frame("index_tip"), FrameRef{},
                    SphereRegion(far, 0.01))});
  StrategyPlanningOptions o = options(5, 4.0);
  const auto t0 = Clock::now();
  const StrategyPlan plan = plan_strategy(g, *f().world, o);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_FALSE(plan.success);
  EXPECT_FALSE(plan.message.empty());
  EXPECT_EQ(plan.subgoals_reached, 0);
  EXPECT_LE(seconds, o.time_limit + 2.0);
  ASSERT_FALSE(plan.statistics.empty());
  EXPECT_GT(rate(plan, 1), 0.0);
}

TEST_F(StrategyPlanner, DeterministicPerSeed) {
  const StrategyGraph g = reach_graph();
  const auto waypoints = [](const StrategyPlan& p) {
    std::vector<Eigen::VectorXd> out;
    for (const PlanSegment& s : p.segments)
      out.insert(out.end(), s.waypoints.begin(), s.waypoints.end());
    return out;
  };
  const StrategyPlan a = plan_strategy(g, *f().world, options(7));
  const StrategyPlan b = plan_strategy(g, *f().world, options(7));
  const StrategyPlan c = plan_strategy(g, *f().world, options(8));
  ASSERT_TRUE(a.success && b.success && c.success) << a.message << b.message << c.message;
  EXPECT_EQ(waypoints(a), waypoints(b));
  EXPECT_NE(waypoints(a), waypoints(c));
}

TEST_F(StrategyPlanner, InputErrors) {
  core::ObjectLibrary library(kDatasets / "objects");
  const StrategyGraph g = reach_graph();
  {
    StrategyGraph human = g;
    human.embodiment.kind = "human";
    EXPECT_THROW((void)PlanningWorld(human, f().scene, library), InputError);
    EXPECT_THROW(plan_strategy(human, *f().world, options(1)), InputError);
  }
  {
    core::Scene scene = f().scene;
    std::erase_if(scene.objects, [](const core::SceneObject& o) { return o.name == "mug"; });
    EXPECT_THROW((void)PlanningWorld(g, scene, library), InputError);
    core::Scene other = f().scene;
    for (core::SceneObject& o : other.objects)
      if (o.name == "mug") o.object = "031_spoon";
    EXPECT_THROW((void)PlanningWorld(g, other, library), InputError);
  }
  const auto expect_error = [&](const StrategyPlanningOptions& o, const char* what) {
    EXPECT_THROW(plan_strategy(g, *f().world, o), InputError) << what;
  };
  StrategyPlanningOptions o = options(1);
  o.first_arc = 2;
  expect_error(o, "first arc past the last");
  o = options(1);
  o.first_arc = 1;
  o.last_arc = 0;
  expect_error(o, "last < first");
  o = options(1);
  o.last_arc = 5;
  expect_error(o, "last arc past the graph");
  o = options(1);
  o.first_arc = -1;
  expect_error(o, "negative first arc");
  o = options(1);
  o.active_constraints = std::set<int>{1, 2, 99};
  expect_error(o, "unknown active id");
  o = options(1);
  o.time_limit = 0.0;
  expect_error(o, "zero time limit");
  o = options(1);
  o.time_limit = -1.0;
  expect_error(o, "negative time limit");
  o = options(1);
  o.arc_time_limit = 0.0;
  expect_error(o, "zero arc time limit");
  o = options(1);
  o.goals_per_round = 0;
  expect_error(o, "no goals per round");
  StrategyGraph empty = f().base;
  EXPECT_THROW(plan_strategy(empty, *f().world, options(1)), InputError);
}

// keep_on_support (StrategyPlanningOptions::support_pivot): a bar 0.2 m long resting on the table,
// predicted to turn by 0.1 rad about its own centre (one end would sink 10 mm into the table), is
// turned by the same rotation about the bottom edge of that end instead; a prediction that
// already turns about a support, or one within the tolerance, is kept.
TEST(KeepOnSupport, APredictionSinkingIntoTheTableTurnsAboutTheSupportInstead) {
  core::ObjectModel bar;
  auto mesh = std::make_shared<core::TriangleMesh>();
  for (int i = 0; i < 8; ++i)
    mesh->vertices.emplace_back(i & 1 ? 0.1 : -0.1, i & 2 ? 0.01 : -0.01, i & 4 ? 0.02 : 0.0);
  bar.convex_pieces = {mesh};
  core::SceneTable table;
  table.X_WT.translation() = Eigen::Vector3d(0.9, 0.0, 0.73);
  Eigen::Isometry3d X0 = Eigen::Isometry3d::Identity();
  X0.translation() = Eigen::Vector3d(0.8, 0.1, 0.73);  // its bottom face on the top
  const auto lowest = [&](const Eigen::Isometry3d& X) {
    double h = 1e9;
    for (const Eigen::Vector3d& p : mesh->vertices) h = std::min(h, (X * p).z() - 0.73);
    return h;
  };
  // Turning about +y by 0.1 rad about the centre of the bottom face: the +x end goes down.
  Eigen::Isometry3d X1 = X0;
  X1.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ASSERT_LT(lowest(X1), -0.009);
  const Eigen::Isometry3d X = keep_on_support(bar, table, X0, X1, 0.003);
  EXPECT_LT(Eigen::AngleAxisd(X.linear() * X1.linear().transpose()).angle(), 1e-12);
  EXPECT_NEAR(lowest(X), 0.0, 1e-9);
  // The pivot: the +x end's bottom edge stays where it was, the -x end rises.
  const Eigen::Vector3d edge(0.1, -0.01, 0.0), other(-0.1, -0.01, 0.0);
  EXPECT_LT((X * edge - X0 * edge).norm(), 1e-9);
  EXPECT_NEAR((X * other).z() - 0.73, 0.2 * std::sin(0.1), 1e-9);
  // Already about the support: kept as it is; and a small sink within the tolerance too.
  EXPECT_TRUE(keep_on_support(bar, table, X0, X, 0.003).isApprox(X, 1e-12));
  Eigen::Isometry3d small = X0;
  small.translation().z() -= 0.002;
  EXPECT_TRUE(keep_on_support(bar, table, X0, small, 0.003).isApprox(small, 1e-12));
  // An object not resting on the table (5 mm above it) is not the rule's business.
  Eigen::Isometry3d up = X0, up1 = X1;
  up.translation().z() += 0.005;
  up1.translation().z() += 0.005;
  EXPECT_TRUE(keep_on_support(bar, table, up, up1, 0.003).isApprox(up1, 1e-12));
}

}  // namespace
}  // namespace dexpbd::planning
