#include "dexpbd/capture/rawlog.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "../test_util.hpp"
#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/capture/dexmv.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/se3.hpp"

namespace dexpbd::capture {
namespace {

namespace fs = std::filesystem;
using core::Json;
using test::error_of;

constexpr const char* kRobotPose = "mrpt::obs::CObservationRobotPose";
constexpr const char* kRawDaq = "mrpt::obs::CObservationRawDAQ";
constexpr const char* kComment = "mrpt::obs::CObservationComment";
constexpr const char* kSensoryFrame = "mrpt::obs::CSensoryFrame";

// A rotation that is not a rounded quaternion: built from an angle-axis and then perturbed in
// the last bits, so a detour through a quaternion or yaw/pitch/roll would change it.
Eigen::Isometry3d odd_pose(double a, double b, double c) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::AngleAxisd(0.7 * a - b + 3.0 * c, Eigen::Vector3d(a + 0.1, b - 0.2, c).normalized())
          .toRotationMatrix();
  X.linear()(0, 1) = std::nextafter(X.linear()(0, 1), 1.0);
  X.translation() = Eigen::Vector3d(a / 3.0, b / 7.0, c + 1e-17);
  return X;
}

// Pitch exactly 90 degrees: yaw and roll are not separable there.
Eigen::Isometry3d gimbal_lock_pose() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << 0.0, 0.6, 0.8, 0.0, 0.8, -0.6, -1.0, 0.0, 0.0;
  X.translation() = Eigen::Vector3d(0.4, -0.1, 0.9);
  return X;
}

