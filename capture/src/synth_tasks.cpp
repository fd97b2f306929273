// The scripted human teacher: task registry and the shared building blocks of the task scripts
// (synth_tasks_kit.hpp). The tasks themselves are in synth_task_*.cpp; docs/synth_tasks.md.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"
#include "synth_tasks_kit.hpp"

namespace dexpbd::capture::synth {

const std::vector<std::string>& task_names() {
  static const std::vector<std::string> names = {"spoon-lift", "bottle-open", "bottle-fridge"};
  return names;
}

std::unique_ptr<TaskScript> make_task_script(const std::string& task, int index,
                                             std::mt19937_64& rng, core::ObjectLibrary& objects) {
  if (index < 0) {
    throw InputError("task script '" + task + "'",
                     "demonstration index must be >= 0, got " + std::to_string(index));
  }
  if (task == "spoon-lift") return internal::make_spoon_lift(index, rng, objects);
  if (task == "bottle-open") return internal::make_bottle_open(index, rng, objects);
  if (task == "bottle-fridge") return internal::make_bottle_fridge(index, rng, objects);
  std::ostringstream known;
  for (std::size_t i = 0; i < task_names().size(); ++i) {
    known << (i ? ", " : "") << task_names()[i];
  }
  throw InputError("task script", "unknown task '" + task + "' (known: " + known.str() + ")");
}

namespace internal {

double min_jerk(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
}

double window(double u, double a, double b) { return min_jerk((u - a) / (b - a)); }

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).matrix(); }
Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).matrix(); }
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).matrix(); }

Eigen::Matrix3d wrist_rotation(double yaw, double pitch, double roll) {
  return rot_z(yaw) * rot_y(pitch) * rot_x(roll);
}

Eigen::VectorXd posture_deg(const std::array<double, 4>& thumb,
                            const std::array<std::array<double, 4>, 4>& fingers) {
  Eigen::VectorXd q(20);
  for (int i = 0; i < 4; ++i) q[i] = deg(thumb[i]);
  for (int f = 0; f < 4; ++f) {
    for (int i = 0; i < 4; ++i) q[4 + 4 * f + i] = deg(fingers[f][i]);
  }
  return q;
}

Eigen::Isometry3d blend(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double w) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = a.translation() + w * (b.translation() - a.translation());
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  X.linear() = qa.slerp(w, qb).normalized().toRotationMatrix();
  return X;
}

HandPath::HandPath(HandKey start) { keys_.push_back(std::move(start)); }

HandPath& HandPath::to(HandKey key, double begin, double end) {
  DEXPBD_DEMAND(end > begin, "hand path window must be increasing");
  keys_.push_back(std::move(key));
  windows_.push_back({begin, end});
  return *this;
}

HandKey HandPath::at(double u) const {
  HandKey out = keys_.front();
  Eigen::Quaterniond R(out.X_WWrist.linear());
  for (std::size_t i = 0; i < windows_.size(); ++i) {
    const double w = window(u, windows_[i][0], windows_[i][1]);
    if (w <= 0.0) continue;
    const HandKey& a = keys_[i];
    const HandKey& b = keys_[i + 1];
    out.X_WWrist.translation() += w * (b.X_WWrist.translation() - a.X_WWrist.translation());
    out.q += w * (b.q - a.q);
    const Eigen::AngleAxisd leg(Eigen::Quaterniond(a.X_WWrist.linear()).inverse() *
                                Eigen::Quaterniond(b.X_WWrist.linear()));
    R = R * Eigen::Quaterniond(Eigen::AngleAxisd(w * leg.angle(), leg.axis()));
  }
  out.X_WWrist.linear() = R.normalized().toRotationMatrix();
  return out;
}

Body object_body(const std::string& name, const core::ObjectModel& object) {
  const core::WorldBody body = core::make_object_body(name, object, Eigen::Isometry3d::Identity());
  return Body{name, body.distance.empty() ? body.collision : body.distance};
}

Body box_body(const std::string& name, const Eigen::Vector3d& size) {
  const core::WorldBody body = core::make_box_body(name, size, Eigen::Isometry3d::Identity());
  return Body{name, body.collision};
}

