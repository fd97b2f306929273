// Executing timed paths, the time-series file, validation of constraints on a simulated run,
// bad input.
#include "dexpbd/simulation/execution.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "../test_util.hpp"
#include "dexpbd/core/hand_map.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "sim_objects.hpp"

namespace dexpbd::simulation {
namespace {

const std::filesystem::path kDatasets = DEXPBD_DATASETS_DIR;

using testing::cube_object;

// The bimanual robot at its scene configuration, a table and a cube dropped 2 cm onto it, far
// from the robot's reach.
struct Fixture {
  std::shared_ptr<const core::KinematicModel> robot =
      core::load_robot(kDatasets / "robots" / "bimanual_lwr4_allegro.json");
  std::shared_ptr<const core::ObjectModel> cube = cube_object(0.05, 0.2);
  core::SceneTable table;
  WorldDescription description;
  Fixture() {
    table.X_WT.translation() = Eigen::Vector3d(0.9, 0.0, 0.73);
    table.size = Eigen::Vector3d(0.8, 1.4, 0.04);
    description.robot = robot;
    description.q = robot->neutral_configuration();
    description.q[robot->dof_index("right_arm_kuka_arm_1_joint")] = 1.0;
    description.q[robot->dof_index("left_arm_kuka_arm_1_joint")] = 1.0;
    description.table = table;
    WorldObject o{"cube", cube, Eigen::Isometry3d::Identity(), true};
    o.X_WO.translation() = Eigen::Vector3d(1.1, 0.4, 0.73 + 0.045);
    description.objects.push_back(o);
  }
  // A straight-line path in joint space, linear in time (for these tests; plans use
  // planning::time_parameterize).
  TimedPath line(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double duration) const {
    TimedPath p;
    p.duration = duration;
    p.sample = [a, b, duration](double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) {
      q = a + (t / duration) * (b - a);
      qd = (b - a) / duration;
    };
    return p;
  }
};

TEST(Execution, TracksPathsAndRecords) {
  Fixture f;
  World world(f.description);
  Eigen::VectorXd q1 = f.description.q;
  q1[f.robot->dof_index("right_arm_kuka_arm_2_joint")] += 0.3;
  q1[f.robot->dof_index("right_hand_joint_1.0")] += 0.5;
  ExecutionOptions o;
  o.settle_time = 0.2;
  o.hold_time = 0.1;
  o.record_every = 5;
  const SimulatedRun run =
      execute_paths(world, {f.line(f.description.q, q1, 0.5), f.line(q1, f.description.q, 0.5)}, o);
  ASSERT_EQ(run.segments.size(), 2u);
  EXPECT_NEAR(run.simulated_time, 0.2 + 2 * (0.5 + 0.1), 1e-9);
  EXPECT_EQ(run.samples.size(), 1u + 280u);  // the initial state + every 5th of 1400 steps
  const SegmentRun& s0 = run.segments[0];
  EXPECT_NEAR(s0.t_begin, 0.2, 1e-9);
  EXPECT_NEAR(s0.t_motion_end, 0.7, 1e-9);
  EXPECT_LT(s0.max_tracking_error, 0.02);
  // At the end of the first hold the arm is where the path ended.
  const Sample& end0 = run.samples[s0.sample_end - 1];
  EXPECT_NEAR(end0.t, 0.8, 1e-9);
  EXPECT_LT((end0.q - q1).cwiseAbs().maxCoeff(), 5e-3);
  // The cube rests on the table throughout the second segment, carried by its contacts.
  const Sample& last = run.samples.back();
  EXPECT_NEAR(last.X_WO[0].translation().z(), 0.73 + 0.025, 2e-3);
  double force = 0.0;
  for (const Contact& c : last.contacts) {
    if (c.a == "cube" && c.b == "table") force += c.normal_force;
  }
  EXPECT_NEAR(force, 0.2 * 9.81, 0.1);
  std::printf("tracking: max error %.2e rad (segment 0), %.2e (segment 1); %.1fx real time\n",
              run.segments[0].max_tracking_error, run.segments[1].max_tracking_error,
              run.simulated_time / run.wall_time);
}

TEST(Execution, TimeSeriesFileRoundTrip) {
  Fixture f;
  World world(f.description);
  ExecutionOptions o;
  o.settle_time = 0.1;
  o.hold_time = 0.05;
  o.record_every = 10;
  SimulatedRun run = execute_paths(world, {f.line(f.description.q, f.description.q, 0.1)}, o);
  ASSERT_FALSE(run.samples.back().contacts.empty());
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "dexpbd_sim_test";
  std::filesystem::create_directories(dir);
  save_run(run, dir / "run.json");
  const SimulatedRun back = load_run(dir / "run.json");
  // Everything but the poses' rotations round-trips exactly (17 significant digits); rotations
  // pass through unit quaternions.
  core::Json ja = to_json(back), jb = to_json(run);
  ja.erase("samples");
  jb.erase("samples");
  EXPECT_EQ(ja, jb);
  ASSERT_EQ(back.samples.size(), run.samples.size());
  for (std::size_t k = 0; k < run.samples.size(); ++k) {
    const Sample& a = back.samples[k];
    const Sample& b = run.samples[k];
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.segment, b.segment);
    EXPECT_EQ(a.q, b.q);
    EXPECT_EQ(a.q_ref, b.q_ref);
    ASSERT_EQ(a.X_WO.size(), b.X_WO.size());
    for (std::size_t i = 0; i < a.X_WO.size(); ++i) {
      EXPECT_TRUE(a.X_WO[i].isApprox(b.X_WO[i], 1e-12));
    }
    ASSERT_EQ(a.contacts.size(), b.contacts.size());
    for (std::size_t i = 0; i < a.contacts.size(); ++i) {
      EXPECT_EQ(a.contacts[i].a, b.contacts[i].a);
      EXPECT_EQ(a.contacts[i].b, b.contacts[i].b);
      EXPECT_EQ(a.contacts[i].p_W, b.contacts[i].p_W);
      EXPECT_EQ(a.contacts[i].n_W, b.contacts[i].n_W);
      EXPECT_EQ(a.contacts[i].normal_force, b.contacts[i].normal_force);
      EXPECT_EQ(a.contacts[i].link, b.contacts[i].link);
      EXPECT_EQ(a.contacts[i].object, b.contacts[i].object);
    }
  }
  const Contact& c = back.samples.back().contacts.front();
  EXPECT_EQ(c.a, "cube");
  EXPECT_EQ(c.object, 0);
  EXPECT_EQ(c.link, -1);

