// Projection onto task-constraint manifolds (planning/projection.hpp): Newton (damped
// pseudo-inverse, CBiRRT's ConstrainConfig) against randomized gradient descent (RGD), the
// measurement behind ProjectionOptions' default method (docs/projection.md, "Measured
// comparison").
//
// Robot and world: the bundled table scene (datasets/scenes/table_three_objects.json), i.e. the
// bimanual KUKA LWR4 + Allegro (46 dofs) at the scene's base pose. Every problem's targets are
// computed by FK at a random target configuration of its planned dofs (so a solution exists;
// frames with a rotation constraint are drawn with a rotation angle < 2 rad, away from the
// rotation-vector jump at pi). Problems:
//   sphere      right index tip in a 1 mm ball (right arm + hand planned);
//   plane       right index tip in a box of half extents (2, 2, 1e-4) m (a thin slab);
//   box+orient  right wrist position in a +-2 cm box, its rotation vector in a +-0.1 rad box
//               (right arm planned);
//   multi       a bimanual grasp goal: both wrists as in box+orient, right and left index tips
//               in 5 mm balls (both arms and hands planned);
//   conjunction the same four frames, each with a box, a sphere, a cylinder and a cone-cut
//               region for its position and for its orientation (32 constraints), as a learned
//               strategy graph's node carries them; the regions are jittered around the target
//               so they overlap without sharing a centre.
// Each benchmark projects a fixed set of starts (one per benchmark iteration, Iterations = the
// number of starts, so every run covers the set exactly once and rates are exact counts):
//   random/restarts:k  uniform draws of the planned dofs in their limits, k = 0 (local) or 3;
//   tree_extension     CBiRRT's per-step case: a point 0.05 rad (Euclidean, in the planned
//                      dofs) away from an on-manifold configuration obtained by projecting
//                      (untimed), restarts 0.
// Counters: success (rate), mean/median wall time and mean CPU time per projection (us),
// iterations per projection (summed over restarts), restarts used; RGD rows carry
// newton_over_rgd, the Newton/RGD mean CPU time ratio of the same problem and starts measured
// just before in the same run (so both sides see the same machine state). A Markdown summary
// table is printed after the run.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/hand_map.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/scene.hpp"
#include "dexpbd/core/se3.hpp"
#include "dexpbd/planning/projection.hpp"

namespace fs = std::filesystem;
using namespace dexpbd;
using constraints::BoxRegion;
using constraints::ConeCutRegion;
using constraints::CylinderRegion;
using constraints::FrameRef;
using constraints::PoseConstraint;
using constraints::PoseQuantity;
using constraints::Region;
using constraints::SphereRegion;
using Method = planning::ProjectionOptions::Method;

