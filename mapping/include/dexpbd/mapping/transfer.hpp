// Contact-frame transfer through a surface map (docs/mapping.md#transfer): the frame's origin is
// located on the nearest face of A (barycentric coordinates), its rotation stored relative to
// that face's local frame; the face is mapped through the correspondence, the origin placed by
// the barycentric coordinates on the mapped face (and onto B's surface), the orientation by the
// stored rotation applied to the mapped face's frame.
#pragma once

#include <Eigen/Geometry>

#include "dexpbd/core/json_io.hpp"
#include "dexpbd/mapping/correspondence.hpp"

namespace dexpbd::mapping {

struct FrameTransfer {
  Eigen::Isometry3d X_OF = Eigen::Isometry3d::Identity();  ///< the frame on B, in B's frame
  SurfacePoint on_a;                                       ///< the nearest point of A to the origin
  SurfacePoint on_b;                                       ///< where the mapped origin lands on B
  Eigen::Vector3i mapped_face = Eigen::Vector3i::Constant(-1);  ///< B vertices of the image
  double normal_offset = 0.0;     ///< origin's signed distance from A's face plane (kept) [m]
  bool degenerate_image = false;  ///< the image triangle collapsed: B's face frame was used
  Eigen::Matrix3d R_face_frame = Eigen::Matrix3d::Identity();  ///< stored relative rotation
};

/// Transfers X_OF (a frame in A's object frame) to B. `map` must come from A's and B's
/// surfaces (sizes checked: InputError naming `where`).
FrameTransfer transfer_frame(const Eigen::Isometry3d& X_OF, const core::TriangleMesh& a,
                             const core::TriangleMesh& b, const SurfaceMap& map,
                             const std::string& where);

core::Json to_json(const FrameTransfer& transfer);

}  // namespace dexpbd::mapping
