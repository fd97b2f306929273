// Human-vs-robot hand workspace comparison (docs/hand_workspace.md).
#include "dexpbd/constraints/hand_workspace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/kinematics.hpp"

namespace dexpbd::constraints {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kNumHumanJoints = 20;
constexpr int kPrimes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53};
constexpr int kMaxHaltonDims = static_cast<int>(sizeof(kPrimes) / sizeof(kPrimes[0]));

double radical_inverse(std::uint64_t i, int base) {
  double inv = 1.0 / base, f = inv, r = 0.0;
  while (i > 0) {
    r += f * static_cast<double>(i % base);
    i /= base;
    f *= inv;
  }
  return r;
}

// Scrambled (Cranley-Patterson shifted) Halton points in the box [lower, upper] (dims <= 16).
std::vector<Eigen::VectorXd> halton_box(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                        int count, std::uint64_t seed, std::uint64_t stream) {
  const int dims = static_cast<int>(lower.size());
  DEXPBD_DEMAND(dims <= kMaxHaltonDims, "halton_box: " << dims << " dimensions");
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(stream)};
  std::mt19937_64 rng(seq);
  Eigen::VectorXd shift(dims);
  for (int d = 0; d < dims; ++d) shift[d] = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  std::vector<Eigen::VectorXd> out;
  out.reserve(count);
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd x(dims);
    for (int d = 0; d < dims; ++d) {
      double u = radical_inverse(static_cast<std::uint64_t>(i) + 1, kPrimes[d]) + shift[d];
      u -= std::floor(u);
      x[d] = lower[d] + u * (upper[d] - lower[d]);
    }
    out.push_back(std::move(x));
  }
  return out;
}

// Lattice points (m per joint) on the box's faces of dimension <= 2: corners, edges, 2-faces.
std::vector<Eigen::VectorXd> box_boundary_lattice(const Eigen::VectorXd& lower,
                                                  const Eigen::VectorXd& upper, int m) {
  std::vector<Eigen::VectorXd> out;
  const int dims = static_cast<int>(lower.size());
  if (m < 2 || dims == 0) return out;
  std::vector<int> idx(dims, 0);
  while (true) {
    int interior = 0;
    for (int d = 0; d < dims; ++d) interior += (idx[d] != 0 && idx[d] != m - 1) ? 1 : 0;
    if (interior <= 2) {
      Eigen::VectorXd x(dims);
      for (int d = 0; d < dims; ++d) {
        x[d] = lower[d] + (upper[d] - lower[d]) * static_cast<double>(idx[d]) / (m - 1);
      }
      out.push_back(std::move(x));
    }
    int d = 0;
    while (d < dims && ++idx[d] == m) idx[d++] = 0;
    if (d == dims) break;
  }
  return out;
}

// One row of the Felzenszwalb-Huttenlocher transform: d[q] = min_p (q - p)^2 + f[p].
void distance_transform_1d(const std::vector<double>& f, std::vector<double>& d,
                           std::vector<int>& v, std::vector<double>& z) {
  const int n = static_cast<int>(f.size());
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!std::isfinite(f[q])) continue;  // +inf never lies on the lower envelope
    const double fq = f[q] + static_cast<double>(q) * q;
    double s = -kInf;
    while (k >= 0) {
      const int p = v[k];
      s = (fq - (f[p] + static_cast<double>(p) * p)) / (2.0 * (q - p));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -kInf : s;
    z[k + 1] = kInf;
  }
  if (k < 0) {
    std::fill(d.begin(), d.end(), kInf);
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const double dq = q - v[j];
    d[q] = dq * dq + f[v[j]];
  }
}

// Applies a 1-D operation along one axis of a grid.
template <typename Row>
void for_each_row(std::vector<double>& grid, const std::array<int, 3>& size, int axis, Row row) {
  const int n = size[axis];
  const std::array<std::size_t, 3> stride = {1, static_cast<std::size_t>(size[0]),
                                             static_cast<std::size_t>(size[0]) * size[1]};
  const int a = axis == 0 ? 1 : 0, b = axis == 2 ? 1 : 2;
  std::vector<double> in(n), out(n);
  for (int j = 0; j < size[b]; ++j) {
    for (int i = 0; i < size[a]; ++i) {
      const std::size_t base = i * stride[a] + j * stride[b];
      for (int q = 0; q < n; ++q) in[q] = grid[base + q * stride[axis]];
      row(in, out);
      for (int q = 0; q < n; ++q) grid[base + q * stride[axis]] = out[q];
    }
  }
}

