// Frames of the learning problem: object and contact frames, start frames, segment contacts.
#include "dexpbd/constraints/frames.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../test_util.hpp"
#include "dexpbd/capture/import.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/constraints/pose_constraints.hpp"
#include "dexpbd/constraints/segment_constraints.hpp"
#include "dexpbd/core/se3.hpp"

namespace dexpbd::constraints {
namespace {

const std::filesystem::path kObjects = std::filesystem::path(DEXPBD_DATASETS_DIR) / "objects";

// 10 samples; a soup can sliding along x on the table; contacts can-table at `contact_samples`.
capture::Demonstration sliding_can(int contact_samples) {
  capture::Demonstration d;
  d.name = "slide";
  d.task = "test";
  d.rate_hz = 25.0;
  core::SceneTable table;
  d.table = table;
  capture::ObjectTrack can;
  can.name = "can";
  can.object_id = "005_tomato_soup_can";
  for (int k = 0; k < 10; ++k) {
    d.t.push_back(k / 25.0);
    can.X_WO.push_back(
        core::make_pose(Eigen::Vector3d(0.01 * k, 0.0, 0.05),
                        Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitZ()))));
    can.valid.push_back(1);
    can.confidence.push_back(1.0);
  }
  d.objects.push_back(can);
  for (int k = 0; k < contact_samples; ++k) {
    capture::ContactSample c;
    c.sample = k;
    c.a = "can";
    c.b = "table";
    // The same point of the can's bottom rim every sample: (0.03, 0, -0.05) in O.
    c.p_WA = can.X_WO[static_cast<std::size_t>(k)] * Eigen::Vector3d(0.03, 0.0, -0.05);
    c.p_WB = c.p_WA;
    c.distance = 0.0;
    d.contacts.push_back(c);
  }
  return d;
}

TEST(Frames, ObjectLabelledFramesAndStartFrames) {
  core::ObjectLibrary library(kObjects);
  const capture::Demonstration demo = sliding_can(10);
  const FrameEvaluator e(demo, library);
  const FrameRef com{FrameRef::Kind::kObject, "can", "com", Eigen::Isometry3d::Identity(), false};
  const capture::FrameTrack t = e.track(com);
  const Eigen::Isometry3d X_OF = library.get("005_tomato_soup_can")->frame("com").X_OF;
  EXPECT_TRUE(t.X_WF[7].isApprox(demo.objects[0].X_WO[7] * X_OF, 1e-12));
  FrameRef start = com;
  start.start = true;
  EXPECT_EQ(start.id(), "start:can/com");
  Eigen::Isometry3d X;
  ASSERT_TRUE(e.pose_in_segment(start, 3, 8, X));
  EXPECT_TRUE(X.isApprox(t.X_WF[3], 1e-12));  // held at the segment's first sample
  ASSERT_TRUE(e.pose_in_segment(com, 3, 8, X));
  EXPECT_TRUE(X.isApprox(t.X_WF[8], 1e-12));
  const FrameRef bad{FrameRef::Kind::kObject, "can", "handle", Eigen::Isometry3d::Identity(),
                     false};
  EXPECT_NE(test::error_of([&] { (void)e.track(bad); }).find("handle"), std::string::npos);
  const FrameRef nobody{FrameRef::Kind::kHand, "left", "index_tip", Eigen::Isometry3d::Identity(),
                        false};
  EXPECT_NE(test::error_of([&] { (void)e.track(nobody); }).find("no hand 'left'"),
            std::string::npos);
}