namespace {

constexpr int kStarts = 200;             // per problem (the conjunction uses fewer, see below)
constexpr int kConjunctionStarts = 50;   // RGD with restarts costs ~0.3 s per start there
constexpr double kExtensionStep = 0.05;  // [rad], CBiRRT's step size scale

struct World {
  core::Scene scene;
  std::shared_ptr<const core::KinematicModel> robot;
  std::shared_ptr<const core::CollisionModel> collision;
  std::unique_ptr<constraints::ConstraintEvaluator> evaluator;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_start;
};

// As tests/planning/table_world.hpp (the planner's world), without the collision world, which
// projection does not use.
const World& world() {
  static const World w = [] {
    World out;
    const fs::path datasets = DEXPBD_DATASETS_DIR;
    out.scene = core::load_scene(datasets / "scenes/table_three_objects.json");
    out.robot = core::load_robot(out.scene.resolve(out.scene.robot->model));
    out.collision = std::make_shared<const core::CollisionModel>(out.robot);
    constraints::ConstraintEvaluatorOptions options;
    options.collision = out.collision;
    out.evaluator = std::make_unique<constraints::ConstraintEvaluator>(
        out.robot, core::load_hand_map(datasets / "robots/bimanual_lwr4_allegro_hand_map.json"),
        std::map<std::string, std::shared_ptr<const core::ObjectModel>>{}, options);
    out.X_WB = out.scene.robot->X_WB;
    out.q_start = out.robot->neutral_configuration();
    for (const auto& [joint, value] : out.scene.robot->configuration) {
      out.q_start[out.robot->dof_index(joint)] = value;
    }
    return out;
  }();
  return w;
}

Eigen::Isometry3d fk(const Eigen::VectorXd& q, const std::string& frame) {
  const World& w = world();
  core::KinematicData k(*w.robot);
  k.X_WRoot = w.X_WB;
  core::forward_kinematics(*w.robot, k, q);
  return core::frame_pose(*w.robot, k, w.robot->frame_index(frame));
}

std::vector<int> dofs_of(std::initializer_list<const char*> groups) {
  std::vector<int> dofs;
  for (const char* g : groups) {
    const std::vector<int>& d = world().robot->dof_groups().at(g);
    dofs.insert(dofs.end(), d.begin(), d.end());
  }
  return dofs;
}

// A hand frame ("right", "index_tip") relative to the world, with its robot frame name.
struct Frame {
  const char* hand;
  const char* name;
  std::string robot_frame() const { return std::string(hand) + "_" + name; }
};

PoseConstraint world_constraint(PoseQuantity quantity, const Frame& f, const Region& region) {
  PoseConstraint c;
  c.quantity = quantity;
  c.a = FrameRef{FrameRef::Kind::kHand, f.hand, f.name, Eigen::Isometry3d::Identity(), false};
  c.b = FrameRef{};  // world
  c.region = region;
  return c;
}

Eigen::Vector3d value(PoseQuantity quantity, const Eigen::Isometry3d& X) {
  return quantity == PoseQuantity::kPosition ? Eigen::Vector3d(X.translation())
                                             : core::rotation_vector(X.linear());
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}
Eigen::Vector3d unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}
Eigen::Vector3d perpendicular(const Eigen::Vector3d& axis, std::mt19937_64& rng) {
  const Eigen::Vector3d u = unit(rng);
  return (u - u.dot(axis) * axis).normalized();
}

// The four region types around v, each containing v off its centre (learned regions are fitted
// to the same samples, so they overlap but neither share a centre nor nest). `s` scales the
// sizes: 1 for positions [m], 5 for orientations [rad].
std::vector<Region> four_regions(const Eigen::Vector3d& v, double s, std::mt19937_64& rng) {
  std::vector<Region> out;
  const Eigen::Vector3d half(uniform(rng, 0.015, 0.04) * s, uniform(rng, 0.015, 0.04) * s,
                             uniform(rng, 0.015, 0.04) * s);
  std::normal_distribution<double> n;  // a uniform rotation from our generator (Eigen's uses rand)
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  Eigen::Vector3d u(uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5));
  out.emplace_back(BoxRegion(v - R * u.cwiseProduct(half), R, half));
  const double radius = uniform(rng, 0.02, 0.04) * s;
  out.emplace_back(SphereRegion(v + unit(rng) * uniform(rng, 0.0, 0.5) * radius, radius));
  Eigen::Vector3d axis = unit(rng);
  const double r_cyl = uniform(rng, 0.015, 0.03) * s;
  const double h_cyl = uniform(rng, 0.02, 0.04) * s;
  out.emplace_back(CylinderRegion(v + axis * uniform(rng, -0.5, 0.5) * h_cyl +
                                      perpendicular(axis, rng) * uniform(rng, 0.0, 0.5) * r_cyl,
                                  axis, r_cyl, h_cyl));
  // Cone cut: v at mid-depth t0 from the apex, within half of the local radius of the axis.
  axis = unit(rng);
  const double t0 = 0.1 * s, depth = 0.03 * s, angle = 0.2;
  out.emplace_back(ConeCutRegion(
      v - axis * t0 + perpendicular(axis, rng) * uniform(rng, 0.0, 0.5) * t0 * std::tan(angle),
      axis, angle, t0 - depth, t0 + depth));
  for (const Region& r : out) {
    if (!(r.signed_distance(v) < 0.0)) throw std::logic_error("region does not contain target");
  }
  return out;
}

// Constraints of one trial, built from its target configuration.
using Builder = std::vector<PoseConstraint> (*)(const Eigen::VectorXd& q_t, std::mt19937_64& rng);

const Frame kRightTip{"right", "index_tip"};
const Frame kLeftTip{"left", "index_tip"};
const Frame kRightWrist{"right", "wrist"};
const Frame kLeftWrist{"left", "wrist"};

