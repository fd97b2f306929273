// Tests of learning strategy graphs: learn_strategy on synthesised spoon-lift demonstrations
// (segment count, the press segment's contacts, counts), the graph file (round trip, bad input),
// the correspondence relaxation (exactly the right constraints enlarged / dropped), DOT.
#include "dexpbd/constraints/strategy_graph.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <set>

#include "../test_util.hpp"
#include "dexpbd/capture/dexmv.hpp"
#include "dexpbd/capture/import.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/constraints/learn.hpp"
#include "dexpbd/constraints/region_json.hpp"
#include "dexpbd/constraints/relaxation.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::constraints {
namespace {

namespace fs = std::filesystem;
using test::error_of;

const fs::path kDatasets = DEXPBD_DATASETS_DIR;

// JSON equality with numbers equal to `tolerance` (rotations pass through unit quaternions).
::testing::AssertionResult json_near(const core::Json& a, const core::Json& b, double tolerance,
                                     const std::string& path = "") {
  if (a.is_number() && b.is_number()) {
    if (std::abs(a.get<double>() - b.get<double>()) <= tolerance)
      return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << path << ": " << a << " vs " << b;
  }
  if (a.type() != b.type() || a.size() != b.size()) {
    return ::testing::AssertionFailure()
           << path << ": " << a.dump().substr(0, 200) << " vs " << b.dump().substr(0, 200);
  }
  if (a.is_object()) {
    for (const auto& [k, v] : a.items()) {
      if (!b.contains(k)) return ::testing::AssertionFailure() << path << "." << k << " missing";
      auto r = json_near(v, b[k], tolerance, path + "." + k);
      if (!r) return r;
    }
    return ::testing::AssertionSuccess();
  }
  if (a.is_array()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      auto r = json_near(a[i], b[i], tolerance, path + "[" + std::to_string(i) + "]");
      if (!r) return r;
    }
    return ::testing::AssertionSuccess();
  }
  if (a == b) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << path << ": " << a << " vs " << b;
}

struct Learned {
  std::vector<capture::Demonstration> demos;
  std::vector<capture::synth::GroundTruth> truths;
  LearnResult result;
};

// Six spoon-lift demonstrations (seed 1), imported with contacts, learned with box and sphere
// regions (the two fastest of the four types keep the test short; the fitting of all four is
// tested in frames_test and regions_test, the CLI test runs all four).
const Learned& spoon() {
  static const Learned learned = [] {
    Learned l;
    const fs::path out =
        fs::temp_directory_path() / ("dexpbd_strategy_graph_test_" + std::to_string(::getpid()));
    fs::remove_all(out);
    capture::synth::SynthOptions options;
    options.task = "spoon-lift";
    options.demos = 6;
    options.seed = 1;
    options.objects_root = kDatasets / "objects";
    capture::ImportOptions import_options;
    import_options.objects_root = options.objects_root;
    for (const auto& s : capture::synth::synthesize(options, out)) {
      l.demos.push_back(capture::import_session_file(s.session, import_options));
      l.truths.push_back(capture::synth::load_ground_truth(s.ground_truth));
    }
    fs::remove_all(out);
    core::ObjectLibrary objects(kDatasets / "objects");
    LearnOptions lo;
    lo.regions = {RegionType::kBox, RegionType::kSphere};
    l.result = learn_strategy(l.demos, objects, lo);
    return l;
  }();
  return learned;
}

const TaskConstraint* find(const std::vector<TaskConstraint>& list, const std::string& name) {
  for (const TaskConstraint& c : list) {
    if (c.name() == name) return &c;
  }
  return nullptr;
}

