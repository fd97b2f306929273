// Session import: device clocks onto one timeline, calibrations composed, gaps per strict /
// lenient, contacts against independently computed distances, the `dexpbd import` command.
#include "dexpbd/capture/import.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "../test_util.hpp"
#include "dexpbd/capture/hand_frames.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/se3.hpp"

namespace fs = std::filesystem;
using dexpbd::test::error_of;
using nlohmann::json;

namespace dexpbd::capture {
namespace {

const fs::path kDatasets = DEXPBD_DATASETS_DIR;
const fs::path kObjects = kDatasets / "objects";
const fs::path kDevices = fs::path(DEXPBD_TEST_DATA_DIR) / "devices";
constexpr double kPi = 3.14159265358979323846;

// Fastrak az/el/roll [deg] of a rotation R = Rz(az) Ry(el) Rx(roll).
Eigen::Vector3d polhemus_angles_deg(const Eigen::Matrix3d& R) {
  const double az = std::atan2(R(1, 0), R(0, 0));
  const double el = std::asin(-R(2, 0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  return Eigen::Vector3d(az, el, roll) * 180.0 / kPi;
}

// A recording built in a temporary folder: right hand with glove (raw), tactile and tracker
// station 2; left hand with tracker station 1 only; a soup can seen by the camera, placed 2 mm
// from the right index fingertip; the table under the can.
class ImportSession : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dexpbd_import_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    X_WTracker_ =
        core::make_pose(Eigen::Vector3d(0.3, -0.4, -0.1),
                        Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ())));
    X_SensorWrist_ =
        core::make_pose(Eigen::Vector3d(0.0, 0.01, -0.025), Eigen::Quaterniond::Identity());
    X_WRight_ =
        core::make_pose(Eigen::Vector3d(0.5, 0.1, 0.3),
                        Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())));
    X_WLeft_ = core::make_pose(Eigen::Vector3d(0.5, 0.8, 0.4), Eigen::Quaterniond::Identity());
    X_WCamera_ =
        core::make_pose(Eigen::Vector3d(0.0, 0.0, 1.0),
                        Eigen::Quaterniond(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX())));
    write_glove(dir_ / "glove_right.txt", {});
    write_tactile();
    write_tracker(dir_ / "fastrak.txt", false);
    place_can();
    write_vision();
    save_session(session(), dir_ / "session.json");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // 100 Hz from device time 10 s to 12 s; sensor 4 ramps. Lines with times in `skip` are left out.
  void write_glove(const fs::path& path, std::pair<double, double> skip) {
    std::ofstream out(path);
    out << "# CyberGlove II raw log\n";
    for (int i = 0; i <= 200; ++i) {
      const double t = 10.0 + 0.01 * i;
      if (t > skip.first + 1e-9 && t < skip.second - 1e-9) continue;
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f", t);
      out << buf;
      for (int s = 0; s < 22; ++s) out << ' ' << (s == 4 ? 100 + i / 4 : 128);
      out << '\n';
    }
  }
  void write_tactile() {
    std::ofstream out(dir_ / "tactile.txt");
    for (int i = 0; i <= 200; ++i) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f", 5.0 + 0.01 * i);
      out << buf << " 0 500 0 0 0 0 0 0 0 0\n";
    }
  }
  void write_tracker(const fs::path& path, bool undeclared_station) {
    std::ofstream out(path);
    out << "# Fastrak, inches\n";
    for (int i = 0; i <= 100; ++i) {
      const double t = 100.0 + 0.02 * i;
      for (int station : {1, 2}) {
        const Eigen::Isometry3d X_WWrist = station == 1 ? X_WLeft_ : X_WRight_;
        const Eigen::Isometry3d X_TS = X_WTracker_.inverse() * X_WWrist * X_SensorWrist_.inverse();
        const Eigen::Vector3d p = X_TS.translation() / 0.0254;
        const Eigen::Vector3d a = polhemus_angles_deg(X_TS.linear());
        char buf[200];
        std::snprintf(buf, sizeof buf, "%.3f %d %.9f %.9f %.9f %.9f %.9f %.9f\n", t, station, p.x(),
                      p.y(), p.z(), a.x(), a.y(), a.z());
        out << buf;
      }
      if (undeclared_station && i == 50) out << "101.001 3 0 0 0 0 0 0\n";
    }
  }
  // Independent distance (core FCL query) of the right index_distal capsule to the can's mesh
  // at glove sample i with the can at X_WO.
  double finger_distance(int i, const Eigen::Isometry3d& X_WO) {
    if (!can_mesh_) {
      can_mesh_ = core::make_collision_shape(
          {core::Shape::from_mesh(can_->mesh, false), Eigen::Isometry3d::Identity(), "can"});
    }
    const core::KinematicModel& hand = right_hand_;
    core::KinematicData data(hand);
    data.X_WRoot = X_WRight_;
    core::forward_kinematics(hand, data, expected_q(i));
    const int link = *hand.find_link("index_distal");
    const core::CollisionShape capsule =
        core::make_collision_shape(hand.links()[static_cast<std::size_t>(link)].collision.at(0));
    return core::shape_distance(capsule, data.X_WL[static_cast<std::size_t>(link)], *can_mesh_,
                                X_WO)
        .distance;
  }
  // Moves the can along x towards the right index_distal capsule (glove sample 0) until the
  // distance is 2 mm; the table top is at the can's bottom.
  void place_can() {
    core::ObjectLibrary library(kObjects);
    can_ = library.get("005_tomato_soup_can");
    const core::KinematicModel hand = core::build_human_hand({});
    core::KinematicData data(hand);
    data.X_WRoot = X_WRight_;
    core::forward_kinematics(hand, data, expected_q(0));
    const Eigen::Vector3d centre =
        data.X_WL[static_cast<std::size_t>(*hand.find_link("index_distal"))].translation();
    const Eigen::Vector3d p_OCom = can_->frame("com").X_OF.translation();
    const auto X_WO_at = [&](double d) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = centre + Eigen::Vector3d(d, 0.0, 0.0) - p_OCom;
      return X;
    };
    double lo = 0.0, hi = 0.2;
    EXPECT_GT(finger_distance(0, X_WO_at(hi)), 0.05);
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (finger_distance(0, X_WO_at(mid)) > 0.002 ? hi : lo) = mid;
    }
    X_WCan_ = X_WO_at(hi);
    can_distance_ = finger_distance(0, X_WCan_);
    table_.X_WT.translation() = X_WCan_ * can_->frame("bottom").X_OF.translation();
  }
  // 30 Hz from device time 50 s; no detections between 50.8 s and 51.2 s (occlusion).
  void write_vision() {
    std::ofstream out(dir_ / "vision.csv");
    out << "time,object_id,x,y,z,qw,qx,qy,qz,confidence\n";
    const Eigen::Isometry3d X_CO = X_WCamera_.inverse() * X_WCan_;
    const Eigen::Quaterniond q(X_CO.linear());
    for (int i = 0; i <= 60; ++i) {
      const double t = 50.0 + i / 30.0;
      if (t > 50.8 && t < 51.2) continue;
      char buf[256];
      std::snprintf(buf, sizeof buf, "%.6f,can,%.12f,%.12f,%.12f,%.15f,%.15f,%.15f,%.15f,0.9\n", t,
                    X_CO.translation().x(), X_CO.translation().y(), X_CO.translation().z(), q.w(),
                    q.x(), q.y(), q.z());
      out << buf;
    }
  }
  Session session() const {
    Session s;
    s.name = "test_demo";
    s.task = "touch-can";
    TrackerSource t;
    t.name = "fastrak";
    t.file = "fastrak.txt";
    t.X_WTracker = X_WTracker_;
    t.clock_offset_s = -100.0;
    s.trackers.push_back(t);
    HandSource right;
    right.glove = GloveSource{GloveSource::Format::kRaw, "glove_right.txt",
                              kDevices / "glove_calibration.json", -10.0};
    right.tactile = TactileSource{"tactile.txt", kDevices / "tactile_calibration.json", -5.0};
    right.tracker = "fastrak";
    right.station = 2;
    right.X_SensorWrist = X_SensorWrist_;
    s.hands.push_back(right);
    HandSource left;
    left.hand.side = core::HandSide::kLeft;
    left.tracker = "fastrak";
    left.station = 1;
    left.X_SensorWrist = X_SensorWrist_;
    s.hands.push_back(left);
    VisionSource v;
    v.file = "vision.csv";
    v.X_WCamera = X_WCamera_;
    v.clock_offset_s = -50.0;
    v.objects.push_back({"can", "005_tomato_soup_can", "can"});
    s.vision = v;
    s.table = table_;
    return s;
  }
  // The calibrated glove angles at device sample i (parsed from a one-line log).
  Eigen::VectorXd expected_q(int i) {
    if (const auto it = expected_q_.find(i); it != expected_q_.end()) return it->second;
    const fs::path p = fs::temp_directory_path() / "dexpbd_import_one_line.txt";
    {
      std::ofstream out(p);
      out << "0.0";
      for (int s = 0; s < 22; ++s) out << ' ' << (s == 4 ? 100 + i / 4 : 128);
      out << '\n';
    }
    const GloveLog log =
        read_glove_raw(p, load_glove_calibration(kDevices / "glove_calibration.json"));
    fs::remove(p);
    return expected_q_[i] = log.q.values.at(0);
  }
  ImportOptions options(bool strict = true) const {
    ImportOptions o;
    o.objects_root = kObjects;
    o.parse.strict = strict;
    return o;
  }
  static const json& device(const json& report, const std::string& name) {
    for (const json& d : report["devices"]) {
      if (d["device"] == name) return d;
    }
    ADD_FAILURE() << "no device " << name << " in " << report.dump();
    static const json empty = json::object();
    return empty;
  }

  fs::path dir_;
  Eigen::Isometry3d X_WTracker_, X_SensorWrist_, X_WRight_, X_WLeft_, X_WCamera_;
  Eigen::Isometry3d X_WCan_ = Eigen::Isometry3d::Identity();
  double can_distance_ = 0.0;
  std::shared_ptr<const core::ObjectModel> can_;
  std::optional<core::CollisionShape> can_mesh_;
  core::KinematicModel right_hand_ = core::build_human_hand({});
  std::map<int, Eigen::VectorXd> expected_q_;
  core::SceneTable table_;
};

