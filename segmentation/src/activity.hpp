// Private: the activity measures of a demonstration (smoothed speeds of finger joints,
// fingertips, forces and wrists) for segment().
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/segmentation/segmentation.hpp"

namespace dexpbd::segmentation::internal {

/// Savitzky-Golay first-derivative weights for the window offsets -h..h at sample spacing dt
/// (quadratic fit; for a symmetric window they equal the linear fit's j / (dt sum j^2)).
std::vector<double> derivative_weights(int h, double dt);

/// Norm of the smoothed derivative of a vector stream; known where the whole window is valid.
void vector_speed(const std::vector<Eigen::VectorXd>& x, const std::vector<char>& valid,
                  const std::vector<double>& weights, ActivitySignal& out);

/// Wrist linear speed and body-frame angular speed of a pose stream.
void pose_speeds(const std::vector<Eigen::Isometry3d>& X, const std::vector<char>& valid,
                 const std::vector<double>& weights, ActivitySignal& linear,
                 ActivitySignal& angular);

/// True when the hand has finger data (q, or measured fingertip frames) and a wrist stream.
bool hand_is_usable(const capture::HandTrack& hand);

/// Every measure of every hand with the streams for it, named "<hand>.<measure>".
std::vector<ActivitySignal> activity_signals(const capture::Demonstration& demo,
                                             const SegmentationOptions& options);

}  // namespace dexpbd::segmentation::internal