std::vector<PoseConstraint> wrist_box_and_orientation(const Frame& f, const Eigen::VectorXd& q_t) {
  const Eigen::Isometry3d X = fk(q_t, f.robot_frame());
  return {world_constraint(PoseQuantity::kPosition, f,
                           BoxRegion(X.translation(), Eigen::Matrix3d::Identity(),
                                     Eigen::Vector3d::Constant(0.02))),
          world_constraint(PoseQuantity::kOrientation, f,
                           BoxRegion(core::rotation_vector(X.linear()), Eigen::Matrix3d::Identity(),
                                     Eigen::Vector3d::Constant(0.1)))};
}

struct Problem {
  const char* name;
  std::vector<int> dofs;       // planned dofs (the starts draw and the projector moves)
  std::vector<Frame> rotated;  // frames whose target rotation angle must stay < 2 rad
  Builder build;
  int starts;
  std::uint64_t seed;
};

std::vector<Problem> problems() {
  return {
      {"sphere",
       dofs_of({"right_arm", "right_hand"}),
       {},
       [](const Eigen::VectorXd& q_t, std::mt19937_64&) {
         return std::vector<PoseConstraint>{
             world_constraint(PoseQuantity::kPosition, kRightTip,
                              SphereRegion(fk(q_t, kRightTip.robot_frame()).translation(), 1e-3))};
       },
       kStarts,
       1001},
      {"plane",
       dofs_of({"right_arm", "right_hand"}),
       {},
       [](const Eigen::VectorXd& q_t, std::mt19937_64&) {
         return std::vector<PoseConstraint>{
             world_constraint(PoseQuantity::kPosition, kRightTip,
                              BoxRegion(fk(q_t, kRightTip.robot_frame()).translation(),
                                        Eigen::Matrix3d::Identity(), {2.0, 2.0, 1e-4}))};
       },
       kStarts,
       1002},
      {"box+orient",
       dofs_of({"right_arm"}),
       {kRightWrist},
       [](const Eigen::VectorXd& q_t, std::mt19937_64&) {
         return wrist_box_and_orientation(kRightWrist, q_t);
       },
       kStarts,
       1003},
      {"multi",
       dofs_of({"right_arm", "right_hand", "left_arm", "left_hand"}),
       {kRightWrist, kLeftWrist},
       [](const Eigen::VectorXd& q_t, std::mt19937_64&) {
         std::vector<PoseConstraint> cs = wrist_box_and_orientation(kRightWrist, q_t);
         for (PoseConstraint& c : wrist_box_and_orientation(kLeftWrist, q_t)) cs.push_back(c);
         for (const Frame& f : {kRightTip, kLeftTip}) {
           cs.push_back(
               world_constraint(PoseQuantity::kPosition, f,
                                SphereRegion(fk(q_t, f.robot_frame()).translation(), 5e-3)));
         }
         return cs;
       },
       kStarts,
       1004},
      {"conjunction",
       dofs_of({"right_arm", "right_hand", "left_arm", "left_hand"}),
       {kRightWrist, kLeftWrist, kRightTip, kLeftTip},
       [](const Eigen::VectorXd& q_t, std::mt19937_64& rng) {
         std::vector<PoseConstraint> cs;
         for (const Frame& f : {kRightWrist, kLeftWrist, kRightTip, kLeftTip}) {
           const Eigen::Isometry3d X = fk(q_t, f.robot_frame());
           for (const PoseQuantity quantity :
                {PoseQuantity::kPosition, PoseQuantity::kOrientation}) {
             const double scale = quantity == PoseQuantity::kPosition ? 1.0 : 5.0;
             for (const Region& r : four_regions(value(quantity, X), scale, rng)) {
               cs.push_back(world_constraint(quantity, f, r));
             }
           }
         }
         return cs;
       },
       kConjunctionStarts,
       1005},
  };
}

constraints::WorldState make_state(const Eigen::VectorXd& q) {
  constraints::WorldState s;
  s.robot = world().robot.get();
  s.q = q;
  s.X_WRoot = world().X_WB;
  return s;
}

// One trial: its constraints (owned here; the projectors point into them) and its starts.
struct Trial {
  std::vector<PoseConstraint> constraints;
  constraints::WorldState random_start;     // uniform in the planned dofs' limits
  constraints::WorldState extension_start;  // 0.05 rad away from an on-manifold configuration
};

struct ProblemSet {
  Problem problem;
  std::vector<Trial> trials;
  double extension_violated = 0.0;  // fraction of extension starts violating some constraint
};