TEST_F(ImportSession, DeviceClocksMapOntoOneTimeline) {
  const Demonstration d = import_session_file(dir_ / "session.json", options());
  // All devices cover session time [0, 2] s: 25 Hz gives 51 samples.
  ASSERT_EQ(d.num_samples(), 51u);
  EXPECT_DOUBLE_EQ(d.t[50], 2.0);
  EXPECT_EQ(d.import_report["timeline"]["samples"], 51);
  ASSERT_EQ(d.hands.size(), 2u);
  const HandTrack& right = d.hands[0];
  EXPECT_EQ(right.name, "right");
  // Every timeline sample falls on a 100 Hz glove sample: q[k] is glove sample 4k itself.
  for (int k = 0; k < 51; ++k) {
    ASSERT_TRUE(right.q_valid[static_cast<std::size_t>(k)]);
    EXPECT_TRUE(right.q[static_cast<std::size_t>(k)].isApprox(expected_q(4 * k), 1e-12)) << k;
  }
  EXPECT_FALSE(right.q[0].isApprox(right.q[50], 1e-6));  // the ramp is there
  // Tracker: calibration and sensor-to-wrist offset composed back to the true wrist.
  for (std::size_t k = 0; k < 51; ++k) {
    ASSERT_TRUE(right.wrist_valid[k]);
    EXPECT_LT((right.X_WWrist[k].translation() - X_WRight_.translation()).norm(), 1e-6);
    EXPECT_LT(core::rotation_distance(right.X_WWrist[k].linear(), X_WRight_.linear()), 1e-6);
    EXPECT_LT((d.hands[1].X_WWrist[k].translation() - X_WLeft_.translation()).norm(), 1e-6);
  }
  EXPECT_TRUE(d.hands[1].q.empty());
  // Tactile: channel 1 (index_distal, 0..1023 counts -> 0..10 N) at 500 counts.
  ASSERT_EQ(right.force_channels.at(1), "index_distal");
  EXPECT_NEAR(right.forces[20](1), 500.0 * 10.0 / 1023.0, 1e-9);
  // Provenance: the session and every file with its digest.
  ASSERT_GE(d.provenance.size(), 7u);
  EXPECT_EQ(d.provenance[0].device, "session");
  for (const SourceFile& s : d.provenance) EXPECT_EQ(s.sha256.size(), 64u) << s.path;
}