TEST(Learn, SpoonLiftHasTheGroundTruthSegmentsAndThePressContacts) {
  const Learned& l = spoon();
  const StrategyGraph& g = l.result.graph;
  const std::size_t truth_segments = l.truths.front().segments.size();
  ASSERT_EQ(truth_segments, 4u);
  EXPECT_EQ(g.arcs.size(), truth_segments);
  EXPECT_EQ(g.nodes.size(), truth_segments + 1);
  EXPECT_EQ(g.demonstrations.size(), 6u);
  EXPECT_TRUE(g.nodes[0].constraints.empty());
  // The press segment (ground truth "press_bowl", the second): finger-spoon and spoon-table
  // contact constraints on the arc and the node.
  ASSERT_EQ(l.truths.front().segments[1].name, "press_bowl");
  for (const auto* list : {&g.arcs[1].constraints, &g.nodes[2].constraints}) {
    EXPECT_NE(find(*list, "contact(right.index_distal, spoon)"), nullptr);
    EXPECT_NE(find(*list, "contact(spoon, table)"), nullptr);
  }
  // The lift (last segment) has no spoon-table contact; the reach has no finger contact.
  EXPECT_EQ(find(g.arcs[3].constraints, "contact(spoon, table)"), nullptr);
  EXPECT_EQ(find(g.arcs[0].constraints, "contact(right.index_distal, spoon)"), nullptr);
  // Contact frames of the press segment take part in pose constraints.
  EXPECT_NE(find(g.arcs[1].constraints,
                 "position(right.index_distal<>spoon, start:spoon<>right.index_distal)/box"),
            nullptr);
  // Every arc constraint's region contains the arc's samples: spot check one constraint
  // against its own samples.
  const TaskConstraint* c =
      find(g.arcs[1].constraints, "position(right/index_tip, spoon/bowl)/box");
  ASSERT_NE(c, nullptr);
  core::ObjectLibrary objects(kDatasets / "objects");
  std::vector<FrameEvaluator> evaluators;
  SegmentSamples seg;
  for (std::size_t d = 0; d < l.demos.size(); ++d) {
    evaluators.emplace_back(l.demos[d], objects);
    seg.begin.push_back(g.demonstrations[d].segment_begin[1]);
    seg.end.push_back(g.demonstrations[d].segment_end[1]);
  }
  const auto& p = std::get<PoseConstraint>(c->value);
  const auto points =
      pose_samples(evaluators, seg, p.a, p.b, p.quantity, SampleSelection::kWholeSegment);
  ASSERT_EQ(static_cast<int>(points.size()), p.samples);
  for (const Eigen::Vector3d& x : points) EXPECT_LE(p.region.signed_distance(x), 1e-9);
  // Temporal constraints: arc durations are the demonstrated ones.
  for (std::size_t i = 0; i < g.arcs.size(); ++i) {
    for (const GraphDemonstration& d : g.demonstrations) {
      // Up to rounding: the learner multiplies the sample count by 1 / rate.
      const double duration = (d.segment_end[i] - d.segment_begin[i]) / d.rate_hz;
      EXPECT_GE(duration, g.arcs[i].duration.min_s - 1e-12) << i;
      EXPECT_LE(duration, g.arcs[i].duration.max_s + 1e-12) << i;
    }
  }
  // Counts: 2 region types -> every pose pair gives 4 constraints.
  const core::Json counts = constraint_counts(g);
  EXPECT_EQ(counts["by_type"]["position"], counts["by_type"]["orientation"]);
  EXPECT_EQ(counts["by_region"]["box"], counts["by_region"]["sphere"]);
  EXPECT_EQ(counts["total"].get<std::size_t>(), g.num_constraints());
  EXPECT_EQ(counts["nodes_total"].get<std::size_t>() + counts["arcs_total"].get<std::size_t>(),
            g.num_constraints());
}

TEST(Learn, NoPairOfFramesOnOneRigidBody) {
  const StrategyGraph& g = spoon().result.graph;
  for (const TaskConstraint* c : g.all_constraints()) {
    if (const auto* p = std::get_if<PoseConstraint>(&c->value)) {
      EXPECT_NE(rigid_body_of(p->a), rigid_body_of(p->b)) << c->name();
      EXPECT_FALSE(p->a.start) << c->name();
    }
  }
  EXPECT_EQ(
      rigid_body_of(FrameRef{FrameRef::Kind::kHand, "right", "index_tip", {}, false}),
      rigid_body_of(FrameRef{FrameRef::Kind::kContact, "right.index_distal", "spoon", {}, false}));
  EXPECT_EQ(rigid_body_of(FrameRef{FrameRef::Kind::kObject, "spoon", "com", {}, false}),
            rigid_body_of(FrameRef{FrameRef::Kind::kContact, "spoon", "table", {}, false}));
  EXPECT_EQ(rigid_body_of(FrameRef{}),
            rigid_body_of(FrameRef{FrameRef::Kind::kContact, "table", "spoon", {}, false}));
  EXPECT_EQ(rigid_body_of(FrameRef{FrameRef::Kind::kObject, "spoon", "com", {}, true}), "static");
  EXPECT_NE(rigid_body_of(FrameRef{FrameRef::Kind::kHand, "right", "index_tip", {}, false}),
            rigid_body_of(FrameRef{FrameRef::Kind::kHand, "right", "wrist", {}, false}));
}

