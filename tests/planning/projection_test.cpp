// Projection onto task-constraint manifolds (planning/projection.hpp): convergence from random
// starts on analytic manifolds (point, plane, position box + orientation box) for both methods,
// each success verified by independent forward kinematics; conflicting and unreachable
// constraints; exact statistics; determinism; joint limits; dof subsets; input errors.
#include "dexpbd/planning/projection.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>

#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/se3.hpp"

namespace dexpbd::planning {
namespace {

namespace fs = std::filesystem;
using constraints::BoxRegion;
using constraints::FrameRef;
using constraints::PoseConstraint;
using constraints::PoseQuantity;
using constraints::SphereRegion;
using constraints::WorldState;
using Method = ProjectionOptions::Method;

const fs::path kDatasets = DEXPBD_DATASETS_DIR;

FrameRef hand(const std::string& h, const std::string& f) {
  return FrameRef{FrameRef::Kind::kHand, h, f, Eigen::Isometry3d::Identity(), false};
}

PoseConstraint pose_constraint(PoseQuantity quantity, const FrameRef& a,
                               const constraints::Region& region) {
  PoseConstraint c;
  c.quantity = quantity;
  c.a = a;
  c.b = FrameRef{};  // world
  c.region = region;
  return c;
}

const char* name(Method m) { return m == Method::kNewton ? "newton" : "rgd"; }

struct Fixture {
  std::shared_ptr<const core::KinematicModel> robot;
  std::shared_ptr<const core::CollisionModel> collision;
  std::unique_ptr<constraints::ConstraintEvaluator> evaluator;
};

// One trial's constraints, built from a target configuration q_t (so that a solution exists).
using ProblemBuilder = std::function<std::vector<PoseConstraint>(const Eigen::VectorXd& q_t)>;

class Projection : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto f = std::make_unique<Fixture>();
    f->robot = core::load_robot(kDatasets / "robots/bimanual_lwr4_allegro.json");
    f->collision = std::make_shared<const core::CollisionModel>(f->robot);
    constraints::ConstraintEvaluatorOptions options;
    options.collision = f->collision;
    f->evaluator = std::make_unique<constraints::ConstraintEvaluator>(
        f->robot, core::load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json"),
        std::map<std::string, std::shared_ptr<const core::ObjectModel>>{}, options);
    fixture_ = std::move(f);
  }
  static void TearDownTestSuite() { fixture_.reset(); }

  const core::KinematicModel& robot() const { return *fixture_->robot; }
  const constraints::ConstraintEvaluator& evaluator() const { return *fixture_->evaluator; }

  WorldState state(const Eigen::VectorXd& q) const {
    WorldState s;
    s.robot = &robot();
    s.q = q;
    return s;
  }

  // World pose of a robot frame by plain FK (independent of the evaluator).
  Eigen::Isometry3d fk(const Eigen::VectorXd& q, const std::string& frame) const {
    core::KinematicData k(robot());
    core::forward_kinematics(robot(), k, q);
    return core::frame_pose(robot(), k, robot().frame_index(frame));
  }

  // Distance of a world-relative pose constraint on a right/left hand frame, recomputed from FK
  // and the region alone.
  double independent_distance(const PoseConstraint& c, const Eigen::VectorXd& q) const {
    const std::string frame = c.a.model + "_" + c.a.frame;  // "right_index_tip", "right_wrist"
    const Eigen::Isometry3d X_WA = fk(q, frame);
    const Eigen::Vector3d value = c.quantity == PoseQuantity::kPosition
                                      ? Eigen::Vector3d(X_WA.translation())
                                      : core::rotation_vector(X_WA.linear());
    return c.region.signed_distance(value);
  }

  // A random configuration whose right wrist rotation angle (in world) is below 2 rad: the
  // rotation vector jumps at pi, and a box around a value near the jump is cut by it (see
  // docs/projection.md, limitations).
  Eigen::VectorXd target_configuration(std::mt19937_64& rng) const {
    for (;;) {
      Eigen::VectorXd q = robot().random_configuration(rng);
      if (core::rotation_vector(fk(q, "right_wrist").linear()).norm() < 2.0) return q;
    }
  }

  struct Rates {
    int successes = 0;
    int trials = 0;
    double mean_ms = 0.0;
    double rate() const { return trials == 0 ? 0.0 : double(successes) / trials; }
  };

