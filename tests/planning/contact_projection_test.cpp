// Contact projection (planning/contact_projection.hpp) on the bimanual LWR4 + Allegro robot in
// the table scene: a right index fingertip a few mm inside the table and inside the mustard
// bottle is pushed out and brought back into contact; the thumb tip 2-5 cm above the table reaches
// contact along the sampled force direction; an object far out of reach fails naming the
// contact; determinism; input errors. Every result is re-verified independently with the
// evaluator (full-mesh contact distance) and core::in_collision.
#include "dexpbd/planning/contact_projection.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/se3.hpp"
#include "table_world.hpp"

namespace dexpbd::planning {
namespace {

namespace fs = std::filesystem;
using constraints::BoxRegion;
using constraints::ContactConstraint;
using constraints::FrameRef;
using constraints::PoseConstraint;
using constraints::PoseQuantity;
using constraints::SphereRegion;
using Clock = std::chrono::steady_clock;

const fs::path kDatasets = DEXPBD_DATASETS_DIR;

struct Fixture {
  std::shared_ptr<const core::KinematicModel> robot;
  std::shared_ptr<const core::CollisionModel> collision;
  std::unique_ptr<constraints::ConstraintEvaluator> evaluator;  // objects on their full mesh
  std::unique_ptr<constraints::ConstraintEvaluator> convex;     // objects on convex pieces
  core::Scene scene;
  core::CollisionWorld world;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_start;
  std::vector<int> right_arm, arm_hand;
};

ContactConstraint contact(const std::string& a, const std::string& b, double threshold,
                          const Eigen::Vector3d& normal = Eigen::Vector3d::UnitZ(),
                          double normal_radius = 0.3) {
  ContactConstraint c;
  c.a = a;
  c.b = b;
  c.threshold = threshold;
  c.normal_region = SphereRegion(normal, normal_radius);
  return c;
}

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

class ContactProjection : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto f = std::make_unique<Fixture>();
    test::load_table_world(*f, f->world);
    // The fixture's evaluator knows no objects: rebuild it from the scene, twice (full mesh for
    // the verification, convex pieces to construct penetrating starts: the signed distance of a
    // convex piece is exact inside, that of a BVH mesh is not).
    core::ObjectLibrary library(kDatasets / "objects");
    const core::HandMap hands =
        core::load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json");
    constraints::ConstraintEvaluatorOptions options;
    options.collision = f->collision;
    f->evaluator = std::make_unique<constraints::ConstraintEvaluator>(
        constraints::ConstraintEvaluator::from_scene(f->robot, hands, f->scene, library, options));
    options.object_full_mesh = false;
    f->convex = std::make_unique<constraints::ConstraintEvaluator>(
        constraints::ConstraintEvaluator::from_scene(f->robot, hands, f->scene, library, options));
    f->right_arm = f->robot->dof_groups().at("right_arm");
    f->arm_hand = f->right_arm;
    for (const int d : f->robot->dof_groups().at("right_hand")) f->arm_hand.push_back(d);
    fixture_ = std::move(f);
  }
  static void TearDownTestSuite() { fixture_.reset(); }
  static const Fixture& f() { return *fixture_; }

  static constraints::WorldState state(const Eigen::VectorXd& q) {
    constraints::WorldState s;
    s.robot = f().robot.get();
    s.q = q;
    s.X_WRoot = f().X_WB;
    for (const core::SceneObject& o : f().scene.objects) s.X_WO[o.name] = o.X_WO;
    s.table = f().scene.table;
    return s;
  }

  // A start with the right index fingertip at convex-piece contact distance ~gap from `body`
  // (negative: penetrating), by Newton projection of the right arm onto distance <= gap.
  static Eigen::VectorXd place_fingertip(const std::string& body, double gap,
                                         const std::string& link = "right.index_distal") {
    const ContactConstraint c = contact(link, body, gap);
    ProjectionOptions o;
    o.dofs = f().right_arm;
    o.max_iterations = 200;
    Projector projector(*f().convex, {&c}, o);
    constraints::EvaluationData data(*f().robot);
    const ProjectionResult r = projector.project(state(f().q_start), data);
    EXPECT_TRUE(r.success) << r.message;
    return r.q;
  }

