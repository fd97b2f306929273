// Session files: lossless round trip and errors naming file and element.
#include "dexpbd/capture/session.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../test_util.hpp"
#include "dexpbd/core/se3.hpp"

namespace fs = std::filesystem;
using dexpbd::test::error_of;
using nlohmann::json;

namespace dexpbd::capture {
namespace {

Session example_session() {
  Session s;
  s.name = "spoon-lift_000";
  s.task = "spoon-lift";
  s.rate_hz = 30.0;
  s.max_gap_s = 0.15;
  s.contact_threshold = 0.004;
  s.start_s = 1.0;
  s.end_s = 11.0;
  TrackerSource t;
  t.name = "fastrak";
  t.file = "tracker.txt";
  t.unit = LengthUnit::kCentimetre;
  t.X_WTracker =
      core::make_pose(Eigen::Vector3d(0.1, -0.2, -0.3),
                      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ())));
  t.clock_offset_s = -0.004;
  s.trackers.push_back(t);
  HandSource right;
  right.hand.side = core::HandSide::kRight;
  right.hand.hand_length = 0.2;
  right.glove = GloveSource{GloveSource::Format::kRaw, "glove.txt", "glove_cal.json", 0.5};
  right.tracker = "fastrak";
  right.station = 2;
  right.X_SensorWrist =
      core::make_pose(Eigen::Vector3d(0.0, 0.0, -0.03), Eigen::Quaterniond::Identity());
  right.tactile = TactileSource{"tactile.txt", "tactile_cal.json", 0.25};
  s.hands.push_back(right);
  HandSource left;
  left.hand.side = core::HandSide::kLeft;
  left.glove = GloveSource{GloveSource::Format::kExport, "glove_left.txt", "", 0.0};
  left.tracker = "fastrak";
  left.station = 1;
  s.hands.push_back(left);
  VisionSource v;
  v.file = "vision.csv";
  v.X_WCamera.translation() = Eigen::Vector3d(0.5, 0.0, 1.2);
  v.clock_offset_s = -0.033;
  v.objects.push_back({"spoon", "031_spoon", "obj7"});
  s.vision = v;
  s.table = core::SceneTable{};
  core::SceneObstacle shelf;
  shelf.name = "shelf";
  shelf.size = Eigen::Vector3d(0.3, 0.1, 0.02);
  s.obstacles.push_back(shelf);
  return s;
}

class SessionFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dexpbd_session_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const json& j) {
    const fs::path p = dir_ / "session.json";
    std::ofstream(p) << j.dump(1);
    return p;
  }
  json saved() {
    save_session(example_session(), dir_ / "example.json");
    return json::parse(std::ifstream(dir_ / "example.json"));
  }
  fs::path dir_;
};

TEST_F(SessionFile, RoundTripIsLossless) {
  const Session s = example_session();
  save_session(s, dir_ / "a.json");
  const Session r = load_session(dir_ / "a.json");
  EXPECT_EQ(r.name, s.name);
  EXPECT_EQ(r.task, s.task);
  EXPECT_EQ(r.rate_hz, s.rate_hz);
  EXPECT_EQ(r.max_gap_s, s.max_gap_s);
  EXPECT_EQ(r.contact_threshold, s.contact_threshold);
  EXPECT_EQ(r.start_s, s.start_s);
  EXPECT_EQ(r.end_s, s.end_s);
  ASSERT_EQ(r.hands.size(), 2u);
  EXPECT_EQ(r.hands[0].hand.side, core::HandSide::kRight);
  EXPECT_EQ(r.hands[0].hand.hand_length, 0.2);
  ASSERT_TRUE(r.hands[0].glove && r.hands[0].tactile);
  EXPECT_EQ(r.hands[0].glove->calibration, "glove_cal.json");
  EXPECT_EQ(r.hands[0].glove->clock_offset_s, 0.5);
  EXPECT_EQ(r.hands[0].tactile->clock_offset_s, 0.25);
  EXPECT_EQ(r.hands[0].station, 2);
  EXPECT_TRUE(r.hands[0].X_SensorWrist.isApprox(s.hands[0].X_SensorWrist, 1e-15));
  EXPECT_EQ(r.hands[1].glove->format, GloveSource::Format::kExport);
  EXPECT_FALSE(r.hands[1].tactile);
  ASSERT_EQ(r.trackers.size(), 1u);
  EXPECT_EQ(r.trackers[0].unit, LengthUnit::kCentimetre);
  EXPECT_TRUE(r.trackers[0].X_WTracker.isApprox(s.trackers[0].X_WTracker, 1e-15));
  EXPECT_EQ(r.trackers[0].clock_offset_s, -0.004);
  ASSERT_TRUE(r.vision);
  EXPECT_EQ(r.vision->objects[0].label, "obj7");
  EXPECT_EQ(r.vision->objects[0].object_id, "031_spoon");
  ASSERT_EQ(r.obstacles.size(), 1u);
  EXPECT_EQ(r.obstacles[0].size, s.obstacles[0].size);
  ASSERT_TRUE(r.table);
  EXPECT_EQ(r.base_directory, dir_);
  EXPECT_EQ(r.resolve("glove.txt"), dir_ / "glove.txt");
  // Saving what was loaded gives the same bytes.
  save_session(r, dir_ / "b.json");
  std::ifstream a(dir_ / "a.json"), b(dir_ / "b.json");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}),
            std::string(std::istreambuf_iterator<char>(b), {}));
}

