#include "dexpbd/core/hand_map.hpp"

#include <gtest/gtest.h>

#include "../test_util.hpp"
#include "dexpbd/core/robot_loader.hpp"

namespace dexpbd::core {
namespace {

using test::error_of;

const std::filesystem::path kDatasets = DEXPBD_DATASETS_DIR;

TEST(HandMap, BundledAllegroTableNamesRealRobotFramesLinksAndDofs) {
  const HandMap map = load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json");
  const auto robot = load_robot(kDatasets / "robots/bimanual_lwr4_allegro.json");
  ASSERT_EQ(map.robot, robot->name());
  ASSERT_EQ(map.hands.size(), 2u);
  for (const HandCorrespondence& hand : map.hands) {
    EXPECT_FALSE(hand.finger_mapped("little")) << hand.human_hand;
    for (const std::string finger : {"thumb", "index", "middle", "ring"}) {
      EXPECT_TRUE(hand.finger_mapped(finger)) << finger;
      EXPECT_TRUE(hand.frames.count(finger + "_tip")) << finger;
      EXPECT_TRUE(hand.links.count(finger + "_distal")) << finger;
    }
    EXPECT_FALSE(hand.frames.count("little_tip"));
    for (const auto& [human, frame] : hand.frames) {
      EXPECT_TRUE(robot->find_frame(frame).has_value()) << human << " -> " << frame;
    }
    for (const auto& [human, link] : hand.links) {
      EXPECT_TRUE(robot->find_link(link).has_value()) << human << " -> " << link;
    }
    EXPECT_EQ(hand.finger_dofs.size(), 16u);
    for (const std::string& dof : hand.finger_dofs) {
      EXPECT_TRUE(robot->find_dof(dof).has_value()) << dof;
    }
  }
  // The right index fingertip link carries the right index tip frame (mirrored numbering).
  const HandCorrespondence& right = *map.find("right");
  const HandCorrespondence& left = *map.find("left");
  EXPECT_EQ(robot->frames()[robot->frame_index(right.frames.at("index_tip"))].link,
            robot->link_index(right.links.at("index_distal")));
  EXPECT_EQ(robot->frames()[robot->frame_index(left.frames.at("index_tip"))].link,
            robot->link_index(left.links.at("index_distal")));
  EXPECT_EQ(map.find("nobody"), nullptr);
}

TEST(HandMap, JsonRoundTrip) {
  const HandMap map = load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json");
  const HandMap back = hand_map_from_json(to_json(map), "round trip");
  EXPECT_EQ(to_json(back), to_json(map));
}

TEST(HandMap, FingerOfFramesAndLinks) {
  EXPECT_EQ(human_finger_of("thumb_tip"), "thumb");
  EXPECT_EQ(human_finger_of("little_distal"), "little");
  EXPECT_EQ(human_finger_of("index_mcp_flexion"), "index");
  EXPECT_FALSE(human_finger_of("wrist"));
  EXPECT_FALSE(human_finger_of("palm"));
  EXPECT_FALSE(human_finger_of("thumb"));
}

TEST(HandMap, BadInputNamesTheElement) {
  Json j = to_json(load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json"));
  {
    Json bad = j;
    bad["hands"][1]["fingers"].erase("ring");
    EXPECT_NE(error_of([&] { hand_map_from_json(bad, "m.json"); }).find("m.json: hands[1].fingers"),
              std::string::npos);
  }
  {
    Json bad = j;
    bad["hands"][0]["frames"]["little_tip"] = "left_little_tip";
    EXPECT_NE(
        error_of([&] { hand_map_from_json(bad, "m.json"); }).find("'little_tip' maps to the robot"),
        std::string::npos);
  }
  {
    Json bad = j;
    bad["hands"][0]["fingers"]["pinky"] = nullptr;
    EXPECT_NE(error_of([&] { hand_map_from_json(bad, "m.json"); }).find("not a human finger"),
              std::string::npos);
  }
  {
    Json bad = j;
    bad["schema_version"] = 2;
    EXPECT_NE(error_of([&] { hand_map_from_json(bad, "m.json"); }).find("schema_version 2"),
              std::string::npos);
  }
  {
    Json bad = j;
    bad["hands"].push_back(bad["hands"][0]);
    EXPECT_NE(error_of([&] { hand_map_from_json(bad, "m.json"); }).find("listed twice"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace dexpbd::core