// Two hands (the right one with joint angles, wrist, tactile forces and two measured frames;
// the left one without tactile glove), two objects with missing samples, a table, contacts,
// provenance and an import report. Missing samples hold the fill values.
Demonstration two_hand_demonstration() {
  Demonstration d;
  d.name = "bottle-open_007";
  d.task = "bottle-open";
  d.rate_hz = 25.0;
  const int n = 15;
  for (int k = 0; k < n; ++k) d.t.push_back(1.7 + k / 25.0);

  HandTrack right;
  right.name = "right";
  right.hand.side = core::HandSide::kRight;
  right.hand.hand_length = 0.1941;
  right.hand.hand_breadth = 0.0867;
  right.hand.name_prefix = "rh_";
  right.force_channels = {"thumb_distal", "index_distal"};
  for (int k = 0; k < n; ++k) {
    const bool q_ok = k % 4 != 1;
    right.q_valid.push_back(q_ok);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(20);
    if (q_ok) {
      for (int i = 0; i < 20; ++i) q(i) = std::sin(0.3 * i + k) / 3.0;
    }
    right.q.push_back(q);
    const bool w_ok = k != 6 && k != 7;
    right.wrist_valid.push_back(w_ok);
    right.X_WWrist.push_back(w_ok ? (k == 2 ? gimbal_lock_pose() : odd_pose(0.1 * k, 0.3, 0.8))
                                  : Eigen::Isometry3d::Identity());
    right.measured_frames["thumb_tip"].push_back(w_ok ? odd_pose(0.5, 0.02 * k, 0.7)
                                                      : Eigen::Isometry3d::Identity());
    right.measured_frames["index_tip"].push_back(w_ok ? odd_pose(-0.2, 0.5, 0.03 * k)
                                                      : Eigen::Isometry3d::Identity());
    const bool f_ok = k > 1;
    right.forces_valid.push_back(f_ok);
    right.forces.push_back(f_ok ? Eigen::VectorXd(Eigen::Vector2d(0.1 * k, 1.0 / (k + 3.0)))
                                : Eigen::VectorXd::Zero(2).eval());
  }
  d.hands.push_back(right);

  HandTrack left;
  left.name = "left";
  left.hand.side = core::HandSide::kLeft;
  for (int k = 0; k < n; ++k) {
    left.q_valid.push_back(1);
    left.q.push_back(Eigen::VectorXd::LinSpaced(20, -0.2, 0.01 * k));
    left.wrist_valid.push_back(k < 12);
    left.X_WWrist.push_back(k < 12 ? odd_pose(-0.4, 0.1 * k, 0.9) : Eigen::Isometry3d::Identity());
  }
  d.hands.push_back(left);

  const std::vector<std::pair<std::string, std::string>> objects = {
      {"bottle", "006_mustard_bottle"}, {"cap", "cap_01"}};
  for (const auto& [name, id] : objects) {
    ObjectTrack o;
    o.name = name;
    o.object_id = id;
    for (int k = 0; k < n; ++k) {
      const bool ok = name == "bottle" ? k % 5 != 3 : k < 9;
      o.valid.push_back(ok);
      o.X_WO.push_back(ok ? odd_pose(0.9, -0.01 * k, 0.75) : Eigen::Isometry3d::Identity());
      o.confidence.push_back(ok ? 0.97 - 0.013 * k : 0.0);
    }
    d.objects.push_back(o);
  }

  core::SceneTable table;
  table.X_WT = odd_pose(0.9, 0.0, 0.73);
  table.size = Eigen::Vector3d(0.8, 1.4, 0.04);
  d.table = table;
  core::SceneObstacle shelf;
  shelf.name = "shelf";
  shelf.size = Eigen::Vector3d(0.3, 0.12, 0.015);
  shelf.X_WO = odd_pose(0.5, 0.6, 1.1);
  d.obstacles.push_back(shelf);
  core::SceneObstacle door;
  door.name = "door";
  door.kind = core::SceneObstacle::Kind::kMesh;
  door.mesh = "meshes/door.stl";
  door.mesh_scale = Eigen::Vector3d(1.0, 1.5, 0.5);
  door.X_WO = odd_pose(0.4, 0.7, 1.0);
  d.obstacles.push_back(door);

  ContactSample c;
  c.a = "right.thumb_distal";
  c.b = "cap";
  c.distance = -0.00031415926535897931;
  c.p_WA = Eigen::Vector3d(0.91, 0.02, 0.86);
  c.p_WB = Eigen::Vector3d(0.9101, 0.0201, 0.8589);
  c.nhat_BA_W = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  for (int sample : {4, 4, 5, 14}) {
    c.sample = sample;
    d.contacts.push_back(c);
    c.a = "right.index_distal";
    c.distance *= 1.5;
  }
  d.provenance.push_back(
      SourceFile{"glove_right", "raw/glove_right.log",
                 "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad", 3});
  d.provenance.push_back(
      SourceFile{"vision", "raw/vision.csv",
                 "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855", 0});
  d.import_report = Json{{"glove_right", {{"read", 375}, {"rejected", 2}, {"gaps", 1}}},
                         {"vision", {{"read", 375}, {"rejected", 0}, {"repaired", 0.5}}}};
  return d;
}

// Pose equality: bit for bit, or (json) each rotation entry within 1e-15 as the JSON format
// promises.
void expect_pose_eq(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, bool exact,
                    const std::string& what) {
  EXPECT_EQ(a.translation(), b.translation()) << what;
  if (exact) {
    EXPECT_EQ(a.linear(), b.linear()) << what;
  } else {
    EXPECT_LE((a.linear() - b.linear()).cwiseAbs().maxCoeff(), 1e-15) << what;
  }
}

// The value a reader gives a sample: itself where the flag is 1, the fill value where it is 0.
Eigen::VectorXd read_back(const Eigen::VectorXd& v, char valid, Eigen::Index size) {
  return valid ? v : Eigen::VectorXd::Zero(size).eval();
}
Eigen::Isometry3d read_back(const Eigen::Isometry3d& X, char valid) {
  return valid ? X : Eigen::Isometry3d::Identity();
}

