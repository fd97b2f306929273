// The simulated devices of `dexpbd synth`: every written log parses strictly, the sensor models
// stay within their documented error bounds, output is deterministic, the ground truth round
// trips, and synth -> import reproduces the true hand frames and contacts.
#include "dexpbd/capture/synth.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <numbers>
#include <set>
#include <sstream>

#include "../test_util.hpp"
#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/capture/devices.hpp"
#include "dexpbd/capture/hand_frames.hpp"
#include "dexpbd/capture/import.hpp"
#include "dexpbd/capture/session.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/se3.hpp"

namespace dexpbd::capture::synth {
namespace {

namespace fs = std::filesystem;
const fs::path kObjects = fs::path(DEXPBD_DATASETS_DIR) / "objects";
constexpr double kDeg = std::numbers::pi / 180.0;

// A small scripted demonstration: the right hand moves above the table flexing every finger
// and pressing with its ten tactile channels in load/unload cycles; the left hand rests; a
// spoon slides slowly on the table, away from both palms.
class TestScript : public TaskScript {
 public:
  explicit TestScript(double duration = 4.0) : duration_(duration) {
    TrueHandInfo right;
    right.hand.side = core::HandSide::kRight;
    right.hand.hand_length = 0.19;
    right.hand.hand_breadth = 0.085;
    right.force_channels = {"thumb_distal",   "index_distal", "middle_distal",  "ring_distal",
                            "little_distal",  "index_middle", "index_proximal", "palm",
                            "thumb_proximal", "middle_middle"};
    TrueHandInfo left;
    left.hand.side = core::HandSide::kLeft;
    left.hand.hand_length = 0.185;
    left.hand.hand_breadth = 0.082;
    left.force_channels = right.force_channels;
    hands_ = {right, left};
    objects_ = {{"spoon", "031_spoon"}};
    table_.X_WT.translation() = Eigen::Vector3d(0.8, 0.0, 0.73);
    segments_ = {{"move", 0.0, duration_ / 2, {}},
                 {"press", duration_ / 2, duration_, {{"spoon", "table"}}}};
  }
  std::string task() const override { return "test-task"; }
  double duration() const override { return duration_; }
  TrueState state(double t) const override {
    TrueState s;
    const double w = 2.0 * std::numbers::pi / duration_;
    Eigen::VectorXd q = Eigen::VectorXd::Zero(20);
    const double flex = 0.5 * (1.0 - std::cos(w * t));  // 0 .. 1, rest at the ends
    q(0) = 0.6 * flex;                                  // thumb rotation
    q(1) = 0.3 * flex - 0.1;                            // thumb abduction
    q(2) = 0.4 * flex;
    q(3) = 0.5 * flex;
    for (int f = 0; f < 4; ++f) {
      q(4 + 4 * f) = 1.0 * flex + 0.05 * f;
      q(5 + 4 * f) = f == 1 ? 0.0 : (f == 0 ? 0.1 : -0.1 * f) * (1.0 - flex);
      q(6 + 4 * f) = 1.2 * flex;
      q(7 + 4 * f) = 0.6 * flex;
    }
    Eigen::Isometry3d X_WRight = Eigen::Isometry3d::Identity();
    X_WRight.translation() =
        Eigen::Vector3d(0.6 + 0.1 * std::sin(w * t), -0.3 + 0.05 * std::sin(2 * w * t), 0.95);
    X_WRight.linear() =
        Eigen::AngleAxisd(0.4 * std::sin(w * t), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
        Eigen::AngleAxisd(0.3 * flex, Eigen::Vector3d::UnitX()).toRotationMatrix();
    Eigen::Isometry3d X_WLeft = Eigen::Isometry3d::Identity();
    X_WLeft.translation() = Eigen::Vector3d(0.6, 0.35, 0.9);
    Eigen::VectorXd q_left = Eigen::VectorXd::Constant(20, 0.1);
    q_left(9) = 0.0;  // middle abduction: the glove's reference
    s.q = {q, q_left};
    s.X_WWrist = {X_WRight, X_WLeft};
    Eigen::VectorXd f(10);
    for (int c = 0; c < 10; ++c) {
      const double phase = std::sin(3.0 * w * t + 0.4 * c);
      f(c) = (1.0 + 0.5 * c) * std::max(0.0, phase) * flex;
    }
    s.forces = {f, Eigen::VectorXd::Zero(10)};
    Eigen::Isometry3d X_WSpoon = Eigen::Isometry3d::Identity();
    X_WSpoon.translation() = Eigen::Vector3d(1.0 + 0.05 * flex, 0.1, 0.7306);
    X_WSpoon.linear() =
        Eigen::Quaterniond(0.17260924611813727, 0.0, 0.0, -0.9849903797268927).toRotationMatrix();
    s.X_WO = {X_WSpoon};
    return s;
  }
  const std::vector<TrueHandInfo>& hands() const override { return hands_; }
  const std::vector<TrueObjectInfo>& objects() const override { return objects_; }
  const core::SceneTable& table() const override { return table_; }
  const std::vector<core::SceneObstacle>& obstacles() const override { return obstacles_; }
  const std::vector<TrueSegment>& segments() const override { return segments_; }
  core::Json parameters() const override { return {{"duration", duration_}}; }

 private:
  double duration_;
  std::vector<TrueHandInfo> hands_;
  std::vector<TrueObjectInfo> objects_;
  core::SceneTable table_;
  std::vector<core::SceneObstacle> obstacles_;
  std::vector<TrueSegment> segments_;
};

fs::path scratch(const std::string& name) {
  // One folder per process: ctest runs the tests of this binary in parallel processes.
  const fs::path dir =
      fs::temp_directory_path() / ("dexpbd_synth_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

SynthDemo record(const TaskScript& script, const fs::path& dir, const SynthOptions& options) {
  core::ObjectLibrary objects(kObjects);
  return record_demo(script, "test_000", 0, options, objects, dir);
}

// Every device log of a session, parsed strictly.
struct ParsedSession {
  Session session;
  std::map<std::string, GloveLog> gloves;     // by side
  std::map<std::string, TactileLog> tactile;  // by side
  TrackerLog tracker;
  VisionLog vision;
};

ParsedSession parse_all(const fs::path& session_file) {
  ParsedSession p;
  p.session = load_session(session_file);
  const Session& s = p.session;
  std::set<int> stations;
  for (const HandSource& h : s.hands) stations.insert(h.station);
  for (const HandSource& h : s.hands) {
    const std::string side = core::to_string(h.hand.side);
    if (h.glove) {
      p.gloves[side] = h.glove->format == GloveSource::Format::kRaw
                           ? read_glove_raw(s.resolve(h.glove->file),
                                            load_glove_calibration(s.resolve(h.glove->calibration)))
                           : read_glove_export(s.resolve(h.glove->file));
    }
    if (h.tactile) {
      p.tactile[side] = read_tactile(s.resolve(h.tactile->file),
                                     load_tactile_calibration(s.resolve(h.tactile->calibration)));
    }
  }
  const TrackerSource& tracker = s.trackers.at(0);
  p.tracker = tracker.format == TrackerSource::Format::kFastrakAscii
                  ? read_fastrak_ascii(s.resolve(tracker.file), tracker.unit, stations)
                  : read_liberty_csv(s.resolve(tracker.file), tracker.unit, stations);
  std::set<std::string> labels;
  for (const TrackedObject& o : s.vision->objects) labels.insert(o.label);
  p.vision = read_vision_csv(s.resolve(s.vision->file), labels);
  return p;
}

double clamp_time(const TaskScript& script, double t) {
  return std::clamp(t, 0.0, script.duration());
}

class SynthDevices : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    script_ = new TestScript(4.0);
    options_ = new SynthOptions;
    options_->seed = 7;
    options_->sensors.vision_occlusion_radius_m = 0.0;
    options_->sensors.vision_dropout = 0.2;
    dir_ = new fs::path(scratch("devices"));
    demo_ = new SynthDemo(record(*script_, *dir_, *options_));
    parsed_ = new ParsedSession(parse_all(demo_->session));
  }
  static void TearDownTestSuite() {
    delete parsed_;
    delete demo_;
    fs::remove_all(*dir_);
    delete dir_;
    delete options_;
    delete script_;
  }
  static TestScript* script_;
  static SynthOptions* options_;
  static fs::path* dir_;
  static SynthDemo* demo_;
  static ParsedSession* parsed_;
};
TestScript* SynthDevices::script_ = nullptr;
SynthOptions* SynthDevices::options_ = nullptr;
fs::path* SynthDevices::dir_ = nullptr;
SynthDemo* SynthDevices::demo_ = nullptr;
ParsedSession* SynthDevices::parsed_ = nullptr;

TEST_F(SynthDevices, EveryLogParsesStrictlyWithNothingRejected) {
  const ParsedSession& p = *parsed_;
  ASSERT_EQ(p.session.hands.size(), 2u);
  ASSERT_EQ(p.gloves.size(), 2u);
  ASSERT_EQ(p.tactile.size(), 2u);
  // Right hand: raw log + calibration; left hand: calibrated export (+ .header).
  for (const HandSource& h : p.session.hands) {
    ASSERT_TRUE(h.glove.has_value());
    EXPECT_EQ(h.glove->format, h.hand.side == core::HandSide::kRight
                                   ? GloveSource::Format::kRaw
                                   : GloveSource::Format::kExport);
  }
  std::vector<const ParseReport*> reports{&p.tracker.report, &p.vision.report};
  for (const auto& [side, log] : p.gloves) reports.push_back(&log.report);
  for (const auto& [side, log] : p.tactile) reports.push_back(&log.report);
  for (const ParseReport* r : reports) {
    EXPECT_GT(r->read, 50) << r->file;
    EXPECT_EQ(r->rejected, 0) << r->file;
    EXPECT_EQ(r->repaired, 0) << r->file;
  }
  // 90 Hz glove, 60 Hz per Fastrak station, 100 Hz tactile over the 4 s + 2 x 0.25 s recording.
  EXPECT_NEAR(static_cast<double>(p.gloves.at("right").q.t.size()), 4.5 * 90, 2);
  EXPECT_NEAR(static_cast<double>(p.tracker.X_TrackerSensor.at(1).t.size()), 4.5 * 60, 2);
  EXPECT_NEAR(static_cast<double>(p.tactile.at("left").forces.t.size()), 4.5 * 100, 2);
  EXPECT_EQ(p.session.start_s, 0.0);
  EXPECT_NEAR(*p.session.end_s, 4.0, 1e-12);
  EXPECT_EQ(p.session.rate_hz, 25.0);
  EXPECT_TRUE(p.session.table.has_value());
  for (const fs::path& f : demo_->files) EXPECT_TRUE(fs::exists(f)) << f;
}

TEST_F(SynthDevices, GloveAnglesMatchTruthWithinQuantisationAndNoise) {
  for (const HandSource& h : parsed_->session.hands) {
    const std::string side = core::to_string(h.hand.side);
    const std::size_t hand = h.hand.side == core::HandSide::kRight ? 0 : 1;
    const GloveLog& log = parsed_->gloves.at(side);
    double sum = 0.0, worst = 0.0;
    long n = 0;
    for (std::size_t i = 0; i < log.q.t.size(); ++i) {
      const double t = log.q.t[i] + h.glove->clock_offset_s;
      const Eigen::VectorXd q = script_->state(clamp_time(*script_, t)).q[hand];
      for (int j = 0; j < 20; ++j) {
        const double e = log.q.values[i](j) - q(j);
        sum += e * e;
        worst = std::max(worst, std::abs(e));
        ++n;
      }
    }
    const double rms = std::sqrt(sum / static_cast<double>(n));
    EXPECT_LT(rms, 1.0 * kDeg) << side;
    EXPECT_GT(rms, 0.05 * kDeg) << side << ": the glove should be noisy";
    EXPECT_LT(worst, 3.0 * kDeg) << side;
  }
}

TEST_F(SynthDevices, TrackerPosesMatchTheTrueWristAfterCalibration) {
  const TrackerSource& tracker = parsed_->session.trackers.at(0);
  EXPECT_EQ(tracker.format, TrackerSource::Format::kFastrakAscii);
  EXPECT_EQ(tracker.unit, LengthUnit::kInch);
  for (const HandSource& h : parsed_->session.hands) {
    const std::size_t hand = h.hand.side == core::HandSide::kRight ? 0 : 1;
    const PoseStream X_WWrist = apply_tracker_calibration(
        parsed_->tracker.X_TrackerSensor.at(h.station), tracker.X_WTracker, h.X_SensorWrist);
    double sum_p = 0.0, sum_r = 0.0;
    for (std::size_t i = 0; i < X_WWrist.t.size(); ++i) {
      const double t = X_WWrist.t[i] + tracker.clock_offset_s;
      const Eigen::Isometry3d X = script_->state(clamp_time(*script_, t)).X_WWrist[hand];
      sum_p += (X_WWrist.values[i].translation() - X.translation()).squaredNorm();
      sum_r += std::pow(core::rotation_distance(X_WWrist.values[i].linear(), X.linear()), 2);
    }
    const double n = static_cast<double>(X_WWrist.t.size());
    // Per-axis noise 0.8 mm and 0.15 deg: 3-D RMS 1.4 mm and 0.26 deg.
    EXPECT_LT(std::sqrt(sum_p / n), 0.003);
    EXPECT_GT(std::sqrt(sum_p / n), 0.0008);
    EXPECT_LT(std::sqrt(sum_r / n), 0.5 * kDeg);
  }
  // The transmitter is under the table top; the sensor a few cm from the wrist.
  EXPECT_LT(tracker.X_WTracker.translation().z(), 0.73);
  for (const HandSource& h : parsed_->session.hands) {
    const double d = h.X_SensorWrist.translation().norm();
    EXPECT_GT(d, 0.02);
    EXPECT_LT(d, 0.06);
  }
}

TEST_F(SynthDevices, TactileForcesWithinTheHysteresisBound) {
  const double h = options_->sensors.tactile_hysteresis;
  for (const HandSource& source : parsed_->session.hands) {
    const std::string side = core::to_string(source.hand.side);
    const std::size_t hand = source.hand.side == core::HandSide::kRight ? 0 : 1;
    const TactileLog& log = parsed_->tactile.at(side);
    const std::vector<TactileChannel> calibration =
        load_tactile_calibration(parsed_->session.resolve(source.tactile->calibration));
    EXPECT_EQ(log.segments, script_->hands()[hand].force_channels);
    long n = 0, outside = 0;
    double excess_sum = 0.0;
    for (std::size_t i = 0; i < log.forces.t.size(); ++i) {
      const double t = log.forces.t[i] + source.tactile->clock_offset_s;
      const Eigen::VectorXd f = script_->state(clamp_time(*script_, t)).forces[hand];
      for (int c = 0; c < kTactileChannels; ++c) {
        const double read = log.forces.values[i](c);
        // Hysteresis (relative, unloading reads high) + ADC noise (1.5 counts RMS, 4 sigma) and
        // quantisation through the local slope of the calibration + timing.
        const TactileChannel& ch = calibration[static_cast<std::size_t>(c)];
        double counts = ch.adc.front();
        for (std::size_t k = 1; k < ch.adc.size(); ++k) {
          if (ch.newtons[k] <= read) counts = ch.adc[k];
        }
        const double slope_band = ch.force(counts + 7.0) - ch.force(std::max(0.0, counts - 7.0));
        const double bound = h * f(c) + slope_band + 0.02 + 0.02 * f(c);
        ++n;
        if (std::abs(read - f(c)) > bound) ++outside;
        excess_sum += read - f(c);
      }
    }
    EXPECT_LT(static_cast<double>(outside), 0.005 * static_cast<double>(n)) << side;
    if (hand == 0) {
      EXPECT_GT(excess_sum, 0.0) << "unloading reads high on average";
    }
  }
}

TEST_F(SynthDevices, VisionDropoutsNearTheOptionAndPosesNearTruth) {
  const VisionSource& vision = *parsed_->session.vision;
  ASSERT_EQ(vision.objects.size(), 1u);
  EXPECT_EQ(vision.objects[0].name, "spoon");
  EXPECT_EQ(vision.objects[0].object_id, "031_spoon");
  const ObjectDetections& det = parsed_->vision.objects.at(vision.objects[0].label);
  const double frames = 4.5 * 30 + 1;
  const double missing = 1.0 - static_cast<double>(det.X_CameraObject.t.size()) / frames;
  EXPECT_NEAR(missing, options_->sensors.vision_dropout, 0.09);
  double sum = 0.0;
  for (std::size_t i = 0; i < det.X_CameraObject.t.size(); ++i) {
    const double t = det.X_CameraObject.t[i] + vision.clock_offset_s;
    const Eigen::Isometry3d X = script_->state(clamp_time(*script_, t)).X_WO[0];
    sum += (vision.X_WCamera * det.X_CameraObject.values[i])
               .translation()
               .
               operator-(X.translation())
               .squaredNorm();
    EXPECT_GT(det.confidence[i], 0.8);
  }
  // 2 mm per axis: 3.5 mm 3-D RMS.
  EXPECT_LT(std::sqrt(sum / static_cast<double>(det.X_CameraObject.t.size())), 0.006);
}

TEST_F(SynthDevices, GroundTruthRoundTrips) {
  const GroundTruth truth = load_ground_truth(demo_->ground_truth);
  EXPECT_EQ(truth.name, "test_000");
  EXPECT_EQ(truth.task, "test-task");
  ASSERT_EQ(truth.segments.size(), 2u);
  EXPECT_EQ(truth.segments[1].name, "press");
  EXPECT_DOUBLE_EQ(truth.segments[1].begin_s, 2.0);
  ASSERT_EQ(truth.segments[1].intended_contacts.size(), 1u);
  EXPECT_EQ(truth.segments[1].intended_contacts[0].first, "spoon");
  EXPECT_EQ(truth.begin_sample[1], 50);
  EXPECT_EQ(truth.end_sample[1], 100);
  EXPECT_EQ(truth.samples, 101);
  EXPECT_EQ(truth.parameters["duration"], 4.0);
  EXPECT_EQ(truth.demonstration, demo_->truth_demo);

  const Demonstration demo = load_demonstration(truth.demonstration);
  ASSERT_EQ(demo.num_samples(), 101u);
  EXPECT_NEAR(demo.t[50], 2.0, 1e-12);
  ASSERT_EQ(demo.hands.size(), 2u);
  EXPECT_EQ(demo.hands[0].name, "right");
  EXPECT_EQ(demo.hands[0].force_channels.size(), 10u);
  const TrueState s = script_->state(demo.t[30]);
  EXPECT_LT((demo.hands[0].q[30] - s.q[0]).norm(), 1e-12);
  EXPECT_LT((demo.objects[0].X_WO[30].translation() - s.X_WO[0].translation()).norm(), 1e-12);
  // The spoon rests on the table: the truth has spoon-table contacts.
  const auto touching =
      std::count_if(demo.contacts.begin(), demo.contacts.end(), [](const auto& c) {
        return (c.a == "spoon" && c.b == "table") || (c.a == "table" && c.b == "spoon");
      });
  EXPECT_GT(touching, 0);
}

TEST_F(SynthDevices, LoadGroundTruthNamesFileAndElementOnBadInput) {
  const fs::path dir = scratch("bad_truth");
  fs::create_directories(dir);
  core::Json j = core::read_json_file(demo_->ground_truth);
  j["segments"][1]["begin_sample"] = "ten";
  core::write_json_file_atomic(j, dir / "truth.json");
  try {
    load_ground_truth(dir / "truth.json");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("truth.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("segments[1]"), std::string::npos) << e.what();
  }
  j = core::read_json_file(demo_->ground_truth);
  j.erase("task");
  core::write_json_file_atomic(j, dir / "truth.json");
  EXPECT_THROW(load_ground_truth(dir / "truth.json"), InputError);
}

TEST(Synth, SameSeedSameBytesDifferentSeedDifferentNoise) {
  const TestScript script(2.0);
  SynthOptions options;
  options.seed = 11;
  const SynthDemo a = record(script, scratch("det_a"), options);
  const SynthDemo b = record(script, scratch("det_b"), options);
  ASSERT_EQ(a.files.size(), b.files.size());
  for (std::size_t i = 0; i < a.files.size(); ++i) {
    EXPECT_EQ(a.files[i].filename(), b.files[i].filename());
    EXPECT_EQ(slurp(a.files[i]), slurp(b.files[i])) << a.files[i].filename();
  }
  options.seed = 12;
  const SynthDemo c = record(script, scratch("det_c"), options);
  for (const char* name : {"fastrak.txt", "glove_right.txt", "tactile_right.txt", "vision.csv"}) {
    EXPECT_NE(slurp(a.directory / name), slurp(c.directory / name)) << name;
  }
  // The noise-free truth does not depend on the sensor seed.
  EXPECT_EQ(load_demonstration(a.truth_demo).contacts.size(),
            load_demonstration(c.truth_demo).contacts.size());
}

TEST(Synth, LibertyCsvAndOptionFormatsParse) {
  const TestScript script(1.5);
  SynthOptions options;
  options.sensors.tracker_format = SensorOptions::TrackerFormat::kLiberty;
  options.sensors.right_glove = SensorOptions::GloveFormat::kExport;
  options.sensors.left_glove = SensorOptions::GloveFormat::kRaw;
  const SynthDemo demo = record(script, scratch("liberty"), options);
  const ParsedSession p = parse_all(demo.session);
  const TrackerSource& tracker = p.session.trackers.at(0);
  EXPECT_EQ(tracker.format, TrackerSource::Format::kLibertyCsv);
  EXPECT_EQ(tracker.unit, LengthUnit::kCentimetre);
  EXPECT_EQ(p.tracker.report.rejected, 0);
  EXPECT_EQ(p.tracker.report.repaired, 0);
  EXPECT_NEAR(static_cast<double>(p.tracker.X_TrackerSensor.at(2).t.size()), 2.0 * 240, 2);
  for (const HandSource& h : p.session.hands) {
    EXPECT_EQ(h.glove->format, h.hand.side == core::HandSide::kRight ? GloveSource::Format::kExport
                                                                     : GloveSource::Format::kRaw);
  }
  const PoseStream X_WWrist = apply_tracker_calibration(
      p.tracker.X_TrackerSensor.at(1), tracker.X_WTracker, p.session.hands[0].X_SensorWrist);
  double sum = 0.0;
  for (std::size_t i = 0; i < X_WWrist.t.size(); ++i) {
    const double t = clamp_time(script, X_WWrist.t[i] + tracker.clock_offset_s);
    sum += (X_WWrist.values[i].translation() - script.state(t).X_WWrist[0].translation())
               .squaredNorm();
  }
  EXPECT_LT(std::sqrt(sum / static_cast<double>(X_WWrist.t.size())), 0.003);
}

TEST(Synth, BadOptionsAreInputErrors) {
  SynthOptions options;
  options.objects_root = kObjects;
  options.task = "juggle";
  try {
    synthesize(options, scratch("bad"));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("juggle"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("spoon-lift"), std::string::npos) << e.what();
  }
  options.task = "spoon-lift";
  options.demos = 0;
  EXPECT_THROW(synthesize(options, scratch("bad")), InputError);
}

// fraction of truth contacts (sample, a, b) that the imported demonstration also has
double contact_agreement(const Demonstration& truth, const Demonstration& imported) {
  std::set<std::tuple<int, std::string, std::string>> found;
  for (const ContactSample& c : imported.contacts) found.insert({c.sample, c.a, c.b});
  if (truth.contacts.empty()) return 1.0;
  long agree = 0;
  for (const ContactSample& c : truth.contacts) agree += found.contains({c.sample, c.a, c.b});
  return static_cast<double>(agree) / static_cast<double>(truth.contacts.size());
}

TEST(Synth, SpoonLiftRoundTripThroughImport) {
  SynthOptions options;
  options.task = "spoon-lift";
  options.demos = 1;
  options.seed = 3;
  options.objects_root = kObjects;
  const fs::path out = scratch("spoon_lift");
  const std::vector<SynthDemo> demos = synthesize(options, out);
  ASSERT_EQ(demos.size(), 1u);
  EXPECT_EQ(demos[0].name, "spoon-lift_000");
  EXPECT_EQ(demos[0].directory, out / "spoon-lift_000");
  const ParsedSession parsed = parse_all(demos[0].session);
  EXPECT_EQ(parsed.tracker.report.rejected, 0);
  EXPECT_EQ(parsed.vision.report.rejected, 0);

  ImportOptions import_options;
  import_options.objects_root = kObjects;
  const Demonstration imported = import_session(parsed.session, import_options);
  const Demonstration truth = load_demonstration(demos[0].truth_demo);
  ASSERT_EQ(imported.num_samples(), truth.num_samples());
  for (std::size_t k = 0; k < truth.num_samples(); ++k) {
    ASSERT_NEAR(imported.t[k], truth.t[k], 1e-6);
  }
  // Bound (docs/synth.md#error-budget): wrist 1.4 mm 3-D RMS tracker noise (less after
  // interpolation), 0.26 deg orientation noise over a 0.2 m lever (0.9 mm), glove noise
  // 0.45 deg per joint over three joints and 0.1 m (1.3 mm): fingertips about 2 mm RMS; we
  // require wrist < 3 mm and fingertips < 5 mm RMS; orientation < 0.5 deg for the wrist and
  // palm, < 1.5 deg for the fingertips (three noisy joints: sqrt(3) x 0.45 deg).
  for (const HandTrack& truth_hand : truth.hands) {
    const HandTrack* imported_hand = imported.find_hand(truth_hand.name);
    ASSERT_NE(imported_hand, nullptr) << truth_hand.name;
    const auto truth_frames = hand_frames(truth_hand);
    const auto imported_frames = hand_frames(*imported_hand);
    for (const char* frame : {"wrist", "palm", "thumb_tip", "index_tip", "little_tip"}) {
      const FrameTrack& a = truth_frames.at(frame);
      const FrameTrack& b = imported_frames.at(frame);
      double sum_p = 0.0, sum_r = 0.0;
      long n = 0;
      for (std::size_t k = 0; k < a.X_WF.size(); ++k) {
        if (!a.valid[k] || !b.valid[k]) continue;
        sum_p += (a.X_WF[k].translation() - b.X_WF[k].translation()).squaredNorm();
        sum_r += std::pow(core::rotation_distance(a.X_WF[k].linear(), b.X_WF[k].linear()), 2);
        ++n;
      }
      ASSERT_GT(n, static_cast<long>(0.95 * static_cast<double>(a.X_WF.size()))) << frame;
      const double rms_p = std::sqrt(sum_p / static_cast<double>(n));
      const double rms_r = std::sqrt(sum_r / static_cast<double>(n));
      std::printf("  %s %s: position RMS %.2f mm, orientation RMS %.2f deg\n",
                  truth_hand.name.c_str(), frame, 1000.0 * rms_p, rms_r / kDeg);
      EXPECT_LT(rms_p, std::string(frame) == "wrist" ? 0.003 : 0.005) << truth_hand.name << frame;
      const bool rigid = std::string(frame) == "wrist" || std::string(frame) == "palm";
      EXPECT_LT(rms_r, (rigid ? 0.5 : 1.5) * kDeg) << truth_hand.name << frame;
    }
  }
  const double recall = contact_agreement(truth, imported);
  const double precision = contact_agreement(imported, truth);
  std::printf(
      "  contacts: %zu true, %zu imported; %.0f %% of the true found, %.0f %% of the "
      "imported true\n",
      truth.contacts.size(), imported.contacts.size(), 100.0 * recall, 100.0 * precision);
  EXPECT_GT(recall, 0.7);
  EXPECT_GT(precision, 0.7);
}

// The scripted tasks (bottle-fridge joins the list when its script lands; its Liberty CSV path is
// covered by LibertyCsvAndOptionFormatsParse).
TEST(Synth, EveryScriptedTaskWritesLogsThatParseStrictly) {
  for (const std::string task : {"spoon-lift", "bottle-open"}) {
    SynthOptions options;
    options.task = task;
    options.demos = 1;
    options.seed = 21;
    options.objects_root = kObjects;
    const std::vector<SynthDemo> demos = synthesize(options, scratch("task_" + task));
    ASSERT_EQ(demos.size(), 1u) << task;
    const ParsedSession p = parse_all(demos[0].session);
    std::vector<const ParseReport*> reports{&p.tracker.report, &p.vision.report};
    for (const auto& [side, log] : p.gloves) reports.push_back(&log.report);
    for (const auto& [side, log] : p.tactile) reports.push_back(&log.report);
    for (const ParseReport* r : reports) {
      EXPECT_GT(r->read, 0) << task << " " << r->file;
      EXPECT_EQ(r->rejected, 0) << task << " " << r->file;
      EXPECT_EQ(r->repaired, 0) << task << " " << r->file;
    }
    EXPECT_EQ(p.session.trackers.at(0).format, task == "bottle-fridge"
                                                   ? TrackerSource::Format::kLibertyCsv
                                                   : TrackerSource::Format::kFastrakAscii);
    const GroundTruth truth = load_ground_truth(demos[0].ground_truth);
    EXPECT_EQ(truth.task, task);
    EXPECT_FALSE(truth.segments.empty()) << task;
    EXPECT_EQ(load_demonstration(truth.demonstration).num_samples(),
              static_cast<std::size_t>(truth.samples));
  }
}

TEST(SynthCommand, WritesDemosAndReportAndRejectsBadArguments) {
  const fs::path out = scratch("command");
  const test::CommandRun ok = test::run_dexpbd(
      "synth --task spoon-lift --demos 1 --seed 4 -o " + (out / "demos").string() + " --datasets " +
      std::string(DEXPBD_DATASETS_DIR) + " --report " + (out / "report.json").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("spoon-lift_000"), std::string::npos) << ok.output;
  const core::Json report = core::read_json_file(out / "report.json");
  EXPECT_EQ(report["command"], "synth");
  ASSERT_EQ(report["demos"].size(), 1u);
  EXPECT_EQ(report["demos"][0]["name"], "spoon-lift_000");
  EXPECT_GT(report["demos"][0]["duration_s"].get<double>(), 1.0);
  EXPECT_TRUE(fs::exists(report["demos"][0]["session"].get<std::string>()));
  EXPECT_TRUE(fs::exists(out / "demos" / "spoon-lift_000" / "truth.json"));

  const test::CommandRun unknown =
      test::run_dexpbd("synth --task juggle --demos 1 -o " + (out / "x").string());
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("juggle"), std::string::npos) << unknown.output;
  EXPECT_NE(unknown.output.find("bottle-open"), std::string::npos) << unknown.output;
  const test::CommandRun none =
      test::run_dexpbd("synth --task spoon-lift --demos 0 -o " + (out / "x").string());
  EXPECT_EQ(none.exit_code, 2) << none.output;
  EXPECT_NE(none.output.find("--demos"), std::string::npos) << none.output;
  EXPECT_FALSE(fs::exists(out / "x"));
}

}  // namespace
}  // namespace dexpbd::capture::synth
