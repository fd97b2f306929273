// Tests of the segmentation stage: the hysteresis segmenter on synthetic signals with known
// boundaries, consistency selection, boundary scoring, bad input, and end to end on
// synthesised spoon-lift demonstrations against the simulator's ground truth.
#include "dexpbd/segmentation/segmentation.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "dexpbd/capture/import.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/segmentation/consistency.hpp"
#include "dexpbd/segmentation/scoring.hpp"

namespace {

namespace fs = std::filesystem;
using dexpbd::InputError;
using dexpbd::capture::Demonstration;
using dexpbd::capture::HandTrack;
using namespace dexpbd::segmentation;

constexpr double kRate = 25.0;

double min_jerk(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
}

// A synthetic demonstration: one right hand alternating rests and minimum-jerk moves of the
// wrist (0.2 m along x, 0.3 rad yaw), the fingers (0.5 rad on every joint) and the forces
// (2 N on two channels), with sensor-like noise. `phases` are sample counts, rest first.
struct Script {
  std::vector<int> phases;  // rest, move, rest, move, ..., rest
  std::uint64_t seed = 7;
  double wrist_noise_m = 0.0008;
  double angle_noise_rad = 0.0026;
  double joint_noise_rad = 0.007;
  double force_noise_n = 0.03;
};

Demonstration make_demo(const Script& script, const std::string& name = "synthetic",
                        const std::string& task = "test-task") {
  std::mt19937_64 rng(script.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Demonstration d;
  d.name = name;
  d.task = task;
  d.rate_hz = kRate;
  int n = 0;
  for (int p : script.phases) n += p;
  HandTrack h;
  h.name = "right";
  h.force_channels = {
      "thumb_distal",   "index_distal",   "middle_distal",   "ring_distal",  "little_distal",
      "thumb_proximal", "index_proximal", "middle_proximal", "index_middle", "palm"};
  int moves_done = 0;
  int phase = 0, phase_start = 0;
  for (int k = 0; k < n; ++k) {
    while (k >= phase_start + script.phases[static_cast<std::size_t>(phase)]) {
      phase_start += script.phases[static_cast<std::size_t>(phase)];
      if (phase % 2 == 1) ++moves_done;
      ++phase;
    }
    double progress = moves_done;
    if (phase % 2 == 1)
      progress +=
          min_jerk((k - phase_start + 0.5) / script.phases[static_cast<std::size_t>(phase)]);
    d.t.push_back(k / kRate);
    // Even moves go out, odd moves come back.
    const double frac = progress - std::floor(progress);
    const double level = (static_cast<int>(std::floor(progress)) % 2 == 0) ? frac : 1.0 - frac;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(0.6 + 0.2 * level, -0.2, 0.9);
    const Eigen::Vector3d noise_r(gauss(rng), gauss(rng), gauss(rng));
    X.linear() = (Eigen::AngleAxisd(0.3 * level, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(script.angle_noise_rad * noise_r.norm(), noise_r.normalized()))
                     .toRotationMatrix();
    X.translation() += script.wrist_noise_m * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    h.X_WWrist.push_back(X);
    h.wrist_valid.push_back(1);
    Eigen::VectorXd q = Eigen::VectorXd::Constant(20, 0.2 + 0.5 * level);
    for (int i = 0; i < 20; ++i) q[i] += script.joint_noise_rad * gauss(rng);
    h.q.push_back(q);
    h.q_valid.push_back(1);
    Eigen::VectorXd f = Eigen::VectorXd::Zero(10);
    f[0] = f[1] = 2.0 * level;
    for (int i = 0; i < 10; ++i) f[i] = std::max(0.0, f[i] + script.force_noise_n * gauss(rng));
    h.forces.push_back(f);
    h.forces_valid.push_back(1);
  }
  d.hands.push_back(h);
  return d;
}

// Middles of the interior rests of a script: the true boundaries.
std::vector<int> rest_middles(const Script& s) {
  std::vector<int> b;
  int start = 0;
  for (std::size_t i = 0; i < s.phases.size(); ++i) {
    if (i % 2 == 0 && i > 0 && i + 1 < s.phases.size()) b.push_back(start + s.phases[i] / 2);
    start += s.phases[i];
  }
  return b;
}

void expect_boundaries_near(const Segmentation& seg, const std::vector<int>& truth) {
  ASSERT_EQ(seg.boundaries.size(), truth.size()) << to_json(seg)["boundaries"].dump();
  for (std::size_t i = 0; i < truth.size(); ++i)
    EXPECT_NEAR(seg.boundaries[i], truth[i], 2) << "boundary " << i;
}

TEST(Segmenter, FindsRestMiddlesWithinTwoSamplesUnderNoise) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Script s;
    s.seed = seed;
    s.phases = {15, 50, 10, 60, 12, 45, 14, 55, 15};
    const Segmentation seg = segment(make_demo(s));
    expect_boundaries_near(seg, rest_middles(s));
    EXPECT_EQ(seg.status, SegmentationStatus::kOk);
    ASSERT_EQ(seg.segment_count(), 4);
    EXPECT_EQ(seg.segments.front().begin, 0);
    EXPECT_EQ(seg.segments.back().end, seg.num_samples);
    for (std::size_t i = 1; i < seg.segments.size(); ++i) {
      EXPECT_EQ(seg.segments[i].begin, seg.segments[i - 1].end);
      EXPECT_DOUBLE_EQ(seg.segments[i].begin_s, seg.segments[i].begin / kRate);
    }
    EXPECT_DOUBLE_EQ(seg.segments.back().end_s, seg.num_samples / kRate);
  }
}

TEST(Segmenter, BoundaryPlacementOptions) {
  Script s;
  s.phases = {15, 50, 20, 50, 15};
  SegmentationOptions o;
  const Segmentation middle = segment(make_demo(s), o);
  o.boundary = BoundaryPlacement::kRestStart;
  const Segmentation start = segment(make_demo(s), o);
  o.boundary = BoundaryPlacement::kRestEnd;
  const Segmentation end = segment(make_demo(s), o);
  ASSERT_EQ(middle.boundaries.size(), 1u);
  ASSERT_EQ(start.boundaries.size(), 1u);
  ASSERT_EQ(end.boundaries.size(), 1u);
  ASSERT_EQ(middle.rests.size(), 3u);
  const RestPhase& r = middle.rests[1];
  EXPECT_TRUE(r.interior && r.boundary);
  EXPECT_FALSE(middle.rests[0].interior);
  EXPECT_FALSE(middle.rests[2].interior);
  EXPECT_EQ(start.boundaries[0], r.begin);
  EXPECT_EQ(end.boundaries[0], r.end);
  EXPECT_EQ(middle.boundaries[0], (r.begin + r.calm_end) / 2);
  EXPECT_LE(r.calm_end, r.end);
  EXPECT_GT(r.calm_end, r.begin);
  EXPECT_LT(r.begin, 65);  // the rest covers the dwell [65, 85)
  EXPECT_GT(r.end, 85);
}

// A wrist creeping at a speed that alternates between 0.8 and 1.3 times the enter threshold
// (below leave): the hysteresis keeps one rest; without hysteresis (leave = enter) it chatters.
Demonstration creeping_demo() {
  Script s;
  s.phases = {10, 40, 100, 40, 10};
  s.wrist_noise_m = s.angle_noise_rad = s.joint_noise_rad = s.force_noise_n = 0.0;
  Demonstration d = make_demo(s);
  const double enter = SegmentationOptions{}.wrist_linear_speed.enter;
  double x = 0.0;
  for (int k = 50; k < 150; ++k) {
    const double v = ((k - 50) / 12) % 2 == 0 ? 0.8 * enter : 1.3 * enter;
    x += v / kRate;
    d.hands[0].X_WWrist[static_cast<std::size_t>(k)].translation().y() += x;
  }
  for (int k = 150; k < 200; ++k)
    d.hands[0].X_WWrist[static_cast<std::size_t>(k)].translation().y() += x;
  return d;
}

TEST(Segmenter, HysteresisPreventsChatteringAtTheThreshold) {
  const Demonstration d = creeping_demo();
  SegmentationOptions o;
  o.min_segment_s = 0.0;
  o.wrist_linear_speed.leave = 2.0 * o.wrist_linear_speed.enter;
  const Segmentation with = segment(d, o);
  int interior = 0;
  for (const RestPhase& r : with.rests) interior += r.interior ? 1 : 0;
  EXPECT_EQ(interior, 1);
  EXPECT_EQ(with.boundaries.size(), 1u);

  o.wrist_linear_speed.leave = o.wrist_linear_speed.enter;
  o.min_rest_s = 0.0;
  const Segmentation without = segment(d, o);
  EXPECT_GE(without.boundaries.size(), 3u) << "the creep should chatter without hysteresis";
}

TEST(Segmenter, MinimumSegmentLengthMergesShortSegments) {
  Script s;
  s.phases = {15, 50, 12, 10, 12, 50, 15};  // a 0.4 s move between two rests
  SegmentationOptions o;
  o.min_segment_s = 0.0;
  const Segmentation all = segment(make_demo(s), o);
  EXPECT_EQ(all.boundaries.size(), 2u);
  o.min_segment_s = 1.2;
  const Segmentation merged = segment(make_demo(s), o);
  ASSERT_EQ(merged.boundaries.size(), 1u);
  EXPECT_EQ(merged.stats.merged_segments, 1);
  for (const Segment& seg : merged.segments) EXPECT_GE(seg.end - seg.begin, 30);
  // The kept boundary lies in one of the two rests.
  const int b = merged.boundaries[0];
  EXPECT_TRUE((b >= 60 && b <= 82) || (b >= 82 && b <= 104)) << b;
}

TEST(Segmenter, MinimumRestDurationIgnoresBriefPauses) {
  Script s;
  s.phases = {15, 50, 3, 50, 15};  // 0.12 s dwell: the slowdown around it is a brief pause
  SegmentationOptions o;
  o.min_rest_s = 0.6;
  const Segmentation seg = segment(make_demo(s), o);
  EXPECT_TRUE(seg.boundaries.empty());
  EXPECT_EQ(seg.status, SegmentationStatus::kNoBoundary);
  EXPECT_EQ(seg.segment_count(), 1);
}

TEST(Segmenter, MissingSamplesAreNeverAssumedAtRest) {
  Script s;
  s.phases = {15, 50, 30, 50, 15};
  Demonstration d = make_demo(s);
  // A gap in the middle of the first move and one at the start of the rest [65, 95).
  for (int k = 35; k < 40; ++k) {
    d.hands[0].q_valid[static_cast<std::size_t>(k)] = 0;
    d.hands[0].q[static_cast<std::size_t>(k)].setZero();
  }
  for (int k = 66; k < 68; ++k) {
    d.hands[0].wrist_valid[static_cast<std::size_t>(k)] = 0;
    d.hands[0].X_WWrist[static_cast<std::size_t>(k)].setIdentity();
  }
  const Segmentation seg = segment(d);
  const int h = seg.options.half_window;
  for (int k = 35 - h; k < 40 + h; ++k) EXPECT_EQ(seg.rest[static_cast<std::size_t>(k)], 0) << k;
  for (int k = 66 - h; k < 68 + h; ++k) EXPECT_EQ(seg.rest[static_cast<std::size_t>(k)], 0) << k;
  for (const ActivitySignal& sig : seg.signals) {
    if (sig.name == "right.finger_joints") {
      EXPECT_FALSE(sig.known[37]);
      EXPECT_TRUE(sig.known[37 + 3 + h]);
    }
    if (sig.name == "right.wrist_linear") {
      EXPECT_FALSE(sig.known[67]);
    }
  }
  EXPECT_GT(seg.stats.unknown_samples, 0);
  // The longer part of the rest after the gap still gives the one boundary.
  ASSERT_EQ(seg.boundaries.size(), 1u);
  EXPECT_GT(seg.boundaries[0], 68 + h);
  EXPECT_LT(seg.boundaries[0], 95);
}

TEST(Segmenter, KeypointHandWithMeasuredFingertips) {
  Script s;
  s.phases = {15, 50, 12, 50, 15};
  Demonstration d = make_demo(s);
  HandTrack& h = d.hands[0];
  for (const char* tip : {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "little_tip"}) {
    std::vector<Eigen::Isometry3d> X(d.num_samples());
    for (std::size_t k = 0; k < X.size(); ++k) {
      Eigen::Isometry3d X_WristTip = Eigen::Isometry3d::Identity();
      // Fingers curl with the joint angles: the tip moves 8 cm per radian in the wrist frame.
      X_WristTip.translation() = Eigen::Vector3d(0.08 + 0.08 * h.q[k][0], 0.0, 0.0);
      X[k] = h.X_WWrist[k] * X_WristTip;
    }
    h.measured_frames[tip] = X;
  }
  h.q.clear();
  h.q_valid.clear();
  h.forces.clear();
  h.forces_valid.clear();
  h.force_channels.clear();
  const Segmentation seg = segment(d);
  ASSERT_EQ(seg.signals.size(), 3u);
  EXPECT_EQ(seg.signals[0].name, "right.fingertips");
  expect_boundaries_near(seg, rest_middles(s));
}

TEST(Segmenter, DeterministicAndJson) {
  Script s;
  s.phases = {15, 50, 12, 50, 15};
  Demonstration d = make_demo(s);
  d.hands[0].q_valid[30] = 0;
  const Segmentation a = segment(d);
  const Segmentation b = segment(d);
  const auto ja = to_json(a), jb = to_json(b);
  EXPECT_EQ(ja.dump(), jb.dump());
  EXPECT_EQ(ja["segment_count"], 2);
  EXPECT_EQ(ja["segments"].size(), 2u);
  EXPECT_EQ(ja["rest"].size(), d.num_samples());
  EXPECT_EQ(ja["activity"].size(), d.num_samples());
  EXPECT_EQ(ja["signals"].size(), 4u);
  EXPECT_TRUE(ja["signals"][0]["speed"][30].is_null());
  EXPECT_TRUE(ja["signals"][0]["normalised"][0].is_null());  // edge: window incomplete
  EXPECT_EQ(ja["status"], "ok");
  EXPECT_EQ(ja["options"]["boundary"], "rest_middle");
}

TEST(Segmenter, BadInputNamesTheDemonstration) {
  Script s;
  s.phases = {15, 50, 15};
  Demonstration empty = make_demo(s, "empty_demo");
  empty.t.clear();
  empty.hands.clear();
  try {
    segment(empty);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty_demo"), std::string::npos) << e.what();
  }
  Demonstration no_wrist = make_demo(s, "no_wrist_demo");
  no_wrist.hands[0].X_WWrist.clear();
  no_wrist.hands[0].wrist_valid.clear();
  try {
    segment(no_wrist);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_wrist_demo"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("wrist"), std::string::npos) << e.what();
  }
  Demonstration no_fingers = make_demo(s, "no_fingers");
  no_fingers.hands[0].q.clear();
  no_fingers.hands[0].q_valid.clear();
  EXPECT_THROW(segment(no_fingers), InputError);

  SegmentationOptions o;
  o.force_rate.leave = 0.5 * o.force_rate.enter;
  try {
    segment(make_demo(s), o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("force_rate"), std::string::npos) << e.what();
  }
  o = {};
  o.half_window = 0;
  EXPECT_THROW(o.validate(), InputError);
  o = {};
  o.min_rest_s = -1.0;
  EXPECT_THROW(o.validate(), InputError);
}

Segmentation with_count(const std::string& name, int count, const std::string& task = "t") {
  Segmentation s;
  s.demonstration = name;
  s.task = task;
  s.segments.resize(static_cast<std::size_t>(count));
  return s;
}

TEST(Consistency, KeepsTheLargestSubset) {
  const std::vector<Segmentation> set = {with_count("a", 4), with_count("b", 4), with_count("c", 3),
                                         with_count("d", 4), with_count("e", 5)};
  const ConsistencyResult c = select_consistent(set);
  EXPECT_EQ(c.segment_count, 4);
  EXPECT_EQ(c.kept, (std::vector<std::size_t>{0, 1, 3}));
  ASSERT_EQ(c.rejected.size(), 2u);
  EXPECT_EQ(c.rejected[0].name, "c");
  EXPECT_EQ(c.rejected[0].index, 2u);
  EXPECT_EQ(c.rejected[0].segment_count, 3);
  EXPECT_EQ(c.rejected[0].reason, "3 segments, the kept subset has 4 (3 of 5 demonstrations)");
  EXPECT_EQ(c.rejected[1].name, "e");
  EXPECT_EQ(c.histogram.at(4), 3);
  const auto j = to_json(c);
  EXPECT_EQ(j["rejected"].size(), 2u);
  EXPECT_EQ(j["histogram"]["4"], 3);
}

TEST(Consistency, TiesGoToTheMedianThenTheLargerCount) {
  // sizes: 2 -> 2, 5 -> 2, 3 -> 1; median of {2,2,3,5,5} is 3: 2 is closer.
  ConsistencyResult c =
      select_consistent({with_count("a", 5), with_count("b", 2), with_count("c", 3),
                         with_count("d", 5), with_count("e", 2)});
  EXPECT_EQ(c.segment_count, 2);
  EXPECT_EQ(c.kept, (std::vector<std::size_t>{1, 4}));
  // sizes: 3 -> 2, 5 -> 2, 4 -> 1; median 4 is equally far from 3 and 5: the larger wins.
  c = select_consistent({with_count("a", 3), with_count("b", 5), with_count("c", 4),
                         with_count("d", 3), with_count("e", 5)});
  EXPECT_EQ(c.segment_count, 5);
  c = select_consistent({with_count("only", 1)});
  EXPECT_EQ(c.segment_count, 1);
  EXPECT_TRUE(c.rejected.empty());
}

TEST(Consistency, BadInput) {
  EXPECT_THROW(select_consistent({}), InputError);
  try {
    select_consistent({with_count("a", 2, "spoon-lift"), with_count("b", 2, "bottle-open")});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'b'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bottle-open"), std::string::npos) << e.what();
  }
  EXPECT_THROW(segment_task({}), InputError);
  Script s;
  s.phases = {15, 50, 12, 50, 15};
  std::vector<Demonstration> demos = {make_demo(s, "d0", "x"), make_demo(s, "d1", "y")};
  EXPECT_THROW(segment_task(demos), InputError);
  demos[1] = make_demo(s, "broken_one", "x");
  demos[1].hands[0].X_WWrist.clear();
  demos[1].hands[0].wrist_valid.clear();
  try {
    segment_task(demos);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken_one"), std::string::npos) << e.what();
  }
  demos[1] = make_demo(s, "d1", "x");
  const TaskSegmentation ts = segment_task(demos);
  EXPECT_EQ(ts.consistency.segment_count, 2);
  EXPECT_EQ(ts.consistency.kept.size(), 2u);
  EXPECT_EQ(to_json(ts)["segmentations"].size(), 2u);
}

TEST(Scoring, PrecisionRecallOnHandMadeLists) {
  BoundaryScore s = score_boundaries({80, 10, 30, 52}, {11, 50, 70}, 2);
  EXPECT_EQ(s.true_positives, 2);
  EXPECT_EQ(s.false_positives, 2);
  EXPECT_EQ(s.false_negatives, 1);
  EXPECT_DOUBLE_EQ(s.precision, 0.5);
  EXPECT_DOUBLE_EQ(s.recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.f1, 2.0 * 0.5 * (2.0 / 3.0) / (0.5 + 2.0 / 3.0));
  EXPECT_EQ(s.matches, (std::vector<std::pair<int, int>>{{10, 11}, {52, 50}}));
  // One-to-one: two found near one true boundary count once.
  s = score_boundaries({10, 11}, {10}, 2);
  EXPECT_EQ(s.true_positives, 1);
  EXPECT_EQ(s.false_positives, 1);
  EXPECT_DOUBLE_EQ(s.precision, 0.5);
  EXPECT_DOUBLE_EQ(s.recall, 1.0);
  // Maximum matching: 12 could take 10 or 14; the sweep gives both true boundaries a partner.
  s = score_boundaries({9, 12}, {10, 14}, 2);
  EXPECT_EQ(s.true_positives, 2);
  // Tolerance is inclusive.
  EXPECT_EQ(score_boundaries({13}, {10}, 3).true_positives, 1);
  EXPECT_EQ(score_boundaries({14}, {10}, 3).true_positives, 0);
  s = score_boundaries({}, {}, 2);
  EXPECT_DOUBLE_EQ(s.precision, 1.0);
  EXPECT_DOUBLE_EQ(s.recall, 1.0);
  EXPECT_DOUBLE_EQ(s.f1, 1.0);
  s = score_boundaries({}, {5}, 2);
  EXPECT_DOUBLE_EQ(s.precision, 1.0);
  EXPECT_DOUBLE_EQ(s.recall, 0.0);
  EXPECT_DOUBLE_EQ(s.f1, 0.0);
  EXPECT_THROW(score_boundaries({1}, {1}, -1), InputError);
}

TEST(Scoring, PoolAndTruth) {
  const BoundaryScore p =
      pool({score_boundaries({10, 30}, {10, 31}, 2), score_boundaries({5}, {20, 40}, 2)});
  EXPECT_EQ(p.true_positives, 2);
  EXPECT_EQ(p.false_positives, 1);
  EXPECT_EQ(p.false_negatives, 2);
  EXPECT_DOUBLE_EQ(p.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(p.recall, 0.5);
  EXPECT_THROW(pool({}), InputError);
  EXPECT_THROW(pool({score_boundaries({}, {}, 1), score_boundaries({}, {}, 2)}), InputError);

  dexpbd::capture::synth::GroundTruth truth;
  truth.name = "x";
  truth.samples = 100;
  truth.segments.resize(3);
  truth.begin_sample = {0, 40, 70};
  truth.end_sample = {40, 70, 99};
  Segmentation seg = with_count("x", 3);
  seg.num_samples = 100;
  seg.boundaries = {41, 75};
  const BoundaryScore s = score_against_truth(seg, truth);
  EXPECT_EQ(s.truth, (std::vector<int>{40, 70}));
  EXPECT_EQ(s.true_positives, 1);
  EXPECT_EQ(s.found_segments, 3);
  EXPECT_EQ(s.true_segments, 3);
  EXPECT_EQ(to_json(s)["recall"], 0.5);
  seg.num_samples = 99;
  EXPECT_THROW(score_against_truth(seg, truth), InputError);
}

// End to end: the simulated rig records six demonstrations of a task; import and segment them
// with the default options and score them against the simulator's ground truth.
struct EndToEndRun {
  TaskSegmentation segmentation;
  std::vector<BoundaryScore> scores;
  BoundaryScore pooled;
};

EndToEndRun run_end_to_end(const std::string& task) {
  const fs::path out = fs::temp_directory_path() /
                       ("dexpbd_segmentation_test_" + std::to_string(::getpid()) + "_" + task);
  fs::remove_all(out);
  dexpbd::capture::synth::SynthOptions options;
  options.task = task;
  options.demos = 6;
  options.seed = 1;
  options.objects_root = fs::path(DEXPBD_DATASETS_DIR) / "objects";
  std::printf("synthesising %s, %d demonstrations, seed %llu\n", task.c_str(), options.demos,
              static_cast<unsigned long long>(options.seed));
  const auto synth = dexpbd::capture::synth::synthesize(options, out);
  dexpbd::capture::ImportOptions import_options;
  import_options.objects_root = options.objects_root;
  import_options.contacts = false;  // segmentation does not read contacts
  std::vector<Demonstration> demos;
  std::vector<dexpbd::capture::synth::GroundTruth> truths;
  for (const auto& s : synth) {
    demos.push_back(dexpbd::capture::import_session_file(s.session, import_options));
    truths.push_back(dexpbd::capture::synth::load_ground_truth(s.ground_truth));
  }
  fs::remove_all(out);
  EndToEndRun run;
  run.segmentation = segment_task(demos);
  for (std::size_t i = 0; i < demos.size(); ++i) {
    run.scores.push_back(score_against_truth(run.segmentation.segmentations[i], truths[i]));
    std::printf("%s: %s\n", demos[i].name.c_str(), to_json(run.scores.back()).dump().c_str());
  }
  run.pooled = pool(run.scores);
  std::printf("%s pooled: precision %.3f recall %.3f f1 %.3f (tp %d fp %d fn %d)\n", task.c_str(),
              run.pooled.precision, run.pooled.recall, run.pooled.f1, run.pooled.true_positives,
              run.pooled.false_positives, run.pooled.false_negatives);
  return run;
}

TEST(EndToEnd, SpoonLiftSegmentsMatchTheGroundTruth) {
  const EndToEndRun run = run_end_to_end("spoon-lift");
  for (const BoundaryScore& s : run.scores) EXPECT_EQ(s.found_segments, s.true_segments);
  EXPECT_TRUE(run.segmentation.consistency.rejected.empty());
  // 1.000 since the scripts' motions are perceptible up to the rests (docs/synth_tasks.md);
  // 0.833 before, see docs/segmentation.md#measured.
  EXPECT_GE(run.pooled.recall, 0.9);
}

TEST(EndToEnd, BottleOpenSegmentCounts) {
  const EndToEndRun run = run_end_to_end("bottle-open");
  for (const BoundaryScore& s : run.scores) EXPECT_EQ(s.found_segments, s.true_segments);
  EXPECT_TRUE(run.segmentation.consistency.rejected.empty());
  // Boundary positions: offsets of 2-5 samples from the scripted dwells' middles
  // (docs/segmentation.md#measured), so only the structure is required here.
  EXPECT_EQ(run.segmentation.consistency.segment_count, 5);
}

TEST(EndToEnd, BottleFridgeSegmentCounts) {
  const EndToEndRun run = run_end_to_end("bottle-fridge");
  for (const BoundaryScore& s : run.scores) EXPECT_EQ(s.found_segments, s.true_segments);
  EXPECT_TRUE(run.segmentation.consistency.rejected.empty());
  EXPECT_EQ(run.segmentation.consistency.segment_count, 5);
}

}  // namespace