// b is what a reader of a file written from a gives back: every field of a, and under a 0 flag
// the fill value.
void expect_read_back(const Demonstration& a, const Demonstration& b, bool exact) {
  EXPECT_EQ(a.schema_version, b.schema_version);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.task, b.task);
  EXPECT_EQ(a.rate_hz, b.rate_hz);
  EXPECT_EQ(a.t, b.t);
  ASSERT_EQ(a.hands.size(), b.hands.size());
  for (std::size_t i = 0; i < a.hands.size(); ++i) {
    const HandTrack& x = a.hands[i];
    const HandTrack& y = b.hands[i];
    const std::string e = "hands[" + std::to_string(i) + "]";
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.hand.side, y.hand.side);
    EXPECT_EQ(x.hand.hand_length, y.hand.hand_length);
    EXPECT_EQ(x.hand.hand_breadth, y.hand.hand_breadth);
    EXPECT_EQ(x.hand.name_prefix, y.hand.name_prefix);
    EXPECT_EQ(x.q_valid, y.q_valid);
    ASSERT_EQ(x.q.size(), y.q.size());
    for (std::size_t k = 0; k < x.q.size(); ++k) {
      EXPECT_EQ(read_back(x.q[k], x.q_valid[k], 20), y.q[k]) << e << ".q[" << k << "]";
    }
    EXPECT_EQ(x.wrist_valid, y.wrist_valid);
    ASSERT_EQ(x.X_WWrist.size(), y.X_WWrist.size());
    for (std::size_t k = 0; k < x.X_WWrist.size(); ++k) {
      expect_pose_eq(read_back(x.X_WWrist[k], x.wrist_valid[k]), y.X_WWrist[k], exact,
                     e + ".X_WWrist[" + std::to_string(k) + "]");
    }
    EXPECT_EQ(x.force_channels, y.force_channels);
    EXPECT_EQ(x.forces_valid, y.forces_valid);
    ASSERT_EQ(x.forces.size(), y.forces.size());
    const auto channels = static_cast<Eigen::Index>(x.force_channels.size());
    for (std::size_t k = 0; k < x.forces.size(); ++k) {
      EXPECT_EQ(read_back(x.forces[k], x.forces_valid[k], channels), y.forces[k]) << e << k;
    }
    ASSERT_EQ(x.measured_frames.size(), y.measured_frames.size());
    for (const auto& [frame, poses] : x.measured_frames) {
      ASSERT_TRUE(y.measured_frames.contains(frame)) << frame;
      const auto& other = y.measured_frames.at(frame);
      ASSERT_EQ(poses.size(), other.size()) << frame;
      for (std::size_t k = 0; k < poses.size(); ++k) {
        expect_pose_eq(read_back(poses[k], x.wrist_valid[k]), other[k], exact,
                       e + "." + frame + "[" + std::to_string(k) + "]");
      }
    }
  }
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    const ObjectTrack& x = a.objects[i];
    const ObjectTrack& y = b.objects[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.object_id, y.object_id);
    EXPECT_EQ(x.valid, y.valid);
    ASSERT_EQ(x.X_WO.size(), y.X_WO.size());
    for (std::size_t k = 0; k < x.X_WO.size(); ++k) {
      expect_pose_eq(read_back(x.X_WO[k], x.valid[k]), y.X_WO[k], exact,
                     x.name + "[" + std::to_string(k) + "]");
    }
    EXPECT_EQ(x.confidence, y.confidence);
  }
  ASSERT_EQ(a.table.has_value(), b.table.has_value());
  if (a.table) {
    expect_pose_eq(a.table->X_WT, b.table->X_WT, exact, "table");
    EXPECT_EQ(a.table->size, b.table->size);
  }
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    const core::SceneObstacle& x = a.obstacles[i];
    const core::SceneObstacle& y = b.obstacles[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.kind, y.kind);
    EXPECT_EQ(x.size, y.size);
    EXPECT_EQ(x.mesh, y.mesh);
    EXPECT_EQ(x.mesh_scale, y.mesh_scale);
    expect_pose_eq(x.X_WO, y.X_WO, exact, "obstacles[" + std::to_string(i) + "]");
  }
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t i = 0; i < a.contacts.size(); ++i) {
    const ContactSample& x = a.contacts[i];
    const ContactSample& y = b.contacts[i];
    EXPECT_EQ(x.sample, y.sample) << i;
    EXPECT_EQ(x.a, y.a) << i;
    EXPECT_EQ(x.b, y.b) << i;
    EXPECT_EQ(x.distance, y.distance) << i;
    EXPECT_EQ(x.p_WA, y.p_WA) << i;
    EXPECT_EQ(x.p_WB, y.p_WB) << i;
    EXPECT_EQ(x.nhat_BA_W, y.nhat_BA_W) << i;
  }
  ASSERT_EQ(a.provenance.size(), b.provenance.size());
  for (std::size_t i = 0; i < a.provenance.size(); ++i) {
    EXPECT_EQ(a.provenance[i].device, b.provenance[i].device);
    EXPECT_EQ(a.provenance[i].path, b.provenance[i].path);
    EXPECT_EQ(a.provenance[i].sha256, b.provenance[i].sha256);
    EXPECT_EQ(a.provenance[i].bytes, b.provenance[i].bytes);
  }
  EXPECT_EQ(a.import_report, b.import_report);
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