Body table_body(const core::SceneTable& table) {
  core::SceneTable at_origin = table;
  at_origin.X_WT = Eigen::Isometry3d::Identity();
  const core::WorldBody body = core::make_table_body(at_origin, "table");
  return Body{"table", body.collision};
}

double body_distance(const Body& a, const Eigen::Isometry3d& X_WA, const Body& b,
                     const Eigen::Isometry3d& X_WB) {
  const Eigen::Isometry3d X_BA = X_WB.inverse() * X_WA;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& sa : a.shapes) {
    for (const auto& sb : b.shapes) {
      best = std::min(best,
                      core::shape_distance(sa, X_BA, sb, Eigen::Isometry3d::Identity()).distance);
    }
  }
  return best;
}

HandGeometry::HandGeometry(core::HandSide side) {
  parameters_.side = side;
  model_ = std::make_shared<const core::KinematicModel>(core::build_human_hand(parameters_));
  for (int l = 0; l < model_->num_links(); ++l) {
    const core::Link& link = model_->links()[l];
    if (link.collision.empty()) continue;
    link_names_.push_back(link.name);
    link_index_.push_back(l);
    std::vector<core::CollisionShape> shapes;
    for (const auto& placed : link.collision) shapes.push_back(core::make_collision_shape(placed));
    shapes_.push_back(std::move(shapes));
  }
}

std::string HandGeometry::side_name() const { return core::to_string(parameters_.side); }

Eigen::Isometry3d HandGeometry::frame_pose(const HandKey& key, const std::string& frame) const {
  core::KinematicData data(*model_);
  data.X_WRoot = key.X_WWrist;
  core::forward_kinematics(*model_, data, key.q);
  return core::frame_pose(*model_, data, model_->frame_index(frame));
}

std::vector<Eigen::Isometry3d> HandGeometry::link_poses(const HandKey& key) const {
  core::KinematicData data(*model_);
  data.X_WRoot = key.X_WWrist;
  core::forward_kinematics(*model_, data, key.q);
  return data.X_WL;
}

double HandGeometry::distance(const HandKey& key, const std::vector<std::string>& links,
                              const Body& body, const Eigen::Isometry3d& X_WB) const {
  const std::vector<Eigen::Isometry3d> X_WL = link_poses(key);
  const Eigen::Isometry3d X_BW = X_WB.inverse();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < link_names_.size(); ++i) {
    if (std::find(links.begin(), links.end(), link_names_[i]) == links.end()) continue;
    const Eigen::Isometry3d X_BL = X_BW * X_WL[link_index_[i]];
    for (const auto& sa : shapes_[i]) {
      for (const auto& sb : body.shapes) {
        best = std::min(best,
                        core::shape_distance(sa, X_BL, sb, Eigen::Isometry3d::Identity()).distance);
      }
    }
  }
  return best;
}

double HandGeometry::distance_except(const HandKey& key, const std::vector<std::string>& exclude,
                                     const Body& body, const Eigen::Isometry3d& X_WB) const {
  std::vector<std::string> links;
  for (const auto& name : link_names_) {
    if (std::find(exclude.begin(), exclude.end(), name) == exclude.end()) links.push_back(name);
  }
  return distance(key, links, body, X_WB);
}