TEST(Learn, IsDeterministicAndIndependentOfThreads) {
  const Learned& l = spoon();
  core::ObjectLibrary objects(kDatasets / "objects");
  LearnOptions lo;
  lo.regions = {RegionType::kBox};
  lo.threads = 1;
  const LearnResult one = learn_strategy(l.demos, objects, lo);
  lo.threads = 3;
  const LearnResult three = learn_strategy(l.demos, objects, lo);
  EXPECT_EQ(to_json(one.graph), to_json(three.graph));
  EXPECT_GT(one.graph.num_constraints(), 1000u);
}

TEST(Learn, KeypointRecordingUsesFingertipFramesForDistalContacts) {
  // The real DexMV recording: a keypoint hand (fingertip and wrist poses, no joint angles).
  capture::DexmvImportOptions options;
  options.objects_root = kDatasets / "objects";
  const capture::Demonstration demo =
      capture::import_dexmv(kDatasets / "demos/dexmv_relocate_mustard", options);
  core::ObjectLibrary objects(kDatasets / "objects");
  FrameEvaluator e(demo, objects);
  // A distal phalanx of a keypoint hand moves with its measured fingertip frame.
  const capture::FrameTrack distal =
      e.track(FrameRef{FrameRef::Kind::kContact, "right.index_distal", "mustard_bottle",
                       Eigen::Isometry3d::Identity(), false});
  const capture::FrameTrack tip = e.track(
      FrameRef{FrameRef::Kind::kHand, "right", "index_tip", Eigen::Isometry3d::Identity(), false});
  ASSERT_EQ(distal.X_WF.size(), tip.X_WF.size());
  EXPECT_TRUE(distal.X_WF[60].isApprox(tip.X_WF[60])) << distal.X_WF[60].matrix() << "\n"
                                                      << tip.X_WF[60].matrix();
  LearnOptions lo;
  lo.regions = {RegionType::kBox};
  const LearnResult r = learn_strategy({demo}, objects, lo);
  EXPECT_GE(r.graph.arcs.size(), 1u);
  EXPECT_GT(r.graph.num_constraints(), 100u);
  int configuration = 0;
  for (const TaskConstraint* c : r.graph.all_constraints()) {
    configuration += c->type() == ConstraintType::kConfiguration;
  }
  EXPECT_EQ(configuration, 0);  // no joint angles recorded
}

TEST(StrategyGraphFile, RoundTripIsLossless) {
  const StrategyGraph& g = spoon().result.graph;
  const fs::path path =
      fs::temp_directory_path() / ("dexpbd_graph_" + std::to_string(::getpid()) + ".json");
  save_strategy_graph(g, path);
  const StrategyGraph back = load_strategy_graph(path);
  fs::remove(path);
  EXPECT_TRUE(json_near(to_json(back), to_json(g), 1e-14));
  EXPECT_EQ(back.num_constraints(), g.num_constraints());
  // Regions come back bit-exact where they are stored as given (sphere/box centres).
  const auto* a = std::get_if<PoseConstraint>(&g.arcs[1].constraints.front().value);
  const auto* b = std::get_if<PoseConstraint>(&back.arcs[1].constraints.front().value);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->a.id(), b->a.id());
  EXPECT_TRUE(a->a.X_MF.isApprox(b->a.X_MF, 0.0));
  // Single constraints round trip too (inline frames).
  for (const TaskConstraint* c : g.all_constraints()) {
    const TaskConstraint r = task_constraint_from_json(to_json(*c), "c");
    EXPECT_TRUE(json_near(to_json(r), to_json(*c), 1e-14));
    if (c->id > 200) break;
  }
}