using dexpbd::test::CommandRun;
CommandRun run(const std::string& args) { return dexpbd::test::run_dexpbd(args); }

class Rawlog : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / (std::string("dexpbd_rawlog_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(Rawlog, RoundTripIsBitExact) {
  const Demonstration d = two_hand_demonstration();
  const fs::path path = dir_ / "demo.rawlog";
  export_rawlog(d, path);
  const Demonstration back = import_rawlog(path);
  expect_read_back(d, back, /*exact=*/true);
  // Missing samples held fill values, so the value itself comes back unchanged.
  EXPECT_EQ(back.hands[0].q, d.hands[0].q);
  EXPECT_EQ(back.hands[0].forces, d.hands[0].forces);
  EXPECT_EQ(back.hands[0].X_WWrist[2].linear(), gimbal_lock_pose().linear());
  // Writing the imported demonstration again gives the same bytes.
  const fs::path again = dir_ / "again.rawlog";
  export_rawlog(back, again);
  EXPECT_EQ(read_bytes(path), read_bytes(again));
}

TEST_F(Rawlog, AgreesWithTheJsonFormat) {
  const Demonstration d = two_hand_demonstration();
  const fs::path json = dir_ / "demo.json";
  save_demonstration(d, json);
  const Demonstration from_json = load_demonstration(json);
  export_rawlog(from_json, dir_ / "demo.rawlog");
  expect_read_back(from_json, import_rawlog(dir_ / "demo.rawlog"), /*exact=*/true);
  expect_read_back(d, import_rawlog(dir_ / "demo.rawlog"), /*exact=*/false);
}

TEST_F(Rawlog, DexmvRecordingRoundTrips) {
  DexmvImportOptions options;
  options.objects_root = fs::path(DEXPBD_DATASETS_DIR) / "objects";
  const Demonstration d =
      import_dexmv(fs::path(DEXPBD_DATASETS_DIR) / "demos" / "dexmv_relocate_mustard", options);
  ASSERT_GT(d.num_samples(), 10u);
  ASSERT_FALSE(d.contacts.empty());
  const fs::path path = dir_ / "dexmv.rawlog";
  export_rawlog(d, path);
  const Demonstration back = import_rawlog(path);
  expect_read_back(d, back, /*exact=*/true);
  // The JSON file of the rawlog's demonstration is the JSON file of the original.
  save_demonstration(d, dir_ / "a.json");
  save_demonstration(back, dir_ / "b.json");
  EXPECT_EQ(read_bytes(dir_ / "a.json"), read_bytes(dir_ / "b.json"));
}

TEST_F(Rawlog, MrptReadsTheFileWithTheExpectedObservations) {
  const Demonstration d = two_hand_demonstration();
  const fs::path path = dir_ / "demo.rawlog";
  export_rawlog(d, path);
  const std::string bytes = read_bytes(path);
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x1f);  // gzip magic
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0x8b);

  const RawlogSummary summary = summarize_rawlog(path);
  ASSERT_EQ(summary.records.size(), d.num_samples() + 1);
  for (const RawlogSummary::Record& r : summary.records) EXPECT_EQ(r.class_name, kSensoryFrame);
  ASSERT_EQ(summary.records[0].observations.size(), 1u);
  EXPECT_EQ(summary.records[0].observations[0].class_name, kComment);
  EXPECT_NEAR(summary.records[0].observations[0].time, d.t[0], 1e-7);

  std::size_t poses = 0, daq = 0, comments = 1;
  for (const HandTrack& h : d.hands) {
    for (std::size_t k = 0; k < d.num_samples(); ++k) {
      daq += h.q_valid[k] + (h.forces_valid.empty() ? 0 : h.forces_valid[k]);
      poses += h.wrist_valid[k] * (1 + h.measured_frames.size());
    }
  }
  for (const ObjectTrack& o : d.objects) {
    for (char v : o.valid) poses += v;
    daq += d.num_samples();  // confidence
  }
  comments += 3;  // samples 4, 5 and 14 have contacts
  EXPECT_EQ(summary.observation_counts.at(kRobotPose), poses);
  EXPECT_EQ(summary.observation_counts.at(kRawDaq), daq);
  EXPECT_EQ(summary.observation_counts.at(kComment), comments);
  EXPECT_EQ(summary.observation_counts.size(), 3u);

  // Sample 6 (record 7): the right wrist is missing, so are its measured frames; timestamps are
  // the sample time after the Unix epoch.
  const RawlogSummary::Record& r7 = summary.records[7];
  std::set<std::string> labels;
  for (const auto& o : r7.observations) {
    labels.insert(o.label);
    EXPECT_NEAR(o.time, d.t[6], 1e-7) << o.label;
  }
  const std::set<std::string> expected = {"right.q",    "right.forces",  "left.q",
                                          "left.wrist", "bottle",        "bottle.confidence",
                                          "cap",        "cap.confidence"};
  EXPECT_EQ(labels, expected);
  // Sample 0: every stream of the right hand but its forces.
  std::set<std::string> first;
  for (const auto& o : summary.records[1].observations) first.insert(o.label + "=" + o.class_name);
  EXPECT_TRUE(first.contains(std::string("right.wrist=") + kRobotPose));
  EXPECT_TRUE(first.contains(std::string("right.measured.thumb_tip=") + kRobotPose));
  EXPECT_TRUE(first.contains(std::string("right.q=") + kRawDaq));
  EXPECT_FALSE(first.contains(std::string("right.forces=") + kRawDaq));
  // Samples 4 and 5 (records 5 and 6) have contacts, sample 6 has none.
  for (std::size_t r : {5, 6, 7}) {
    std::size_t n = 0;
    for (const auto& o : summary.records[r].observations) n += o.class_name == kComment;
    EXPECT_EQ(n, r == 7 ? 0u : 1u) << r;
  }
}