  // The right thumb tip 3 cm above the table (the lowest fingertip at the scene's hand posture:
  // placing the index there leaves the thumb 0.15 mm above the table), by projecting the arm
  // onto contact distance <= 3 cm, and its contact constraint (threshold 5 mm) whose normal
  // region is a ball of radius 0.3 around the measured normal there (the start lies beside the
  // table's edge, whose normal is not the top's +z).
  static std::pair<Eigen::VectorXd, ContactConstraint> above_table() {
    const Eigen::VectorXd q0 = place_fingertip("table", 0.03, "right.thumb_distal");
    ContactConstraint c = contact("right.thumb_distal", "table", 0.005);
    constraints::EvaluationData data(*f().robot);
    const Eigen::Vector3d n0 = f().evaluator->evaluate(c, state(q0), data, false).value;
    c.normal_region = SphereRegion(n0.normalized(), 0.3);
    return {q0, c};
  }

  static double distance(const ContactConstraint& c, const constraints::WorldState& s,
                         const constraints::ConstraintEvaluator& evaluator) {
    constraints::EvaluationData data(*f().robot);
    return evaluator.evaluate(c, s, data, false).contact_distance;
  }
  static bool collides(const constraints::WorldState& s) {
    core::CollisionData data(*f().collision, f().world);
    data.kinematics.X_WRoot = f().X_WB;
    for (const auto& [name, X] : s.X_WO) {
      if (const auto b = f().world.find_body(name)) core::set_body_pose(f().world, data, *b, X);
    }
    return core::in_collision(*f().collision, f().world, data, s.q);
  }

  static ContactProjectionProblem problem(const Eigen::VectorXd& q, const ContactConstraint* c) {
    ContactProjectionProblem p;
    p.evaluator = f().evaluator.get();
    p.contacts = {c};
    p.check_constraints = {c};
    p.start = state(q);
    p.dofs = f().arm_hand;
    p.collision_model = f().collision.get();
    p.collision_world = &f().world;
    return p;
  }

  static void print(const char* what, const ContactProjectionResult& r, double ms) {
    std::printf(
        "[%s] success %d, %d collisions at start (max depth %.4f m), %d penetration "
        "iterations, %.1f ms\n",
        what, r.success, r.initial_collisions, r.initial_max_depth, r.penetration_iterations, ms);
    for (const ContactApproach& a : r.approaches) {
      std::printf(
          "  %s: %.4f -> %.4f m, travelled %.4f m, %d steps, %d rejected, %d dirs, %d blockers\n",
          a.id.c_str(), a.initial_distance, a.final_distance, a.travelled, a.steps, a.rejected,
          a.directions, a.blockers);
    }
    std::printf("  %s\n", r.message.c_str());
  }

  // A penetrating fingertip (inside `body` by ~depth) ends collision-free and in contact.
  static void expect_pushed_out(const std::string& body, double depth) {
    const Eigen::VectorXd q0 = place_fingertip(body, -depth);
    const ContactConstraint c = contact("right.index_distal", body, 0.005);
    // The start really penetrates (convex pieces, what the collision check sees).
    ASSERT_LT(distance(c, state(q0), *f().convex), -0.5 * depth);
    ASSERT_TRUE(collides(state(q0)));
    const ContactProjectionProblem p = problem(q0, &c);
    const auto t0 = Clock::now();
    const ContactProjectionResult r = project_contacts(p);
    print(body.c_str(), r, ms_since(t0));
    ASSERT_TRUE(r.success) << r.message;
    EXPECT_GE(r.initial_collisions, 1);
    EXPECT_GE(r.initial_max_depth, 0.5 * depth);
    EXPECT_GE(r.penetration_iterations, 1);
    EXPECT_TRUE(r.penetration_removed);
    // Independent verification.
    const constraints::WorldState s = state(r.q);
    const double d = distance(c, s, *f().evaluator);
    EXPECT_GE(d, 0.0);
    EXPECT_LE(d, c.threshold);
    EXPECT_FALSE(collides(s));
    EXPECT_TRUE(f().robot->within_limits(r.q));
    // Only the planned dofs moved, and not far: a local correction.
    for (int i = 0; i < r.q.size(); ++i) {
      if (std::find(p.dofs.begin(), p.dofs.end(), i) == p.dofs.end()) {
        EXPECT_EQ(r.q[i], q0[i]) << "dof " << i;
      }
    }
    EXPECT_LT((r.q - q0).cwiseAbs().maxCoeff(), 1.0);
  }

  static std::unique_ptr<Fixture> fixture_;
};
std::unique_ptr<Fixture> ContactProjection::fixture_;