TEST(StrategyGraphFile, BadInputNamesFileAndElement) {
  const core::Json good = to_json(spoon().result.graph);
  const auto error = [](core::Json j) {
    return error_of([&] { strategy_graph_from_json(j, "s.json"); });
  };
  {
    core::Json j = good;
    j["schema_version"] = 7;
    EXPECT_NE(error(j).find("s.json: schema_version: 7 not supported"), std::string::npos)
        << error(j);
  }
  {
    core::Json j = good;
    j["arcs"][2]["to"] = 9;
    EXPECT_NE(error(j).find("s.json: arcs[2]: from/to must name two different nodes"),
              std::string::npos)
        << error(j);
  }
  {
    core::Json j = good;
    j["arcs"][1]["constraints"][3]["id"] = j["arcs"][1]["constraints"][2]["id"];
    EXPECT_NE(error(j).find("s.json: arcs[1].constraints[3].id"), std::string::npos) << error(j);
  }
  {
    core::Json j = good;
    j["arcs"][1]["constraints"][0]["a"] = "right/sixth_tip";
    EXPECT_NE(error(j).find("arcs[1].constraints[0].a: frame 'right/sixth_tip' is not in the "
                            "frames table"),
              std::string::npos)
        << error(j);
  }
  {
    core::Json j = good;
    j["objects"] = core::Json::array();
    EXPECT_NE(error(j).find("unknown object 'spoon'"), std::string::npos) << error(j);
  }
  {
    core::Json j = good;
    j["nodes"][1]["reached_after"] = {2.0, 1.0};
    EXPECT_NE(error(j).find("s.json: nodes[1].reached_after: expected a closed interval"),
              std::string::npos)
        << error(j);
  }
  {
    core::Json j = good;
    j["nodes"][1]["colour"] = "red";
    EXPECT_NE(error(j).find("s.json: nodes[1].colour: unknown field"), std::string::npos)
        << error(j);
  }
  {
    core::Json j = good;
    j["arcs"][0]["constraints"][0]["region"]["type"] = "torus";
    EXPECT_NE(error(j).find("arcs[0].constraints[0].region"), std::string::npos) << error(j);
  }
  {
    core::Json j = good;
    j["format"] = "something.else";
    EXPECT_NE(error(j).find("s.json: format"), std::string::npos) << error(j);
  }
  EXPECT_NE(error_of([] {
              load_strategy_graph("/nonexistent/graph.json");
            }).find("/nonexistent/graph.json"),
            std::string::npos);
}

TEST(Learn, BadDemonstrationSetsGiveClearErrors) {
  const Learned& l = spoon();
  core::ObjectLibrary objects(kDatasets / "objects");
  LearnOptions lo;
  lo.regions = {RegionType::kBox};
  EXPECT_NE(error_of([&] { learn_strategy({}, objects, lo); }).find("empty"), std::string::npos);
  {
    std::vector<capture::Demonstration> demos(l.demos.begin(), l.demos.begin() + 2);
    demos[1].task = "bottle-open";
    const std::string e = error_of([&] { learn_strategy(demos, objects, lo); });
    EXPECT_NE(e.find(demos[1].name), std::string::npos) << e;
    EXPECT_NE(e.find("bottle-open"), std::string::npos) << e;
  }
  {
    // A hand without glove and wrist streams: segmentation has nothing to measure.
    std::vector<capture::Demonstration> demos(l.demos.begin(), l.demos.begin() + 2);
    for (capture::HandTrack& h : demos[1].hands) {
      h.q.clear();
      h.q_valid.clear();
      h.X_WWrist.clear();
      h.wrist_valid.clear();
      h.forces.clear();
      h.forces_valid.clear();
      h.force_channels.clear();
    }
    const std::string e = error_of([&] { learn_strategy(demos, objects, lo); });
    EXPECT_NE(e.find(demos[1].name), std::string::npos) << e;
  }
  {
    std::vector<capture::Demonstration> demos(l.demos.begin(), l.demos.begin() + 2);
    demos[1].objects.front().name = "fork";
    const std::string e = error_of([&] { learn_strategy(demos, objects, lo); });
    EXPECT_NE(e.find("objects"), std::string::npos) << e;
    EXPECT_NE(e.find(demos[1].name), std::string::npos) << e;
  }
  {
    LearnOptions bad = lo;
    bad.node_names = {"only_one"};
    EXPECT_NE(error_of([&] { learn_strategy(l.demos, objects, bad); }).find("node_names"),
              std::string::npos);
  }
}