TEST_F(Rawlog, EmptyDemonstrationRoundTrips) {
  Demonstration d;
  d.name = "empty";
  export_rawlog(d, dir_ / "empty.rawlog");
  const Demonstration back = import_rawlog(dir_ / "empty.rawlog");
  expect_read_back(d, back, true);
  EXPECT_FALSE(back.table.has_value());
  EXPECT_EQ(summarize_rawlog(dir_ / "empty.rawlog").records.size(), 1u);
}

TEST_F(Rawlog, TruncatedFileNamesFileAndRecord) {
  const fs::path path = dir_ / "demo.rawlog";
  export_rawlog(two_hand_demonstration(), path);
  const std::string bytes = read_bytes(path);
  const fs::path cut = dir_ / "cut.rawlog";
  for (const double fraction : {0.02, 0.25, 0.5, 0.75, 0.95}) {
    write_bytes(cut, bytes.substr(0, static_cast<std::size_t>(fraction * bytes.size())));
    const std::string error = error_of([&] { import_rawlog(cut); });
    EXPECT_EQ(error.rfind(cut.string() + ": record ", 0), 0u) << fraction << ": " << error;
  }
  // Only the gzip header left: no record at all.
  write_bytes(cut, bytes.substr(0, 10));
  EXPECT_EQ(error_of([&] { import_rawlog(cut); }),
            cut.string() + ": record 0: missing: the file is empty");
  // A flipped bit in the compressed data.
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x10);
  write_bytes(cut, flipped);
  EXPECT_EQ(error_of([&] { import_rawlog(cut); }).rfind(cut.string() + ":", 0), 0u);
}