TEST_F(ImportSession, VisionDropoutsAreMissingNotInvented) {
  const Demonstration d = import_session_file(dir_ / "session.json", options());
  ASSERT_EQ(d.objects.size(), 1u);
  const ObjectTrack& can = d.objects[0];
  // No detection in (0.8, 1.2) s: the 0.4 s gap exceeds 0.2 s; samples 21..29 (0.84..1.16 s).
  for (std::size_t k = 0; k < 51; ++k) {
    const bool inside = d.t[k] > 0.8 + 1e-9 && d.t[k] < 1.2 - 1e-9;
    EXPECT_EQ(can.valid[k], inside ? 0 : 1) << k;
    EXPECT_NEAR(can.confidence[k], inside ? 0.0 : 0.9, 1e-12) << k;
    if (!inside) {
      EXPECT_LT((can.X_WO[k].translation() - X_WCan_.translation()).norm(), 1e-9);
    }
  }
  const json& vision = device(d.import_report, "vision");
  EXPECT_EQ(vision["gaps"], 1);
  EXPECT_EQ(vision["missing"], 9);
}

TEST_F(ImportSession, ContactsMatchIndependentDistances) {
  const Demonstration d = import_session_file(dir_ / "session.json", options());
  int finger = 0, table = 0, other = 0;
  for (const ContactSample& c : d.contacts) {
    EXPECT_EQ(d.objects[0].valid[static_cast<std::size_t>(c.sample)], 1);
    if (c.a == "right.index_distal" && c.b == "can") {
      ++finger;
      // The index MCP sensor ramps: the finger closes onto the can (sample k = glove 4k).
      EXPECT_NEAR(c.distance, finger_distance(4 * c.sample, X_WCan_), 1e-5) << c.sample;
      if (c.sample == 0) {
        EXPECT_NEAR(c.distance, can_distance_, 1e-6);
      }
      EXPECT_NEAR((c.p_WA - c.p_WB).norm(), std::abs(c.distance), 1e-5);
      EXPECT_NEAR(c.nhat_BA_W.norm(), 1.0, 1e-9);
      if (c.distance > 1e-6) {
        EXPECT_GT((c.p_WA - c.p_WB).dot(c.nhat_BA_W), 0.0);
      } else if (c.distance < -1e-6) {
        EXPECT_LT((c.p_WA - c.p_WB).dot(c.nhat_BA_W), 0.0);
      }
    } else if (c.a == "can" && c.b == "table") {
      ++table;
      EXPECT_LT(std::abs(c.distance), 0.005);
    } else if (c.a.rfind("left.", 0) == 0) {
      ++other;  // the left hand is 0.7 m away
    }
  }
  EXPECT_EQ(finger, 42);  // every sample with a can pose (51 - 9)
  EXPECT_EQ(table, 42);
  EXPECT_EQ(other, 0);
  // A tighter threshold keeps exactly the samples closer than it.
  ImportOptions o = options();
  o.contact_threshold = 0.001;
  const Demonstration tight = import_session_file(dir_ / "session.json", o);
  int expected = 0, found = 0;
  for (std::size_t k = 0; k < tight.num_samples(); ++k) {
    const bool close = finger_distance(4 * static_cast<int>(k), X_WCan_) < 0.001;
    expected += tight.objects[0].valid[k] && close ? 1 : 0;
  }
  for (const ContactSample& c : tight.contacts) found += c.a == "right.index_distal" ? 1 : 0;
  EXPECT_EQ(found, expected);
  EXPECT_GT(expected, 0);
  EXPECT_LT(expected, 42);
}

