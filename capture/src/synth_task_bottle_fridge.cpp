// Task "bottle-fridge": the right thumb and index fingertips pinch the mustard bottle's neck from
// above (hand pronated) while it stands on the table, lift it, carry it over the shelf lip of an
// open fridge door and set it down upright on the shelf floor, release and retreat. The door is
// box obstacles hinged about a vertical axis at a drawn angle. docs/synth_tasks.md.
#include <cmath>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"
#include "synth_tasks_kit.hpp"

namespace dexpbd::capture::synth::internal {
namespace {

constexpr double kTouch = 0.0005;  // target gap of a touching link [m]

// Door geometry in the door frame D: origin on the hinge axis at floor level, x along the door
// from the hinge, z up; the shelves are on the inner side, -y.
constexpr double kDoorWidth = 0.60, kPanelThickness = 0.05, kPanelHeight = 1.70;
constexpr double kShelfDepth = 0.13, kShelfThickness = 0.02, kLipThickness = 0.015;
constexpr double kSideThickness = 0.02, kSideHeight = 0.14;

core::SceneObstacle door_box(const std::string& name, const Eigen::Isometry3d& X_WD,
                             const Eigen::Vector3d& centre_D, const Eigen::Vector3d& size) {
  core::SceneObstacle box;
  box.name = name;
  box.kind = core::SceneObstacle::Kind::kBox;
  box.size = size;
  box.X_WO = X_WD * make_pose(Eigen::Matrix3d::Identity(), centre_D);
  return box;
}

}  // namespace

std::unique_ptr<TaskScript> make_bottle_fridge(int index, std::mt19937_64& rng,
                                               core::ObjectLibrary& objects) {
  const auto bottle = objects.get("006_mustard_bottle");
  const core::SceneTable table = task_table();
  const double z_top = table.X_WT.translation().z();
  const HandGeometry right(core::HandSide::kRight);
  const Body bottle_body = object_body("bottle", *bottle);

  // ---- draws
  const double speed = uniform(rng, 0.85, 1.2);
  const double door_angle = deg(uniform(rng, 60.0, 110.0));
  const Eigen::Vector2d hinge(0.50 + uniform(rng, -0.03, 0.03), -1.45 + uniform(rng, -0.03, 0.03));
  const double shelf_height = uniform(rng, 0.95, 1.05);  // top of the shelf floor [m]
  const double lip_height = uniform(rng, 0.04, 0.06);    // above the shelf floor
  const double place_along = uniform(rng, 0.24, 0.36);   // bottle centre from the hinge
  const Eigen::Vector2d start(0.47 + uniform(rng, -0.03, 0.03), -0.60 + uniform(rng, -0.03, 0.03));
  const double grasp_heading = deg(uniform(rng, -35.0, -15.0));
  const double pinch_pitch = deg(uniform(rng, 5.0, 15.0));
  const double index_flex = uniform(rng, -5.0, 5.0);
  const double lift_height = uniform(rng, 0.06, 0.10);
  const double lip_clearance = uniform(rng, 0.02, 0.035);
  const double pinch_force = uniform(rng, 4.0, 7.0);
  const Eigen::Vector3d right_rest_p(0.36 + uniform(rng, -0.03, 0.03),
                                     -0.86 + uniform(rng, -0.03, 0.03),
                                     0.92 + uniform(rng, -0.02, 0.02));
  const Eigen::Vector3d left_rest_p(0.38 + uniform(rng, -0.03, 0.03),
                                    -0.28 + uniform(rng, -0.03, 0.03),
                                    0.88 + uniform(rng, -0.02, 0.02));
  std::array<double, 6> dwell{};
  for (double& d : dwell) d = uniform(rng, 0.2, 0.4);
  std::array<double, 5> motion{2.6, 1.2, 3.6, 1.8, 2.8};
  for (double& m : motion) m *= uniform(rng, 0.9, 1.1) / speed;

  // ---- the door: hinge axis vertical at `hinge`; closed, the door lies along +y from the hinge
  // (the fridge stands beside the table's right edge, its front facing the teacher's side); open
  // by door_angle its free edge swings towards the teacher and the shelves face the table.
  const Eigen::Isometry3d X_WD =
      make_pose(rot_z(door_angle + 0.5 * kPi), Eigen::Vector3d(hinge.x(), hinge.y(), 0.0));
  const double zs = shelf_height;
  const double inner_width = kDoorWidth - 2.0 * kSideThickness - 0.04;
  std::vector<core::SceneObstacle> door = {
      door_box("door_panel", X_WD,
               {0.5 * kDoorWidth, 0.5 * kPanelThickness, 0.05 + 0.5 * kPanelHeight},
               {kDoorWidth, kPanelThickness, kPanelHeight}),
      door_box("shelf_floor", X_WD,
               {0.5 * kDoorWidth, -0.5 * kShelfDepth, zs - 0.5 * kShelfThickness},
               {inner_width, kShelfDepth, kShelfThickness}),
      door_box("shelf_lip", X_WD,
               {0.5 * kDoorWidth, -kShelfDepth - 0.5 * kLipThickness,
                zs + 0.5 * (lip_height - kShelfThickness)},
               {inner_width, kLipThickness, lip_height + kShelfThickness}),
      door_box("shelf_side_left", X_WD,
               {0.02 + 0.5 * kSideThickness, -0.5 * (kShelfDepth + kLipThickness),
                zs - kShelfThickness + 0.5 * kSideHeight},
               {kSideThickness, kShelfDepth + kLipThickness, kSideHeight}),
      door_box("shelf_side_right", X_WD,
               {kDoorWidth - 0.02 - 0.5 * kSideThickness, -0.5 * (kShelfDepth + kLipThickness),
                zs - kShelfThickness + 0.5 * kSideHeight},
               {kSideThickness, kShelfDepth + kLipThickness, kSideHeight})};
  const Eigen::Vector3d n_W = -X_WD.linear().col(1);  // out of the shelf, towards the table

  // ---- bottle: upright on the table, turned so that the hand's heading is its y axis; on the
  // shelf its y axis points into the door (its major horizontal axis along the shelf).
  const Eigen::Isometry3d X_OBottom = bottle->frame("bottom").X_OF;
  const Eigen::Isometry3d X_WBottom0 = make_pose(
      rot_z(grasp_heading - 0.5 * kPi), Eigen::Vector3d(start.x(), start.y(), z_top + 0.0002));
  const Eigen::Isometry3d X_WO0 = X_WBottom0 * X_OBottom.inverse();
  const Eigen::Isometry3d X_WBottomShelf =
      X_WD * make_pose(Eigen::Matrix3d::Identity(),
                       Eigen::Vector3d(place_along, -0.5 * kShelfDepth, zs + 0.0002));
  const Eigen::Isometry3d X_WO_shelf = X_WBottomShelf * X_OBottom.inverse();

  // ---- right hand: thumb-index pinch of the neck from above, index on the far side
  Eigen::Vector3d p_ONeck = bottle->frame("cap").X_OF.translation();
  p_ONeck.z() = 0.168;
  const Eigen::Vector3d c_W = X_WO0 * p_ONeck;
  const Eigen::Vector3d h_W = X_WBottom0.linear().col(1);  // the grasp heading
  const std::array<double, 4> middle{30, 0, 100, 75}, ring{35, 0, 100, 75}, little{40, 0, 100, 75};
  const Eigen::VectorXd q_open =
      posture_deg({40, 25, 0, 0}, {{{15 + index_flex, 0, 30, 10}, middle, ring, little}});
  const Eigen::VectorXd q_closed =
      posture_deg({80, 0, 45, 50}, {{{55 + index_flex, 0, 60, 30}, middle, ring, little}});
  const Finger index_finger{{4, 6, 7}, {"index_distal"}};
  const Finger thumb{{0, 2, 3}, {"thumb_distal"}};
  const HandKey right_pinch =
      place_top_pinch(right, q_open, q_closed, index_finger, "index_tip", thumb, "thumb_tip", c_W,
                      h_W, pinch_pitch, false, bottle_body, X_WO0, kTouch);
  // Fingers ajar (thumb swung back, index extended a little): approach and release posture.
  Eigen::VectorXd q_ajar = right_pinch.q;
  q_ajar[0] -= deg(25.0);
  q_ajar[2] -= deg(15.0);
  q_ajar[4] -= deg(6.0);
  q_ajar[6] -= deg(15.0);
  // Just before the grasp the fingertips are about 3 mm from the bottle.
  HandKey right_near = close_onto(right, HandKey{right_pinch.X_WWrist, q_ajar}, right_pinch.q,
                                  {4, 6, 7}, {"index_distal"}, bottle_body, X_WO0, 0.003);
  right_near = close_onto(right, right_near, right_pinch.q, {0, 2, 3}, {"thumb_distal"},
                          bottle_body, X_WO0, 0.003);
  const Eigen::Isometry3d X_OWrist = X_WO0.inverse() * right_pinch.X_WWrist;
  const HandKey right_rest{
      make_pose(wrist_rotation(deg(-30.0), deg(10.0), 0.0), right_rest_p),
      posture_deg({30, 10, 15, 15},
                  {{{20, 0, 25, 15}, {25, 0, 30, 15}, {30, 0, 30, 15}, {35, 0, 30, 15}}})};
  const HandKey right_above{shifted(right_pinch.X_WWrist, Eigen::Vector3d(0.0, 0.0, 0.06)), q_ajar};
  const HandKey right_open_at{right_pinch.X_WWrist, q_ajar};
  HandPath right_reach(right_rest);
  right_reach.to(right_above, 0.0, 0.56).to(right_open_at, 0.47, 0.82).to(right_near, 0.76, 1.0);

  // ---- carry: the bottle (with the hand rigidly) rises, moves in front of the shelf above the
  // lip, enters the shelf over the lip and (place) is lowered onto the shelf floor.
  const double z_pass = zs + lip_height + lip_clearance;  // bottle bottom while crossing the lip
  const Eigen::Isometry3d X_WO_up = shifted(X_WO0, Eigen::Vector3d(0.0, 0.0, lift_height));
  const Eigen::Isometry3d X_WO_over = shifted(X_WO_shelf, Eigen::Vector3d(0.0, 0.0, z_pass - zs));
  const Eigen::Isometry3d X_WO_front = shifted(X_WO_over, 0.15 * n_W);
  auto wrist_of = [X_OWrist, q = right_pinch.q](const Eigen::Isometry3d& X_WO) {
    return HandKey{X_WO * X_OWrist, q};
  };
  HandPath carry_path(wrist_of(X_WO0));
  carry_path.to(wrist_of(X_WO_up), 0.0, 0.24)
      .to(wrist_of(X_WO_front), 0.2, 0.67)
      .to(wrist_of(X_WO_over), 0.6, 1.0);
  // Lowered onto the shelf floor over the first 70 % of the place; meanwhile the grip eases to
  // 60 % as the shelf takes the bottle's weight (until the end of the place).
  HandPath place_path(wrist_of(X_WO_over));
  place_path.to(wrist_of(X_WO_shelf), 0.0, 0.7);

  // ---- release: thumb and index ajar, hand up along the bottle, out of the shelf, to rest
  const HandKey right_placed = wrist_of(X_WO_shelf);
  const HandKey right_released{right_placed.X_WWrist, q_ajar};
  const HandKey right_lifted{shifted(right_placed.X_WWrist, Eigen::Vector3d(0.0, 0.0, 0.06)),
                             q_ajar};
  const HandKey right_out{shifted(right_lifted.X_WWrist, 0.15 * n_W), q_ajar};
  HandPath right_leave(right_placed);
  right_leave.to(right_released, 0.26, 0.45)
      .to(right_lifted, 0.4, 0.6)
      .to(right_out, 0.55, 0.75)
      .to(right_rest, 0.6, 1.0);

  const HandKey left_rest{
      make_pose(wrist_rotation(deg(10.0), deg(10.0), 0.0), left_rest_p),
      posture_deg({30, 10, 15, 15},
                  {{{20, 0, 25, 15}, {25, 0, 30, 15}, {30, 0, 30, 15}, {35, 0, 30, 15}}})};

  // ---- script
  std::vector<TrueHandInfo> hands = {hand_info(core::HandSide::kRight),
                                     hand_info(core::HandSide::kLeft)};
  auto script = std::make_unique<PhasedScript>(
      "bottle-fridge", std::move(hands),
      std::vector<TrueObjectInfo>{{"bottle", "006_mustard_bottle"}}, table, door);
  const Eigen::VectorXd f_pinch =
      forces_on({"thumb_distal", "index_distal"}, {pinch_force, pinch_force});
  const Eigen::VectorXd f_set = 0.6 * f_pinch;
  const Eigen::VectorXd f0 = no_forces();
  using Contacts = std::vector<std::pair<std::string, std::string>>;
  const Contacts tips = {{"right.thumb_distal", "bottle"}, {"right.index_distal", "bottle"}};
  Contacts grasping = tips;
  grasping.push_back({"bottle", "table"});

  auto add = [&](const std::string& name, const Contacts& contacts,
                 std::function<void(double, TrueState&)> fn, const Eigen::VectorXd& fb,
                 const Eigen::VectorXd& fe, std::array<double, 2> fw, double dwell_s,
                 double motion_s) {
    Phase p;
    p.segment.name = name;
    p.segment.intended_contacts = contacts;
    p.motion = std::move(fn);
    p.force_begin = {fb, f0};
    p.force_end = {fe, f0};
    p.force_window = {fw, {{0.0, 1.0}}};
    script->add_phase(std::move(p), dwell_s, motion_s);
  };
  auto put = [](TrueState& st, int h, const HandKey& k) {
    st.q[h] = k.q;
    st.X_WWrist[h] = k.X_WWrist;
  };
  add(
      "reach", {{"bottle", "table"}},
      [=](double u, TrueState& st) {
        put(st, 0, right_reach.at(u));
        put(st, 1, left_rest);
        st.X_WO = {X_WO0};
      },
      f0, f0, {{0.0, 1.0}}, dwell[0], motion[0]);
  add(
      "grasp", grasping,
      [=](double u, TrueState& st) {
        put(st, 0,
            HandKey{right_pinch.X_WWrist,
                    right_near.q + window(u, 0.0, 0.26) * (right_pinch.q - right_near.q)});
        put(st, 1, left_rest);
        st.X_WO = {X_WO0};
      },
      f0, f_pinch, {{0.1, 1.0}}, dwell[1], motion[1]);
  add(
      "carry", tips,
      [=](double u, TrueState& st) {
        const HandKey k = carry_path.at(u);
        put(st, 0, k);
        put(st, 1, left_rest);
        st.X_WO = {k.X_WWrist * X_OWrist.inverse()};
      },
      f_pinch, f_pinch, {{0.0, 1.0}}, dwell[2], motion[2]);
  add(
      "place", tips,
      [=](double u, TrueState& st) {
        const HandKey k = place_path.at(u);
        put(st, 0, k);
        put(st, 1, left_rest);
        st.X_WO = {k.X_WWrist * X_OWrist.inverse()};
      },
      f_pinch, f_set, {{0.55, 1.0}}, dwell[3], motion[3]);
  add(
      "release", {{"bottle", "shelf_floor"}},
      [=](double u, TrueState& st) {
        put(st, 0, right_leave.at(u));
        put(st, 1, left_rest);
        st.X_WO = {X_WO_shelf};
      },
      f_set, f0, {{0.0, 0.3}}, dwell[4], motion[4]);

  core::Json params;
  params["index"] = index;
  params["speed_factor"] = speed;
  params["door_angle_deg"] = door_angle * 180.0 / kPi;
  params["hinge_p_W"] = {hinge.x(), hinge.y(), 0.0};
  params["door_X_WD"] = core::pose_to_json(X_WD);
  params["shelf_height_m"] = shelf_height;
  params["lip_height_m"] = lip_height;
  params["place_along_m"] = place_along;
  params["bottle_X_WO"] = core::pose_to_json(X_WO0);
  params["bottle_shelf_X_WO"] = core::pose_to_json(X_WO_shelf);
  params["grasp_heading_deg"] = grasp_heading * 180.0 / kPi;
  params["pinch_pitch_deg"] = pinch_pitch * 180.0 / kPi;
  params["index_flexion_offset_deg"] = index_flex;
  params["lift_height_m"] = lift_height;
  params["lip_clearance_m"] = lip_clearance;
  params["pinch_force_N"] = pinch_force;
  params["dwell_s"] = dwell;
  params["motion_s"] = motion;
  script->finish(dwell[5], params);
  return script;
}

}  // namespace dexpbd::capture::synth::internal
