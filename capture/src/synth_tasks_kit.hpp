// Private building blocks of the scripted teacher (synth_tasks.cpp, synth_task_*.cpp):
// smooth time scalings, multi-leg hand paths, distance queries between the human hand model's
// capsules and bodies, 1-D searches that put fingers on surfaces, and a generic TaskScript made
// of segments with dwell phases. See docs/synth_tasks.md.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "dexpbd/capture/devices.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/model.hpp"

namespace dexpbd::capture::synth::internal {

inline constexpr double kPi = 3.14159265358979323846;
inline double deg(double degrees) { return degrees * kPi / 180.0; }

/// Minimum-jerk time scaling 10x^3 - 15x^4 + 6x^5 of x clamped to [0, 1] (zero velocity and
/// acceleration at both ends).
double min_jerk(double x);
/// min_jerk of u mapped from [a, b] to [0, 1]: a sub-motion inside a segment's phase time u.
double window(double u, double a, double b);

double uniform(std::mt19937_64& rng, double lo, double hi);

Eigen::Matrix3d rot_x(double a);
Eigen::Matrix3d rot_y(double a);
Eigen::Matrix3d rot_z(double a);
/// Wrist orientation: fingers (x) along heading `yaw` pitched down by `pitch`, rolled by `roll`
/// about the finger axis (roll 0: palm down).
Eigen::Matrix3d wrist_rotation(double yaw, double pitch, double roll);

inline Eigen::Isometry3d make_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}
/// X translated by d_W (in world).
inline Eigen::Isometry3d shifted(const Eigen::Isometry3d& X, const Eigen::Vector3d& d_W) {
  Eigen::Isometry3d Y = X;
  Y.translation() += d_W;
  return Y;
}
/// Rotation by `angle` about the world axis through p_W along unit axis_W.
inline Eigen::Isometry3d rotation_about(const Eigen::Vector3d& p_W, const Eigen::Vector3d& axis_W,
                                        double angle) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle, axis_W).matrix();
  X.translation() = p_W - X.linear() * p_W;
  return X;
}

/// A hand posture: 20 joint angles given in degrees, in human_hand_joint_names() order:
/// thumb {cmc_rotation, cmc_abduction, mcp, ip}, fingers {mcp_flexion, mcp_abduction, pip, dip}
/// for index, middle, ring, little.
Eigen::VectorXd posture_deg(const std::array<double, 4>& thumb,
                            const std::array<std::array<double, 4>, 4>& fingers);

/// Wrist pose and joint angles of one hand.
struct HandKey {
  Eigen::Isometry3d X_WWrist = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q;
};

/// A path through waypoints; leg i (from waypoint i to i + 1) progresses by
/// window(u, begin_i, end_i) of the phase time u. Overlapping windows blend legs without stopping
/// at via-points.
class HandPath {
 public:
  explicit HandPath(HandKey start);
  HandPath& to(HandKey key, double begin, double end);
  HandKey at(double u) const;
  const HandKey& start() const { return keys_.front(); }
  const HandKey& end() const { return keys_.back(); }

 private:
  std::vector<HandKey> keys_;
  std::vector<std::array<double, 2>> windows_;
};

/// Pose blend: position linear, rotation along the geodesic.
Eigen::Isometry3d blend(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double w);

/// Collision shapes of a body in its frame B (objects: full mesh as BVH; boxes).
struct Body {
  std::string name;
  std::vector<core::CollisionShape> shapes;
};
Body object_body(const std::string& name, const core::ObjectModel& object);
Body box_body(const std::string& name, const Eigen::Vector3d& size);
Body table_body(const core::SceneTable& table);  ///< body frame = X_WT
/// Signed distance between two bodies at X_WA, X_WB (minimum over shape pairs), queried in B.
double body_distance(const Body& a, const Eigen::Isometry3d& X_WA, const Body& b,
                     const Eigen::Isometry3d& X_WB);

