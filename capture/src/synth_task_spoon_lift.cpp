// Task "spoon-lift": the spoon lies upside down (concave side down) on the back of its bowl and
// its handle; the right index fingertip presses the front of the bowl, beyond the bowl's support,
// so that the spoon see-saws about that support and the handle tips up; the left thumb and index
// pinch the raised handle and lift the spoon while the right hand releases. docs/synth_tasks.md.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "dexpbd/core/object.hpp"
#include "synth_tasks_kit.hpp"

namespace dexpbd::capture::synth::internal {
namespace {

constexpr double kTouch = 0.0005;     // target gap of a touching link [m]
constexpr double kPinchBack = 0.007;  // pinch from the handle frame towards the handle end [m]
constexpr double kPinchPitch = 20.0 * kPi / 180.0;  // left hand pitched wrist-up [rad]

// Spoon pivoting about a fixed support point p_WP with horizontal axis e_W.
struct Pivot {
  Eigen::Isometry3d X_WO0 = Eigen::Isometry3d::Identity();
  Eigen::Vector3d p_WP = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_W = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d at(double theta) const {
    Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
    R.linear() = Eigen::AngleAxisd(theta, e_W).matrix();
    R.translation() = p_WP - R.linear() * p_WP;
    return R * X_WO0;
  }
};

// The points the spoon rests on: the vertices of its convex collision pieces, the geometry the
// robot's physics (simulation/, Bullet) rests it on, so that a demonstrated rest is also a rest
// there (on the full mesh the upside-down spoon rests rolled by about 3 degrees more); the mesh's
// vertices when the object has no pieces.
std::vector<Eigen::Vector3d> support_vertices(const core::ObjectModel& object) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& piece : object.convex_pieces)
    out.insert(out.end(), piece->vertices.begin(), piece->vertices.end());
  if (out.empty()) out = object.mesh->vertices;
  return out;
}

double min_height(const std::vector<Eigen::Vector3d>& vertices, const Eigen::Isometry3d& X_WO) {
  double z = std::numeric_limits<double>::infinity();
  for (const auto& v : vertices) z = std::min(z, (X_WO * v).z());
  return z;
}

// Height of the centre of mass over the object's lowest vertex at orientation R_WO.
double com_height(const std::vector<Eigen::Vector3d>& vertices, const Eigen::Vector3d& p_OCom,
                  const Eigen::Matrix3d& R_WO) {
  double z = std::numeric_limits<double>::infinity();
  for (const auto& v : vertices) z = std::min(z, (R_WO * (v - p_OCom)).z());
  return -z;
}

// The resting orientation next to R_WO: R_WO rotated about the horizontal world axes a_W and b_W
// by the angles that locally minimise the height of the centre of mass over the lowest vertex
// (compass search). A local minimum is a stable rest on the table: the centre of mass lies above
// the support polygon.
Eigen::Matrix3d settle(const std::vector<Eigen::Vector3d>& vertices, const Eigen::Vector3d& p_OCom,
                       const Eigen::Matrix3d& R_WO, const Eigen::Vector3d& a_W,
                       const Eigen::Vector3d& b_W) {
  auto at = [&](double alpha, double beta) {
    return Eigen::Matrix3d(Eigen::AngleAxisd(alpha, a_W) * Eigen::AngleAxisd(beta, b_W) * R_WO);
  };
  double alpha = 0.0, beta = 0.0, step = deg(2.0);
  double h = com_height(vertices, p_OCom, R_WO);
  while (step > 1e-7) {
    bool improved = false;
    const std::array<std::array<double, 2>, 4> moves{
        {{step, 0.0}, {-step, 0.0}, {0.0, step}, {0.0, -step}}};
    for (const auto& d : moves) {
      const double trial = com_height(vertices, p_OCom, at(alpha + d[0], beta + d[1]));
      if (trial < h - 1e-12) {
        h = trial;
        alpha += d[0];
        beta += d[1];
        improved = true;
        break;
      }
    }
    if (!improved) step *= 0.5;
  }
  return at(alpha, beta);
}

}  // namespace

