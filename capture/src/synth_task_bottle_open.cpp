// Task "bottle-open": the left hand holds the bleach bottle upright on the table with a wrap
// grasp; the right thumb and index fingertips pinch the cap and turn it about the bottle's axis;
// release and retreat. docs/synth_tasks.md.
#include <cmath>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"
#include "synth_tasks_kit.hpp"

namespace dexpbd::capture::synth::internal {
namespace {
constexpr double kTouch = 0.0005;  // target gap of a touching link [m]
}  // namespace

std::unique_ptr<TaskScript> make_bottle_open(int index, std::mt19937_64& rng,
                                             core::ObjectLibrary& objects) {
  const auto bottle = objects.get("021_bleach_cleanser");
  const auto cap = objects.get("cap_30mm");
  const core::SceneTable table = task_table();
  const double z_top = table.X_WT.translation().z();
  const HandGeometry right(core::HandSide::kRight), left(core::HandSide::kLeft);
  const Body bottle_body = object_body("bottle", *bottle);
  const Body cap_body = object_body("cap", *cap);

  // ---- draws
  const double speed = uniform(rng, 0.85, 1.2);
  const Eigen::Vector2d centre(0.88 + uniform(rng, -0.03, 0.03), 0.04 + uniform(rng, -0.03, 0.03));
  const double bottle_yaw = deg(90.0 + uniform(rng, -10.0, 10.0));
  const double twist = deg(uniform(rng, 35.0, 90.0));
  const double hold_height = uniform(rng, 0.08, 0.12);
  const double hold_pitch = deg(uniform(rng, -8.0, 8.0));
  const double pinch_yaw = deg(uniform(rng, -20.0, 20.0));
  const double pinch_tilt = deg(uniform(rng, 55.0, 70.0));
  const double pinch_force = uniform(rng, 2.0, 4.0);
  const double wrap_force = uniform(rng, 2.0, 5.0);
  const Eigen::Vector3d right_rest_p(0.62 + uniform(rng, -0.03, 0.03),
                                     -0.26 + uniform(rng, -0.03, 0.03),
                                     0.90 + uniform(rng, -0.02, 0.02));
  const Eigen::Vector3d left_rest_p(0.62 + uniform(rng, -0.03, 0.03),
                                    0.28 + uniform(rng, -0.03, 0.03),
                                    0.88 + uniform(rng, -0.02, 0.02));
  std::array<double, 6> dwell{};
  for (double& d : dwell) d = uniform(rng, 0.2, 0.4);
  std::array<double, 5> motion{2.8, 3.2, 2.6, 3.2, 2.4};
  for (double& m : motion) m *= uniform(rng, 0.9, 1.1) / speed;

  // ---- bottle upright on the table (bottom frame on the top surface), cap on its opening
  const Eigen::Isometry3d X_OBottom = bottle->frame("bottom").X_OF;
  const Eigen::Isometry3d X_WBottom =
      make_pose(rot_z(bottle_yaw), Eigen::Vector3d(centre.x(), centre.y(), z_top + 0.0002));
  const Eigen::Isometry3d X_WBottle = X_WBottom * X_OBottom.inverse();
  const Eigen::Isometry3d X_OOpening = bottle->frame("opening").X_OF;
  const double cap_height = cap->frame("top").X_OF.translation().z();
  // The cap object sits on the top face of the scan's cap (its bottom frame on "opening").
  const Eigen::Isometry3d X_WCap0 = X_WBottle * X_OOpening;

  // ---- left hand: wrap grasp from the +y side, palm towards -y, fingers forward, thumb up
  const Eigen::Vector3d com_W = X_WBottle * bottle->p_OCom;
  Eigen::Matrix3d R_left;
  R_left << Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY();
  R_left = Eigen::AngleAxisd(hold_pitch, Eigen::Vector3d::UnitY()).matrix() * R_left;
  const Eigen::VectorXd q_open_l =
      posture_deg({-10, 30, 0, 0}, {{{5, 0, 10, 5}, {5, 0, 10, 5}, {5, 0, 10, 5}, {5, 0, 10, 5}}});
  HandKey left_hold{Eigen::Isometry3d::Identity(), q_open_l};
  const Eigen::Vector3d p_WristPalm = left.frame_pose(left_hold, "palm").translation();
  const Eigen::Vector3d palm_target(com_W.x() - 0.015, com_W.y() + 0.10, z_top + hold_height);
  left_hold.X_WWrist = make_pose(R_left, palm_target - R_left * p_WristPalm);
  std::vector<std::string> wrap_links;
  left_hold = wrap_onto(left, left_hold, -Eigen::Vector3d::UnitY(), bottle_body, X_WBottle, kTouch,
                        wrap_links);
  const HandKey left_rest{
      make_pose(wrist_rotation(deg(-15.0), deg(10.0), 0.0), left_rest_p),
      posture_deg({30, 10, 15, 15},
                  {{{20, 0, 25, 15}, {25, 0, 30, 15}, {30, 0, 30, 15}, {35, 0, 30, 15}}})};
  const HandKey left_pre{shifted(left_hold.X_WWrist, Eigen::Vector3d(-0.02, 0.05, 0.0)), q_open_l};
  const HandKey left_flat{left_hold.X_WWrist, q_open_l};
  HandPath left_reach(left_rest);
  left_reach.to(left_pre, 0.0, 0.6).to(left_flat, 0.5, 0.85).to(left_hold, 0.8, 1.0);
  HandPath left_leave(left_hold);
  left_leave.to(left_pre, 0.0, 0.45).to(left_rest, 0.35, 1.0);

  // ---- right hand: thumb-index pinch across the cap, fingers pointing down
  const Eigen::VectorXd q_pinch_open = posture_deg(
      {45, 15, 0, 0}, {{{0, 0, 45, 30}, {30, 0, 60, 40}, {40, 0, 70, 40}, {45, 0, 70, 40}}});
  const Eigen::VectorXd q_pinch_closed = posture_deg(
      {80, 0, 50, 60}, {{{75, 0, 60, 35}, {30, 0, 60, 40}, {40, 0, 70, 40}, {45, 0, 70, 40}}});
  const Eigen::Vector3d f_W =
      Eigen::Vector3d(std::sin(pinch_tilt), 0.0, -std::cos(pinch_tilt));  // fingers: down, ahead
  const Eigen::Vector3d c_W = X_WCap0 * Eigen::Vector3d(0.0, 0.0, 0.6 * cap_height);
  const Eigen::Vector3d p_WAxis = X_WCap0.translation();  // on the bottle's (vertical) axis
  const Eigen::Vector3d z_W = Eigen::Vector3d::UnitZ();
  // The bottle is not rotationally symmetric below the cap: take the first pinch direction (the
  // drawn one, then steps of 20 deg about the axis) whose hand clears the bottle over the twist.
  // Candidates: the drawn direction, then steps of 10 deg either side up to 60 deg (the hand
  // stays on the teacher's side); the first that clears, else the one with the best clearance.
  double pinch_azimuth = 0.0;
  HandKey right_pinch;
  Eigen::Vector3d f_used = f_W;
  double best_score = -1e9;
  for (int attempt = 0; attempt < 13; ++attempt) {
    const double azimuth = deg(10.0 * ((attempt + 1) / 2) * (attempt % 2 ? 1.0 : -1.0));
    const Eigen::Matrix3d R_az = Eigen::AngleAxisd(azimuth, z_W).matrix();
    const Eigen::Vector3d f_az = R_az * f_W;
    const Eigen::Vector3d n_az =
        Eigen::AngleAxisd(pinch_yaw, f_az).matrix() * (R_az * Eigen::Vector3d::UnitY());
    const HandKey candidate = place_pinch(
        right, q_pinch_open, q_pinch_closed,
        {{4, 6, 7}, {"index_distal", "index_middle", "index_proximal"}}, "index_tip",
        {{0, 2, 3}, {"thumb_distal"}}, "thumb_tip", c_W, n_az, f_az, cap_body, X_WCap0, kTouch);
    double clearance = 1.0;
    for (int i = 0; i <= 8; ++i) {
      const Eigen::Isometry3d X = rotation_about(p_WAxis, z_W, twist * i / 8.0);
      const HandKey k{X * candidate.X_WWrist, candidate.q};
      clearance = std::min(clearance, right.distance_except(k, {}, bottle_body, X_WBottle));
      clearance = std::min(clearance, right.distance_except(k, {"thumb_distal", "index_distal"},
                                                            cap_body, X * X_WCap0) -
                                          0.0025);
    }
    // Both fingertips (not another phalanx) must hold the cap.
    const double tips = std::max(right.distance(candidate, {"index_distal"}, cap_body, X_WCap0),
                                 right.distance(candidate, {"thumb_distal"}, cap_body, X_WCap0));
    const double score = std::min(clearance, 0.001 - tips);
    if (score > best_score) {
      best_score = score;
      right_pinch = candidate;
      pinch_azimuth = azimuth;
      f_used = f_az;
    }
    if (score > 0.0) break;
  }
  const HandKey right_rest{
      make_pose(wrist_rotation(deg(10.0), deg(10.0), 0.0), right_rest_p),
      posture_deg({30, 10, 15, 15},
                  {{{20, 0, 25, 15}, {25, 0, 30, 15}, {30, 0, 30, 15}, {35, 0, 30, 15}}})};
  // Slightly opened pinch (index and thumb swung back by 20 deg): clear of cap and shoulder.
  Eigen::VectorXd q_ajar = right_pinch.q;
  q_ajar[0] -= deg(20.0);
  q_ajar[4] -= deg(20.0);
  const HandKey right_open_at_cap{right_pinch.X_WWrist, q_ajar};
  // Approach backwards along the fingers (and a little from above), fingers ajar.
  const HandKey right_pre{
      shifted(right_pinch.X_WWrist, -0.06 * f_used + Eigen::Vector3d(0.0, 0.0, 0.02)), q_ajar};
  HandPath right_reach(right_rest);
  const HandKey right_via{shifted(right_pre.X_WWrist, Eigen::Vector3d(-0.05, -0.08, 0.05)), q_ajar};
  right_reach.to(right_via, 0.0, 0.45)
      .to(right_pre, 0.35, 0.7)
      .to(right_open_at_cap, 0.6, 0.88)
      .to(right_pinch, 0.82, 1.0);
  const Eigen::Isometry3d X_turn = rotation_about(p_WAxis, z_W, twist);
  const HandKey right_turned{X_turn * right_pinch.X_WWrist, right_pinch.q};
  const HandKey right_opened{right_turned.X_WWrist, q_ajar};
  // Leave as it came: backwards along the (turned) fingers and up.
  const HandKey right_up{shifted(right_turned.X_WWrist, X_turn.linear() * (-0.06 * f_used) +
                                                            Eigen::Vector3d(0.0, 0.0, 0.03)),
                         q_ajar};
  HandPath right_leave(right_turned);
  const HandKey right_away{shifted(right_up.X_WWrist, Eigen::Vector3d(-0.05, -0.08, 0.03)), q_ajar};
  right_leave.to(right_opened, 0.05, 0.3)
      .to(right_up, 0.25, 0.5)
      .to(right_away, 0.4, 0.7)
      .to(right_rest, 0.5, 1.0);

  // ---- script
  std::vector<TrueHandInfo> hands = {hand_info(core::HandSide::kRight),
                                     hand_info(core::HandSide::kLeft)};
  auto script = std::make_unique<PhasedScript>(
      "bottle-open", std::move(hands),
      std::vector<TrueObjectInfo>{{"bottle", "021_bleach_cleanser"}, {"cap", "cap_30mm"}}, table,
      std::vector<core::SceneObstacle>{});
  std::vector<std::string> wrap_channels;
  std::vector<double> wrap_newtons;
  for (const auto& link : wrap_links) {
    const auto& channels = force_channel_links();
    if (std::find(channels.begin(), channels.end(), link) != channels.end()) {
      wrap_channels.push_back(link);
      wrap_newtons.push_back(wrap_force);
    }
  }
  const Eigen::VectorXd f_wrap = forces_on(wrap_channels, wrap_newtons);
  const Eigen::VectorXd f_pinch =
      forces_on({"thumb_distal", "index_distal"}, {pinch_force, pinch_force});
  const Eigen::VectorXd f_twist =
      forces_on({"thumb_distal", "index_distal"}, {1.5 * pinch_force, 1.5 * pinch_force});
  const Eigen::VectorXd f0 = no_forces();
  using Contacts = std::vector<std::pair<std::string, std::string>>;
  const Contacts resting = {{"bottle", "table"}, {"cap", "bottle"}};
  Contacts holding = resting;
  for (const auto& link : wrap_links) holding.push_back({"left." + link, "bottle"});
  Contacts twisting = holding;
  twisting.push_back({"right.thumb_distal", "cap"});
  twisting.push_back({"right.index_distal", "cap"});

  auto add = [&](const std::string& name, const Contacts& contacts,
                 std::function<void(double, TrueState&)> fn, std::vector<Eigen::VectorXd> fb,
                 std::vector<Eigen::VectorXd> fe, std::vector<std::array<double, 2>> fw,
                 double dwell_s, double motion_s) {
    Phase p;
    p.segment.name = name;
    p.segment.intended_contacts = contacts;
    p.motion = std::move(fn);
    p.force_begin = std::move(fb);
    p.force_end = std::move(fe);
    p.force_window = std::move(fw);
    script->add_phase(std::move(p), dwell_s, motion_s);
  };
  auto put = [](TrueState& st, int h, const HandKey& k) {
    st.q[h] = k.q;
    st.X_WWrist[h] = k.X_WWrist;
  };
  add(
      "hold_bottle", resting,
      [=](double s, TrueState& st) {
        put(st, 0, right_rest);
        put(st, 1, left_reach.at(s));
        st.X_WO = {X_WBottle, X_WCap0};
      },
      {f0, f0}, {f0, f_wrap}, {{{0.0, 1.0}}, {{0.96, 1.0}}}, dwell[0], motion[0]);
  add(
      "grasp_cap", holding,
      [=](double s, TrueState& st) {
        put(st, 0, right_reach.at(s));
        put(st, 1, left_hold);
        st.X_WO = {X_WBottle, X_WCap0};
      },
      {f0, f_wrap}, {f_pinch, f_wrap}, {{{0.96, 1.0}}, {{0.0, 1.0}}}, dwell[1], motion[1]);
  add(
      "twist_cap", twisting,
      [=](double s, TrueState& st) {
        const Eigen::Isometry3d X = rotation_about(p_WAxis, z_W, twist * window(s, 0.1, 1.0));
        put(st, 0, HandKey{X * right_pinch.X_WWrist, right_pinch.q});
        put(st, 1, left_hold);
        st.X_WO = {X_WBottle, X * X_WCap0};
      },
      {f_pinch, f_wrap}, {f_twist, f_wrap}, {{{0.0, 0.15}}, {{0.0, 1.0}}}, dwell[2], motion[2]);
  const Eigen::Isometry3d X_WCap1 = X_turn * X_WCap0;
  add(
      "release_cap", holding,
      [=](double s, TrueState& st) {
        put(st, 0, right_leave.at(s));
        put(st, 1, left_hold);
        st.X_WO = {X_WBottle, X_WCap1};
      },
      {f_twist, f_wrap}, {f0, f_wrap}, {{{0.0, 0.06}}, {{0.0, 1.0}}}, dwell[3], motion[3]);
  add(
      "retreat", resting,
      [=](double s, TrueState& st) {
        put(st, 0, right_rest);
        put(st, 1, left_leave.at(s));
        st.X_WO = {X_WBottle, X_WCap1};
      },
      {f0, f_wrap}, {f0, f0}, {{{0.0, 1.0}}, {{0.0, 0.06}}}, dwell[4], motion[4]);

  core::Json params;
  params["index"] = index;
  params["speed_factor"] = speed;
  params["bottle_X_WO"] = core::pose_to_json(X_WBottle);
  params["bottle_yaw_deg"] = bottle_yaw * 180.0 / kPi;
  params["cap_X_WO"] = core::pose_to_json(X_WCap0);
  params["twist_deg"] = twist * 180.0 / kPi;
  params["hold_height_m"] = hold_height;
  params["hold_pitch_deg"] = hold_pitch * 180.0 / kPi;
  params["pinch_yaw_deg"] = pinch_yaw * 180.0 / kPi;
  params["pinch_azimuth_deg"] = pinch_azimuth * 180.0 / kPi;
  params["pinch_tilt_deg"] = pinch_tilt * 180.0 / kPi;
  params["pinch_force_N"] = pinch_force;
  params["wrap_force_N"] = wrap_force;
  params["wrap_links"] = wrap_links;
  params["dwell_s"] = dwell;
  params["motion_s"] = motion;
  script->finish(dwell[5], params);
  return script;
}

}  // namespace dexpbd::capture::synth::internal
