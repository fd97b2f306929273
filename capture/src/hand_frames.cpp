// Hand frames through the human hand model (capture/hand_frames.hpp).
#include "dexpbd/capture/hand_frames.hpp"

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/kinematics.hpp"

namespace dexpbd::capture {

std::vector<Eigen::Isometry3d> hand_link_poses(const core::KinematicModel& hand_model,
                                               const Eigen::VectorXd& q,
                                               const Eigen::Isometry3d& X_WWrist) {
  core::KinematicData data(hand_model);
  data.X_WRoot = X_WWrist;
  core::forward_kinematics(hand_model, data, q);
  return data.X_WL;
}

std::map<std::string, FrameTrack> hand_frames(const HandTrack& hand) {
  std::map<std::string, FrameTrack> out;
  const std::size_t n = hand.X_WWrist.size();
  if (!hand.measured_frames.empty()) {
    for (const auto& [name, poses] : hand.measured_frames) {
      out[name] = FrameTrack{poses, hand.wrist_valid};
    }
    return out;
  }
  if (hand.q.empty() || n == 0) return out;
  DEXPBD_DEMAND(hand.q.size() == n, "hand streams of different lengths");
  core::HumanHandParameters parameters = hand.hand;
  parameters.name_prefix.clear();
  const core::KinematicModel model = core::build_human_hand(parameters);
  core::KinematicData data(model);
  const int num_frames = model.num_frames();
  std::vector<FrameTrack*> tracks(static_cast<std::size_t>(num_frames));
  for (int f = 0; f < num_frames; ++f) {
    FrameTrack& track = out[model.frames()[static_cast<std::size_t>(f)].name];
    track.X_WF.assign(n, Eigen::Isometry3d::Identity());
    track.valid.assign(n, 0);
    tracks[static_cast<std::size_t>(f)] = &track;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!hand.q_valid[k] || !hand.wrist_valid[k]) continue;
    data.X_WRoot = hand.X_WWrist[k];
    core::forward_kinematics(model, data, hand.q[k]);
    for (int f = 0; f < num_frames; ++f) {
      FrameTrack& track = *tracks[static_cast<std::size_t>(f)];
      track.X_WF[k] = core::frame_pose(model, data, f);
      track.valid[k] = 1;
    }
  }
  return out;
}

}  // namespace dexpbd::capture