  // `trials` projections from random starts onto the problem built at a random q_t. Every
  // success is verified independently; every result is checked against the joint limits.
  Rates run(const ProblemBuilder& build, Method method, int trials, std::uint64_t seed,
            int restarts = 0) const {
    std::mt19937_64 rng(seed);
    constraints::EvaluationData data(robot());
    Rates rates;
    double total_ms = 0.0;
    for (int t = 0; t < trials; ++t) {
      const Eigen::VectorXd q_t = target_configuration(rng);
      const Eigen::VectorXd q_s = robot().random_configuration(rng);
      const std::vector<PoseConstraint> cs = build(q_t);
      std::vector<ProjectionConstraint> refs;
      for (const auto& c : cs) refs.emplace_back(&c);
      ProjectionOptions options;
      options.method = method;
      options.restarts = restarts;
      Projector projector(evaluator(), refs, options);
      const auto t0 = std::chrono::steady_clock::now();
      const ProjectionResult r = projector.project(state(q_s), data, rng);
      total_ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      EXPECT_TRUE(robot().within_limits(r.q)) << name(method) << " trial " << t;
      EXPECT_EQ(r.distances.size(), cs.size());
      if (r.success) {
        ++rates.successes;
        for (std::size_t i = 0; i < cs.size(); ++i) {
          EXPECT_LE(independent_distance(cs[i], r.q), options.tolerance)
              << name(method) << " trial " << t << " constraint " << cs[i].id();
        }
        EXPECT_LE(r.max_distance, options.tolerance);
      } else {
        int at_limit = 0;
        for (int i = 0; i < r.q.size(); ++i) {
          at_limit += r.q[i] <= robot().lower_limits()[i] || r.q[i] >= robot().upper_limits()[i];
        }
        std::printf("  %s trial %d failed (%d dofs at a limit): %s\n", name(method), t, at_limit,
                    r.message.c_str());
      }
    }
    rates.trials = trials;
    rates.mean_ms = total_ms / trials;
    return rates;
  }

  // Both methods, 50 trials each: success rate >= 95 % with `restarts` restarts; the rate
  // without restarts (a purely local projection) is printed too, and must reach `local_rate`.
  void expect_converges(const char* problem, const ProblemBuilder& build, std::uint64_t seed,
                        int restarts, double local_rate) {
    for (const Method method : {Method::kNewton, Method::kRandomizedGradientDescent}) {
      for (const int k : restarts > 0 ? std::vector<int>{0, restarts} : std::vector<int>{0}) {
        const Rates r = run(build, method, 50, seed, k);
        std::printf("%s %s, %d restarts (seed %llu): %d/%d succeeded (%.0f %%), %.2f ms each\n",
                    problem, name(method), k, static_cast<unsigned long long>(seed), r.successes,
                    r.trials, 100.0 * r.rate(), r.mean_ms);
        EXPECT_GE(r.rate(), k == restarts ? 0.95 : local_rate)
            << problem << " " << name(method) << " restarts " << k;
      }
    }
  }

  // Problem builders.
  ProblemBuilder sphere() const {
    return [this](const Eigen::VectorXd& q_t) {
      const Eigen::Vector3d p = fk(q_t, "right_index_tip").translation();
      return std::vector<PoseConstraint>{pose_constraint(
          PoseQuantity::kPosition, hand("right", "index_tip"), SphereRegion(p, 1e-3))};
    };
  }
  ProblemBuilder plane() const {
    return [this](const Eigen::VectorXd& q_t) {
      const Eigen::Vector3d p = fk(q_t, "right_wrist").translation();
      return std::vector<PoseConstraint>{
          pose_constraint(PoseQuantity::kPosition, hand("right", "wrist"),
                          BoxRegion(p, Eigen::Matrix3d::Identity(), {2.0, 2.0, 1e-4}))};
    };
  }
  ProblemBuilder box_and_orientation() const {
    return [this](const Eigen::VectorXd& q_t) {
      const Eigen::Isometry3d X = fk(q_t, "right_wrist");
      const Eigen::Vector3d r = core::rotation_vector(X.linear());
      return std::vector<PoseConstraint>{
          pose_constraint(
              PoseQuantity::kPosition, hand("right", "wrist"),
              BoxRegion(X.translation(), Eigen::Matrix3d::Identity(), {0.02, 0.02, 0.02})),
          pose_constraint(PoseQuantity::kOrientation, hand("right", "wrist"),
                          BoxRegion(r, Eigen::Matrix3d::Identity(), {0.1, 0.1, 0.1}))};
    };
  }