TEST_F(ContactProjection, FingertipInsideTableIsPushedOutIntoContact) {
  expect_pushed_out("table", 0.004);
}

TEST_F(ContactProjection, FingertipInsideObjectIsPushedOutIntoContact) {
  expect_pushed_out("mustard_bottle", 0.004);
}

TEST_F(ContactProjection, FingertipAboveTableApproachesIntoContact) {
  const auto [q0, c] = above_table();
  const double d0 = distance(c, state(q0), *f().evaluator);
  std::printf("[approach table] start distance %.4f m\n", d0);
  ASSERT_GT(d0, 0.025);
  ASSERT_LT(d0, 0.035);
  ASSERT_FALSE(collides(state(q0)));
  // The wrist keeps its orientation within 0.2 rad: the approach is a local correction.
  PoseConstraint wrist;
  wrist.quantity = PoseQuantity::kOrientation;
  wrist.a = FrameRef{FrameRef::Kind::kHand, "right", "wrist", Eigen::Isometry3d::Identity(), false};
  wrist.b = FrameRef{};
  {
    constraints::EvaluationData data(*f().robot);
    const Eigen::Isometry3d X_WW =
        f().evaluator->frame_pose(f().evaluator->resolve(wrist.a), state(q0), data);
    wrist.region = BoxRegion(core::rotation_vector(X_WW.linear()), Eigen::Matrix3d::Identity(),
                             {0.2, 0.2, 0.2});
  }
  ContactProjectionProblem p = problem(q0, &c);
  p.check_constraints = {&c, &wrist};
  const auto t0 = Clock::now();
  const ContactProjectionResult r = project_contacts(p);
  print("approach table", r, ms_since(t0));
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.initial_collisions, 0);
  EXPECT_EQ(r.penetration_iterations, 0);
  ASSERT_EQ(r.approaches.size(), 1u);
  const ContactApproach& a = r.approaches[0];
  EXPECT_TRUE(a.established);
  EXPECT_GT(a.initial_distance, 0.02);
  // It moved roughly the gap: along a direction within ~17 degrees of the normal.
  EXPECT_GT(a.travelled, a.initial_distance - 0.005);
  EXPECT_LT(a.travelled, 1.2 * a.initial_distance);
  EXPECT_GE(a.steps, 2);
  // The sampled direction is -n for n in the normal region (a ball of radius 0.3 around the
  // unit normal at the start: within asin(0.3) = 17.5 degrees of it).
  const Eigen::Vector3d n0_W =
      f().scene.table->X_WT.linear() * c.normal_region.get_if<SphereRegion>()->center();
  EXPECT_LT(a.direction_W.dot(n0_W), -0.95);
  // Independent verification: contact, no collision, the wrist constraint.
  const constraints::WorldState s = state(r.q);
  const double d = distance(c, s, *f().evaluator);
  EXPECT_GE(d, 0.0);
  EXPECT_LE(d, c.threshold);
  EXPECT_NEAR(d, a.final_distance, 1e-9);
  EXPECT_FALSE(collides(s));
  constraints::EvaluationData data(*f().robot);
  EXPECT_LE(f().evaluator->evaluate(wrist, s, data, false).distance, 1e-4);
  ASSERT_EQ(r.check_distances.size(), 2u);
  EXPECT_LE(r.check_distances[0], 1e-4);
  EXPECT_LE(r.check_distances[1], 1e-4);
}

TEST_F(ContactProjection, UnreachableContactFailsNamingIt) {
  // The mug moved 3 m away along world x (beyond the arm's ~1.2 m reach).
  // A contact with any normal, only to measure the fingertip-mug direction for the real one.
  const ContactConstraint probe = contact("right.index_distal", "mug", 0.005);
  ContactProjectionProblem p = problem(f().q_start, &probe);
  Eigen::Isometry3d X_WO = p.start.X_WO.at("mug");
  X_WO.translation() += Eigen::Vector3d(3.0, 0.0, 0.0);
  p.start.X_WO["mug"] = X_WO;
  // Normal region: around the direction from the mug towards the fingertip, in the mug frame.
  constraints::EvaluationData data(*f().robot);
  const auto e = f().evaluator->evaluate(probe, p.start, data, false);
  ASSERT_GT(e.contact_distance, 2.0);
  const ContactConstraint c =
      contact("right.index_distal", "mug", 0.005,
              X_WO.linear().transpose() * (e.p_WA - e.p_WB).normalized(), 0.1);
  p.contacts = {&c};
  p.check_constraints = {&c};
  ContactProjectionOptions o;
  o.approach.max_distance = 5.0;  // only reach and the step budget stop it
  o.approach.max_steps = 300;
  const auto t0 = Clock::now();
  const ContactProjectionResult r = project_contacts(p, o);
  const double ms = ms_since(t0);
  print("unreachable", r, ms);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("contact(right.index_distal, mug)"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("not established"), std::string::npos) << r.message;
  ASSERT_EQ(r.approaches.size(), 1u);
  EXPECT_FALSE(r.approaches[0].established);
  EXPECT_LE(r.approaches[0].steps + r.approaches[0].rejected, o.approach.max_steps);
  EXPECT_GT(r.approaches[0].final_distance, 1.0);
  EXPECT_LT(ms, 10000.0);
  // Failure still returns a valid, collision-free configuration.
  EXPECT_TRUE(f().robot->within_limits(r.q));
  EXPECT_FALSE(collides(state(r.q)));
}