void check_options(const WorkspaceOptions& o) {
  auto fail = [](const std::string& field, const std::string& rule) {
    throw InputError("WorkspaceOptions." + field, rule);
  };
  if (o.samples_per_finger < 1) fail("samples_per_finger", "must be >= 1");
  if (o.robot_samples_per_finger < 1) fail("robot_samples_per_finger", "must be >= 1");
  if (o.boundary_lattice != 0 && o.boundary_lattice < 2) fail("boundary_lattice", "0 or >= 2");
  if (!(o.voxel_size > 0.0) || !std::isfinite(o.voxel_size)) fail("voxel_size", "must be > 0");
  if (!(o.grid_margin >= 0.0) || !std::isfinite(o.grid_margin)) fail("grid_margin", "must be >= 0");
  if (o.dilation_voxels < 0) fail("dilation_voxels", "must be >= 0");
  if (o.restarts < 0) fail("restarts", "must be >= 0");
  for (const auto& [finger, w] : o.weights) {
    if (!std::isfinite(w) || w < 0.0) fail("weights." + finger, "must be finite and >= 0");
  }
}

void check_points(const std::vector<Eigen::Vector3d>& points, const std::string& where) {
  if (points.empty()) throw InputError(where, "no points");
  for (const auto& p : points) {
    if (!p.allFinite()) throw InputError(where, "non-finite point");
  }
}

Eigen::Isometry3d alignment(const Eigen::VectorXd& x) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(x[3], Eigen::Vector3d::UnitY()).toRotationMatrix();
  X.translation() = x.head<3>();
  return X;
}

struct PreparedFinger {
  const FingerPointSets* sets = nullptr;
  double weight = 0.0;
  WorkspaceGrid grid;
};

std::vector<FingerWorkspaceDistance> evaluate(const std::vector<PreparedFinger>& fingers,
                                              const Eigen::VectorXd& x) {
  const Eigen::Isometry3d X = alignment(x);
  std::vector<FingerWorkspaceDistance> out;
  out.reserve(fingers.size());
  for (const auto& f : fingers) {
    FingerWorkspaceDistance r;
    r.finger = f.sets->finger;
    r.weight = f.weight;
    r.human_points = static_cast<int>(f.sets->human.size());
    r.robot_points = static_cast<int>(f.sets->robot.size());
    double sum = 0.0;
    int outside = 0;
    for (const auto& p : f.sets->human) {
      const double d = f.grid.distance(X * p);
      if (d > 0.0) {
        sum += d;
        ++outside;
        r.max_distance_m = std::max(r.max_distance_m, d);
      }
    }
    r.fraction_outside = static_cast<double>(outside) / r.human_points;
    r.mean_distance_m = outside > 0 ? sum / outside : 0.0;
    r.mean_all_m = sum / r.human_points;
    out.push_back(std::move(r));
  }
  return out;
}

double objective_value(const std::vector<FingerWorkspaceDistance>& fingers, bool seed) {
  double total = 0.0;
  for (const auto& f : fingers) total += f.weight * (seed ? f.mean_distance_m : f.mean_all_m);
  return total;
}

}  // namespace

HumanJointRange model_joint_range(const core::KinematicModel& human_hand) {
  if (human_hand.num_dofs() != kNumHumanJoints) {
    throw InputError("model " + human_hand.name(), "expected a 20-dof human hand model");
  }
  return {human_hand.lower_limits(), human_hand.upper_limits()};
}

