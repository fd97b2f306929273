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
  const double pinch_heading = deg(uniform(rng, -35.0, -15.0));
  const double pinch_pitch = deg(uniform(rng, 5.0, 15.0));
  const double index_flex = uniform(rng, -5.0, 5.0);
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
  left_reach.to(left_pre, 0.0, 0.48).to(left_flat, 0.4, 0.66).to(left_hold, 0.58, 0.82);
  HandPath left_leave(left_hold);
  left_leave.to(left_pre, 0.43, 0.7).to(left_rest, 0.6, 1.0);

  // ---- right hand: thumb-index pinch of the cap from above, hand pronated (palm down), index
  // on the far side, thumb opposed on the near side, middle/ring/little curled out of the way.
  const Eigen::Vector3d c_W = X_WCap0 * Eigen::Vector3d(0.0, 0.0, 0.55 * cap_height);
  const Eigen::Vector3d p_WAxis = X_WCap0.translation();  // on the bottle's (vertical) axis
  const Eigen::Vector3d z_W = Eigen::Vector3d::UnitZ();
  const Finger index_finger{{4, 6, 7}, {"index_distal"}};
  const Finger thumb{{0, 2, 3}, {"thumb_distal"}};
  const std::vector<std::string> tips = {"index_distal", "thumb_distal"};
  // Candidates: heading offsets about the drawn heading, wrist pitch, curl of the other fingers.
  // The first that clears the bottle and the cap (but for the two fingertips) over the whole
  // twist, also with the fingers ajar, wins; else the one with the best clearance.
  const std::array<double, 5> heading_offsets{0.0, 10.0, -10.0, 20.0, -20.0};
  const std::array<double, 3> pitch_offsets{0.0, 10.0, -8.0};
  const std::array<std::array<double, 4>, 2> curls{{{40, 0, 100, 70}, {25, 0, 100, 80}}};
  double best_score = -1e9, pinch_heading_used = pinch_heading, pinch_pitch_used = pinch_pitch;
  HandKey right_pinch;
  Eigen::VectorXd q_ajar;
  bool cleared = false;
  for (const auto& curl : curls) {
    const std::array<double, 4> middle{curl[0], 0, curl[2], curl[3]};
    const std::array<double, 4> ring{curl[0] + 5, 0, curl[2], curl[3]};
    const std::array<double, 4> little{curl[0] + 10, 0, curl[2], curl[3]};
    const Eigen::VectorXd q_open =
        posture_deg({45, 20, 5, 5}, {{{20 + index_flex, 0, 35, 15}, middle, ring, little}});
    const Eigen::VectorXd q_closed =
        posture_deg({80, 0, 45, 50}, {{{50 + index_flex, 0, 60, 30}, middle, ring, little}});
    for (double dp : pitch_offsets) {
      for (double dh : heading_offsets) {
        const double heading = pinch_heading + deg(dh);
        const double pitch = pinch_pitch + deg(dp);
        const Eigen::Vector3d h_W(std::cos(heading), std::sin(heading), 0.0);
        const HandKey candidate =
            place_top_pinch(right, q_open, q_closed, index_finger, "index_tip", thumb, "thumb_tip",
                            c_W, h_W, pitch, true, cap_body, X_WCap0, kTouch);
        Eigen::VectorXd q_a = candidate.q;
        q_a[0] -= deg(25.0);
        q_a[4] -= deg(20.0);
        q_a[6] -= deg(15.0);
        const HandKey ajar{candidate.X_WWrist, q_a};
        double clearance = 1.0;
        for (int i = 0; i <= 8; ++i) {
          const Eigen::Isometry3d X = rotation_about(p_WAxis, z_W, twist * i / 8.0);
          const HandKey k{X * candidate.X_WWrist, candidate.q};
          clearance =
              std::min(clearance, right.distance_except(k, {}, bottle_body, X_WBottle) - 0.002);
          clearance =
              std::min(clearance, right.distance_except(k, tips, cap_body, X * X_WCap0) + 0.0005);
        }
        clearance =
            std::min(clearance, right.distance_except(ajar, {}, bottle_body, X_WBottle) - 0.002);
        clearance = std::min(clearance, right.distance_except(ajar, {}, cap_body, X_WCap0) - 0.002);
        // Both fingertips (not another phalanx) must hold the cap.
        const double tip_gap =
            std::max(right.distance(candidate, {"index_distal"}, cap_body, X_WCap0),
                     right.distance(candidate, {"thumb_distal"}, cap_body, X_WCap0));
        const double score = std::min(clearance, 0.001 - tip_gap);
        if (score > best_score) {
          best_score = score;
          right_pinch = candidate;
          q_ajar = q_a;
          pinch_heading_used = heading;
          pinch_pitch_used = pitch;
        }
        if (score > 0.0) {
          cleared = true;
          break;
        }
      }
      if (cleared) break;
    }
    if (cleared) break;
  }
  const HandKey right_rest{
      make_pose(wrist_rotation(deg(10.0), deg(10.0), 0.0), right_rest_p),
      posture_deg({30, 10, 15, 15},
                  {{{20, 0, 25, 15}, {25, 0, 30, 15}, {30, 0, 30, 15}, {35, 0, 30, 15}}})};
  // Fingers ajar over the cap, lowered onto it from above, then closed.
  const HandKey right_open_at_cap{right_pinch.X_WWrist, q_ajar};
  const HandKey right_pre{shifted(right_pinch.X_WWrist, Eigen::Vector3d(0.0, 0.0, 0.05)), q_ajar};
  const HandKey right_via{shifted(right_pre.X_WWrist, Eigen::Vector3d(-0.06, -0.08, 0.04)), q_ajar};
  HandPath right_reach(right_rest);
  right_reach.to(right_via, 0.0, 0.38)
      .to(right_pre, 0.33, 0.55)
      .to(right_open_at_cap, 0.5, 0.7)
      .to(right_pinch, 0.6, 0.84);
  const Eigen::Isometry3d X_turn = rotation_about(p_WAxis, z_W, twist);
  const HandKey right_turned{X_turn * right_pinch.X_WWrist, right_pinch.q};
  const HandKey right_opened{right_turned.X_WWrist, q_ajar};
  // Leave upwards with the fingers ajar, then back to rest.
  const HandKey right_up{shifted(right_turned.X_WWrist, Eigen::Vector3d(0.0, 0.0, 0.06)), q_ajar};
  const HandKey right_away{shifted(right_up.X_WWrist, Eigen::Vector3d(-0.05, -0.08, 0.03)), q_ajar};
  HandPath right_leave(right_turned);
  right_leave.to(right_opened, 0.36, 0.52)
      .to(right_up, 0.47, 0.66)
      .to(right_away, 0.55, 0.8)
      .to(right_rest, 0.58, 1.0);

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
      [=](double u, TrueState& st) {
        put(st, 0, right_rest);
        put(st, 1, left_reach.at(u));
        st.X_WO = {X_WBottle, X_WCap0};
      },
      {f0, f0}, {f0, f_wrap}, {{{0.0, 1.0}}, {{0.74, 1.0}}}, dwell[0], motion[0]);
  add(
      "grasp_cap", holding,
      [=](double u, TrueState& st) {
        put(st, 0, right_reach.at(u));
        put(st, 1, left_hold);
        st.X_WO = {X_WBottle, X_WCap0};
      },
      {f0, f_wrap}, {f_pinch, f_wrap}, {{{0.79, 1.0}}, {{0.0, 1.0}}}, dwell[1], motion[1]);
  add(
      "twist_cap", twisting,
      [=](double u, TrueState& st) {
        const Eigen::Isometry3d X = rotation_about(p_WAxis, z_W, twist * window(u, 0.15, 1.0));
        put(st, 0, HandKey{X * right_pinch.X_WWrist, right_pinch.q});
        put(st, 1, left_hold);
        st.X_WO = {X_WBottle, X * X_WCap0};
      },
      {f_pinch, f_wrap}, {f_twist, f_wrap}, {{{0.0, 0.28}}, {{0.0, 1.0}}}, dwell[2], motion[2]);
  const Eigen::Isometry3d X_WCap1 = X_turn * X_WCap0;
  add(
      "release_cap", holding,
      [=](double u, TrueState& st) {
        put(st, 0, right_leave.at(u));
        put(st, 1, left_hold);
        st.X_WO = {X_WBottle, X_WCap1};
      },
      {f_twist, f_wrap}, {f0, f_wrap}, {{{0.0, 0.42}}, {{0.0, 1.0}}}, dwell[3], motion[3]);
  add(
      "retreat", resting,
      [=](double u, TrueState& st) {
        put(st, 0, right_rest);
        put(st, 1, left_leave.at(u));
        st.X_WO = {X_WBottle, X_WCap1};
      },
      {f0, f_wrap}, {f0, f0}, {{{0.0, 1.0}}, {{0.0, 0.5}}}, dwell[4], motion[4]);

  core::Json params;
  params["index"] = index;
  params["speed_factor"] = speed;
  params["bottle_X_WO"] = core::pose_to_json(X_WBottle);
  params["bottle_yaw_deg"] = bottle_yaw * 180.0 / kPi;
  params["cap_X_WO"] = core::pose_to_json(X_WCap0);
  params["twist_deg"] = twist * 180.0 / kPi;
  params["hold_height_m"] = hold_height;
  params["hold_pitch_deg"] = hold_pitch * 180.0 / kPi;
  params["pinch_heading_drawn_deg"] = pinch_heading * 180.0 / kPi;
  params["pinch_heading_deg"] = pinch_heading_used * 180.0 / kPi;
  params["pinch_pitch_drawn_deg"] = pinch_pitch * 180.0 / kPi;
  params["pinch_pitch_deg"] = pinch_pitch_used * 180.0 / kPi;
  params["index_flexion_offset_deg"] = index_flex;
  params["pinch_clearance_m"] = best_score;
  params["pinch_force_N"] = pinch_force;
  params["wrap_force_N"] = wrap_force;
  params["wrap_links"] = wrap_links;
  params["dwell_s"] = dwell;
  params["motion_s"] = motion;
  script->finish(dwell[5], params);
  return script;
}

}  // namespace dexpbd::capture::synth::internal