TEST_F(ContactProjection, ContactsWithoutRobotSideAreIgnored) {
  const ContactConstraint c = contact("mug", "table", 0.005);
  ContactProjectionProblem p = problem(f().q_start, &c);
  p.check_constraints = {};
  const ContactProjectionResult r = project_contacts(p);
  EXPECT_TRUE(r.success) << r.message;
  ASSERT_EQ(r.ignored.size(), 1u);
  EXPECT_EQ(r.ignored[0], "contact(mug, table)");
  EXPECT_TRUE(r.approaches.empty());
  EXPECT_EQ(r.q, f().q_start);
}

TEST_F(ContactProjection, SameSeedSameResult) {
  const auto [q0, c] = above_table();
  const ContactProjectionProblem p = problem(q0, &c);
  ContactProjectionOptions o;
  o.seed = 42;
  const ContactProjectionResult r1 = project_contacts(p, o);
  const ContactProjectionResult r2 = project_contacts(p, o);
  ASSERT_TRUE(r1.success) << r1.message;
  EXPECT_EQ(r1.q, r2.q);  // bit-identical
  EXPECT_EQ(r1.approaches[0].direction_W, r2.approaches[0].direction_W);
  o.seed = 43;
  const ContactProjectionResult r3 = project_contacts(p, o);
  EXPECT_NE(r1.approaches[0].direction_W, r3.approaches[0].direction_W);
}

TEST_F(ContactProjection, InputErrors) {
  const ContactConstraint c = contact("right.index_distal", "table", 0.005);
  const ContactConstraint unknown = contact("right.index_distal", "teapot", 0.005);
  const ContactConstraint unmapped = contact("right.little_distal", "table", 0.005);
  const ContactProjectionProblem good = problem(f().q_start, &c);
  const auto expect_throw = [](const ContactProjectionProblem& p, const char* what,
                               const ContactProjectionOptions& o = {}) {
    EXPECT_THROW(project_contacts(p, o), InputError) << what;
  };
  ContactProjectionProblem p = good;
  p.evaluator = nullptr;
  expect_throw(p, "null evaluator");
  p = good;
  p.collision_model = nullptr;
  expect_throw(p, "null collision model");
  p = good;
  p.collision_world = nullptr;
  expect_throw(p, "null collision world");
  p = good;
  p.dofs = {0, f().robot->num_dofs()};
  expect_throw(p, "dof out of range");
  p.dofs = {-1};
  expect_throw(p, "negative dof");
  p.dofs = {3, 3};
  expect_throw(p, "repeated dof");
  p = good;
  p.start.q = Eigen::VectorXd::Zero(3);
  expect_throw(p, "q size");
  p = good;
  p.collision_options.padding = 0.01;
  expect_throw(p, "padding");
  p = good;
  p.contacts = {nullptr};
  expect_throw(p, "null contact");
  p = good;
  p.contacts = {&unknown};
  expect_throw(p, "unknown object");
  p = good;
  p.contacts = {&unmapped};
  expect_throw(p, "unmapped finger");
  ContactProjectionOptions o;
  o.approach.target_fraction = 1.0;
  expect_throw(good, "target_fraction", o);
  o = {};
  o.penetration.damping = 0.0;
  expect_throw(good, "damping", o);
  // The good problem does not throw.
  EXPECT_NO_THROW(project_contacts(good));
}

}  // namespace
}  // namespace dexpbd::planning