TEST(Frames, ContactFramesOfAContactHeldThroughTheSegment) {
  core::ObjectLibrary library(kObjects);
  const capture::Demonstration demo = sliding_can(10);
  std::vector<FrameEvaluator> demos;
  demos.emplace_back(demo, library);
  const std::vector<SegmentContact> contacts = segment_contacts(demos, {{0}, {10}});
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0].a, "can");
  EXPECT_EQ(contacts[0].b, "table");
  EXPECT_DOUBLE_EQ(contacts[0].fraction, 1.0);
  // can<>table sits at the rim point in the can's frame; table<>can in the table's top frame.
  EXPECT_LT((contacts[0].a_b.X_MF.translation() - Eigen::Vector3d(0.03, 0.0, -0.05)).norm(), 1e-12);
  EXPECT_EQ(contacts[0].a_b.id(), "can<>table");
  EXPECT_EQ(contacts[0].b_a.id(), "table<>can");
  // The contact frame moves with the can.
  const capture::FrameTrack t = demos[0].track(contacts[0].a_b);
  EXPECT_LT((t.X_WF[6].translation() - demo.contacts[6].p_WA).norm(), 1e-12);
  // segment_contacts cached the same contact at offset identity: the cache must not answer
  // for the located frame (the learner asks through pose_in_segment).
  Eigen::Isometry3d X_WF;
  ASSERT_TRUE(demos[0].pose_in_segment(contacts[0].a_b, 0, 6, X_WF));
  EXPECT_LT((X_WF.translation() - demo.contacts[6].p_WA).norm(), 1e-12);
  FrameRef origin = contacts[0].a_b;
  origin.X_MF = Eigen::Isometry3d::Identity();
  ASSERT_TRUE(demos[0].pose_in_segment(origin, 0, 6, X_WF));
  EXPECT_LT((X_WF.translation() - demo.objects[0].X_WO[6].translation()).norm(), 1e-12);
  // Held in 9 of 10 samples: below the 95 % rule.
  std::vector<FrameEvaluator> fewer;
  const capture::Demonstration nine = sliding_can(9);
  fewer.emplace_back(nine, library);
  EXPECT_TRUE(segment_contacts(fewer, {{0}, {10}}).empty());
  ContactFrameOptions loose;
  loose.min_fraction = 0.9;
  EXPECT_EQ(segment_contacts(fewer, {{0}, {10}}, loose).size(), 1u);
}

TEST(Frames, JsonRoundTripAndErrors) {
  FrameRef f{FrameRef::Kind::kContact, "right.index_distal", "spoon",
             core::make_pose(Eigen::Vector3d(0.001, 0.002, 0.003), Eigen::Quaterniond::Identity()),
             true};
  const FrameRef r = frame_from_json(to_json(f), "graph.json: frames[0]");
  EXPECT_EQ(r.id(), f.id());
  EXPECT_TRUE(r.X_MF.isApprox(f.X_MF, 1e-15));
  EXPECT_TRUE(r.start);
  core::Json j = to_json(f);
  j["kind"] = "joint";
  EXPECT_NE(test::error_of([&] {
              (void)frame_from_json(j, "g.json: frames[2]");
            }).find("g.json: frames[2].kind"),
            std::string::npos);
}

TEST(PoseConstraints, EveryPairAndRegionTypeEnclosesTheSamples) {
  core::ObjectLibrary library(kObjects);
  const capture::Demonstration demo = sliding_can(10);
  std::vector<FrameEvaluator> demos;
  demos.emplace_back(demo, library);
  const FrameRef com{FrameRef::Kind::kObject, "can", "com", Eigen::Isometry3d::Identity(), false};
  FrameRef start = com;
  start.start = true;
  const FrameRef world{};
  const SegmentSamples segment{{2}, {9}};
  int skipped = -1;
  const std::vector<PoseConstraint> arc =
      generate_pose_constraints(demos, segment, {com}, {world, start, com}, {}, &skipped);
  // (com, world) and (com, start:com), position and orientation, four region types each.
  ASSERT_EQ(arc.size(), 2u * 2u * 4u);
  EXPECT_EQ(skipped, 0);
  for (const PoseConstraint& c : arc) {
    EXPECT_EQ(c.samples, 7);
    for (int k = 2; k < 9; ++k) {
      Eigen::Isometry3d X_WA, X_WB;
      ASSERT_TRUE(demos[0].pose_in_segment(c.a, 2, k, X_WA));
      ASSERT_TRUE(demos[0].pose_in_segment(c.b, 2, k, X_WB));
      EXPECT_TRUE(c.satisfied(X_WA, X_WB)) << c.id() << " sample " << k;
    }
  }
  EXPECT_EQ(arc[0].id(), "position(can/com, world)/box");
  // Relative to its own start frame: the com's displacement since sample 2 in that frame,
  // computed here from the can's poses. The minimal ball's radius lies between half the
  // diameter of the set and Jung's bound sqrt(3/8) * diameter.
  const PoseConstraint& sphere = arc[9];
  ASSERT_EQ(sphere.id(), "position(can/com, start:can/com)/sphere");
  const Eigen::Isometry3d X_OF = library.get("005_tomato_soup_can")->frame("com").X_OF;
  const Eigen::Isometry3d X_WStart = demo.objects[0].X_WO[2] * X_OF;
  double diameter = 0.0;
  for (int i = 2; i < 9; ++i) {
    for (int j = 2; j < 9; ++j) {
      const Eigen::Vector3d pi =
          (X_WStart.inverse() * demo.objects[0].X_WO[i] * X_OF).translation();
      const Eigen::Vector3d pj =
          (X_WStart.inverse() * demo.objects[0].X_WO[j] * X_OF).translation();
      diameter = std::max(diameter, (pi - pj).norm());
    }
  }
  const double radius = sphere.region.get_if<SphereRegion>()->radius();
  EXPECT_GT(diameter, 0.02);
  EXPECT_GE(radius, 0.5 * diameter - 1e-9);
  EXPECT_LE(radius, std::sqrt(3.0 / 8.0) * diameter + 1e-9);
  // Node constraints: one end sample per demonstration.
  PoseConstraintOptions node;
  node.selection = SampleSelection::kEndSamples;
  node.regions = {RegionType::kSphere};
  const std::vector<PoseConstraint> goal =
      generate_pose_constraints(demos, segment, {com}, {world}, node);
  ASSERT_EQ(goal.size(), 2u);
  EXPECT_EQ(goal[0].samples, 1);
}