/// The human hand model with its link collision shapes.
class HandGeometry {
 public:
  explicit HandGeometry(core::HandSide side);
  const core::KinematicModel& model() const { return *model_; }
  const core::HumanHandParameters& parameters() const { return parameters_; }
  std::string side_name() const;
  /// World pose of a named frame (link or frame).
  Eigen::Isometry3d frame_pose(const HandKey& key, const std::string& frame) const;
  /// World poses of all links.
  std::vector<Eigen::Isometry3d> link_poses(const HandKey& key) const;
  /// Names of the links that carry collision geometry.
  const std::vector<std::string>& collision_link_names() const { return link_names_; }
  /// Signed distance between the named links' shapes and a body at X_WB (min over links).
  double distance(const HandKey& key, const std::vector<std::string>& links, const Body& body,
                  const Eigen::Isometry3d& X_WB) const;
  /// Min distance over all links except `exclude`.
  double distance_except(const HandKey& key, const std::vector<std::string>& exclude,
                         const Body& body, const Eigen::Isometry3d& X_WB) const;

 private:
  core::HumanHandParameters parameters_;
  std::shared_ptr<const core::KinematicModel> model_;
  std::vector<std::string> link_names_;
  std::vector<int> link_index_;                            // per entry of link_names_
  std::vector<std::vector<core::CollisionShape>> shapes_;  // per entry of link_names_
};

/// Moves the wrist along unit direction dir_W (towards the body) until the named links are at
/// distance `target` from the body. Returns the new key.
HandKey place_along(const HandGeometry& hand, HandKey key, const Eigen::Vector3d& dir_W,
                    const std::vector<std::string>& links, const Body& body,
                    const Eigen::Isometry3d& X_WB, double target);

/// Closes `dofs` linearly from key.q towards q_closed until the named links reach distance
/// `target` from the body (bisection on the closure fraction). Returns the closed key.
HandKey close_onto(const HandGeometry& hand, HandKey key, const Eigen::VectorXd& q_closed,
                   const std::vector<int>& dofs, const std::vector<std::string>& links,
                   const Body& body, const Eigen::Isometry3d& X_WB, double target);

/// A finger for pinch_onto: the dofs that close it and the links that should touch.
struct Finger {
  std::vector<int> dofs;
  std::vector<std::string> links;
};
/// Orientation of a hand whose tip-to-tip axis a_H (wrist frame, unit) maps to n_W and whose
/// finger direction (wrist x, made orthogonal to a_H) maps to the unit f_W (orthogonal to n_W).
Eigen::Matrix3d align_pinch(const Eigen::Vector3d& a_H, const Eigen::Vector3d& n_W,
                            const Eigen::Vector3d& f_W);
/// Wrap grasp: the palm is placed at `target` from the body along dir_W (already aimed), then
/// each finger and the thumb close onto the body. Returns the key; `touching` gets the links
/// closer than 1.5 mm.
HandKey wrap_onto(const HandGeometry& hand, HandKey key, const Eigen::Vector3d& dir_W,
                  const Body& body, const Eigen::Isometry3d& X_WB, double target,
                  std::vector<std::string>& touching);

/// Two-finger pinch across a body: `upper` closes along -n_W onto the body, `lower` along
/// +n_W. Both are closed from key.q towards q_closed; when one cannot reach, the wrist shifts
/// along n_W and both close again (a few rounds).
HandKey pinch_onto(const HandGeometry& hand, HandKey key, const Eigen::VectorXd& q_closed,
                   const Finger& upper, const Finger& lower, const Eigen::Vector3d& n_W,
                   const Body& body, const Eigen::Isometry3d& X_WB, double target);

/// Places a pinch so that the tips of `upper` and `lower` (frames <finger>_tip named by
/// upper_tip / lower_tip) close on the body around the point c_W along n_W with the fingers
/// pointing along f_W: orient, pinch_onto, re-orient from the closed posture, a few rounds.
HandKey place_pinch(const HandGeometry& hand, const Eigen::VectorXd& q_open,
                    const Eigen::VectorXd& q_closed, const Finger& upper,
                    const std::string& upper_tip, const Finger& lower, const std::string& lower_tip,
                    const Eigen::Vector3d& c_W, const Eigen::Vector3d& n_W,
                    const Eigen::Vector3d& f_W, const Body& body, const Eigen::Isometry3d& X_WB,
                    double target);

