// Small synthetic meshes for the mapping tests.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <utility>

#include "dexpbd/core/mesh.hpp"

namespace dexpbd::mapping::testing {

/// Icosphere of radius 1 with `levels` subdivisions (level 3: 642 vertices).
inline core::TriangleMesh icosphere(int levels) {
  core::TriangleMesh m;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  for (const Eigen::Vector3d& v :
       {Eigen::Vector3d(-1, t, 0), Eigen::Vector3d(1, t, 0), Eigen::Vector3d(-1, -t, 0),
        Eigen::Vector3d(1, -t, 0), Eigen::Vector3d(0, -1, t), Eigen::Vector3d(0, 1, t),
        Eigen::Vector3d(0, -1, -t), Eigen::Vector3d(0, 1, -t), Eigen::Vector3d(t, 0, -1),
        Eigen::Vector3d(t, 0, 1), Eigen::Vector3d(-t, 0, -1), Eigen::Vector3d(-t, 0, 1)})
    m.vertices.push_back(v.normalized());
  m.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    const auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back(
          (m.vertices[static_cast<std::size_t>(a)] + m.vertices[static_cast<std::size_t>(b)])
              .normalized());
      const int id = static_cast<int>(m.vertices.size()) - 1;
      mid[key] = id;
      return id;
    };
    std::vector<Eigen::Vector3i> faces;
    for (const Eigen::Vector3i& f : m.faces) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      faces.emplace_back(f[0], a, c);
      faces.emplace_back(f[1], b, a);
      faces.emplace_back(f[2], c, b);
      faces.emplace_back(a, b, c);
    }
    m.faces = faces;
  }
  return m;
}

/// An asymmetric genus-zero blob (no mirror or rotational symmetry), about 10 cm long.
inline core::TriangleMesh blob(int levels) {
  core::TriangleMesh m = icosphere(levels);
  for (Eigen::Vector3d& v : m.vertices) {
    const double r =
        1.0 + 0.35 * std::exp(-8.0 * (v - Eigen::Vector3d(1, 0, 0)).squaredNorm()) +
        0.2 * std::exp(-10.0 * (v - Eigen::Vector3d(0, 0.8, 0.6).normalized()).squaredNorm()) +
        0.1 * v.y() * v.z();
    v = Eigen::Vector3d(0.05 * r * v.x(), 0.03 * r * v.y(), 0.02 * r * v.z());
  }
  return m;
}

/// A torus (genus one): major radius R, minor r, n x m grid.
inline core::TriangleMesh torus(double R, double r, int n, int m) {
  core::TriangleMesh t;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / m;
      t.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u),
                              (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const int a = i * m + j, b = ((i + 1) % n) * m + j, c = ((i + 1) % n) * m + (j + 1) % m,
                d = i * m + (j + 1) % m;
      t.faces.emplace_back(a, b, c);
      t.faces.emplace_back(a, c, d);
    }
  return t;
}

}  // namespace dexpbd::mapping::testing