std::vector<planning::ProjectionConstraint> refs(const Trial& t) {
  std::vector<planning::ProjectionConstraint> out;
  for (const PoseConstraint& c : t.constraints) out.emplace_back(&c);
  return out;
}

planning::ProjectionOptions options(const Problem& p, Method method, int restarts) {
  planning::ProjectionOptions o;
  o.method = method;
  o.restarts = restarts;
  o.dofs = p.dofs;
  return o;
}

// Built on first use (a --benchmark_filter skips the others' setup), deterministic in the
// problem's seed.
const ProblemSet& problem_set(const Problem& p) {
  static std::map<std::string, std::unique_ptr<ProblemSet>> sets;
  auto& slot = sets[p.name];
  if (slot) return *slot;
  auto set = std::make_unique<ProblemSet>();
  set->problem = p;
  const World& w = world();
  std::mt19937_64 rng(p.seed);
  constraints::EvaluationData data(*w.robot);
  int violated = 0;
  set->trials.resize(static_cast<std::size_t>(p.starts));
  for (Trial& t : set->trials) {
    Eigen::VectorXd q_t;
    for (;;) {
      q_t = w.q_start;
      w.robot->randomize_dofs(q_t, p.dofs, rng);
      bool ok = true;
      for (const Frame& f : p.rotated) {
        ok = ok && core::rotation_vector(fk(q_t, f.robot_frame()).linear()).norm() < 2.0;
      }
      if (ok) break;
    }
    t.constraints = p.build(q_t, rng);
    Eigen::VectorXd q_s = w.q_start;
    w.robot->randomize_dofs(q_s, p.dofs, rng);
    t.random_start = make_state(q_s);

    // A tree node lies where a projection ended (on the region boundary, not at the target
    // inside it): project the random start with Newton and many restarts (untimed), falling
    // back to the target; then step 0.05 rad along a random direction of the planned dofs.
    planning::Projector on(*w.evaluator, refs(t), options(p, Method::kNewton, 20));
    const planning::ProjectionResult r = on.project(t.random_start, data, rng);
    Eigen::VectorXd q = r.success ? r.q : q_t;
    Eigen::VectorXd dir(static_cast<Eigen::Index>(p.dofs.size()));
    std::normal_distribution<double> n;
    for (Eigen::Index i = 0; i < dir.size(); ++i) dir[i] = n(rng);
    dir *= kExtensionStep / dir.norm();
    for (std::size_t i = 0; i < p.dofs.size(); ++i) {
      const int d = p.dofs[i];
      q[d] = std::clamp(q[d] + dir[static_cast<Eigen::Index>(i)], w.robot->lower_limits()[d],
                        w.robot->upper_limits()[d]);
    }
    t.extension_start = make_state(q);
    const std::vector<double> d = on.distances(t.extension_start, data);
    violated += *std::max_element(d.begin(), d.end()) > on.options().tolerance;
  }
  set->extension_violated = double(violated) / p.starts;
  slot = std::move(set);
  return *slot;
}

struct Row {
  std::string problem, method, starts;
  int restarts = 0;
  int successes = 0, trials = 0;
  double mean_us = 0.0, median_us = 0.0, cpu_us = 0.0, iterations = 0.0;
  double ratio = 0.0;  // Newton / RGD mean CPU time, RGD rows only (0: Newton not run)
};
std::vector<Row>& rows() {
  static std::vector<Row> r;
  return r;
}
std::map<std::string, double>& newton_cpu_us() {  // key: problem/starts/restarts
  static std::map<std::string, double> m;
  return m;
}

double thread_cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e9 * static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec);
}

