// Contact, configuration and force task constraints of a segment (seed 003, section 4.2):
// - contact: a's model touches b's model (distance below the contact threshold), the contact
//   normal (from b towards a, expressed in b's frame) inside a region fitted to the measured
//   normals;
// - configuration: a hand's joint angles inside the hypercube of the demonstrated ones;
// - force: a tactile channel's force magnitude inside the demonstrated range (normal force
//   sensors: the direction is the channel's segment normal; the magnitude range is learned).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "dexpbd/constraints/frames.hpp"
#include "dexpbd/constraints/pose_constraints.hpp"
#include "dexpbd/constraints/regions.hpp"

namespace dexpbd::constraints {

struct ContactConstraint {
  std::string a, b;          ///< model names as in capture::ContactSample
  double threshold = 0.005;  ///< [m] a touches b when their distance is below
  /// Region of the unit normal nhat_BA expressed in b's frame (a box fitted to the normals).
  Region normal_region = SphereRegion(Eigen::Vector3d::UnitZ(), 1.0);
  int samples = 0;
  std::string id() const;  ///< "contact(a, b)"
};

struct ConfigurationConstraint {
  std::string hand;              ///< hand name
  Eigen::VectorXd lower, upper;  ///< [rad] per joint, core::human_hand_joint_names() order
  int samples = 0;
  std::string id() const;  ///< "configuration(hand)"
  bool satisfied(const Eigen::VectorXd& q) const;
};

struct ForceConstraint {
  std::string hand, channel;  ///< channel = the hand link the sensor sits on
  double min_newtons = 0.0, max_newtons = 0.0;
  int samples = 0;
  std::string id() const;  ///< "force(hand.channel)"
};

struct SegmentConstraintOptions {
  double contact_threshold = 0.005;
  ContactFrameOptions contacts;  ///< which contacts take part (>= 95 % of the samples)
  /// A force channel takes part when its force exceeds min_force_newtons in at least
  /// min_force_fraction of the samples (an idle sensor carries no constraint; forces ramp up
  /// and down inside a segment, so the fraction is lower than the contacts' 95 %).
  double min_force_newtons = 0.2;
  double min_force_fraction = 0.5;
  SampleSelection selection = SampleSelection::kWholeSegment;
};

struct SegmentConstraints {
  std::vector<ContactConstraint> contacts;
  std::vector<ConfigurationConstraint> configurations;
  std::vector<ForceConstraint> forces;
};

/// The contact, configuration and force constraints of a segment over all demonstrations.
SegmentConstraints generate_segment_constraints(const std::vector<FrameEvaluator>& demos,
                                                const SegmentSamples& segment,
                                                const SegmentConstraintOptions& options = {});

}  // namespace dexpbd::constraints