  static std::unique_ptr<Fixture> fixture_;
};
std::unique_ptr<Fixture> Projection::fixture_;

TEST_F(Projection, SphereFromRandomStarts) { expect_converges("sphere", sphere(), 11, 0, 0.95); }

TEST_F(Projection, PlaneFromRandomStarts) { expect_converges("plane", plane(), 12, 0, 0.95); }

// A nearly full 6-d pose constraint on a 7-dof arm: from random starts the local methods stop in
// joint-limit local minima (~15-25 % of the starts), restarts recover them.
TEST_F(Projection, BoxAndOrientationFromRandomStarts) {
  expect_converges("box+orientation", box_and_orientation(), 13, 3, 0.7);
}

// The same frame in two disjoint balls: no configuration satisfies both.
TEST_F(Projection, ConflictingConstraintsFailAndNameBoth) {
  std::mt19937_64 rng(21);
  const Eigen::Vector3d p = fk(robot().random_configuration(rng), "right_index_tip").translation();
  const PoseConstraint a = pose_constraint(PoseQuantity::kPosition, hand("right", "index_tip"),
                                           SphereRegion(p + Eigen::Vector3d(0.1, 0, 0), 0.01));
  const PoseConstraint b = pose_constraint(PoseQuantity::kPosition, hand("right", "index_tip"),
                                           SphereRegion(p - Eigen::Vector3d(0.1, 0, 0), 0.01));
  constraints::EvaluationData data(robot());
  for (const Method method : {Method::kNewton, Method::kRandomizedGradientDescent}) {
    ProjectionOptions options;
    options.method = method;
    Projector projector(evaluator(), {&a, &b}, options);
    const ProjectionResult r = projector.project(state(robot().random_configuration(rng)), data);
    EXPECT_FALSE(r.success) << name(method);
    ASSERT_EQ(r.distances.size(), 2u);
    // At best the tip sits between the balls: 0.18 m of summed violation.
    EXPECT_GT(r.distances[0] + r.distances[1], 0.17) << name(method);
    EXPECT_GT(r.distances[0], options.tolerance) << name(method);
    EXPECT_GT(r.distances[1], options.tolerance) << name(method);
    EXPECT_DOUBLE_EQ(r.max_distance, std::max(r.distances[0], r.distances[1]));
    ASSERT_EQ(projector.statistics().size(), 2u);
    EXPECT_EQ(projector.statistics()[0].attempts, 1);
    EXPECT_EQ(projector.statistics()[0].failures, 1);
    EXPECT_EQ(projector.statistics()[1].attempts, 1);
    EXPECT_EQ(projector.statistics()[1].failures, 1);
    EXPECT_NE(r.message.find(a.id()), std::string::npos) << r.message;
    std::printf("conflict %s: %s\n", name(method), r.message.c_str());
  }
}

TEST_F(Projection, UnreachableTargetFailsAndIsCounted) {
  std::mt19937_64 rng(22);
  const PoseConstraint far = pose_constraint(PoseQuantity::kPosition, hand("right", "index_tip"),
                                             SphereRegion({3.0, 0.0, 3.0}, 0.01));
  constraints::EvaluationData data(robot());
  for (const Method method : {Method::kNewton, Method::kRandomizedGradientDescent}) {
    ProjectionOptions options;
    options.method = method;
    Projector projector(evaluator(), {&far}, options);
    for (int k = 1; k <= 2; ++k) {
      const ProjectionResult r = projector.project(state(robot().random_configuration(rng)), data);
      EXPECT_FALSE(r.success);
      ASSERT_EQ(r.distances.size(), 1u);
      EXPECT_GT(r.distances[0], 1.0);  // the robot's reach is well under 3 m
      EXPECT_EQ(projector.statistics()[0].attempts, k);
      EXPECT_EQ(projector.statistics()[0].failures, k);
    }
  }
}