TEST_F(SessionFile, ErrorsNameFileAndElement) {
  struct Case {
    std::function<void(json&)> edit;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](json& j) { j["schema_version"] = 9; }, "schema_version: unsupported schema_version 9"},
      {[](json& j) { j["colour"] = 1; }, "unknown key 'colour'"},
      {[](json& j) { j["rate_hz"] = -25; }, "rate_hz: expected a positive number [Hz]"},
      {[](json& j) { j.erase("end_s"); }, "give both start_s and end_s"},
      {[](json& j) { j["hands"][0]["side"] = "middle"; },
       "hands[0].side: expected \"left\" or \"right\""},
      {[](json& j) { j["hands"][1]["side"] = "right"; }, "hands[1].side: two hands with side"},
      {[](json& j) { j["hands"][0]["tracker"]["name"] = "liberty"; },
       "hands[0].tracker.name: unknown tracker 'liberty' (declared: fastrak)"},
      {[](json& j) { j["hands"][1]["tracker"]["station"] = 2; },
       "hands[1].tracker.station: station 2 of 'fastrak' is already used"},
      {[](json& j) { j["hands"][0]["tracker"]["station"] = 0; }, "expected a station number >= 1"},
      {[](json& j) { j["hands"][0]["glove"]["format"] = "5dt"; },
       "hands[0].glove.format: expected \"cyberglove-raw\" or \"cyberglove-export\""},
      {[](json& j) { j["hands"][0]["glove"].erase("calibration"); },
       "hands[0].glove: missing field 'calibration'"},
      {[](json& j) { j["trackers"][0]["unit"] = "feet"; }, "trackers[0].unit: expected \"inch\""},
      {[](json& j) { j["trackers"].push_back(j["trackers"][0]); },
       "trackers[1].name: duplicate tracker name 'fastrak'"},
      {[](json& j) { j["vision"]["objects"].push_back(j["vision"]["objects"][0]); },
       "vision.objects[1].name: duplicate object name 'spoon'"},
      {[](json& j) { j["obstacles"][0]["name"] = "spoon"; },
       "obstacles[0].name: obstacle name 'spoon'"},
      {[](json& j) {
         j["obstacles"][0]["box"] = {0.1, -0.1, 0.1};
       },
       "obstacles[0].box"},
      {[](json& j) {
         j["trackers"][0]["X_WTracker"]["position"] = {1, 2};
       },
       "trackers[0].X_WTracker"},
  };
  for (const Case& c : cases) {
    json j = saved();
    c.edit(j);
    const fs::path p = write(j);
    const std::string message = error_of([&] { load_session(p); });
    EXPECT_NE(message.find(p.string()), std::string::npos) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos)
        << "expected '" << c.expected << "' in: " << message;
  }
}

}  // namespace
}  // namespace dexpbd::capture