TEST_F(ImportSession, HandFramesFollowTheHandModel) {
  const Demonstration d = import_session_file(dir_ / "session.json", options());
  const auto frames = hand_frames(d.hands[0]);
  ASSERT_TRUE(frames.count("index_tip") && frames.count("index_distal") && frames.count("wrist"));
  const core::KinematicModel hand = core::build_human_hand({});
  core::KinematicData data(hand);
  data.X_WRoot = X_WRight_;
  core::forward_kinematics(hand, data, expected_q(40));
  const Eigen::Isometry3d X_WTip = core::frame_pose(hand, data, *hand.find_frame("index_tip"));
  EXPECT_LT((frames.at("index_tip").X_WF[10].translation() - X_WTip.translation()).norm(), 1e-6);
  EXPECT_TRUE(hand_frames(d.hands[1]).empty());  // no glove: no model frames
}

TEST_F(ImportSession, GlovesGapStrictNamesFileAndLineLenientCounts) {
  write_glove(dir_ / "glove_right.txt", {10.5, 10.9});
  const std::string message =
      error_of([&] { import_session_file(dir_ / "session.json", options()); });
  // Line 1 is the comment, samples 0-50 on lines 2-52; the sample after the gap (i = 90) on 53.
  EXPECT_NE(message.find((dir_ / "glove_right.txt").string() + ":53"), std::string::npos)
      << message;
  EXPECT_NE(message.find("gap of 0.4000 s"), std::string::npos) << message;
  const Demonstration d = import_session_file(dir_ / "session.json", options(false));
  const json& glove = device(d.import_report, "right.glove");
  EXPECT_EQ(glove["gaps"], 1);
  EXPECT_EQ(glove["missing"], 10);  // 0.52 .. 0.88 s
  EXPECT_EQ(d.hands[0].q_valid[12], 1);
  EXPECT_EQ(d.hands[0].q_valid[13], 0);
  EXPECT_EQ(d.hands[0].q_valid[22], 0);
  EXPECT_EQ(d.hands[0].q_valid[23], 1);
}

