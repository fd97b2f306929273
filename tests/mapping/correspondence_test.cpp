#include "dexpbd/mapping/correspondence.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "dexpbd/core/error.hpp"
#include "dexpbd/mapping/evaluation.hpp"
#include "test_meshes.hpp"

namespace dexpbd::mapping {
namespace {

using testing::blob;
using testing::torus;

TEST(Surface, BlobIsAGenusZeroManifold) {
  const Surface s = prepare_surface(blob(3), "blob", {.require_genus_zero = true});
  EXPECT_TRUE(s.topology.manifold);
  EXPECT_EQ(s.topology.genus, 0);
  EXPECT_EQ(s.topology.components, 1);
  EXPECT_EQ(s.topology.boundary_loops, 0);
  EXPECT_EQ(s.topology.euler_characteristic, 2);
  EXPECT_GT(s.area, 0.0);
}

TEST(Surface, TorusIsRejectedWhenGenusZeroIsRequired) {
  const core::TriangleMesh t = torus(0.05, 0.02, 24, 12);
  EXPECT_EQ(prepare_surface(t, "torus.ply").topology.genus, 1);
  try {
    prepare_surface(t, "torus.ply", {.require_genus_zero = true});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("torus.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("genus 1"), std::string::npos) << e.what();
  }
}

TEST(Surface, NonManifoldEdgeIsAnError) {
  core::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0.2}};
  // A tetrahedron plus a fin on edge (0, 1): three faces on one edge.
  m.faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}, {0, 1, 4}};
  try {
    prepare_surface(m, "fin.ply", {.repair_non_manifold = false});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fin.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a 2-manifold"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("more than two faces"), std::string::npos) << e.what();
  }
}

TEST(Surface, NonManifoldEdgeIsRepairedAndReported) {
  core::TriangleMesh m = testing::icosphere(2);
  // A second sphere sharing one edge with the first (as welding two coincident scan vertices
  // does): that edge then has four faces.
  core::TriangleMesh other = testing::icosphere(2);
  const Eigen::Vector3i shared = m.faces[0];
  const Eigen::Vector3d a = m.vertices[static_cast<std::size_t>(shared[0])];
  const Eigen::Vector3d b = m.vertices[static_cast<std::size_t>(shared[1])];
  // Mirror the copy through the plane through a, b perpendicular to the sphere's radius.
  const Eigen::Vector3d n = (0.5 * (a + b)).normalized();
  std::vector<int> index(other.vertices.size());
  for (std::size_t i = 0; i < other.vertices.size(); ++i) {
    Eigen::Vector3d v = other.vertices[i];
    v = v - 2.0 * (v - 0.5 * (a + b)).dot(n) * n;
    if ((v - a).norm() < 1e-12) {
      index[i] = shared[0];
    } else if ((v - b).norm() < 1e-12) {
      index[i] = shared[1];
    } else {
      index[i] = static_cast<int>(m.vertices.size());
      m.vertices.push_back(v);
    }
  }
  for (const Eigen::Vector3i& f : other.faces)
    m.faces.emplace_back(index[static_cast<std::size_t>(f[0])],
                         index[static_cast<std::size_t>(f[2])],
                         index[static_cast<std::size_t>(f[1])]);
  const Surface s = prepare_surface(m, "two_spheres.ply", {.require_connected = false});
  EXPECT_TRUE(s.topology.manifold);
  EXPECT_FALSE(s.repaired.empty());
  EXPECT_GE(s.duplicated_vertices, 2);
  EXPECT_GT(s.mesh.volume(), 0.0);
}

TEST(Surface, EmptyAndDegenerateMeshesAreErrors) {
  core::TriangleMesh m;
  EXPECT_THROW(prepare_surface(m, "empty.ply"), InputError);
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  m.faces = {{0, 1, 2}};  // zero area
  EXPECT_THROW(prepare_surface(m, "flat.ply"), InputError);
}

TEST(Surface, KdTreeFindsTheNearestPoint) {
  const core::TriangleMesh m = blob(3);
  const PointKdTree tree(m.vertices);
  for (std::size_t i = 0; i < m.vertices.size(); i += 37) {
    const Eigen::Vector3d q = m.vertices[i] + Eigen::Vector3d(1e-4, -2e-4, 3e-4);
    int brute = 0;
    for (std::size_t j = 1; j < m.vertices.size(); ++j)
      if ((m.vertices[j] - q).squaredNorm() <
          (m.vertices[static_cast<std::size_t>(brute)] - q).squaredNorm())
        brute = static_cast<int>(j);
    EXPECT_EQ(tree.nearest(q), brute);
  }
}

TEST(Spectral, EigenbasisIsMassOrthonormalAndStartsAtZero) {
  const Surface s = prepare_surface(blob(3), "blob");
  const Eigenbasis e = laplace_beltrami_basis(s.mesh, 20, "blob");
  ASSERT_EQ(e.eigenvectors.cols(), 20);
  EXPECT_NEAR(e.eigenvalues[0], 0.0, 1e-6);
  for (int k = 1; k < 20; ++k) EXPECT_GE(e.eigenvalues[k], e.eigenvalues[k - 1] - 1e-9);
  const Eigen::MatrixXd G = e.eigenvectors.transpose() * e.mass.asDiagonal() * e.eigenvectors;
  EXPECT_LT((G - Eigen::MatrixXd::Identity(20, 20)).cwiseAbs().maxCoeff(), 1e-6);
}

// Both methods map a scaled, rigidly moved copy: nearly all points within 5% of sqrt(area) in
// geodesic error. The extrinsic method takes a non-uniform scaling; the intrinsic one needs a
// near-isometry (it measures 7% under 0.05 on this non-uniform scaling, see docs/mapping.md), so
// it gets a uniform scaling (an isometry after the unit-area normalisation).
class ScaledCopy : public ::testing::TestWithParam<CorrespondenceMethod> {};