void project(benchmark::State& s, const Problem& p, Method method, bool extension, int restarts) {
  const ProblemSet& set = problem_set(p);
  const World& w = world();
  constraints::EvaluationData data(*w.robot);
  // Projectors and generators are prepared outside the timed loop: a planner builds a node's
  // Projector once and projects many times. Each trial has its own generator (seeded by its
  // index), so a result does not depend on which trials ran before it.
  std::vector<planning::Projector> projectors;
  std::vector<std::mt19937_64> rngs;
  projectors.reserve(set.trials.size());
  for (std::size_t i = 0; i < set.trials.size(); ++i) {
    projectors.emplace_back(*w.evaluator, refs(set.trials[i]), options(p, method, restarts));
    rngs.emplace_back(p.seed * 1000003ULL + i);
  }
  // Wall time per call (what the benchmark's Time column averages) for the median, and this
  // thread's CPU time per call: on a shared, loaded machine the wall time includes waiting for a
  // core, so the ratio is taken on CPU time.
  std::vector<double> ns;
  ns.reserve(set.trials.size());
  double cpu_ns = 0.0;
  int successes = 0;
  long iterations = 0, restarts_used = 0;
  std::size_t i = 0;
  for (auto _ : s) {
    const Trial& t = set.trials[i];
    const double c0 = thread_cpu_ns();
    const auto t0 = std::chrono::steady_clock::now();
    const planning::ProjectionResult r =
        projectors[i].project(extension ? t.extension_start : t.random_start, data, rngs[i]);
    ns.push_back(
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
    cpu_ns += thread_cpu_ns() - c0;
    benchmark::DoNotOptimize(r.q.data());
    successes += r.success;
    iterations += r.iterations;
    restarts_used += r.restarts;
    ++i;
  }
  const double n = static_cast<double>(ns.size());
  Row row;
  row.problem = p.name;
  row.method = method == Method::kNewton ? "Newton" : "RGD";
  row.starts = extension ? "extension" : "random";
  row.restarts = restarts;
  row.successes = successes;
  row.trials = static_cast<int>(ns.size());
  for (const double x : ns) row.mean_us += x * 1e-3 / n;
  std::sort(ns.begin(), ns.end());
  row.median_us = ns[ns.size() / 2] * 1e-3;
  row.cpu_us = cpu_ns * 1e-3 / n;
  row.iterations = static_cast<double>(iterations) / n;
  const std::string key = row.problem + "/" + row.starts + "/" + std::to_string(restarts);
  s.counters["success"] = successes / n;
  s.counters["mean_us"] = row.mean_us;
  s.counters["median_us"] = row.median_us;
  s.counters["cpu_us"] = row.cpu_us;
  s.counters["iterations"] = row.iterations;
  s.counters["restarts_used"] = static_cast<double>(restarts_used) / n;
  if (extension) s.counters["violated_start"] = set.extension_violated;
  if (method == Method::kNewton) {
    newton_cpu_us()[key] = row.cpu_us;
  } else if (const auto it = newton_cpu_us().find(key); it != newton_cpu_us().end()) {
    row.ratio = it->second / row.cpu_us;
    s.counters["newton_over_rgd"] = row.ratio;
  }
  rows().push_back(row);
}

void print_summary() {
  if (rows().empty()) return;
  std::printf(
      "\n| problem | starts | method | restarts | success | mean time per projection | median | "
      "mean CPU | iterations | Newton/RGD CPU time |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const Row& r : rows()) {
    char ratio[32] = "";
    if (r.ratio > 0.0) std::snprintf(ratio, sizeof ratio, "%.3f", r.ratio);
    std::printf(
        "| %s | %s | %s | %d | %d/%d (%.1f %%) | %.3f ms | %.3f ms | %.3f ms | %.1f | %s |\n",
        r.problem.c_str(), r.starts.c_str(), r.method.c_str(), r.restarts, r.successes, r.trials,
        100.0 * r.successes / r.trials, r.mean_us * 1e-3, r.median_us * 1e-3, r.cpu_us * 1e-3,
        r.iterations, ratio);
  }
}

}  // namespace

int main(int argc, char** argv) {
  // Registered per problem with Newton before RGD, so an RGD row can report the ratio to the
  // Newton row of the same starts measured just before it.
  static const std::vector<Problem> ps = problems();
  for (const Problem& p : ps) {
    struct Case {
      bool extension;
      int restarts;
    };
    for (const Case c : {Case{false, 0}, Case{false, 3}, Case{true, 0}}) {
      for (const Method m : {Method::kNewton, Method::kRandomizedGradientDescent}) {
        const std::string name =
            std::string("BM_Project/") + p.name + "/" + (m == Method::kNewton ? "newton" : "rgd") +
            (c.extension ? "/tree_extension" : "/random/restarts:" + std::to_string(c.restarts));
        benchmark::RegisterBenchmark(
            name.c_str(),
            [&p, m, c](benchmark::State& s) { project(s, p, m, c.extension, c.restarts); })
            ->Iterations(p.starts)
            ->Unit(benchmark::kMicrosecond);
      }
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  print_summary();
  return 0;
}
