// Contact detection on a synchronised demonstration: for every sample, the distance between each
// hand segment (the human hand model's capsules) and each object (its full scan mesh, FCL BVH),
// between objects, and between objects and the table / static obstacles. A contact is recorded
// when closer than a threshold, with the closest points and the normal.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::capture {

/// Distance from a capsule (segment p0_W-p1_W, radius) to a body whose distance shapes are given
/// in its frame B at X_WB; nullopt when not closer than `threshold`. p_WA is on the capsule,
/// p_WB on the body, nhat_BA_W from the body towards the capsule. The query runs in B with the
/// body at the identity (FCL's mesh witness points are only reliable there).
std::optional<ContactSample> capsule_body_contact(const Eigen::Vector3d& p0_W,
                                                  const Eigen::Vector3d& p1_W, double radius,
                                                  const core::WorldBody& body,
                                                  const Eigen::Isometry3d& X_WB, double threshold);

/// Distance between two bodies (shapes in their frames) posed at X_WA and X_WB; nullopt when not
/// closer than threshold. Same conventions as capsule_body_contact.
std::optional<ContactSample> body_body_contact(const core::WorldBody& a,
                                               const Eigen::Isometry3d& X_WA,
                                               const core::WorldBody& b,
                                               const Eigen::Isometry3d& X_WB, double threshold);

struct ContactOptions {
  double threshold = 0.005;  ///< [m]
  bool hand_object = true;
  bool object_object = true;
  bool object_environment = true;  ///< objects vs table and static obstacles
};

/// Computes all contacts of a demonstration from its hand frames (capture/hand_frames.hpp:
/// glove + tracker through the hand model, or measured keypoint frames) and object poses, and
/// returns them sorted by sample, then (a, b). Samples where a body's pose is missing give no
/// contact for it. Model names as in ContactSample ("right.index_distal", object instance names,
/// "table", obstacle names). Objects are looked up by id in `objects`.
std::vector<ContactSample> compute_contacts(const Demonstration& demo,
                                            const std::vector<core::SceneObstacle>& obstacles,
                                            core::ObjectLibrary& objects,
                                            const ContactOptions& options);

}  // namespace dexpbd::capture