HumanJointRange demonstrated_joint_range(const std::vector<const capture::HandTrack*>& tracks,
                                         const std::string& where) {
  HumanJointRange range;
  range.lower = Eigen::VectorXd::Constant(kNumHumanJoints, kInf);
  range.upper = Eigen::VectorXd::Constant(kNumHumanJoints, -kInf);
  int valid = 0;
  for (const capture::HandTrack* track : tracks) {
    DEXPBD_DEMAND(track != nullptr, "demonstrated_joint_range: null track");
    for (std::size_t i = 0; i < track->q.size(); ++i) {
      if (i >= track->q_valid.size() || !track->q_valid[i]) continue;
      const Eigen::VectorXd& q = track->q[i];
      if (q.size() != kNumHumanJoints || !q.allFinite()) {
        std::ostringstream s;
        s << "hand '" << track->name << "' q[" << i << "]: expected 20 finite joint angles";
        throw InputError(where, s.str());
      }
      range.lower = range.lower.cwiseMin(q);
      range.upper = range.upper.cwiseMax(q);
      ++valid;
    }
  }
  if (valid == 0) throw InputError(where, "no valid glove samples (HandTrack::q) in the hand");
  return range;
}

core::RosenbrockOptions default_workspace_optimiser() {
  core::RosenbrockOptions o;
  o.initial_step = Eigen::Vector4d(0.01, 0.01, 0.01, 0.1);
  o.step_tolerance = 1e-3;
  o.function_tolerance = 1e-7;  // stops on the plateau f = 0 (the human box fits entirely)
  o.max_evaluations = 4000;
  return o;
}

std::string to_string(WorkspaceObjective objective) {
  switch (objective) {
    case WorkspaceObjective::kSeed:
      return "seed";
    case WorkspaceObjective::kMeanOverAll:
      return "mean_over_all";
    case WorkspaceObjective::kMeanOverAllThenSeed:
      return "mean_over_all_then_seed";
  }
  return "unknown";
}

std::vector<double> squared_distance_transform(const std::vector<char>& occupied,
                                               const std::array<int, 3>& size) {
  DEXPBD_DEMAND(size[0] >= 1 && size[1] >= 1 && size[2] >= 1, "grid sizes must be >= 1");
  const std::size_t n = static_cast<std::size_t>(size[0]) * size[1] * size[2];
  DEXPBD_DEMAND(occupied.size() == n, "occupancy has " << occupied.size() << " cells, not " << n);
  std::vector<double> grid(n);
  for (std::size_t i = 0; i < n; ++i) grid[i] = occupied[i] ? 0.0 : kInf;
  const int longest = std::max({size[0], size[1], size[2]});
  std::vector<int> v(longest);
  std::vector<double> z(longest + 1);
  for (int axis = 0; axis < 3; ++axis) {
    for_each_row(grid, size, axis, [&](const std::vector<double>& in, std::vector<double>& out) {
      distance_transform_1d(in, out, v, z);
    });
  }
  return grid;
}

WorkspaceGrid::WorkspaceGrid(const std::vector<Eigen::Vector3d>& points, double voxel_size,
                             double margin, int dilation_voxels)
    : voxel_(voxel_size) {
  check_points(points, "WorkspaceGrid: points");
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size) || !(margin >= 0.0) ||
      !std::isfinite(margin) || dilation_voxels < 0) {
    throw InputError("WorkspaceGrid", "expected voxel_size > 0, margin >= 0, dilation_voxels >= 0");
  }
  Eigen::Vector3d lo = points.front(), hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  origin_ = lo - Eigen::Vector3d::Constant(margin);
  for (int a = 0; a < 3; ++a) {
    size_[a] = std::max(2, static_cast<int>(std::ceil((hi[a] - lo[a] + 2 * margin) / voxel_)) + 1);
  }
  const std::size_t n = static_cast<std::size_t>(size_[0]) * size_[1] * size_[2];
  // Occupancy as 0 / 1 doubles so the dilation (a separable max filter) reuses for_each_row.
  std::vector<double> occ(n, 0.0);
  for (const auto& p : points) {
    std::array<int, 3> i{};
    for (int a = 0; a < 3; ++a) {
      i[a] =
          std::clamp(static_cast<int>(std::lround((p[a] - origin_[a]) / voxel_)), 0, size_[a] - 1);
    }
    occ[i[0] + static_cast<std::size_t>(size_[0]) *
                   (i[1] + static_cast<std::size_t>(size_[1]) * i[2])] = 1.0;
  }
  if (dilation_voxels > 0) {
    for (int axis = 0; axis < 3; ++axis) {
      for_each_row(occ, size_, axis, [&](const std::vector<double>& in, std::vector<double>& out) {
        const int m = static_cast<int>(in.size());
        for (int q = 0; q < m; ++q) {
          double v = 0.0;
          for (int k = std::max(0, q - dilation_voxels);
               k <= std::min(m - 1, q + dilation_voxels) && v == 0.0; ++k) {
            v = in[k];
          }
          out[q] = v;
        }
      });
    }
  }
  std::vector<char> occupied(n);
  for (std::size_t i = 0; i < n; ++i) {
    occupied[i] = occ[i] > 0.0 ? 1 : 0;
    occupied_ += occupied[i];
  }
  const std::vector<double> d2 = squared_distance_transform(occupied, size_);
  distance_.resize(n);
  for (std::size_t i = 0; i < n; ++i) distance_[i] = static_cast<float>(std::sqrt(d2[i]) * voxel_);
}

