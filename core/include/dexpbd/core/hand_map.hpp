// The human-to-robot hand correspondence table (issue 4, seed 003 section 6.1): which robot
// frame, link and finger stands for each human hand frame, link and finger. A robot hand with
// fewer fingers (the Allegro has four) leaves a human finger unmapped; constraints on it are
// dropped by the relaxation and reported. The table is data (datasets/robots/*_hand_map.json,
// format in docs/hand_map.md), so another robot hand needs no code change.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"

namespace dexpbd::core {

/// The five human fingers in the human hand model's order.
const std::vector<std::string>& human_finger_names();

/// The finger a human hand frame or link belongs to: "thumb_tip" -> "thumb", "index_distal" ->
/// "index"; nullopt for the wrist, palm and anything else.
std::optional<std::string> human_finger_of(const std::string& frame_or_link);

struct HandCorrespondence {
  std::string human_hand;   ///< demonstrator's hand name: "left" / "right"
  std::string robot_hand;   ///< a name for reports, e.g. "right Allegro"
  std::string robot_wrist;  ///< robot frame that corresponds to the human wrist frame
  /// human finger -> robot finger name (the robot's own word), nullopt: no counterpart.
  std::map<std::string, std::optional<std::string>> fingers;
  /// human frame (wrist, palm, <finger>_tip) -> robot frame name in the robot model.
  std::map<std::string, std::string> frames;
  /// human link (palm, <finger>_proximal/_middle/_distal, thumb_metacarpal) -> robot link.
  std::map<std::string, std::string> links;
  /// Robot dofs (joint names) of this hand's fingers.
  std::vector<std::string> finger_dofs;

  /// True when the human finger has a robot counterpart (unknown finger names: false).
  bool finger_mapped(const std::string& human_finger) const;
};

struct HandMap {
  int schema_version = 1;
  std::string robot;  ///< robot model name the frames and links belong to
  std::vector<HandCorrespondence> hands;

  /// nullptr when the human hand has no correspondence.
  const HandCorrespondence* find(const std::string& human_hand) const;
};

Json to_json(const HandMap& map);
/// InputError naming `where` and the element on malformed input.
HandMap hand_map_from_json(const Json& j, const std::string& where);
HandMap load_hand_map(const std::filesystem::path& path);

}  // namespace dexpbd::core