std::unique_ptr<TaskScript> make_spoon_lift(int index, std::mt19937_64& rng,
                                            core::ObjectLibrary& objects) {
  const auto spoon = objects.get("031_spoon");
  const core::SceneTable table = task_table();
  const double z_top = table.X_WT.translation().z();
  const HandGeometry right(core::HandSide::kRight), left(core::HandSide::kLeft);
  const Body spoon_body = object_body("spoon", *spoon);
  const std::vector<Eigen::Vector3d> support = support_vertices(*spoon);

  // ---- draws (all variation of the demonstration)
  const double speed = uniform(rng, 0.85, 1.2);
  const double yaw_dev = deg(uniform(rng, -15.0, 15.0));
  const Eigen::Vector2d centre(0.9 + uniform(rng, -0.04, 0.04), uniform(rng, -0.05, 0.05));
  const double tilt = deg(uniform(rng, 10.0, 13.0));
  const double press_along = uniform(rng, 0.020, 0.028);
  const double press_force = uniform(rng, 3.0, 6.0);
  const double pinch_force = uniform(rng, 2.0, 4.0);
  const double lift_height = uniform(rng, 0.10, 0.16);
  const double right_yaw = deg(uniform(rng, -5.0, 15.0));
  const double right_pitch = deg(uniform(rng, 20.0, 30.0));
  const double index_flex = uniform(rng, -5.0, 5.0);
  const double left_roll = deg(uniform(rng, -10.0, 0.0));
  const Eigen::Vector3d right_rest_p(0.62 + uniform(rng, -0.03, 0.03),
                                     -0.26 + uniform(rng, -0.03, 0.03),
                                     0.88 + uniform(rng, -0.02, 0.02));
  const Eigen::Vector3d left_rest_p(0.62 + uniform(rng, -0.03, 0.03),
                                    0.26 + uniform(rng, -0.03, 0.03),
                                    0.88 + uniform(rng, -0.02, 0.02));
  const double via_height = uniform(rng, 0.06, 0.10);
  std::array<double, 5> dwell{};
  for (double& d : dwell) d = uniform(rng, 0.2, 0.4);
  std::array<double, 4> motion{2.6, 2.0, 3.2, 3.0};
  for (double& m : motion) m *= uniform(rng, 0.9, 1.1) / speed;
  // Drawn last: the draws above (and the demonstration's spoon pose) do not depend on it.
  const double press_aside = uniform(rng, 0.004, 0.006);

  // ---- spoon placement: upside down (turned half a revolution about its long axis from the
  // scan's pose, concave side down), settled into its stable rest on the back of the bowl and
  // the handle, tip direction u along -y turned by yaw_dev
  const Eigen::Matrix3d R_OU = spoon->frame("com").X_OF.linear();
  const Eigen::Vector3d u_O = R_OU.col(0);
  const Eigen::Vector3d u_flat = Eigen::Vector3d(u_O.x(), u_O.y(), 0.0).normalized();
  const Eigen::Vector3d e_flat = Eigen::Vector3d::UnitZ().cross(u_flat);
  const Eigen::Matrix3d R_rest =
      settle(support, spoon->p_OCom, Eigen::AngleAxisd(kPi, u_flat).matrix(), e_flat, u_flat);
  const Eigen::Vector3d u_rest = R_rest * u_O;
  const Eigen::Vector3d u_W0 = rot_z(yaw_dev) * Eigen::Vector3d(0.0, -1.0, 0.0);
  const double yaw = std::atan2(u_W0.y(), u_W0.x()) - std::atan2(u_rest.y(), u_rest.x());
  Pivot pivot;
  pivot.X_WO0.linear() = rot_z(yaw) * R_rest;
  const Eigen::Vector3d com_W = pivot.X_WO0.linear() * spoon->p_OCom;
  pivot.X_WO0.translation() =
      Eigen::Vector3d(centre.x() - com_W.x(), centre.y() - com_W.y(), z_top);
  Eigen::Vector3d u_W = pivot.X_WO0.linear() * u_O;
  u_W.z() = 0.0;
  u_W.normalize();
  pivot.e_W = Eigen::Vector3d::UnitZ().cross(u_W);  // positive rotation raises the handle
  // Support point: the lowest vertex when tipped by the full tilt (the front end of the bowl's
  // support; the tip, curled up, stays clear below the geometric limit of about 16.7 degrees).
  const Eigen::Matrix3d R_tilt = Eigen::AngleAxisd(tilt, pivot.e_W).matrix();
  Eigen::Vector3d p_OP = support.front();
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& v : support) {
    const double z = (R_tilt * (pivot.X_WO0 * v)).z();
    if (z < lowest) {
      lowest = z;
      p_OP = v;
    }
  }
  pivot.p_WP = pivot.X_WO0 * p_OP;
  // Height: the spoon's lowest point along the whole pivoting motion touches the table.
  double min_z = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 20; ++i)
    min_z = std::min(min_z, min_height(support, pivot.at(tilt * i / 20.0)));
  const double lift_z = z_top + 0.0002 - min_z;
  pivot.X_WO0.translation().z() += lift_z;
  pivot.p_WP.z() += lift_z;
  const Eigen::Isometry3d X_WO_flat = pivot.at(0.0);

  // ---- right hand: index fingertip on the front of the bowl (beyond the support, towards the
  // tip), 4-6 mm to the side of the spoon's centre line (+y of the com frame): pressed on the
  // centre line the tipped spoon balances on the line from the pivot to the fingertip with its
  // centre of mass above it, and falls to either side; off the line it falls to one (below)
  const Eigen::VectorXd q_press = posture_deg(
      {40, 0, 30, 30},
      {{{25 + index_flex, 0, 25, 10}, {45, 0, 100, 70}, {50, 0, 100, 70}, {55, 0, 100, 70}}});
  const Eigen::Vector3d p_Obowl = spoon->frame("bowl").X_OF.translation();
  Eigen::Vector3d c_W =
      X_WO_flat * (p_Obowl + press_along * R_OU.col(0) + press_aside * R_OU.col(1));
  c_W.z() = z_top + 0.045;
  const Eigen::Matrix3d R_right = wrist_rotation(right_yaw, right_pitch, 0.0);
  HandKey right_contact{Eigen::Isometry3d::Identity(), q_press};
  const Eigen::Vector3d p_WristTip = right.frame_pose(right_contact, "index_tip").translation();
  right_contact.X_WWrist = make_pose(R_right, c_W - R_right * p_WristTip);
  right_contact = place_along(right, right_contact, -Eigen::Vector3d::UnitZ(), {"index_distal"},
                              spoon_body, X_WO_flat, kTouch);
  const Eigen::Isometry3d X_OWrist_right = X_WO_flat.inverse() * right_contact.X_WWrist;

  // Pressed at one point F and resting on one point of the bowl's back (the pivot P), the tipped
  // spoon is free to roll: it rolls, its centre of mass going down, until a third point comes down
  // onto the table (a vertex of the bowl's back next to P), as it does in physics (Bullet,
  // simulation/). The roll axis: the horizontal line through P towards F (the fingertip holds F's
  // height and slides < 1 mm sideways; rolling about the line PF itself, tilted ~30 degrees, also
  // turned the spoon about the vertical by ~0.025 rad, which physics does not). The roll at a
  // tilt: the smallest turn about that axis, the way the centre of mass descends, at which a
  // support vertex more than 1 mm from P and F is as low as P. F: the support vertex nearest to
  // the index fingertip on the flat spoon.
  const Eigen::Vector3d p_OF = [&] {
    const Eigen::Vector3d tip_O =
        X_WO_flat.inverse() * right.frame_pose(right_contact, "index_tip").translation();
    Eigen::Vector3d best = support.front();
    for (const auto& v : support) {
      if ((v - tip_O).norm() < (best - tip_O).norm()) best = v;
    }
    return best;
  }();
  const auto roll_axis = [pivot, p_OF](double theta) {  // by value: the phases keep it
    Eigen::Vector3d a = pivot.at(theta) * p_OF - pivot.p_WP;
    a.z() = 0.0;
    return Eigen::Vector3d(a.normalized());
  };
  const auto roll_at = [&](double theta) {
    const Eigen::Isometry3d X = pivot.at(theta);
    const Eigen::Vector3d a = roll_axis(theta);
    const Eigen::Vector3d F_W = X * p_OF;
    const double dz = a.cross(X * spoon->p_OCom - pivot.p_WP).z();  // d(com height)/d(roll)
    if (std::abs(dz) < 1e-9) return 0.0;
    const double sign = dz > 0.0 ? -1.0 : 1.0;
    const auto gap = [&](double phi) {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(sign * phi, a).matrix();
      double g = std::numeric_limits<double>::infinity();
      for (const auto& v : support) {
        const Eigen::Vector3d p = X * v;
        if ((p - pivot.p_WP).norm() < 0.001 || (p - F_W).norm() < 0.001) continue;
        g = std::min(g, (R * (p - pivot.p_WP)).z());
      }
      return g;
    };
    if (gap(0.0) <= 0.0) return 0.0;
    double lo = 0.0, hi = deg(15.0);
    if (gap(hi) > 0.0) return sign * hi;
    for (int i = 0; i < 40; ++i) (gap(0.5 * (lo + hi)) > 0.0 ? lo : hi) = 0.5 * (lo + hi);
    return sign * lo;
  };
  // The roll grows in proportion to the tilt (the motion stays smooth; the physical roll sets in
  // once the handle has left the table, faster than a demonstrator's press would show it).
  const double roll = roll_at(tilt);
  const auto tipped = [=](double w) {  // w in [0, 1] of the full tilt
    const double f = std::clamp(w, 0.0, 1.0);
    return rotation_about(pivot.p_WP, roll_axis(f * tilt), f * roll) * pivot.at(f * tilt);
  };
  const Eigen::Isometry3d X_WO_tilted = tipped(1.0);
  const Eigen::VectorXd q_relaxed_r = posture_deg(
      {30, 10, 15, 15}, {{{20, 0, 25, 15}, {25, 0, 30, 15}, {30, 0, 30, 15}, {35, 0, 30, 15}}});
  const HandKey right_rest{make_pose(wrist_rotation(right_yaw * 0.5, deg(10.0), 0.0), right_rest_p),
                           q_relaxed_r};
  const HandKey right_pre{shifted(right_contact.X_WWrist, Eigen::Vector3d(0, 0, 0.03)), q_press};
  const HandKey right_via{
      shifted(right_contact.X_WWrist, Eigen::Vector3d(-0.04, 0.0, 0.03 + via_height)), q_press};
  HandPath right_reach(right_rest);
  right_reach.to(right_via, 0.0, 0.55).to(right_pre, 0.42, 0.8).to(right_contact, 0.68, 1.0);

  // ---- left hand: thumb-index pinch on the raised handle (thumb below, index above), kPinchBack
  // from the handle frame towards the handle end, where the handle is highest
  const Eigen::VectorXd q_pinch_open = posture_deg(
      {45, 15, 0, 0}, {{{0, 0, 45, 30}, {50, 0, 90, 60}, {60, 0, 95, 60}, {65, 0, 95, 60}}});
  const Eigen::VectorXd q_pinch_closed = posture_deg(
      {75, 0, 45, 55}, {{{70, 0, 55, 35}, {50, 0, 90, 60}, {60, 0, 95, 60}, {65, 0, 95, 60}}});
  const Eigen::VectorXd q_pinch_mid = 0.5 * (q_pinch_open + q_pinch_closed);
  const HandKey mid_key{Eigen::Isometry3d::Identity(), q_pinch_mid};
  const Eigen::Vector3d p_T = left.frame_pose(mid_key, "thumb_tip").translation();
  const Eigen::Vector3d p_I = left.frame_pose(mid_key, "index_tip").translation();
  const Eigen::Vector3d a_H = (p_I - p_T).normalized();
  const Eigen::Vector3d m_H = 0.5 * (p_I + p_T);
  const Eigen::Vector3d x_H = (Eigen::Vector3d::UnitX() - a_H.x() * a_H).normalized();
  Eigen::Matrix3d B_H;
  B_H << a_H, x_H, a_H.cross(x_H);
  const Eigen::Vector3d n_W = -(X_WO_tilted.linear() * R_OU.col(2));  // up: the spoon is flipped
  Eigen::Vector3d t_W = X_WO_tilted.linear() * R_OU.col(0);
  t_W = (t_W - t_W.dot(n_W) * n_W).normalized();
  const Eigen::Matrix3d R_roll = Eigen::AngleAxisd(left_roll, n_W).matrix();
  const Eigen::Vector3d t_rolled = R_roll * t_W;
  Eigen::Matrix3d B_W;
  B_W << n_W, t_rolled, n_W.cross(t_rolled);
  // Pitched about the lateral axis so that the palm, behind the pinch, rises clear of the table.
  const Eigen::Matrix3d R_left =
      Eigen::AngleAxisd(kPinchPitch, n_W.cross(t_rolled)).matrix() * B_W * B_H.transpose();
  const Eigen::Vector3d g_W =
      X_WO_tilted * (spoon->frame("handle").X_OF.translation() - kPinchBack * u_O);
  HandKey left_grasp{make_pose(R_left, g_W - R_left * m_H), q_pinch_open};
  left_grasp = pinch_onto(left, left_grasp, q_pinch_closed, {{4, 6, 7}, {"index_distal"}},
                          {{0, 2, 3}, {"thumb_distal", "thumb_proximal"}}, n_W, spoon_body,
                          X_WO_tilted, kTouch);
  const Eigen::VectorXd q_relaxed_l = q_relaxed_r;
  const HandKey left_rest{make_pose(wrist_rotation(deg(-20.0), deg(10.0), 0.0), left_rest_p),
                          q_relaxed_l};
  const HandKey left_pre{shifted(left_grasp.X_WWrist, -0.05 * t_W + Eigen::Vector3d(0, 0, 0.02)),
                         q_pinch_open};
  HandKey left_via_up{blend(left_rest.X_WWrist, left_pre.X_WWrist, 0.6),
                      0.5 * (q_relaxed_l + q_pinch_open)};
  left_via_up.X_WWrist.translation().z() += 0.03;
  HandPath left_reach(left_rest);
  left_reach.to(left_via_up, 0.0, 0.55).to(left_pre, 0.42, 0.72).to(left_grasp, 0.6, 0.85);

  // ---- lift: left raises the spoon, right releases and returns
  const Eigen::Isometry3d X_WristO_left = left_grasp.X_WWrist.inverse() * X_WO_tilted;
  const HandKey left_lifted{shifted(left_grasp.X_WWrist, Eigen::Vector3d(-0.02, 0.0, lift_height)),
                            left_grasp.q};
  HandPath left_lift(left_grasp);
  left_lift.to(left_lifted, 0.38, 1.0);
  const HandKey right_pressing{X_WO_tilted * X_OWrist_right, q_press};
  const HandKey right_up{shifted(right_pressing.X_WWrist, Eigen::Vector3d(-0.02, 0.0, 0.06)),
                         q_press};
  HandPath right_release(right_pressing);
  right_release.to(right_up, 0.26, 0.5).to(right_rest, 0.44, 1.0);

  // ---- script
  std::vector<TrueHandInfo> hands = {hand_info(core::HandSide::kRight),
                                     hand_info(core::HandSide::kLeft)};
  auto script = std::make_unique<PhasedScript>("spoon-lift", std::move(hands),
                                               std::vector<TrueObjectInfo>{{"spoon", "031_spoon"}},
                                               table, std::vector<core::SceneObstacle>{});
  const Eigen::VectorXd f_press = forces_on({"index_distal"}, {press_force});
  const Eigen::VectorXd f_pinch =
      forces_on({"thumb_distal", "index_distal"}, {pinch_force, pinch_force});
  const Eigen::VectorXd f_hold =
      forces_on({"thumb_distal", "index_distal"}, {1.4 * pinch_force, 1.4 * pinch_force});
  const Eigen::VectorXd f0 = no_forces();
  const std::string rs = "right.", ls = "left.";

  Phase reach;
  reach.segment.name = "reach";
  reach.segment.intended_contacts = {{"spoon", "table"}};
  reach.motion = [=](double u, TrueState& st) {
    const HandKey r = right_reach.at(u);
    st.q[0] = r.q;
    st.X_WWrist[0] = r.X_WWrist;
    st.q[1] = left_rest.q;
    st.X_WWrist[1] = left_rest.X_WWrist;
    st.X_WO[0] = X_WO_flat;
  };
  reach.force_begin = {f0, f0};
  reach.force_end = {f0, f0};
  reach.force_window = {{{0.0, 1.0}}, {{0.0, 1.0}}};
  script->add_phase(std::move(reach), dwell[0], motion[0]);

  Phase press;
  press.segment.name = "press_bowl";
  press.segment.intended_contacts = {{rs + "index_distal", "spoon"}, {"spoon", "table"}};
  press.motion = [=](double u, TrueState& st) {
    const Eigen::Isometry3d X_WO = tipped(window(u, 0.4, 1.0));
    st.X_WO[0] = X_WO;
    st.q[0] = q_press;
    st.X_WWrist[0] = X_WO * X_OWrist_right;
    st.q[1] = left_rest.q;
    st.X_WWrist[1] = left_rest.X_WWrist;
  };
  press.force_begin = {f0, f0};
  press.force_end = {f_press, f0};
  press.force_window = {{{0.0, 0.58}}, {{0.0, 1.0}}};
  script->add_phase(std::move(press), dwell[1], motion[1]);

  Phase grasp;
  grasp.segment.name = "grasp_handle";
  grasp.segment.intended_contacts = {{rs + "index_distal", "spoon"}, {"spoon", "table"}};
  grasp.motion = [=](double u, TrueState& st) {
    st.X_WO[0] = X_WO_tilted;
    st.q[0] = right_pressing.q;
    st.X_WWrist[0] = right_pressing.X_WWrist;
    const HandKey l = left_reach.at(u);
    st.q[1] = l.q;
    st.X_WWrist[1] = l.X_WWrist;
  };
  grasp.force_begin = {f_press, f0};
  grasp.force_end = {f_press, f_pinch};
  grasp.force_window = {{{0.0, 1.0}}, {{0.8, 1.0}}};
  script->add_phase(std::move(grasp), dwell[2], motion[2]);

  Phase lift;
  lift.segment.name = "lift";
  lift.segment.intended_contacts = {{ls + "thumb_distal", "spoon"}, {ls + "index_distal", "spoon"}};
  lift.motion = [=](double u, TrueState& st) {
    const HandKey l = left_lift.at(u);
    const HandKey r = right_release.at(u);
    st.q[0] = r.q;
    st.X_WWrist[0] = r.X_WWrist;
    st.q[1] = l.q;
    st.X_WWrist[1] = l.X_WWrist;
    st.X_WO[0] = l.X_WWrist * X_WristO_left;
  };
  lift.force_begin = {f_press, f_pinch};
  lift.force_end = {f0, f_hold};
  lift.force_window = {{{0.0, 0.26}}, {{0.0, 0.38}}};
  script->add_phase(std::move(lift), dwell[3], motion[3]);

  core::Json params;
  params["index"] = index;
  params["speed_factor"] = speed;
  params["spoon_X_WO"] = core::pose_to_json(X_WO_flat);
  params["spoon_yaw_deviation_deg"] = yaw_dev * 180.0 / kPi;
  params["tilt_deg"] = tilt * 180.0 / kPi;
  params["roll_deg"] = roll * 180.0 / kPi;
  params["pivot_p_W"] = {pivot.p_WP.x(), pivot.p_WP.y(), pivot.p_WP.z()};
  params["press_point_from_bowl_m"] = press_along;
  params["press_aside_m"] = press_aside;
  params["press_force_N"] = press_force;
  params["pinch_force_N"] = pinch_force;
  params["lift_height_m"] = lift_height;
  params["right_wrist_yaw_deg"] = right_yaw * 180.0 / kPi;
  params["right_wrist_pitch_deg"] = right_pitch * 180.0 / kPi;
  params["left_grasp_roll_deg"] = left_roll * 180.0 / kPi;
  params["dwell_s"] = dwell;
  params["motion_s"] = motion;
  script->finish(dwell[4], params);
  return script;
}

}  // namespace dexpbd::capture::synth::internal