TEST_P(ScaledCopy, MapsWithinTolerance) {
  const Surface a = prepare_surface(blob(4), "blob");
  DeformationOptions d;
  d.scale = GetParam() == CorrespondenceMethod::kExtrinsic ? Eigen::Vector3d(1.25, 0.85, 1.1)
                                                           : Eigen::Vector3d(1.3, 1.3, 1.3);
  const DeformedCopy copy = deform(a.mesh, Deformation::kNonUniformScale, 3, d);
  const Surface b = prepare_surface(copy.mesh, "scaled blob");
  CorrespondenceOptions options;
  options.method = GetParam();
  options.intrinsic.samples = 800;
  const SurfaceMap map = compute_correspondence(a, b, options);
  ASSERT_EQ(map.target_vertex.size(), a.mesh.vertices.size());
  const std::vector<int> samples = farthest_point_samples(a.mesh, 100, 1);
  const std::vector<double> errors = geodesic_errors(map, copy.true_target_vertex, b.mesh, samples);
  const std::vector<double> curve = error_curve(errors, {0.05, 0.25});
  EXPECT_GE(curve[0], 0.9) << to_string(GetParam());
  EXPECT_GE(curve[1], 0.99) << to_string(GetParam());
}

INSTANTIATE_TEST_SUITE_P(Methods, ScaledCopy,
                         ::testing::Values(CorrespondenceMethod::kExtrinsic,
                                           CorrespondenceMethod::kIntrinsic),
                         [](const auto& info) { return to_string(info.param); });

// The extrinsic method's deformation-graph non-rigid ICP maps a bent, rigidly moved copy of the
// asymmetric blob (measured: 89 % under 0.05, 100 % under 0.25).
TEST(Correspondence, ExtrinsicMapsABentCopy) {
  const Surface a = prepare_surface(blob(4), "blob");
  const DeformedCopy copy = deform(a.mesh, Deformation::kBend, 5);
  const Surface b = prepare_surface(copy.mesh, "bent blob");
  CorrespondenceOptions options;
  options.method = CorrespondenceMethod::kExtrinsic;
  const SurfaceMap map = compute_correspondence(a, b, options);
  const std::vector<int> samples = farthest_point_samples(a.mesh, 100, 1);
  const std::vector<double> errors = geodesic_errors(map, copy.true_target_vertex, b.mesh, samples);
  const std::vector<double> curve = error_curve(errors, {0.05, 0.25});
  EXPECT_GE(curve[0], 0.85);
  EXPECT_GE(curve[1], 0.99);
}

TEST(Correspondence, DeterministicForASeed) {
  const Surface a = prepare_surface(blob(3), "blob");
  const Surface b = prepare_surface(deform(a.mesh, Deformation::kBend, 2).mesh, "bent");
  for (CorrespondenceMethod m :
       {CorrespondenceMethod::kExtrinsic, CorrespondenceMethod::kIntrinsic}) {
    CorrespondenceOptions o;
    o.method = m;
    o.seed = 7;
    EXPECT_EQ(compute_correspondence(a, b, o).target_vertex,
              compute_correspondence(a, b, o).target_vertex);
  }
}

TEST(Correspondence, MapFileRoundTripsAndRejectsBadInput) {
  SurfaceMap map;
  map.method = CorrespondenceMethod::kIntrinsic;
  map.target_vertex = {2, 0, 1};
  map.target_vertices = 3;
  const core::Json j = to_json(map, "a.ply", "b.ply");
  const SurfaceMap back = surface_map_from_json(j, "map.json");
  EXPECT_EQ(back.target_vertex, map.target_vertex);
  EXPECT_EQ(back.method, map.method);
  core::Json bad = j;
  bad["target_vertex"][1] = 5;
  try {
    surface_map_from_json(bad, "map.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("target_vertex[1]"), std::string::npos) << e.what();
  }
  bad = j;
  bad["method"] = "magic";
  EXPECT_THROW(surface_map_from_json(bad, "map.json"), InputError);
  EXPECT_THROW(correspondence_method_from_string("magic", "--method"), InputError);
}

TEST(Evaluation, ErrorCurveCountsFractions) {
  const std::vector<double> c = error_curve({0.0, 0.01, 0.1, 0.3}, {0.0, 0.05, 0.25, 1.0});
  EXPECT_DOUBLE_EQ(c[0], 0.25);
  EXPECT_DOUBLE_EQ(c[1], 0.5);
  EXPECT_DOUBLE_EQ(c[2], 0.75);
  EXPECT_DOUBLE_EQ(c[3], 1.0);
}

TEST(Evaluation, GeodesicDistancesOnASphereMatchArcs) {
  const core::TriangleMesh s = testing::icosphere(4);
  const GeodesicDistances g(s);
  const std::vector<double> d = g.from(0);
  for (std::size_t i = 0; i < s.vertices.size(); i += 97) {
    const double arc = std::acos(std::clamp(s.vertices[0].dot(s.vertices[i]), -1.0, 1.0));
    EXPECT_NEAR(d[i], arc, 0.03 + 0.02 * arc);
  }
}

TEST(Evaluation, RemeshedCopyHasADifferentConnectivity) {
  const core::TriangleMesh a = blob(3);
  const DeformedCopy r = deform(a, Deformation::kRemesh, 1);
  EXPECT_NE(r.mesh.faces.size(), a.faces.size());
  EXPECT_EQ(r.true_target_vertex.size(), a.vertices.size());
  const Surface s = prepare_surface(r.mesh, "remeshed");
  EXPECT_EQ(s.topology.genus, 0);
}

}  // namespace
}  // namespace dexpbd::mapping
