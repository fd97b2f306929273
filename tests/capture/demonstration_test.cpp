#include "dexpbd/capture/demonstration.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/se3.hpp"

namespace dexpbd::capture {
namespace {

namespace fs = std::filesystem;
using core::Json;

// A rotation matrix that passes through a unit quaternion comes back equal to rounding.
constexpr double kRotationRoundTrip = 1e-15;

Eigen::Isometry3d pose(double a, double b, double c) {
  const Eigen::Vector3d axis = Eigen::Vector3d(a, b - 0.3, c + 0.1).normalized();
  return core::make_pose(Eigen::Vector3d(a, b, c) / 7.0,
                         Eigen::Quaterniond(Eigen::AngleAxisd(a + 2.0 * b - c, axis)));
}

// Two hands (the left one without tactile glove or measured frames), two objects, a table,
// contacts, provenance, and missing samples in every stream.
Demonstration sample_demonstration() {
  Demonstration d;
  d.name = "spoon-lift_003";
  d.task = "spoon-lift";
  d.rate_hz = 25.0;
  const int n = 12;
  for (int k = 0; k < n; ++k) d.t.push_back(0.3 + k / 25.0);

  HandTrack right;
  right.name = "right";
  right.hand.side = core::HandSide::kRight;
  right.hand.hand_length = 0.1937;
  right.hand.hand_breadth = 0.0851;
  right.hand.name_prefix = "rh_";
  right.force_channels = {"thumb_distal", "index_distal", "index_middle"};
  right.measured_frames["thumb_tip"] = {};
  for (int k = 0; k < n; ++k) {
    const bool q_ok = k != 4 && k != 5;
    right.q_valid.push_back(q_ok);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(20);
    if (q_ok) {
      for (int i = 0; i < 20; ++i) q(i) = 0.1 * i + 1.0 / (3.0 + k);
    }
    right.q.push_back(q);
    const bool w_ok = k != 7;
    right.wrist_valid.push_back(w_ok);
    right.X_WWrist.push_back(w_ok ? pose(0.1 * k, 0.2, -0.3) : Eigen::Isometry3d::Identity());
    right.measured_frames["thumb_tip"].push_back(w_ok ? pose(0.3, 0.01 * k, 0.5)
                                                      : Eigen::Isometry3d::Identity());
    const bool f_ok = k != 0;
    right.forces_valid.push_back(f_ok);
    right.forces.push_back(f_ok ? Eigen::VectorXd(Eigen::Vector3d(0.5 * k, 1.0 / 3.0, 2e-7))
                                : Eigen::VectorXd::Zero(3).eval());
  }
  d.hands.push_back(right);

  HandTrack left;
  left.name = "left";
  left.hand.side = core::HandSide::kLeft;
  for (int k = 0; k < n; ++k) {
    left.q_valid.push_back(1);
    left.q.push_back(Eigen::VectorXd::Constant(20, -0.01 * k));
    left.wrist_valid.push_back(k < 10);
    left.X_WWrist.push_back(k < 10 ? pose(-0.2, 0.1 * k, 0.9) : Eigen::Isometry3d::Identity());
  }
  d.hands.push_back(left);

  ObjectTrack spoon;
  spoon.name = "spoon";
  spoon.object_id = "031_spoon";
  for (int k = 0; k < n; ++k) {
    const bool ok = k % 5 != 2;
    spoon.valid.push_back(ok);
    spoon.X_WO.push_back(ok ? pose(0.9, -0.05 * k, 0.75) : Eigen::Isometry3d::Identity());
    spoon.confidence.push_back(ok ? 0.9 - 0.01 * k : 0.0);
  }
  d.objects.push_back(spoon);
  ObjectTrack bottle = spoon;
  bottle.name = "bottle";
  bottle.object_id = "006_mustard_bottle";
  d.objects.push_back(bottle);

  core::SceneTable table;
  table.X_WT = pose(0.9, 0.0, 0.73);
  table.size = Eigen::Vector3d(0.8, 1.4, 0.04);
  d.table = table;
  core::SceneObstacle shelf;
  shelf.name = "shelf";
  shelf.size = Eigen::Vector3d(0.3, 0.12, 0.015);
  shelf.X_WO = pose(0.5, 0.6, 1.1);
  d.obstacles.push_back(shelf);

  ContactSample c;
  c.sample = 3;
  c.a = "right.index_distal";
  c.b = "spoon";
  c.distance = -0.0012345678901234567;
  c.p_WA = Eigen::Vector3d(0.91, 0.02, 0.76);
  c.p_WB = Eigen::Vector3d(0.9101, 0.0201, 0.7589);
  c.nhat_BA_W = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  d.contacts.push_back(c);
  c.sample = 3;
  c.a = "spoon";
  c.b = "table";
  d.contacts.push_back(c);
  c.sample = 11;
  d.contacts.push_back(c);

  d.provenance.push_back(
      SourceFile{"glove_right", "raw/glove_right.log",
                 "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad", 3});
  d.import_report = Json{{"glove_right", {{"read", 300}, {"rejected", 1}, {"gaps", 0}}}};
  return d;
}

void expect_pose_eq(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                    const std::string& what) {
  EXPECT_EQ(a.translation(), b.translation()) << what;
  EXPECT_LE((a.linear() - b.linear()).cwiseAbs().maxCoeff(), kRotationRoundTrip) << what;
}

void expect_poses_eq(const std::vector<Eigen::Isometry3d>& a,
                     const std::vector<Eigen::Isometry3d>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t k = 0; k < a.size(); ++k) expect_pose_eq(a[k], b[k], what + std::to_string(k));
}

void expect_equal(const Demonstration& a, const Demonstration& b) {
  EXPECT_EQ(a.schema_version, b.schema_version);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.task, b.task);
  EXPECT_EQ(a.rate_hz, b.rate_hz);
  EXPECT_EQ(a.t, b.t);
  ASSERT_EQ(a.hands.size(), b.hands.size());
  for (std::size_t i = 0; i < a.hands.size(); ++i) {
    const HandTrack& x = a.hands[i];
    const HandTrack& y = b.hands[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.hand.side, y.hand.side);
    EXPECT_EQ(x.hand.hand_length, y.hand.hand_length);
    EXPECT_EQ(x.hand.hand_breadth, y.hand.hand_breadth);
    EXPECT_EQ(x.hand.name_prefix, y.hand.name_prefix);
    EXPECT_EQ(x.q_valid, y.q_valid);
    EXPECT_EQ(x.q, y.q);
    EXPECT_EQ(x.wrist_valid, y.wrist_valid);
    expect_poses_eq(x.X_WWrist, y.X_WWrist, x.name + ".X_WWrist");
    EXPECT_EQ(x.force_channels, y.force_channels);
    EXPECT_EQ(x.forces_valid, y.forces_valid);
    EXPECT_EQ(x.forces, y.forces);
    ASSERT_EQ(x.measured_frames.size(), y.measured_frames.size());
    for (const auto& [frame, poses] : x.measured_frames) {
      ASSERT_TRUE(y.measured_frames.contains(frame)) << frame;
      expect_poses_eq(poses, y.measured_frames.at(frame), frame);
    }
  }
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].name, b.objects[i].name);
    EXPECT_EQ(a.objects[i].object_id, b.objects[i].object_id);
    EXPECT_EQ(a.objects[i].valid, b.objects[i].valid);
    expect_poses_eq(a.objects[i].X_WO, b.objects[i].X_WO, a.objects[i].name);
    EXPECT_EQ(a.objects[i].confidence, b.objects[i].confidence);
  }
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    EXPECT_EQ(a.obstacles[i].name, b.obstacles[i].name);
    EXPECT_EQ(a.obstacles[i].size, b.obstacles[i].size);
    EXPECT_TRUE(a.obstacles[i].X_WO.isApprox(b.obstacles[i].X_WO, 1e-15));
  }
  ASSERT_EQ(a.table.has_value(), b.table.has_value());
  if (a.table) {
    expect_pose_eq(a.table->X_WT, b.table->X_WT, "table");
    EXPECT_EQ(a.table->size, b.table->size);
  }
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t i = 0; i < a.contacts.size(); ++i) {
    const ContactSample& x = a.contacts[i];
    const ContactSample& y = b.contacts[i];
    EXPECT_EQ(x.sample, y.sample);
    EXPECT_EQ(x.a, y.a);
    EXPECT_EQ(x.b, y.b);
    EXPECT_EQ(x.distance, y.distance);
    EXPECT_EQ(x.p_WA, y.p_WA);
    EXPECT_EQ(x.p_WB, y.p_WB);
    EXPECT_EQ(x.nhat_BA_W, y.nhat_BA_W);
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

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

class DemonstrationFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / (std::string("dexpbd_demo_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = dir_ / "demo.json";
    save_demonstration(sample_demonstration(), path_);
    json_ = core::read_json_file(path_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The message of loading the saved file after `edit`, or "" when it loads.
  template <typename Edit>
  std::string load_error(Edit edit) {
    Json j = json_;
    edit(j);
    const fs::path bad = dir_ / "demo.json";
    std::ofstream(bad) << j.dump();
    try {
      load_demonstration(bad);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
  fs::path path_;
  Json json_;
};

TEST_F(DemonstrationFile, RoundTripIsLossless) {
  const Demonstration original = sample_demonstration();
  const Demonstration loaded = load_demonstration(path_);
  expect_equal(original, loaded);
  // A second pass stays within the rounding of one quaternion round trip.
  const fs::path again = dir_ / "again.json";
  save_demonstration(loaded, again);
  expect_equal(original, load_demonstration(again));
}

TEST_F(DemonstrationFile, MissingSamplesAreNullAndFlagsAuthoritative) {
  const Json& q = json_["hands"][0]["q"];
  EXPECT_TRUE(q[4].is_null());
  EXPECT_EQ(q[3].size(), 20u);
  EXPECT_TRUE(json_["hands"][0]["X_WWrist"][7].is_null());
  EXPECT_TRUE(json_["hands"][0]["measured_frames"]["thumb_tip"][7].is_null());
  EXPECT_EQ(json_["hands"][0]["X_WWrist"][6].size(), 7u);
  EXPECT_EQ(json_["hands"][1]["forces"], Json::array());
  EXPECT_EQ(json_["hands"][0]["q_valid"][4], 0);
  // One sample per line.
  const std::string text = read_text(path_);
  EXPECT_NE(text.find("\n        null,\n"), std::string::npos);
}

TEST_F(DemonstrationFile, EmptyDemonstrationRoundTrips) {
  Demonstration d;
  d.name = "empty";
  const fs::path p = dir_ / "empty.json";
  save_demonstration(d, p);
  const Demonstration loaded = load_demonstration(p);
  expect_equal(d, loaded);
  EXPECT_FALSE(loaded.table.has_value());
}

TEST_F(DemonstrationFile, FindHandAndObject) {
  const Demonstration d = load_demonstration(path_);
  ASSERT_NE(d.find_hand("left"), nullptr);
  EXPECT_EQ(d.find_hand("left")->hand.side, core::HandSide::kLeft);
  EXPECT_EQ(d.find_hand("middle"), nullptr);
  ASSERT_NE(d.find_object("bottle"), nullptr);
  EXPECT_EQ(d.find_object("bottle")->object_id, "006_mustard_bottle");
  EXPECT_EQ(d.find_object("mug"), nullptr);
  EXPECT_EQ(d.num_samples(), 12u);
}

TEST_F(DemonstrationFile, BadInputNamesFileAndElement) {
  const std::string file = path_.string();
  EXPECT_EQ(load_error([](Json& j) { j["hands"][1]["q"][7].erase(0); }),
            file + ": hands[1].q[7]: expected 20 numbers, got 19");
  EXPECT_EQ(load_error([](Json& j) { j["schema_version"] = 2; }),
            file + ": schema_version: unsupported schema_version 2 (this build reads 1)");
  EXPECT_NE(load_error([](Json& j) { j["colour"] = "red"; }).find(file + ": unknown key 'colour'"),
            std::string::npos);
  EXPECT_NE(load_error([](Json& j) {
              j["hands"][0]["hand"]["thumbs"] = 1;
            }).find("hands[0].hand: unknown key 'thumbs'"),
            std::string::npos);
  EXPECT_NE(load_error([](Json& j) {
              j["contacts"][0]["force"] = 1;
            }).find("contacts[0]: unknown key 'force'"),
            std::string::npos);
  EXPECT_EQ(load_error([](Json& j) { j.erase("t"); }), file + ": missing field 't'");
  EXPECT_EQ(load_error([](Json& j) { j["name"] = 3; }),
            file + ": name: expected a string, got number");
  EXPECT_EQ(load_error([](Json& j) { j["hands"][0]["q_valid"][2] = 2; }),
            file + ": hands[0].q_valid[2]: validity flag must be 0 or 1, got 2");
  EXPECT_EQ(load_error([](Json& j) { j["hands"][0]["q_valid"][4] = 1; }),
            file + ": hands[0].q[4]: null but q_valid[4] is 1");
  EXPECT_EQ(load_error([](Json& j) { j["hands"][0]["wrist_valid"][3] = 0; }),
            file + ": hands[0].X_WWrist[3]: wrist_valid[3] is 0, so the sample must be null");
  EXPECT_EQ(load_error([](Json& j) { j["hands"][0]["forces"].erase(11); }),
            file + ": hands[0].forces: 11 samples but forces_valid has 12");
  EXPECT_EQ(load_error([](Json& j) {
              j["hands"][1]["q"].erase(11);
              j["hands"][1]["q_valid"].erase(11);
            }),
            file + ": hands[1].q_valid: 11 flags but t has 12 samples (expected 12, or none)");
  EXPECT_EQ(load_error([](Json& j) { j["hands"][0]["forces"][3].push_back(1.0); }),
            file + ": hands[0].forces[3]: expected 3 numbers, got 4");
  EXPECT_NE(load_error([](Json& j) { j["objects"][1]["X_WO"][0][3] = 0.5; })
                .find(file + ": objects[1].X_WO[0]: [x, y, z, qw, qx, qy, qz]: the quaternion "
                             "must be a unit quaternion"),
            std::string::npos);
  EXPECT_EQ(load_error([](Json& j) { j["objects"][0]["confidence"][1] = 1.5; }),
            file + ": objects[0].confidence[1]: expected a number in [0, 1]");
  EXPECT_EQ(load_error([](Json& j) { j["objects"][1]["name"] = "spoon"; }),
            file + ": objects[1].name: duplicate object name 'spoon'");
  EXPECT_NE(load_error([](Json& j) {
              j["t"][5] = 0.51;
            }).find(file + ": t[5]: the timeline must be uniform"),
            std::string::npos);
  EXPECT_EQ(load_error([](Json& j) { j["t"][5] = "x"; }),
            file + ": t[5]: expected a number, got string");
  EXPECT_EQ(load_error([](Json& j) { j["rate_hz"] = -1; }),
            file + ": rate_hz: expected a positive rate [Hz]");
  EXPECT_EQ(load_error([](Json& j) { j["hands"][0]["hand"]["side"] = "middle"; }),
            file + ": hands[0].hand.side: expected \"left\" or \"right\", got \"middle\"");
  EXPECT_EQ(load_error([](Json& j) { j["contacts"][2]["sample"] = 12; }),
            file + ": contacts[2].sample: sample index 12 outside [0, 12)");
  EXPECT_EQ(load_error([](Json& j) { j["contacts"][0]["sample"] = 5; }),
            file + ": contacts[1].sample: contacts must be sorted by sample (3 after 5)");
  EXPECT_EQ(load_error([](Json& j) { j["contacts"][0]["sample"] = 1.5; }),
            file + ": contacts[0].sample: expected an integer, got 1.5");
  EXPECT_EQ(load_error([](Json& j) {
              j["contacts"][1]["nhat_BA_W"] = {0.0, 0.0, 2.0};
            }),
            file + ": contacts[1].nhat_BA_W: expected a unit vector");
  EXPECT_EQ(load_error([](Json& j) {
              j["contacts"][1]["p_WA"] = {0.0, 0.0};
            }),
            file + ": contacts[1].p_WA: expected 3 numbers, got 2");
  EXPECT_EQ(load_error([](Json& j) { j["provenance"][0]["sha256"] = "ABC"; }),
            file + ": provenance[0].sha256: expected 64 lower-case hex digits");
  EXPECT_EQ(load_error([](Json& j) { j["provenance"][0]["bytes"] = -4; }),
            file + ": provenance[0].bytes: expected a size >= 0");
  EXPECT_EQ(load_error([](Json& j) { j["import_report"] = 3; }),
            file + ": import_report: expected an object or null, got number");
  EXPECT_NE(load_error([](Json& j) {
              j["table"]["size"] = {1.0, 0.0, 1.0};
            }).find("table.size"),
            std::string::npos);
  EXPECT_EQ(load_error([](Json& j) { j["hands"][0]["measured_frames"]["thumb_tip"].erase(0); }),
            file + ": hands[0].measured_frames.thumb_tip: 11 samples but wrist_valid has 12");
  // Optional sections may be left out.
  EXPECT_EQ(load_error([](Json& j) {
              j.erase("table");
              j.erase("contacts");
              j.erase("provenance");
              j.erase("import_report");
            }),
            "");
}

TEST_F(DemonstrationFile, MalformedJsonAndMissingFile) {
  std::ofstream(path_) << "{\"schema_version\": 1,\n \"name\": }";
  try {
    load_demonstration(path_);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path_.string() + ":2:", 0), 0u) << e.what();
  }
  EXPECT_THROW(load_demonstration(dir_ / "absent.json"), InputError);
}

TEST_F(DemonstrationFile, SaveRejectsAnInvalidDemonstrationAndWritesNothing) {
  Demonstration d = sample_demonstration();
  d.hands[0].X_WWrist[2].linear() *= 1.01;
  const fs::path p = dir_ / "bad.json";
  try {
    save_demonstration(d, p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string() + ": hands[0].X_WWrist[2]: rotation is not"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(p));

  d = sample_demonstration();
  d.hands[0].q[1](3) = std::nan("");
  EXPECT_THROW(validate(d, "mem"), InputError);
  d = sample_demonstration();
  d.hands[1].q_valid[0] = 3;
  EXPECT_THROW(validate(d, "mem"), InputError);
  d = sample_demonstration();
  d.objects[0].valid.pop_back();
  EXPECT_THROW(validate(d, "mem"), InputError);
  d = sample_demonstration();
  d.hands[1].measured_frames["index_tip"] = d.hands[1].X_WWrist;
  d.hands[1].wrist_valid.clear();
  d.hands[1].X_WWrist.clear();
  EXPECT_THROW(validate(d, "mem"), InputError);
  EXPECT_NO_THROW(validate(sample_demonstration(), "mem"));
}

TEST_F(DemonstrationFile, DocumentedSampleLoads) {
  const std::string doc =
      read_text(fs::path(DEXPBD_TEST_DATA_DIR) / ".." / ".." / "docs" / "demonstration.md");
  const std::size_t begin = doc.find("```json\n");
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = doc.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  std::ofstream(path_) << doc.substr(begin + 8, end - begin - 8);
  const Demonstration d = load_demonstration(path_);
  EXPECT_EQ(d.num_samples(), 3u);
  ASSERT_EQ(d.hands.size(), 1u);
  EXPECT_EQ(d.hands[0].q_valid, (std::vector<char>{1, 0, 1}));
  EXPECT_EQ(d.hands[0].q[1], Eigen::VectorXd::Zero(20));
  EXPECT_EQ(d.objects[0].valid, (std::vector<char>{1, 1, 0}));
  EXPECT_TRUE(d.objects[0].X_WO[2].isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_EQ(d.contacts.size(), 1u);
  EXPECT_TRUE(d.table.has_value());
}

TEST_F(DemonstrationFile, Sha256KnownDigests) {
  const fs::path abc = dir_ / "abc.txt";
  std::ofstream(abc, std::ios::binary) << "abc";
  EXPECT_EQ(sha256_file(abc), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const fs::path empty = dir_ / "empty.bin";
  std::ofstream(empty, std::ios::binary).flush();
  EXPECT_EQ(sha256_file(empty), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // One million 'a' (FIPS 180-2 test vector) spans many read buffers.
  const fs::path million = dir_ / "million.txt";
  std::ofstream(million, std::ios::binary) << std::string(1000000, 'a');
  const SourceFile s = describe_source_file("glove_right", million);
  EXPECT_EQ(s.sha256, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  EXPECT_EQ(s.bytes, 1000000u);
  EXPECT_EQ(s.device, "glove_right");
  EXPECT_EQ(s.path, million.string());
  EXPECT_THROW(sha256_file(dir_ / "absent.bin"), InputError);
}

}  // namespace
}  // namespace dexpbd::capture