TEST_F(ImportSession, UndeclaredStationStrictErrorLenientRejected) {
  write_tracker(dir_ / "fastrak.txt", true);
  const std::string message =
      error_of([&] { import_session_file(dir_ / "session.json", options()); });
  EXPECT_NE(message.find((dir_ / "fastrak.txt").string() + ":"), std::string::npos) << message;
  EXPECT_NE(message.find("station 3"), std::string::npos) << message;
  const Demonstration d = import_session_file(dir_ / "session.json", options(false));
  const json& tracker = device(d.import_report, "tracker.fastrak");
  EXPECT_EQ(tracker["rejected"], 1);
  EXPECT_EQ(tracker["read"], 203);
  EXPECT_EQ(d.import_report["mode"], "lenient");
}

TEST_F(ImportSession, DeviceOutsideTheTimelineIsAnError) {
  Session s = session();
  s.hands[0].tactile->clock_offset_s = 100.0;  // wrong offset: tactile at 105..107 s
  s.start_s = 0.0;
  s.end_s = 2.0;
  save_session(s, dir_ / "session.json");
  const std::string message =
      error_of([&] { import_session_file(dir_ / "session.json", options()); });
  EXPECT_NE(message.find("tactile.txt"), std::string::npos) << message;
  EXPECT_NE(message.find("no sample inside the timeline"), std::string::npos) << message;
}

TEST_F(ImportSession, CommandWritesDemonstrationAndReport) {
  const fs::path out = dir_ / "out";
  const auto r =
      test::run_dexpbd("import " + dir_.string() + " -o " + out.string() + " --datasets " +
                       kObjects.string() + " --report " + (dir_ / "r.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("test_demo: 51 samples"), std::string::npos) << r.output;
  const Demonstration d = load_demonstration(out / "test_demo.json");
  EXPECT_EQ(d.num_samples(), 51u);
  const json report = json::parse(std::ifstream(dir_ / "r.json"));
  EXPECT_EQ(report["command"], "import");
  EXPECT_EQ(report["mode"], "strict");
  const json& devices = report["demonstrations"][0]["import_report"]["devices"];
  EXPECT_EQ(devices.size(), 4u);
  for (const json& dev : devices) {
    for (const char* key : {"read", "rejected", "repaired", "gaps", "samples", "missing"}) {
      EXPECT_TRUE(dev.contains(key)) << key;
    }
  }
  // Bad input: exit 2 and the file and line in the message.
  write_glove(dir_ / "glove_right.txt", {10.5, 10.9});
  const auto bad = test::run_dexpbd("import " + (dir_ / "session.json").string() + " -o " +
                                    out.string() + " --datasets " + kObjects.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("glove_right.txt:53"), std::string::npos) << bad.output;
  const auto missing =
      test::run_dexpbd("import " + (dir_ / "nothing").string() + " -o " + out.string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.output.find("no such file or folder"), std::string::npos) << missing.output;
}

}  // namespace
}  // namespace dexpbd::capture