TEST_F(Rawlog, NonRawlogFilesAreRejected) {
  const fs::path json = dir_ / "demo.json";
  save_demonstration(two_hand_demonstration(), json);
  const std::string error = error_of([&] { import_rawlog(json); });
  EXPECT_EQ(error.rfind(json.string() + ": record 0: ", 0), 0u) << error;

  const fs::path zeros = dir_ / "zeros.rawlog";
  write_bytes(zeros, std::string(64, '\0'));
  EXPECT_EQ(error_of([&] { import_rawlog(zeros); }).rfind(zeros.string() + ": record 0: ", 0), 0u);

  EXPECT_EQ(error_of([&] { import_rawlog(dir_ / "missing.rawlog"); }),
            (dir_ / "missing.rawlog").string() + ": cannot open file for reading");
  EXPECT_EQ(error_of([&] { import_rawlog(dir_); }), dir_.string() + ": not a regular file");
}

TEST_F(Rawlog, ExportValidatesFirstAndWritesNothingOnError) {
  Demonstration d = two_hand_demonstration();
  d.hands[0].q[3].resize(19);
  const fs::path path = dir_ / "bad.rawlog";
  EXPECT_EQ(error_of([&] { export_rawlog(d, path); }),
            path.string() + ": hands[0].q[3]: expected 20 numbers, got 19");
  EXPECT_FALSE(fs::exists(path));

  d = two_hand_demonstration();
  d.objects[1].name = "right.wrist";
  const std::string collision = error_of([&] { export_rawlog(d, path); });
  EXPECT_NE(collision.find("rawlog observation label 'right.wrist'"), std::string::npos)
      << collision;
  EXPECT_FALSE(fs::exists(path));

  EXPECT_NE(error_of([&] {
              export_rawlog(two_hand_demonstration(), dir_ / "no_such_folder" / "x.rawlog");
            }).find("cannot create a file in folder"),
            std::string::npos);
  // Nothing but the (absent) target: no temporary files are left behind.
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(Rawlog, CommandLineRoundTrip) {
  const Demonstration d = two_hand_demonstration();
  const fs::path json = dir_ / "demo.json";
  save_demonstration(d, json);
  const fs::path rawlog = dir_ / "demo.rawlog";
  const fs::path report = dir_ / "export.json";
  CommandRun r = run("rawlog export " + json.string() + " -o " + rawlog.string() + " --report " +
                     report.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json exported = core::read_json_file(report);
  EXPECT_EQ(exported.at("command"), "rawlog export");
  EXPECT_EQ(exported.at("status"), "ok");
  EXPECT_EQ(exported.at("records"), d.num_samples() + 1);
  EXPECT_EQ(exported.at("observations").at(kComment), 4);

  const fs::path back = dir_ / "back.json";
  r = run("rawlog import " + rawlog.string() + " -o " + back.string() + " --report " +
          (dir_ / "import.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(core::read_json_file(dir_ / "import.json").at("demonstration").at("samples"),
            d.num_samples());
  // back.json went through one more quaternion: rotations equal within 1e-15.
  expect_read_back(load_demonstration(json), load_demonstration(back), /*exact=*/false);

  r = run("rawlog import " + json.string() + " -o " + (dir_ / "x.json").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(json.string() + ": record 0"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
  r = run("rawlog");
  EXPECT_NE(r.exit_code, 0) << r.output;
}

}  // namespace
}  // namespace dexpbd::capture
