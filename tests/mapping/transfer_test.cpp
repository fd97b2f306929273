#include "dexpbd/mapping/transfer.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "dexpbd/core/error.hpp"
#include "dexpbd/mapping/evaluation.hpp"
#include "test_meshes.hpp"

namespace dexpbd::mapping {
namespace {

SurfaceMap identity_map(std::size_t n) {
  SurfaceMap m;
  m.target_vertex.resize(n);
  for (std::size_t i = 0; i < n; ++i) m.target_vertex[i] = static_cast<int>(i);
  m.target_vertices = static_cast<int>(n);
  return m;
}

// A frame on face f at barycentric (0.2, 0.3, 0.5), 1 mm above it, with a random orientation.
Eigen::Isometry3d frame_on_face(const core::TriangleMesh& m, int f, std::mt19937_64& rng) {
  const Eigen::Vector3i& t = m.faces[static_cast<std::size_t>(f)];
  const Eigen::Vector3d p = 0.2 * m.vertices[static_cast<std::size_t>(t[0])] +
                            0.3 * m.vertices[static_cast<std::size_t>(t[1])] +
                            0.5 * m.vertices[static_cast<std::size_t>(t[2])];
  Eigen::Matrix3d R;
  triangle_frame(m.vertices[static_cast<std::size_t>(t[0])],
                 m.vertices[static_cast<std::size_t>(t[1])],
                 m.vertices[static_cast<std::size_t>(t[2])], R);
  std::normal_distribution<double> n(0, 1);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  X.translation() = p + 0.001 * R.col(2);
  return X;
}

TEST(Transfer, ExactUnderTheIdentityMap) {
  const core::TriangleMesh m = testing::blob(3);
  const SurfaceMap id = identity_map(m.vertices.size());
  std::mt19937_64 rng(1);
  for (int f : {0, 17, 400, 1200}) {
    const Eigen::Isometry3d X = frame_on_face(m, f, rng);
    const FrameTransfer t = transfer_frame(X, m, m, id, "test");
    EXPECT_EQ(t.on_a.face, f);
    EXPECT_NEAR(t.on_a.barycentric[0], 0.2, 1e-12);
    EXPECT_NEAR(t.on_a.barycentric[2], 0.5, 1e-12);
    EXPECT_NEAR(t.normal_offset, 0.001, 1e-12);
    EXPECT_FALSE(t.degenerate_image);
    EXPECT_LT((t.X_OF.translation() - X.translation()).norm(), 1e-12);
    EXPECT_LT((t.X_OF.linear() - X.linear()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Transfer, ExactUnderARigidMotion) {
  const core::TriangleMesh a = testing::blob(3);
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  M.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  M.translation() = Eigen::Vector3d(0.3, -0.1, 0.2);
  core::TriangleMesh b = a;
  for (Eigen::Vector3d& v : b.vertices) v = M * v;
  const SurfaceMap id = identity_map(a.vertices.size());
  std::mt19937_64 rng(2);
  for (int f : {3, 250, 999}) {
    const Eigen::Isometry3d X = frame_on_face(a, f, rng);
    const FrameTransfer t = transfer_frame(X, a, b, id, "test");
    const Eigen::Isometry3d expected = M * X;
    EXPECT_LT((t.X_OF.translation() - expected.translation()).norm(), 1e-9);
    EXPECT_LT((t.X_OF.linear() - expected.linear()).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Transfer, RotationStaysOrthonormalThroughACorrespondence) {
  const Surface a = prepare_surface(testing::blob(3), "blob");
  const DeformedCopy copy = deform(a.mesh, Deformation::kBend, 4);
  const Surface b = prepare_surface(copy.mesh, "bent");
  CorrespondenceOptions o;
  o.method = CorrespondenceMethod::kExtrinsic;
  const SurfaceMap map = compute_correspondence(a, b, o);
  std::mt19937_64 rng(3);
  for (int f = 0; f < static_cast<int>(a.mesh.faces.size()); f += 211) {
    const Eigen::Isometry3d X = frame_on_face(a.mesh, f, rng);
    const FrameTransfer t = transfer_frame(X, a.mesh, b.mesh, map, "test");
    const Eigen::Matrix3d R = t.X_OF.linear();
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    // The origin lands on B (plus the kept 1 mm offset) near the true image of the point.
    EXPECT_LT(closest_surface_point(b.mesh, t.X_OF.translation()).distance, 0.0011);
    const Eigen::Vector3i& tri = a.mesh.faces[static_cast<std::size_t>(f)];
    const Eigen::Vector3d truth = 0.2 * b.mesh.vertices[static_cast<std::size_t>(tri[0])] +
                                  0.3 * b.mesh.vertices[static_cast<std::size_t>(tri[1])] +
                                  0.5 * b.mesh.vertices[static_cast<std::size_t>(tri[2])];
    EXPECT_LT((t.on_b.position - truth).norm(), 0.01);
  }
}

TEST(Transfer, MismatchedMapIsAnError) {
  const core::TriangleMesh m = testing::blob(2);
  SurfaceMap bad = identity_map(m.vertices.size() - 1);
  try {
    transfer_frame(Eigen::Isometry3d::Identity(), m, m, bad, "graph.json: arcs[0]");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("graph.json: arcs[0]"), std::string::npos);
  }
}

TEST(Transfer, ClosestPointOnTriangleRegions) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Eigen::Vector3d bary;
  EXPECT_LT((closest_point_on_triangle({0.2, 0.2, 1}, a, b, c, bary) - Eigen::Vector3d(0.2, 0.2, 0))
                .norm(),
            1e-15);
  EXPECT_NEAR(bary.sum(), 1.0, 1e-15);
  EXPECT_LT((closest_point_on_triangle({-1, -1, 0}, a, b, c, bary) - a).norm(), 1e-15);
  EXPECT_LT(
      (closest_point_on_triangle({1, 1, 0}, a, b, c, bary) - Eigen::Vector3d(0.5, 0.5, 0)).norm(),
      1e-15);
}

}  // namespace
}  // namespace dexpbd::mapping
