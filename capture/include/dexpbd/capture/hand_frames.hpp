// Frames of a demonstrator's hand over a demonstration: wrist, palm, fingertips and every
// phalanx, in world, from the glove angles and the wrist tracker through the human hand model
// (or the measured frames of a keypoint recording such as DexMV).
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/core/model.hpp"

namespace dexpbd::capture {

/// A frame's track: one pose per demonstration sample, valid where every input was measured.
struct FrameTrack {
  std::vector<Eigen::Isometry3d> X_WF;
  std::vector<char> valid;
};

/// All frames of one hand, keyed by name without the hand prefix:
/// - a hand with joint angles and a wrist stream: every link of core::build_human_hand (e.g.
///   "index_distal", "thumb_metacarpal") and its named frames ("wrist", "palm", "thumb_tip", ...,
///   "little_tip"), valid where q and the wrist are both valid;
/// - a hand with measured_frames: those frames, valid where wrist_valid.
/// A hand with neither gives an empty map.
std::map<std::string, FrameTrack> hand_frames(const HandTrack& hand);

/// Link poses of the hand model at one configuration, wrist at X_WWrist, indexed like
/// model.links(). (The building block of hand_frames and of contact computation.)
std::vector<Eigen::Isometry3d> hand_link_poses(const core::KinematicModel& hand_model,
                                               const Eigen::VectorXd& q,
                                               const Eigen::Isometry3d& X_WWrist);

}  // namespace dexpbd::capture
