// Building blocks of hand-written strategy graphs for tests and benches: a pose constraint
// between two frames in a region, an axis-aligned cube region.
#pragma once

#include <Eigen/Core>

#include "dexpbd/constraints/strategy_graph.hpp"

namespace dexpbd::testing {

inline constraints::TaskConstraint pose_tc(int id, constraints::PoseQuantity quantity,
                                           const constraints::FrameRef& a,
                                           const constraints::FrameRef& b,
                                           const constraints::Region& region) {
  constraints::PoseConstraint p;
  p.quantity = quantity;
  p.a = a;
  p.b = b;
  p.region = region;
  constraints::TaskConstraint t;
  t.id = id;
  t.value = p;
  return t;
}

/// The cube of half side `half` [m or rad] around `center`, axis-aligned.
inline constraints::BoxRegion cube(const Eigen::Vector3d& center, double half) {
  return constraints::BoxRegion(center, Eigen::Matrix3d::Identity(),
                                Eigen::Vector3d::Constant(half));
}

}  // namespace dexpbd::testing
