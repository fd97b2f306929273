#include "activity.hpp"

#include <array>
#include <cmath>
#include <string>

#include "dexpbd/core/error.hpp"

namespace dexpbd::segmentation::internal {
namespace {

const std::array<const char*, 5> kTipNames = {"thumb_tip", "index_tip", "middle_tip", "ring_tip",
                                              "little_tip"};

ActivitySignal make_signal(const std::string& name, const std::string& unit, Hysteresis h,
                           std::size_t n) {
  ActivitySignal s;
  s.name = name;
  s.unit = unit;
  s.thresholds = h;
  s.speed.assign(n, 0.0);
  s.known.assign(n, 0);
  s.normalised.assign(n, 0.0);
  return s;
}

// Prefix sums of the validity flags: the window [k-h, k+h] is fully valid iff its sum is 2h+1.
std::vector<int> valid_prefix(const std::vector<char>& valid) {
  std::vector<int> prefix(valid.size() + 1, 0);
  for (std::size_t i = 0; i < valid.size(); ++i) prefix[i + 1] = prefix[i] + (valid[i] ? 1 : 0);
  return prefix;
}

bool window_valid(const std::vector<int>& prefix, int k, int h) {
  const int n = static_cast<int>(prefix.size()) - 1;
  if (k - h < 0 || k + h >= n) return false;
  return prefix[k + h + 1] - prefix[k - h] == 2 * h + 1;
}

void normalise(ActivitySignal& s) {
  for (std::size_t k = 0; k < s.speed.size(); ++k)
    s.normalised[k] = s.known[k] ? s.speed[k] / s.thresholds.enter : 0.0;
}

}  // namespace

std::vector<double> derivative_weights(int h, double dt) {
  DEXPBD_DEMAND(h >= 1 && dt > 0.0, "differentiator needs h >= 1 and dt > 0");
  double sum_j2 = 0.0;
  for (int j = -h; j <= h; ++j) sum_j2 += static_cast<double>(j) * j;
  std::vector<double> w(2 * h + 1);
  for (int j = -h; j <= h; ++j) w[j + h] = j / (dt * sum_j2);
  return w;
}

void vector_speed(const std::vector<Eigen::VectorXd>& x, const std::vector<char>& valid,
                  const std::vector<double>& weights, ActivitySignal& out) {
  const int n = static_cast<int>(x.size());
  const int h = static_cast<int>(weights.size() / 2);
  DEXPBD_DEMAND(valid.size() == x.size() && out.speed.size() == x.size(), "stream sizes differ");
  const std::vector<int> prefix = valid_prefix(valid);
  for (int k = 0; k < n; ++k) {
    if (!window_valid(prefix, k, h)) continue;
    Eigen::VectorXd d = Eigen::VectorXd::Zero(x[k].size());
    for (int j = -h; j <= h; ++j) d += weights[j + h] * x[k + j];
    out.speed[k] = d.norm();
    out.known[k] = 1;
  }
  normalise(out);
}

void pose_speeds(const std::vector<Eigen::Isometry3d>& X, const std::vector<char>& valid,
                 const std::vector<double>& weights, ActivitySignal& linear,
                 ActivitySignal& angular) {
  const int n = static_cast<int>(X.size());
  const int h = static_cast<int>(weights.size() / 2);
  DEXPBD_DEMAND(valid.size() == X.size(), "stream sizes differ");
  const std::vector<int> prefix = valid_prefix(valid);
  for (int k = 0; k < n; ++k) {
    if (!window_valid(prefix, k, h)) continue;
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    const Eigen::Matrix3d R_kW = X[k].linear().transpose();
    for (int j = -h; j <= h; ++j) {
      v += weights[j + h] * X[k + j].translation();
      // Rotations relative to the window's centre stay far from the log map's cut at pi, so
      // the derivative is free of wrap-around jumps.
      const Eigen::AngleAxisd aa(R_kW * X[k + j].linear());
      w += weights[j + h] * aa.angle() * aa.axis();
    }
    linear.speed[k] = v.norm();
    angular.speed[k] = w.norm();
    linear.known[k] = angular.known[k] = 1;
  }
  normalise(linear);
  normalise(angular);
}

bool hand_is_usable(const capture::HandTrack& hand) {
  const bool wrist = !hand.wrist_valid.empty() && hand.X_WWrist.size() == hand.wrist_valid.size();
  bool tips = false;
  for (const char* tip : kTipNames) tips = tips || hand.measured_frames.count(tip) > 0;
  return wrist && (!hand.q.empty() || tips);
}

std::vector<ActivitySignal> activity_signals(const capture::Demonstration& demo,
                                             const SegmentationOptions& options) {
  const std::size_t n = demo.num_samples();
  const std::vector<double> weights = derivative_weights(options.half_window, 1.0 / demo.rate_hz);
  std::vector<ActivitySignal> signals;
  for (const capture::HandTrack& hand : demo.hands) {
    if (!hand_is_usable(hand)) continue;
    const std::string prefix = hand.name + ".";
    if (!hand.q.empty()) {
      ActivitySignal s =
          make_signal(prefix + "finger_joints", "rad/s", options.finger_joint_speed, n);
      vector_speed(hand.q, hand.q_valid, weights, s);
      signals.push_back(std::move(s));
    } else {
      // Keypoint hands: fingertip positions in the wrist frame, so that wrist motion does not
      // count as finger motion (it has measures of its own).
      std::vector<Eigen::VectorXd> p(n);
      std::vector<const std::vector<Eigen::Isometry3d>*> tips;
      for (const char* tip : kTipNames) {
        const auto it = hand.measured_frames.find(tip);
        if (it != hand.measured_frames.end()) tips.push_back(&it->second);
      }
      for (std::size_t k = 0; k < n; ++k) {
        p[k].resize(3 * static_cast<Eigen::Index>(tips.size()));
        const Eigen::Isometry3d X_WristW = hand.X_WWrist[k].inverse();
        for (std::size_t i = 0; i < tips.size(); ++i)
          p[k].segment<3>(3 * static_cast<Eigen::Index>(i)) =
              X_WristW * (*tips[i])[k].translation();
      }
      ActivitySignal s = make_signal(prefix + "fingertips", "m/s", options.fingertip_speed, n);
      vector_speed(p, hand.wrist_valid, weights, s);
      signals.push_back(std::move(s));
    }
    if (!hand.forces.empty()) {
      ActivitySignal s = make_signal(prefix + "force_rate", "N/s", options.force_rate, n);
      vector_speed(hand.forces, hand.forces_valid, weights, s);
      signals.push_back(std::move(s));
    }
    ActivitySignal lin = make_signal(prefix + "wrist_linear", "m/s", options.wrist_linear_speed, n);
    ActivitySignal ang =
        make_signal(prefix + "wrist_angular", "rad/s", options.wrist_angular_speed, n);
    pose_speeds(hand.X_WWrist, hand.wrist_valid, weights, lin, ang);
    signals.push_back(std::move(lin));
    signals.push_back(std::move(ang));
  }
  return signals;
}

}  // namespace dexpbd::segmentation::internal