double WorkspaceGrid::distance(const Eigen::Vector3d& p) const {
  std::array<int, 3> i0{};
  std::array<double, 3> frac{};
  double outside2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double u = (p[a] - origin_[a]) / voxel_;
    const double uc = std::clamp(u, 0.0, static_cast<double>(size_[a] - 1));
    outside2 += (u - uc) * (u - uc);
    i0[a] = std::min(static_cast<int>(std::floor(uc)), size_[a] - 2);
    frac[a] = uc - i0[a];
  }
  const std::size_t sx = 1, sy = size_[0], sz = static_cast<std::size_t>(size_[0]) * size_[1];
  const std::size_t base = i0[0] * sx + i0[1] * sy + i0[2] * sz;
  double value = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? frac[0] : 1.0 - frac[0]) * (dy ? frac[1] : 1.0 - frac[1]) *
                     (dz ? frac[2] : 1.0 - frac[2]);
    if (w == 0.0) continue;
    value += w * distance_[base + dx * sx + dy * sy + dz * sz];
  }
  return value + std::sqrt(outside2) * voxel_;
}

WorkspaceComparison align_point_workspaces(const std::vector<FingerPointSets>& fingers,
                                           const WorkspaceOptions& options) {
  check_options(options);
  if (fingers.empty()) throw InputError("align_point_workspaces", "no fingers");
  std::vector<PreparedFinger> prepared;
  prepared.reserve(fingers.size());
  for (const auto& f : fingers) {
    const std::string where = "align_point_workspaces: finger '" + f.finger + "'";
    check_points(f.human, where + " human points");
    check_points(f.robot, where + " robot points");
    const auto w = options.weights.find(f.finger);
    if (w == options.weights.end()) {
      throw InputError("WorkspaceOptions.weights", "no weight for finger '" + f.finger + "'");
    }
    prepared.push_back(
        {&f, w->second,
         WorkspaceGrid(f.robot, options.voxel_size, options.grid_margin, options.dilation_voxels)});
  }

  WorkspaceComparison result;
  result.minimised = options.objective;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(4);
  result.fingers_before = evaluate(prepared, x0);
  result.before_objective = objective_value(result.fingers_before, true);

  // One Rosenbrock run, then restarts (fresh directions and initial steps) from its optimum
  // while they lower f by more than the function tolerance.
  auto run = [&](bool seed, const Eigen::VectorXd& start) {
    const core::Objective f = [&](const Eigen::VectorXd& x) {
      return objective_value(evaluate(prepared, x), seed);
    };
    Eigen::VectorXd best = start;
    double best_f = kInf;
    for (int attempt = 0; attempt <= options.restarts; ++attempt) {
      const core::RosenbrockResult r = core::minimize_rosenbrock(f, best, options.optimiser);
      result.evaluations += r.evaluations;
      result.status = r.status;
      const bool improved = r.f < best_f - options.optimiser.function_tolerance;
      if (r.f < best_f) {
        best = r.x;
        best_f = r.f;
      }
      if (!improved || best_f <= 0.0) break;
    }
    return best;
  };
  Eigen::VectorXd x = x0;
  switch (options.objective) {
    case WorkspaceObjective::kSeed:
      x = run(true, x0);
      break;
    case WorkspaceObjective::kMeanOverAll:
      x = run(false, x0);
      break;
    case WorkspaceObjective::kMeanOverAllThenSeed: {
      x = run(false, x0);
      if (objective_value(evaluate(prepared, x), true) > result.before_objective) x = x0;
      x = run(true, x);
      break;
    }
  }
  result.fingers = evaluate(prepared, x);
  result.objective = objective_value(result.fingers, true);
  if (result.objective > result.before_objective) {  // kMeanOverAll may end above the start
    x = x0;
    result.fingers = result.fingers_before;
    result.objective = result.before_objective;
  }
  result.translation = x.head<3>();
  result.rotation_y_rad = x[3];
  result.X_RobotWrist_HumanWrist = alignment(x);
  return result;
}