HandKey place_along(const HandGeometry& hand, HandKey key, const Eigen::Vector3d& dir_W,
                    const std::vector<std::string>& links, const Body& body,
                    const Eigen::Isometry3d& X_WB, double target) {
  // Bisection on the offset along dir_W: distance decreases as the hand moves towards the body.
  const Eigen::Vector3d p0 = key.X_WWrist.translation();
  auto at = [&](double delta) {
    HandKey k = key;
    k.X_WWrist.translation() = p0 + delta * dir_W;
    return k;
  };
  // Sweep in 2 mm steps from 5 cm behind the start (the first step closer than target brackets
  // the first touch; a plain bisection could pass through a thin body), then bisect.
  const double step = 0.002;
  double lo = -0.05;
  if (hand.distance(at(lo), links, body, X_WB) <= target) return at(lo);
  double hi = lo;
  bool found = false;
  while (hi < 0.2) {
    hi += step;
    if (hand.distance(at(hi), links, body, X_WB) <= target) {
      found = true;
      break;
    }
    lo = hi;
  }
  DEXPBD_DEMAND(found, "place_along: the hand never reaches the body");
  for (int it = 0; it < 30; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (hand.distance(at(mid), links, body, X_WB) > target) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return at(lo);
}

HandKey close_onto(const HandGeometry& hand, HandKey key, const Eigen::VectorXd& q_closed,
                   const std::vector<int>& dofs, const std::vector<std::string>& links,
                   const Body& body, const Eigen::Isometry3d& X_WB, double target) {
  const Eigen::VectorXd q_open = key.q;
  auto at = [&](double lambda) {
    HandKey k = key;
    for (int d : dofs) k.q[d] = q_open[d] + lambda * (q_closed[d] - q_open[d]);
    return k;
  };
  // Sweep the closure in steps of 2 % (a finger could pass through a thin body), then bisect.
  double lo = 0.0;
  if (hand.distance(at(lo), links, body, X_WB) <= target) return at(lo);
  double hi = lo;
  bool found = false;
  while (hi < 1.0) {
    hi = std::min(1.0, hi + 0.02);
    if (hand.distance(at(hi), links, body, X_WB) <= target) {
      found = true;
      break;
    }
    lo = hi;
  }
  if (!found) return at(1.0);
  for (int it = 0; it < 30; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (hand.distance(at(mid), links, body, X_WB) > target) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return at(lo);
}

HandKey pinch_onto(const HandGeometry& hand, HandKey key, const Eigen::VectorXd& q_closed,
                   const Finger& upper, const Finger& lower, const Eigen::Vector3d& n_W,
                   const Body& body, const Eigen::Isometry3d& X_WB, double target) {
  HandKey closed = key;
  for (int it = 0; it < 8; ++it) {
    closed = close_onto(hand, key, q_closed, upper.dofs, upper.links, body, X_WB, target);
    closed = close_onto(hand, closed, q_closed, lower.dofs, lower.links, body, X_WB, target);
    const double d_up = hand.distance(closed, upper.links, body, X_WB);
    const double d_low = hand.distance(closed, lower.links, body, X_WB);
    const double tolerance = 0.0003;
    if (d_up < target + tolerance && d_low < target + tolerance) break;
    // A finger that cannot reach: move the wrist towards its side by the remaining gap.
    const double shift = (d_low > target + tolerance ? (d_low - target) : 0.0) -
                         (d_up > target + tolerance ? (d_up - target) : 0.0);
    key.X_WWrist.translation() += std::clamp(shift, -0.01, 0.01) * n_W;
  }
  return closed;
}

Eigen::Matrix3d align_pinch(const Eigen::Vector3d& a_H, const Eigen::Vector3d& n_W,
                            const Eigen::Vector3d& f_W) {
  const Eigen::Vector3d x_H = (Eigen::Vector3d::UnitX() - a_H.x() * a_H).normalized();
  Eigen::Matrix3d B_H, B_W;
  B_H << a_H, x_H, a_H.cross(x_H);
  B_W << n_W, f_W, n_W.cross(f_W);
  return B_W * B_H.transpose();
}

HandKey wrap_onto(const HandGeometry& hand, HandKey key, const Eigen::Vector3d& dir_W,
                  const Body& body, const Eigen::Isometry3d& X_WB, double target,
                  std::vector<std::string>& touching) {
  // The first link to touch stops the approach (usually the palm; a thumb or finger otherwise).
  key = place_along(hand, key, dir_W, hand.collision_link_names(), body, X_WB, target);
  const Eigen::VectorXd q_closed =
      posture_deg({80, -10, 50, 70},
                  {{{85, 0, 100, 80}, {85, 0, 100, 80}, {85, 0, 100, 80}, {85, 0, 100, 80}}});
  const std::array<std::string, 4> fingers = {"index", "middle", "ring", "little"};
  for (int f = 0; f < 4; ++f) {
    key = close_onto(hand, key, q_closed, {4 + 4 * f, 6 + 4 * f, 7 + 4 * f},
                     {fingers[f] + "_proximal", fingers[f] + "_middle", fingers[f] + "_distal"},
                     body, X_WB, target);
  }
  key = close_onto(hand, key, q_closed, {0, 2, 3},
                   {"thumb_metacarpal", "thumb_proximal", "thumb_distal"}, body, X_WB, target);
  touching.clear();
  for (const auto& link : hand.collision_link_names()) {
    if (hand.distance(key, {link}, body, X_WB) < 0.0015) touching.push_back(link);
  }
  return key;
}

HandKey place_pinch(const HandGeometry& hand, const Eigen::VectorXd& q_open,
                    const Eigen::VectorXd& q_closed, const Finger& upper,
                    const std::string& upper_tip, const Finger& lower, const std::string& lower_tip,
                    const Eigen::Vector3d& c_W, const Eigen::Vector3d& n_W,
                    const Eigen::Vector3d& f_W, const Body& body, const Eigen::Isometry3d& X_WB,
                    double target) {
  Eigen::VectorXd q_ref = 0.5 * (q_open + q_closed);
  HandKey closed;
  for (int round = 0; round < 4; ++round) {
    const HandKey ref{Eigen::Isometry3d::Identity(), q_ref};
    const Eigen::Vector3d p_U = hand.frame_pose(ref, upper_tip).translation();
    const Eigen::Vector3d p_L = hand.frame_pose(ref, lower_tip).translation();
    const Eigen::Vector3d a_H = (p_U - p_L).normalized();
    const Eigen::Vector3d m_H = 0.5 * (p_U + p_L);
    const Eigen::Matrix3d R = align_pinch(a_H, n_W, f_W);
    const HandKey start{make_pose(R, c_W - R * m_H), q_open};
    closed = pinch_onto(hand, start, q_closed, upper, lower, n_W, body, X_WB, target);
    q_ref = closed.q;
  }
  return closed;
}

HandKey place_top_pinch(const HandGeometry& hand, const Eigen::VectorXd& q_open,
                        const Eigen::VectorXd& q_closed, const Finger& upper,
                        const std::string& upper_tip, const Finger& lower,
                        const std::string& lower_tip, const Eigen::Vector3d& c_W,
                        const Eigen::Vector3d& heading_W, double pitch, bool level_axis,
                        const Body& body, const Eigen::Isometry3d& X_WB, double target) {
  const Eigen::Vector3d z_W = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d h_W = (heading_W - heading_W.dot(z_W) * z_W).normalized();
  const Eigen::Matrix3d R0 = wrist_rotation(std::atan2(h_W.y(), h_W.x()), pitch, 0.0);
  Eigen::VectorXd q_ref = 0.5 * (q_open + q_closed);
  HandKey closed;
  for (int round = 0; round < 3; ++round) {
    const HandKey ref{Eigen::Isometry3d::Identity(), q_ref};
    const Eigen::Vector3d p_U = hand.frame_pose(ref, upper_tip).translation();
    const Eigen::Vector3d p_L = hand.frame_pose(ref, lower_tip).translation();
    const Eigen::Vector3d m_H = 0.5 * (p_U + p_L);
    // Level the tip-to-tip axis, then turn it about the vertical onto the heading.
    const Eigen::Vector3d a_W = R0 * (p_U - p_L).normalized();
    if (!level_axis) {
      const HandKey start{make_pose(R0, c_W - R0 * m_H), q_open};
      closed = pinch_onto(hand, start, q_closed, upper, lower, a_W, body, X_WB, target);
      q_ref = closed.q;
      continue;
    }
    Eigen::Vector3d a_flat = a_W - a_W.dot(z_W) * z_W;
    DEXPBD_DEMAND(a_flat.norm() > 0.2, "place_top_pinch: the tip-to-tip axis is near vertical");
    a_flat.normalize();
    const Eigen::Matrix3d R_level = Eigen::Quaterniond::FromTwoVectors(a_W, a_flat).matrix();
    const double turn = std::atan2(a_flat.cross(h_W).dot(z_W), a_flat.dot(h_W));
    const Eigen::Matrix3d R = rot_z(turn) * R_level * R0;
    const HandKey start{make_pose(R, c_W - R * m_H), q_open};
    closed = pinch_onto(hand, start, q_closed, upper, lower, h_W, body, X_WB, target);
    q_ref = closed.q;
  }
  return closed;
}

const std::vector<std::string>& force_channel_links() {
  static const std::vector<std::string> links = {
      "thumb_distal",   "index_distal",   "middle_distal",   "ring_distal",  "little_distal",
      "thumb_proximal", "index_proximal", "middle_proximal", "index_middle", "palm"};
  return links;
}

Eigen::VectorXd no_forces() { return Eigen::VectorXd::Zero(kTactileChannels); }

Eigen::VectorXd forces_on(const std::vector<std::string>& links,
                          const std::vector<double>& newtons) {
  DEXPBD_DEMAND(links.size() == newtons.size(), "one force per link");
  Eigen::VectorXd f = no_forces();
  const auto& channels = force_channel_links();
  for (std::size_t i = 0; i < links.size(); ++i) {
    const auto it = std::find(channels.begin(), channels.end(), links[i]);
    DEXPBD_DEMAND(it != channels.end(), "no tactile channel on link " << links[i]);
    f[it - channels.begin()] = newtons[i];
  }
  return f;
}

PhasedScript::PhasedScript(std::string task, std::vector<TrueHandInfo> hands,
                           std::vector<TrueObjectInfo> objects, core::SceneTable table,
                           std::vector<core::SceneObstacle> obstacles)
    : task_(std::move(task)),
      hands_(std::move(hands)),
      objects_(std::move(objects)),
      table_(std::move(table)),
      obstacles_(std::move(obstacles)) {}

void PhasedScript::add_phase(Phase phase, double dwell_before_s, double motion_s) {
  DEXPBD_DEMAND(motion_s > 0.0 && dwell_before_s >= 0.0, "phase durations must be positive");
  DEXPBD_DEMAND(phase.force_begin.size() == hands_.size() &&
                    phase.force_end.size() == hands_.size() &&
                    phase.force_window.size() == hands_.size(),
                "one force profile per hand");
  if (phases_.empty()) {
    phase.segment.begin_s = 0.0;
  } else {
    phase.segment.begin_s = clock_ + 0.5 * dwell_before_s;
    phases_.back().segment.end_s = phase.segment.begin_s;
  }
  phase.motion_begin = clock_ + dwell_before_s;
  phase.motion_end = phase.motion_begin + motion_s;
  clock_ = phase.motion_end;
  phases_.push_back(std::move(phase));
}

void PhasedScript::finish(double tail_s, core::Json parameters) {
  DEXPBD_DEMAND(!phases_.empty(), "a script needs at least one phase");
  duration_ = clock_ + tail_s;
  phases_.back().segment.end_s = duration_;
  segments_.clear();
  for (const auto& p : phases_) segments_.push_back(p.segment);
  parameters_ = std::move(parameters);
}

TrueState PhasedScript::state(double t) const {
  t = std::clamp(t, 0.0, duration_);
  std::size_t k = 0;
  while (k + 1 < phases_.size() && t >= phases_[k].segment.end_s) ++k;
  const Phase& p = phases_[k];
  // Phase time u (linear in t, clamped): every sub-motion has its own minimum-jerk window in u,
  // so a sub-motion that ends with the phase is perceptible right up to the following rest.
  const double u = std::clamp((t - p.motion_begin) / (p.motion_end - p.motion_begin), 0.0, 1.0);
  TrueState st;
  st.q.resize(hands_.size());
  st.X_WWrist.resize(hands_.size());
  st.X_WO.resize(objects_.size());
  p.motion(u, st);
  st.forces.resize(hands_.size());
  for (std::size_t h = 0; h < hands_.size(); ++h) {
    const double w = window(u, p.force_window[h][0], p.force_window[h][1]);
    st.forces[h] = (p.force_begin[h] + w * (p.force_end[h] - p.force_begin[h])).cwiseMax(0.0);
  }
  return st;
}

core::SceneTable task_table() {
  core::SceneTable table;
  table.X_WT = Eigen::Isometry3d::Identity();
  table.X_WT.translation() = Eigen::Vector3d(0.9, 0.0, 0.73);
  table.size = Eigen::Vector3d(1.2, 1.6, 0.04);
  return table;
}

TrueHandInfo hand_info(core::HandSide side) {
  TrueHandInfo info;
  info.hand.side = side;
  info.force_channels = force_channel_links();
  return info;
}

}  // namespace internal
}  // namespace dexpbd::capture::synth
