// Linear velocity Jacobian of a point fixed on a robot frame's body (internal to planning/).
#pragma once

#include <Eigen/Core>

#include "dexpbd/core/kinematics.hpp"

namespace dexpbd::planning::internal {

/// d p_W / d q (3 x num_dofs) of the point p_W moving rigidly with `frame`, from the FK in
/// `data`; J6 is the frame's 6 x num_dofs scratch Jacobian.
inline Eigen::Matrix3Xd point_jacobian(const core::KinematicModel& model,
                                       const core::KinematicData& data, int frame,
                                       const Eigen::Vector3d& p_W, core::Matrix6X& J6) {
  core::frame_jacobian(model, data, frame, J6);
  const Eigen::Vector3d r = p_W - core::frame_pose(model, data, frame).translation();
  Eigen::Matrix3Xd J = J6.topRows<3>();
  for (int d = 0; d < J.cols(); ++d) J.col(d) += J6.col(d).tail<3>().cross(r);
  return J;
}

}  // namespace dexpbd::planning::internal
