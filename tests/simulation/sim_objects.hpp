// Test objects for the simulation tests.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "dexpbd/core/object.hpp"

namespace dexpbd::simulation::testing {

// A cube object of side s [m] and mass m [kg] (uniform density), its origin at the centre.
inline std::shared_ptr<const core::ObjectModel> cube_object(double s, double m) {
  auto mesh = std::make_shared<core::TriangleMesh>();
  for (int i = 0; i < 8; ++i) {
    mesh->vertices.emplace_back((i & 1 ? 0.5 : -0.5) * s, (i & 2 ? 0.5 : -0.5) * s,
                                (i & 4 ? 0.5 : -0.5) * s);
  }
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) mesh->faces.emplace_back(t[0], t[1], t[2]);
  auto o = std::make_shared<core::ObjectModel>();
  o->id = "cube";
  o->name = "cube";
  o->mesh = mesh;
  o->convex_pieces = {mesh};
  o->mass = m;
  o->inertia_Com = Eigen::Matrix3d::Identity() * (m * s * s / 6.0);
  o->friction = 0.6;
  return o;
}

}  // namespace dexpbd::simulation::testing