  // Bad records name the file and the element.
  core::Json j = to_json(run);
  j["samples"][3]["q"] = {1.0, 2.0};
  core::write_json_file_atomic(j, dir / "bad.json");
  const std::string e = test::error_of([&] { (void)load_run(dir / "bad.json"); });
  EXPECT_NE(e.find("bad.json"), std::string::npos) << e;
  EXPECT_NE(e.find("samples[3].q"), std::string::npos) << e;
  j = to_json(run);
  j["format"] = "something else";
  core::write_json_file_atomic(j, dir / "bad.json");
  EXPECT_NE(test::error_of([&] { (void)load_run(dir / "bad.json"); }).find("format"),
            std::string::npos);
  std::ofstream(dir / "broken.json") << "{ not json";
  EXPECT_NE(test::error_of([&] { (void)load_run(dir / "broken.json"); }).find("broken.json"),
            std::string::npos);
}

// A one-arc graph whose node asks for the cube's position in the world: the simulated run
// (cube resting on the table) satisfies the box around its resting place and violates the
// box 5 cm higher by the 5 cm minus its half height.
TEST(Validation, FlagsViolatedPositionConstraint) {
  Fixture f;
  constraints::StrategyGraph g;
  g.task = "cube-rest";
  g.nodes.resize(2);
  g.nodes[0].name = "start";
  g.nodes[1].name = "rest";
  g.arcs.resize(1);
  g.arcs[0].from = 0;
  g.arcs[0].to = 1;
  const auto position = [](int id, const Eigen::Vector3d& center, double half) {
    constraints::PoseConstraint p;
    p.quantity = constraints::PoseQuantity::kPosition;
    p.a.kind = constraints::FrameRef::Kind::kObject;
    p.a.model = "cube";
    p.a.frame = "origin";
    p.b.kind = constraints::FrameRef::Kind::kWorld;
    p.region = constraints::BoxRegion(center, Eigen::Matrix3d::Identity(),
                                      Eigen::Vector3d::Constant(half));
    constraints::TaskConstraint c;
    c.id = id;
    c.value = p;
    return c;
  };
  g.nodes[1].constraints.push_back(position(1, Eigen::Vector3d(1.1, 0.4, 0.755), 0.005));
  g.nodes[1].constraints.push_back(position(2, Eigen::Vector3d(1.1, 0.4, 0.825), 0.02));
  g.arcs[0].constraints.push_back(position(3, Eigen::Vector3d(1.1, 0.4, 0.76), 0.03));

  planning::StrategyPlan plan;
  for (int d = 0; d < f.robot->num_dofs(); ++d) plan.dof_names.push_back(f.robot->dof_name(d));
  planning::PlanSegment s;
  s.kind = "arc";
  s.arc = 0;
  s.from = 0;
  s.to = 1;
  s.waypoints = {f.description.q, f.description.q};
  plan.segments.push_back(s);

  World world(f.description);
  ExecutionOptions o;
  o.settle_time = 0.3;
  o.record_every = 10;
  const SimulatedRun run =
      execute_paths(world, {f.line(f.description.q, f.description.q, 0.2)}, o, &plan.segments);
  const constraints::ConstraintEvaluator ev(
      f.robot, core::load_hand_map(kDatasets / "robots" / "bimanual_lwr4_allegro_hand_map.json"),
      {{"cube", f.cube}});
  const Validation v = validate_run(run, plan, g, ev, f.table, Eigen::Isometry3d::Identity());
  ASSERT_EQ(v.checks.size(), 3u);
  EXPECT_FALSE(v.success);
  EXPECT_EQ(v.object_constraints, 3);
  EXPECT_EQ(v.object_violated, 1);
  EXPECT_EQ(v.worst_object_violation, g.nodes[1].constraints[1].name());
  for (const ConstraintCheck& c : v.checks) {
    EXPECT_EQ(c.cls, ConstraintClass::kObject);
    EXPECT_TRUE(c.evaluated);
    if (c.id == 2) {
      EXPECT_FALSE(c.held);
      EXPECT_TRUE(c.node);
      EXPECT_NEAR(c.distance, 0.825 - 0.02 - 0.755, 2e-3);  // 5 cm below the box
    } else {
      EXPECT_TRUE(c.held) << c.name << " " << c.distance;
    }
  }
  const core::Json j = to_json(v);
  EXPECT_EQ(j["checks"][2]["held"], false);
  EXPECT_GT(j["checks"][2]["violated_by"].get<double>(), 0.04);

  // Only the plan's constraints: none listed here.
  ValidationOptions only;
  only.plan_constraints_only = true;
  EXPECT_TRUE(
      validate_run(run, plan, g, ev, f.table, Eigen::Isometry3d::Identity(), only).checks.empty());

  // The same graph mapped to another object (dexpbd map's provenance): the positions of the
  // cube's frame are the old object's geometry and are skipped with a note; the rotation of the
  // frame against its own start is evaluated (and holds: the cube rests).
  constraints::TaskConstraint turn;
  turn.id = 4;
  {
    constraints::PoseConstraint p;
    p.quantity = constraints::PoseQuantity::kOrientation;
    p.a.kind = p.b.kind = constraints::FrameRef::Kind::kObject;
    p.a.model = p.b.model = "cube";
    p.a.frame = p.b.frame = "origin";
    p.b.start = true;
    p.region = constraints::BoxRegion(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                                      Eigen::Vector3d::Constant(0.01));
    turn.value = p;
  }
  g.nodes[1].constraints.push_back(turn);
  g.provenance["mapping"]["instances"] = {{"cube", "old_cube=cube"}};
  const Validation mapped = validate_run(run, plan, g, ev, f.table, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(mapped.success);
  EXPECT_EQ(mapped.skipped, 3);
  EXPECT_EQ(mapped.object_constraints, 1);
  for (const ConstraintCheck& c : mapped.checks) {
    EXPECT_EQ(c.evaluated, c.id == 4) << c.name;
    if (c.id != 4) {
      EXPECT_NE(c.note.find("old_cube=cube"), std::string::npos) << c.note;
    }
  }
  ValidationOptions all;
  all.skip_old_geometry = false;
  const Validation kept =
      validate_run(run, plan, g, ev, f.table, Eigen::Isometry3d::Identity(), all);
  EXPECT_EQ(kept.skipped, 0);
  EXPECT_EQ(kept.object_violated, 1);
}

// The press guard stops a press once its object has made the predicted motion. Here the
// "pushed" object is the cube falling 2 cm onto the table (no settling), predicted to fall 1 cm
// while the right arm moves: the arm stops when the cube has fallen 1 cm (~45 ms), and the next
// segment starts where it stopped. Without the guard the arm moves to the press's end.
TEST(Execution, PressGuardStopsWhenTheObjectMadeItsPredictedMotion) {
  Fixture f;
  f.description.objects[0].X_WO.translation().z() = 0.73 + 0.025 + 0.02;
  planning::StrategyPlan plan;
  for (int d = 0; d < f.robot->num_dofs(); ++d) plan.dof_names.push_back(f.robot->dof_name(d));
  Eigen::VectorXd q1 = f.description.q;
  q1[f.robot->dof_index("right_arm_kuka_arm_2_joint")] += 0.3;
  planning::PlanSegment press;
  press.kind = "arc";
  press.arc = 0;
  press.press = true;
  press.waypoints = {f.description.q, q1};
  press.X_WO["cube"] = f.description.objects[0].X_WO;
  press.X_WO_after["cube"] = f.description.objects[0].X_WO;
  press.X_WO_after["cube"].translation().z() -= 0.01;
  planning::PlanSegment back = press;
  back.press = false;
  back.arc = 1;
  back.X_WO_after = back.X_WO;  // no motion predicted: no guard
  back.waypoints = {q1, f.description.q};
  plan.segments = {press, back};
  ExecutionOptions o;
  o.settle_time = 0.0;
  o.hold_time = 0.05;
  o.velocity_scale = 0.2;  // a slow press: the cube lands long before the arm arrives
  const SimulatedRun guarded = execute_plan(plan, f.description, o);
  ASSERT_EQ(guarded.segments.size(), 2u);
  const SegmentRun& s0 = guarded.segments[0];
  EXPECT_TRUE(s0.stopped_early);
  EXPECT_FALSE(guarded.segments[1].stopped_early);
  const double fall_time = std::sqrt(2.0 * 0.01 / 9.81);
  EXPECT_NEAR(s0.t_motion_end - s0.t_begin, fall_time, 0.005);
  const Sample& at_stop = guarded.samples[s0.sample_motion_end - 1];
  const double fallen = 0.73 + 0.045 - at_stop.X_WO[0].translation().z();
  EXPECT_GE(fallen, 0.01);
  EXPECT_LT(fallen, 0.0105);
  // The next segment starts where the arm stopped: the reference moves on continuously.
  const Sample& last0 = guarded.samples[s0.sample_end - 1];
  const Sample& first1 = guarded.samples[guarded.segments[1].sample_begin];
  EXPECT_LT((first1.q_ref - last0.q_ref).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_GT((last0.q_ref - q1).cwiseAbs().maxCoeff(), 0.1);  // far from the press's end
  EXPECT_LT((guarded.samples.back().q_ref - f.description.q).cwiseAbs().maxCoeff(), 1e-9);
  // A push the tree search planned (not a press riding with the object): guarded with
  // guard_searched_pushes only.
  plan.segments[0].press = false;
  EXPECT_FALSE(execute_plan(plan, f.description, o).segments[0].stopped_early);
  o.guard_searched_pushes = true;
  const SimulatedRun searched = execute_plan(plan, f.description, o);
  EXPECT_TRUE(searched.segments[0].stopped_early);
  EXPECT_NEAR(searched.segments[0].t_motion_end - searched.segments[0].t_begin, fall_time, 0.005);
  o.guard_searched_pushes = false;
  plan.segments[0].press = true;
  o.press_guard = false;
  const SimulatedRun full = execute_plan(plan, f.description, o);
  EXPECT_FALSE(full.segments[0].stopped_early);
  EXPECT_GT(full.segments[0].t_motion_end - full.segments[0].t_begin, 10 * fall_time);
  EXPECT_LT((full.samples[full.segments[0].sample_end - 1].q_ref - q1).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Execution, BadInput) {
  Fixture f;
  planning::StrategyPlan plan;
  EXPECT_NE(test::error_of([&] { (void)execute_plan(plan, f.description, {}); }).find("plan"),
            std::string::npos);
  for (int d = 0; d < f.robot->num_dofs(); ++d) plan.dof_names.push_back(f.robot->dof_name(d));
  plan.dof_names[5] = "elbow";
  planning::PlanSegment s;
  s.kind = "arc";
  s.waypoints = {f.description.q, f.description.q};
  plan.segments.push_back(s);
  EXPECT_NE(test::error_of([&] {
              (void)execute_plan(plan, f.description, {});
            }).find("plan: dof_names[5]"),
            std::string::npos);
  plan.dof_names[5] = f.robot->dof_name(5);
  plan.segments[0].waypoints[1] = Eigen::VectorXd::Zero(3);
  EXPECT_NE(test::error_of([&] {
              (void)execute_plan(plan, f.description, {});
            }).find("plan: segments[0].waypoints[1]"),
            std::string::npos);
  World world(f.description);
  ExecutionOptions o;
  o.record_every = 0;
  EXPECT_NE(test::error_of([&] { (void)execute_paths(world, {}, o); }).find("record_every"),
            std::string::npos);
}

TEST(ExecuteCommand, BadInputExitsWithTwo) {
  const std::string exe = DEXPBD_BINARY;
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "dexpbd_sim_cli";
  std::filesystem::create_directories(dir);
  const test::CommandRun r = test::run_command(
      exe + " execute " + (dir / "missing_plan.json").string() + " --graph " +
      (dir / "missing_graph.json").string() + " --scene " +
      (kDatasets / "scenes" / "spoon_lift_synth.json").string() + " -o " + (dir / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("missing_graph.json"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace dexpbd::simulation