/// A pinch from above (hand pronated, palm down): the wrist is oriented with the fingers along
/// the horizontal unit `heading_W` pitched down by `pitch`. With `level_axis`, the hand is then
/// turned so that the tip-to-tip axis (upper tip minus lower tip, at the reference posture) is
/// horizontal and along heading_W (`upper` on the far side); without, the orientation is kept
/// and the pinch closes along the hand's own tip-to-tip axis. The tips' midpoint goes to c_W and
/// pinch_onto closes both fingers along that axis. Re-oriented from the closed posture.
HandKey place_top_pinch(const HandGeometry& hand, const Eigen::VectorXd& q_open,
                        const Eigen::VectorXd& q_closed, const Finger& upper,
                        const std::string& upper_tip, const Finger& lower,
                        const std::string& lower_tip, const Eigen::Vector3d& c_W,
                        const Eigen::Vector3d& heading_W, double pitch, bool level_axis,
                        const Body& body, const Eigen::Isometry3d& X_WB, double target);

/// The ten tactile channels (hand links) of every hand: thumb_distal, index_distal,
/// middle_distal, ring_distal, little_distal, thumb_proximal, index_proximal, middle_proximal,
/// index_middle, palm.
const std::vector<std::string>& force_channel_links();
/// A force vector with `newtons` on the channels of the given links, 0 elsewhere.
Eigen::VectorXd forces_on(const std::vector<std::string>& links,
                          const std::vector<double>& newtons);
Eigen::VectorXd no_forces();

/// One scripted segment: motion during [motion_begin, motion_end] at phase time
/// u = (t - motion_begin) / (motion_end - motion_begin) clamped to [0, 1]; still outside. Every
/// sub-motion is a window(u, a, b) of its own (minimum jerk in time); a sub-motion that is
/// active at u = 0 or u = 1 should start or end there (a = 0, b = 1) over a short enough window
/// that the motion is perceptible right next to the rests (docs/synth_tasks.md, timeline).
struct Phase {
  TrueSegment segment;
  double motion_begin = 0.0, motion_end = 0.0;
  /// Fills q, X_WWrist and X_WO of the state at phase time u.
  std::function<void(double u, TrueState&)> motion;
  /// Per hand: forces at u = 0 and u = 1, blended with window(u, a, b).
  std::vector<Eigen::VectorXd> force_begin, force_end;
  std::vector<std::array<double, 2>> force_window;
};

/// A TaskScript assembled from phases (segments separated by dwells where everything rests).
class PhasedScript final : public TaskScript {
 public:
  PhasedScript(std::string task, std::vector<TrueHandInfo> hands,
               std::vector<TrueObjectInfo> objects, core::SceneTable table,
               std::vector<core::SceneObstacle> obstacles);

  /// Appends a segment whose motion lasts `motion_s`, preceded by the dwell `dwell_before_s`
  /// (its first half belongs to the previous segment).
  void add_phase(Phase phase, double dwell_before_s, double motion_s);
  /// Closes the timeline with a final rest of `tail_s`.
  void finish(double tail_s, core::Json parameters);

  std::string task() const override { return task_; }
  double duration() const override { return duration_; }
  TrueState state(double t) const override;
  const std::vector<TrueHandInfo>& hands() const override { return hands_; }
  const std::vector<TrueObjectInfo>& objects() const override { return objects_; }
  const core::SceneTable& table() const override { return table_; }
  const std::vector<core::SceneObstacle>& obstacles() const override { return obstacles_; }
  const std::vector<TrueSegment>& segments() const override { return segments_; }
  core::Json parameters() const override { return parameters_; }

 private:
  std::string task_;
  std::vector<TrueHandInfo> hands_;
  std::vector<TrueObjectInfo> objects_;
  core::SceneTable table_;
  std::vector<core::SceneObstacle> obstacles_;
  std::vector<Phase> phases_;
  std::vector<TrueSegment> segments_;
  core::Json parameters_;
  double duration_ = 0.0;
  double clock_ = 0.0;
};

/// The table used by every task: top surface centred at (0.9, 0, 0.73), 1.2 x 1.6 x 0.04 m
/// (the pose of datasets/scenes/spoon_lift.json).
core::SceneTable task_table();
TrueHandInfo hand_info(core::HandSide side);

std::unique_ptr<TaskScript> make_spoon_lift(int index, std::mt19937_64& rng,
                                            core::ObjectLibrary& objects);
std::unique_ptr<TaskScript> make_bottle_open(int index, std::mt19937_64& rng,
                                             core::ObjectLibrary& objects);
std::unique_ptr<TaskScript> make_bottle_fridge(int index, std::mt19937_64& rng,
                                               core::ObjectLibrary& objects);

}  // namespace dexpbd::capture::synth::internal