// A known sequence: success, failure of the second constraint only, success.
TEST_F(Projection, StatisticsCountExactly) {
  std::mt19937_64 rng(23);
  const Eigen::VectorXd q_t = robot().random_configuration(rng);
  const PoseConstraint right =
      pose_constraint(PoseQuantity::kPosition, hand("right", "wrist"),
                      SphereRegion(fk(q_t, "right_wrist").translation(), 0.005));
  const Eigen::Vector3d p_left = fk(q_t, "left_wrist").translation();
  PoseConstraint left =
      pose_constraint(PoseQuantity::kPosition, hand("left", "wrist"), SphereRegion(p_left, 0.005));
  constraints::EvaluationData data(robot());
  Projector projector(evaluator(), {&right, &left});

  const Eigen::VectorXd q_s = robot().random_configuration(rng);
  ProjectionResult r = projector.project(state(q_s), data);
  EXPECT_TRUE(r.success) << r.message;
  left.region = SphereRegion(p_left + Eigen::Vector3d(0.0, 0.0, 3.0), 0.005);  // out of reach
  r = projector.project(state(q_s), data);
  EXPECT_FALSE(r.success);
  EXPECT_LE(r.distances[0], projector.options().tolerance);  // the right arm still converges
  EXPECT_GT(r.distances[1], 1.0);
  left.region = SphereRegion(p_left, 0.005);
  r = projector.project(state(q_s), data);
  EXPECT_TRUE(r.success) << r.message;

  const auto& s = projector.statistics();
  EXPECT_EQ(s[0].attempts, 3);
  EXPECT_EQ(s[0].failures, 0);
  EXPECT_EQ(s[1].attempts, 3);
  EXPECT_EQ(s[1].failures, 1);
  projector.reset_statistics();
  EXPECT_EQ(projector.statistics()[1].attempts, 0);
  EXPECT_EQ(projector.statistics()[1].failures, 0);
}

TEST_F(Projection, DeterministicForASeed) {
  std::mt19937_64 rng(24);
  const Eigen::VectorXd q_t = target_configuration(rng);
  const Eigen::VectorXd q_s = robot().random_configuration(rng);
  const auto cs = box_and_orientation()(q_t);
  constraints::EvaluationData data(robot());
  for (const Method method : {Method::kNewton, Method::kRandomizedGradientDescent}) {
    ProjectionOptions options;
    options.method = method;
    options.seed = 99;
    Projector p1(evaluator(), {&cs[0], &cs[1]}, options);
    Projector p2(evaluator(), {&cs[0], &cs[1]}, options);
    const ProjectionResult r1 = p1.project(state(q_s), data);
    const ProjectionResult r2 = p2.project(state(q_s), data);
    EXPECT_TRUE(r1.success) << name(method) << ": " << r1.message;
    EXPECT_EQ(r1.q, r2.q) << name(method);
    EXPECT_EQ(r1.iterations, r2.iterations);
    // The explicit-generator overload is deterministic in the generator's seed.
    std::mt19937_64 g1(5), g2(5);
    EXPECT_EQ(p1.project(state(q_s), data, g1).q, p2.project(state(q_s), data, g2).q);
    if (method == Method::kRandomizedGradientDescent) {
      options.seed = 100;
      Projector p3(evaluator(), {&cs[0], &cs[1]}, options);
      EXPECT_NE(p3.project(state(q_s), data).q, r1.q) << "the seed has no effect";
    }
  }
}

// Targets at the edge of the range and starts beyond the limits (clamped first): results stay
// within the limits.
TEST_F(Projection, JointLimitsRespected) {
  std::mt19937_64 rng(25);
  constraints::EvaluationData data(robot());
  const Eigen::VectorXd& lo = robot().lower_limits();
  const Eigen::VectorXd& hi = robot().upper_limits();
  for (const Method method : {Method::kNewton, Method::kRandomizedGradientDescent}) {
    for (int t = 0; t < 10; ++t) {
      // Target with every dof near a limit, start far outside the range.
      Eigen::VectorXd q_t = robot().random_configuration(rng);
      for (int i = 0; i < q_t.size(); ++i) q_t[i] = (t % 2 == 0) ? lo[i] + 1e-3 : hi[i] - 1e-3;
      Eigen::VectorXd q_s = robot().random_configuration(rng);
      for (int i = 0; i < q_s.size(); ++i) q_s[i] += (i % 2 == 0 ? 5.0 : -5.0);
      const auto cs = sphere()(q_t);
      ProjectionOptions options;
      options.method = method;
      Projector projector(evaluator(), {&cs[0]}, options);
      const ProjectionResult r = projector.project(state(q_s), data, rng);
      EXPECT_TRUE(robot().within_limits(r.q)) << name(method) << " trial " << t;
    }
  }
}