WorkspaceComparison compare_hand_workspaces(const core::HumanHandParameters& human,
                                            const HumanJointRange& range,
                                            const core::KinematicModel& robot,
                                            const core::HandCorrespondence& hand,
                                            const WorkspaceOptions& options) {
  check_options(options);
  if (range.lower.size() != kNumHumanJoints || range.upper.size() != kNumHumanJoints) {
    throw InputError("HumanJointRange", "expected 20 lower and 20 upper joint values");
  }
  if (!range.lower.allFinite() || !range.upper.allFinite() ||
      (range.lower.array() > range.upper.array()).any()) {
    throw InputError("HumanJointRange", "expected finite values with lower <= upper");
  }
  const std::string side = core::to_string(human.side);
  const std::string where = "HandCorrespondence '" + hand.robot_hand + "'";
  if (side != hand.human_hand) {
    throw InputError(where, "is for the human " + hand.human_hand + " hand, not the " + side);
  }
  const core::KinematicModel human_model = core::build_human_hand(human);
  const std::string& prefix = human.name_prefix;
  const auto& joint_names = core::human_hand_joint_names();

  // Robot side: the wrist and the fixed configuration.
  const auto wrist_it = hand.frames.find("wrist");
  const std::string robot_wrist_name =
      wrist_it != hand.frames.end() ? wrist_it->second : hand.robot_wrist;
  if (robot_wrist_name.empty()) throw InputError(where, "no robot frame for 'wrist'");
  const int robot_wrist = robot.frame_index(robot_wrist_name);
  const std::set<std::string> finger_dofs(hand.finger_dofs.begin(), hand.finger_dofs.end());
  core::KinematicData robot_data(robot);
  const Eigen::VectorXd robot_q0 = robot.neutral_configuration();

  core::KinematicData human_data(human_model);
  const Eigen::VectorXd human_q0 = (range.lower + range.upper) / 2;  // dof order == name order
  const int human_wrist = human_model.frame_index(prefix + "wrist");

  std::vector<FingerPointSets> sets;
  std::vector<std::string> unmapped;
  std::uint64_t stream = 0;
  for (const std::string& finger : core::human_finger_names()) {
    ++stream;
    if (!hand.finger_mapped(finger)) {
      unmapped.push_back(finger);
      continue;
    }
    FingerPointSets s;
    s.finger = finger;

    // Human: the finger's joint box (other joints at mid-range; the tip does not depend on them).
    std::vector<int> dofs;
    Eigen::VectorXd lo, hi;
    for (int j = 0; j < kNumHumanJoints; ++j) {
      if (joint_names[j].rfind(finger + "_", 0) == 0) dofs.push_back(j);
    }
    lo.resize(static_cast<int>(dofs.size()));
    hi.resize(lo.size());
    std::vector<int> model_dofs;
    for (std::size_t k = 0; k < dofs.size(); ++k) {
      lo[k] = range.lower[dofs[k]];
      hi[k] = range.upper[dofs[k]];
      model_dofs.push_back(human_model.dof_index(prefix + joint_names[dofs[k]]));
    }
    const int human_tip = human_model.frame_index(prefix + finger + "_tip");
    Eigen::VectorXd q = human_q0;
    for (const Eigen::VectorXd& u :
         halton_box(lo, hi, options.samples_per_finger, options.seed, 2 * stream)) {
      for (std::size_t k = 0; k < dofs.size(); ++k) q[model_dofs[k]] = u[k];
      core::forward_kinematics(human_model, human_data, q);
      s.human.push_back((core::frame_pose(human_model, human_data, human_wrist).inverse() *
                         core::frame_pose(human_model, human_data, human_tip))
                            .translation());
    }

    // Robot: the finger's dofs that move its tip frame.
    const auto tip_it = hand.frames.find(finger + "_tip");
    if (tip_it == hand.frames.end()) {
      throw InputError(where, "no robot frame for '" + finger + "_tip'");
    }
    const int robot_tip = robot.frame_index(tip_it->second);
    std::vector<int> rdofs;
    for (int joint : robot.support_joints(robot.frames()[robot_tip].link)) {
      const core::Joint& J = robot.joints()[joint];
      if (J.dof >= 0 && finger_dofs.count(J.name)) rdofs.push_back(J.dof);
    }
    if (rdofs.empty() || static_cast<int>(rdofs.size()) > kMaxHaltonDims) {
      throw InputError(where,
                       "frame '" + tip_it->second + "': no (or too many) finger_dofs move it");
    }
    Eigen::VectorXd rlo(static_cast<int>(rdofs.size())), rhi(rlo.size());
    for (std::size_t k = 0; k < rdofs.size(); ++k) {
      const bool cont = robot.dof_is_continuous(rdofs[k]);
      rlo[k] = cont ? -M_PI : robot.lower_limits()[rdofs[k]];
      rhi[k] = cont ? M_PI : robot.upper_limits()[rdofs[k]];
    }
    std::vector<Eigen::VectorXd> samples =
        halton_box(rlo, rhi, options.robot_samples_per_finger, options.seed, 2 * stream + 1);
    for (auto& b : box_boundary_lattice(rlo, rhi, options.boundary_lattice)) {
      samples.push_back(std::move(b));
    }
    Eigen::VectorXd rq = robot_q0;
    for (const Eigen::VectorXd& u : samples) {
      for (std::size_t k = 0; k < rdofs.size(); ++k) rq[rdofs[k]] = u[k];
      core::forward_kinematics(robot, robot_data, rq);
      s.robot.push_back((core::frame_pose(robot, robot_data, robot_wrist).inverse() *
                         core::frame_pose(robot, robot_data, robot_tip))
                            .translation());
    }
    sets.push_back(std::move(s));
  }
  if (sets.empty()) throw InputError(where, "no mapped finger");

  WorkspaceComparison result = align_point_workspaces(sets, options);
  result.human_hand = side;
  result.robot_hand = hand.robot_hand;
  result.unmapped_fingers = std::move(unmapped);
  return result;
}