// The margin the relaxation must apply, written from the rule in docs/relaxation.md
// independently of frame_margin().
double expected_margin(const FrameRef& f, bool position,
                       const std::map<std::string, double>& fingers, double object_position,
                       double object_orientation) {
  // Frames on an object: its labelled frames and contact frames whose body (model) is it.
  if (f.kind == FrameRef::Kind::kObject ||
      (f.kind == FrameRef::Kind::kContact && f.model.find('.') == std::string::npos &&
       f.model != "table"))
    return position ? object_position : object_orientation;
  std::string part;
  if (f.kind == FrameRef::Kind::kHand) part = f.frame;
  if (f.kind == FrameRef::Kind::kContact && f.model.find('.') != std::string::npos) {
    part = f.model.substr(f.model.find('.') + 1);
  }
  if (part.empty()) return 0.0;
  for (const auto& [finger, m] : fingers) {
    if (part.rfind(finger + "_", 0) == 0) return position ? m : 0.0;
  }
  return position ? 0.040 : 15.0 * M_PI / 180.0;
}

TEST(Relaxation, EnlargesExactlyTheHandAndObjectConstraintsAndDropsTheLittleFinger) {
  const StrategyGraph& human = spoon().result.graph;
  const core::HandMap map =
      core::load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json");
  RelaxationOptions o;
  o.finger_position_margins = {
      {"thumb", 0.001}, {"index", 0.002}, {"middle", 0.003}, {"ring", 0.004}};
  o.object_position_margin = 0.0025;
  o.object_orientation_margin = 0.015;
  const RelaxationResult r = relax_strategy(human, map, "robot.json", o);
  EXPECT_EQ(r.graph.embodiment.kind, "robot");
  EXPECT_EQ(r.graph.embodiment.robot, "bimanual_lwr4_allegro");
  std::map<int, const TaskConstraint*> after;
  for (const TaskConstraint* c : r.graph.all_constraints()) after[c->id] = c;
  std::set<int> dropped;
  for (const DroppedConstraint& d : r.dropped) dropped.insert(d.id);
  int little = 0, configuration = 0, grown = 0, untouched = 0;
  for (const TaskConstraint* c : human.all_constraints()) {
    bool on_little = false;
    double margin = 0.0;
    if (const auto* p = std::get_if<PoseConstraint>(&c->value)) {
      for (const FrameRef* f : {&p->a, &p->b}) {
        on_little |= f->id().find("little_") != std::string::npos;
        margin += expected_margin(*f, p->quantity == PoseQuantity::kPosition,
                                  {{"thumb", 0.001},
                                   {"index", 0.002},
                                   {"middle", 0.003},
                                   {"ring", 0.004},
                                   {"little", 0.0}},
                                  0.0025, 0.015);
      }
    } else if (const auto* k = std::get_if<ContactConstraint>(&c->value)) {
      on_little = (k->a + k->b).find("little_") != std::string::npos;
    } else if (const auto* f = std::get_if<ForceConstraint>(&c->value)) {
      on_little = f->channel.rfind("little_", 0) == 0;
    }
    const bool is_configuration = c->type() == ConstraintType::kConfiguration;
    if (on_little || is_configuration) {
      little += on_little;
      configuration += is_configuration;
      EXPECT_TRUE(dropped.count(c->id)) << c->name();
      EXPECT_FALSE(after.count(c->id)) << c->name();
      continue;
    }
    ASSERT_TRUE(after.count(c->id)) << c->name();
    const TaskConstraint& a = *after.at(c->id);
    EXPECT_EQ(a.name(), c->name());
    EXPECT_NEAR(a.relaxed_by, margin, 1e-15) << c->name();
    const Region* before_region = c->region();
    if (margin > 0.0) {
      ++grown;
      EXPECT_GT(a.region()->volume(), before_region->volume()) << c->name();
      EXPECT_TRUE(json_near(region_to_json(*a.region()),
                            region_to_json(enlarged(*before_region, margin)), 1e-15));
    } else {
      ++untouched;
      if (before_region) {
        EXPECT_EQ(region_to_json(*a.region()), region_to_json(*before_region));
      }
    }
  }
  EXPECT_GT(little, 0);
  EXPECT_GT(configuration, 0);
  EXPECT_GT(grown, 0);
  EXPECT_GT(untouched, 0);
  EXPECT_EQ(r.enlarged, grown);
  EXPECT_EQ(r.dropped.size(), static_cast<std::size_t>(little + configuration));
  // A specific one: the right index tip relative to the spoon bowl grows by the index margin
  // and the object's (the bowl frame is measured by the camera).
  const TaskConstraint* c =
      find(r.graph.arcs[1].constraints, "position(right/index_tip, spoon/bowl)/box");
  ASSERT_NE(c, nullptr);
  EXPECT_DOUBLE_EQ(c->relaxed_by, 0.002 + 0.0025);
  const TaskConstraint* w =
      find(r.graph.arcs[1].constraints, "orientation(right/wrist, world)/box");
  ASSERT_NE(w, nullptr);
  EXPECT_DOUBLE_EQ(w->relaxed_by, 15.0 * M_PI / 180.0);
  // Object frames: the handle relative to its start grows by two object margins, relative to
  // the world by one; the hand's contact frame on the spoon by the index margin plus the object's.
  const TaskConstraint* h =
      find(r.graph.arcs[1].constraints, "position(spoon/handle, start:spoon/handle)/box");
  ASSERT_NE(h, nullptr);
  EXPECT_DOUBLE_EQ(h->relaxed_by, 2 * 0.0025);
  const TaskConstraint* hw =
      find(r.graph.arcs[1].constraints, "orientation(spoon/handle, world)/box");
  ASSERT_NE(hw, nullptr);
  EXPECT_DOUBLE_EQ(hw->relaxed_by, 0.015);
  RelaxationOptions negative = o;
  negative.object_orientation_margin = -0.01;
  EXPECT_NE(error_of([&] { relax_strategy(human, map, "robot.json", negative); }).find(">= 0"),
            std::string::npos);
  // The relaxed graph round-trips through its file format and cannot be relaxed again.
  EXPECT_TRUE(json_near(to_json(strategy_graph_from_json(to_json(r.graph), "relaxed.json")),
                        to_json(r.graph), 1e-14));
  EXPECT_NE(
      error_of([&] { relax_strategy(r.graph, map, "robot.json", o); }).find("already relaxed"),
      std::string::npos);
  RelaxationOptions missing = o;
  missing.finger_position_margins.erase("ring");
  EXPECT_NE(
      error_of([&] { relax_strategy(human, map, "robot.json", missing); }).find("finger 'ring'"),
      std::string::npos);
}