// Two synthesised spoon-lift demonstrations, imported; the true segments from the simulator.
TEST(SegmentConstraints, PressingTheBowlGivesFingerSpoonAndSpoonTableContacts) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "dexpbd_frames_spoon";
  std::filesystem::remove_all(dir);
  capture::synth::SynthOptions synth;
  synth.task = "spoon-lift";
  synth.demos = 2;
  synth.seed = 3;
  synth.objects_root = kObjects;
  const auto written = capture::synth::synthesize(synth, dir);
  core::ObjectLibrary library(kObjects);
  std::vector<capture::Demonstration> demos;
  SegmentSamples press;
  capture::ImportOptions import;
  import.objects_root = kObjects;
  for (const auto& w : written) {
    demos.push_back(capture::import_session_file(w.session, import));
    const auto truth = capture::synth::load_ground_truth(w.ground_truth);
    ASSERT_EQ(truth.segments.at(1).name, "press_bowl");
    press.begin.push_back(truth.begin_sample.at(1));
    press.end.push_back(truth.end_sample.at(1));
  }
  std::vector<FrameEvaluator> evaluators;
  for (const auto& d : demos) evaluators.emplace_back(d, library);
  const SegmentConstraints c = generate_segment_constraints(evaluators, press);
  std::vector<std::string> ids;
  for (const ContactConstraint& k : c.contacts) ids.push_back(k.id());
  const auto has = [&](const std::string& id) {
    return std::find(ids.begin(), ids.end(), id) != ids.end();
  };
  EXPECT_TRUE(has("contact(right.index_distal, spoon)")) << ::testing::PrintToString(ids);
  EXPECT_TRUE(has("contact(spoon, table)")) << ::testing::PrintToString(ids);
  for (const ContactConstraint& k : c.contacts) EXPECT_GT(k.samples, 0) << k.id();
  // The pressing fingertip's sensor carries a force constraint; both hands a configuration one.
  bool index_force = false;
  for (const ForceConstraint& f : c.forces) {
    index_force |= f.id() == "force(right.index_distal)";
    EXPECT_LE(f.min_newtons, f.max_newtons);
  }
  EXPECT_TRUE(index_force);
  EXPECT_EQ(c.configurations.size(), 2u);
  for (std::size_t d = 0; d < demos.size(); ++d) {
    const capture::HandTrack& right =
        demos[d].hands[0].name == "right" ? demos[d].hands[0] : demos[d].hands[1];
    const ConfigurationConstraint& q =
        c.configurations[0].hand == "right" ? c.configurations[0] : c.configurations[1];
    EXPECT_TRUE(q.satisfied(right.q[static_cast<std::size_t>(press.begin[d])]));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dexpbd::constraints