core::Json to_json(const WorkspaceComparison& c) {
  auto fingers = [](const std::vector<FingerWorkspaceDistance>& list) {
    core::Json a = core::Json::array();
    for (const auto& f : list) {
      a.push_back({{"finger", f.finger},
                   {"weight", f.weight},
                   {"mean_distance_m", f.mean_distance_m},
                   {"mean_all_m", f.mean_all_m},
                   {"max_distance_m", f.max_distance_m},
                   {"fraction_outside", f.fraction_outside},
                   {"human_points", f.human_points},
                   {"robot_points", f.robot_points}});
    }
    return a;
  };
  return {{"human_hand", c.human_hand},
          {"robot_hand", c.robot_hand},
          {"translation_m", {c.translation.x(), c.translation.y(), c.translation.z()}},
          {"rotation_y_rad", c.rotation_y_rad},
          {"X_RobotWrist_HumanWrist", core::pose_to_json(c.X_RobotWrist_HumanWrist)},
          {"fingers", fingers(c.fingers)},
          {"fingers_before", fingers(c.fingers_before)},
          {"unmapped_fingers", c.unmapped_fingers},
          {"objective_m", c.objective},
          {"before_objective_m", c.before_objective},
          {"minimised", to_string(c.minimised)},
          {"evaluations", c.evaluations},
          {"status", std::string(core::to_string(c.status))}};
}

}  // namespace dexpbd::constraints