TEST_F(Projection, OnlyListedDofsMove) {
  std::mt19937_64 rng(26);
  const std::vector<int>& arm = robot().dof_groups().at("right_arm");
  constraints::EvaluationData data(robot());
  for (const Method method : {Method::kNewton, Method::kRandomizedGradientDescent}) {
    int successes = 0;
    for (int t = 0; t < 10; ++t) {
      const Eigen::VectorXd q_t = robot().random_configuration(rng);
      Eigen::VectorXd q_s = robot().random_configuration(rng);
      // The fingers keep their target values, so the arm alone can reach the point.
      const std::vector<int>& fingers = robot().dof_groups().at("right_hand");
      for (const int i : fingers) q_s[i] = q_t[i];
      const auto cs = sphere()(q_t);
      ProjectionOptions options;
      options.method = method;
      options.dofs = arm;
      Projector projector(evaluator(), {&cs[0]}, options);
      const ProjectionResult r = projector.project(state(q_s), data, rng);
      successes += r.success ? 1 : 0;
      for (int i = 0; i < q_s.size(); ++i) {
        if (std::find(arm.begin(), arm.end(), i) == arm.end()) {
          EXPECT_EQ(r.q[i], q_s[i])
              << name(method) << " moved unlisted dof " << robot().dof_name(i);
        }
      }
    }
    EXPECT_GE(successes, 9) << name(method);
  }
}

// A contact constraint (scalar distance row): the right index fingertip onto a table 5 cm below
// it; verified by evaluating again on fresh data.
TEST_F(Projection, ContactWithTableConverges) {
  std::mt19937_64 rng(27);
  for (const Method method : {Method::kNewton, Method::kRandomizedGradientDescent}) {
    int successes = 0;
    for (int t = 0; t < 10; ++t) {
      const Eigen::VectorXd q_s = robot().random_configuration(rng);
      WorldState s = state(q_s);
      core::SceneTable table;
      table.X_WT.translation() =
          fk(q_s, "right_index_tip").translation() - Eigen::Vector3d(0.0, 0.0, 0.05);
      s.table = table;
      constraints::ContactConstraint contact;
      contact.a = "right.index_distal";
      contact.b = "table";
      contact.threshold = 0.005;
      ProjectionOptions options;
      options.method = method;
      Projector projector(evaluator(), {&contact}, options);
      constraints::EvaluationData data(robot());
      ASSERT_GT(evaluator().evaluate(contact, s, data, false).distance, 0.02);  // not trivial
      const ProjectionResult r = projector.project(s, data, rng);
      EXPECT_TRUE(robot().within_limits(r.q));
      if (!r.success) {
        std::printf("  contact %s trial %d failed: %s\n", name(method), t, r.message.c_str());
        continue;
      }
      ++successes;
      WorldState check = s;
      check.q = r.q;
      constraints::EvaluationData fresh(robot());
      const auto e = evaluator().evaluate(contact, check, fresh, false);
      EXPECT_LE(e.distance, options.tolerance) << name(method) << " trial " << t;
      EXPECT_LE(e.contact_distance, contact.threshold + options.tolerance);
    }
    std::printf("contact %s: %d/10 succeeded\n", name(method), successes);
    EXPECT_GE(successes, 9) << name(method);
  }
}

TEST_F(Projection, InvalidInputThrows) {
  const PoseConstraint c = pose_constraint(PoseQuantity::kPosition, hand("right", "index_tip"),
                                           SphereRegion({0.5, 0.0, 0.5}, 0.01));
  const PoseConstraint unmapped = pose_constraint(
      PoseQuantity::kPosition, hand("right", "little_tip"), SphereRegion({0.5, 0.0, 0.5}, 0.01));
  EXPECT_THROW(Projector(evaluator(), {static_cast<const PoseConstraint*>(nullptr)}), InputError);
  EXPECT_THROW(Projector(evaluator(), {&unmapped}), InputError);
  ProjectionOptions bad;
  bad.dofs = {0, 0};
  EXPECT_THROW(Projector(evaluator(), {&c}, bad), InputError);
  bad.dofs = {robot().num_dofs()};
  EXPECT_THROW(Projector(evaluator(), {&c}, bad), InputError);
  bad = ProjectionOptions{};
  bad.tolerance = -1.0;
  EXPECT_THROW(Projector(evaluator(), {&c}, bad), InputError);
  bad = ProjectionOptions{};
  bad.rgd.shrink = 1.5;
  EXPECT_THROW(Projector(evaluator(), {&c}, bad), InputError);
}

// Measurement behind the default method (docs/projection.md); timing is printed, not asserted.
// Run with --gtest_also_run_disabled_tests --gtest_filter='*MeasureMethods'.
}  // namespace
}  // namespace dexpbd::planning