TEST(Relaxation, DemonstratedJointRangeIsTheUnionOfTheArcsHypercubes) {
  const StrategyGraph& g = spoon().result.graph;
  Eigen::VectorXd lower, upper;
  ASSERT_TRUE(graph_joint_range(g, "right", lower, upper));
  ASSERT_EQ(lower.size(), 20);
  for (const StrategyArc& a : g.arcs) {
    for (const TaskConstraint& c : a.constraints) {
      if (const auto* q = std::get_if<ConfigurationConstraint>(&c.value); q && q->hand == "right") {
        EXPECT_TRUE((q->lower.array() >= lower.array()).all());
        EXPECT_TRUE((q->upper.array() <= upper.array()).all());
      }
    }
  }
  EXPECT_FALSE(graph_joint_range(g, "nobody", lower, upper));
}

TEST(StrategyGraphDot, ListsEveryNodeAndArc) {
  const StrategyGraph& g = spoon().result.graph;
  const std::string dot = to_dot(g);
  EXPECT_EQ(dot.rfind("digraph strategy {", 0), 0u);
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    EXPECT_NE(dot.find("  n" + std::to_string(i) + " [label="), std::string::npos) << i;
  }
  for (const StrategyArc& a : g.arcs) {
    EXPECT_NE(dot.find("n" + std::to_string(a.from) + " -> n" + std::to_string(a.to)),
              std::string::npos);
  }
}

}  // namespace
}  // namespace dexpbd::constraints
