#include "dexpbd/mapping/transfer.hpp"

#include "dexpbd/core/error.hpp"

namespace dexpbd::mapping {
namespace {

const Eigen::Vector3d& vertex(const core::TriangleMesh& m, int i) {
  return m.vertices[static_cast<std::size_t>(i)];
}

Eigen::Matrix3d orthonormalised(const Eigen::Matrix3d& R) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace

FrameTransfer transfer_frame(const Eigen::Isometry3d& X_OF, const core::TriangleMesh& a,
                             const core::TriangleMesh& b, const SurfaceMap& map,
                             const std::string& where) {
  if (map.target_vertex.size() != a.vertices.size() ||
      map.target_vertices != static_cast<int>(b.vertices.size()))
    throw InputError(
        where, "the surface map is for meshes of " + std::to_string(map.target_vertex.size()) +
                   " -> " + std::to_string(map.target_vertices) + " vertices, not " +
                   std::to_string(a.vertices.size()) + " -> " + std::to_string(b.vertices.size()));
  if (a.faces.empty() || b.faces.empty()) throw InputError(where, "mesh without faces");
  FrameTransfer t;
  const Eigen::Vector3d p = X_OF.translation();
  t.on_a = closest_surface_point(a, p);
  const Eigen::Vector3i& fa = a.faces[static_cast<std::size_t>(t.on_a.face)];
  Eigen::Matrix3d Fa;
  if (!triangle_frame(vertex(a, fa[0]), vertex(a, fa[1]), vertex(a, fa[2]), Fa))
    throw InputError(where, "degenerate face " + std::to_string(t.on_a.face) + " of the source");
  t.normal_offset = (p - t.on_a.position).dot(Fa.col(2));
  t.R_face_frame = Fa.transpose() * X_OF.linear();

  for (int k = 0; k < 3; ++k) t.mapped_face[k] = map.target_vertex[static_cast<std::size_t>(fa[k])];
  const Eigen::Vector3d q0 = vertex(b, t.mapped_face[0]), q1 = vertex(b, t.mapped_face[1]),
                        q2 = vertex(b, t.mapped_face[2]);
  const Eigen::Vector3d q =
      t.on_a.barycentric[0] * q0 + t.on_a.barycentric[1] * q1 + t.on_a.barycentric[2] * q2;
  // The image triangle is a chord of B: the origin is put on B's surface.
  t.on_b = closest_surface_point(b, q);
  const Eigen::Vector3i& fb = b.faces[static_cast<std::size_t>(t.on_b.face)];
  Eigen::Matrix3d Fb_face;
  triangle_frame(vertex(b, fb[0]), vertex(b, fb[1]), vertex(b, fb[2]), Fb_face);
  Eigen::Matrix3d Fb;
  if (triangle_frame(q0, q1, q2, Fb)) {
    // A map that reverses orientation turns the image normal inwards: keep B's outward side.
    if (Fb.col(2).dot(Fb_face.col(2)) < 0.0) {
      Fb.col(2) = -Fb.col(2);
      Fb.col(1) = Fb.col(2).cross(Fb.col(0));
    }
  } else {
    t.degenerate_image = true;
    Fb = Fb_face;
    // Keep the image of the face's first edge as x where it does not vanish.
    const Eigen::Vector3d e = q1 - q0;
    const Eigen::Vector3d z = Fb.col(2);
    const Eigen::Vector3d ex = e - e.dot(z) * z;
    if (ex.norm() > 1e-12) {
      Fb.col(0) = ex.normalized();
      Fb.col(1) = z.cross(Fb.col(0));
    }
  }
  t.X_OF = Eigen::Isometry3d::Identity();
  t.X_OF.linear() = orthonormalised(Fb * t.R_face_frame);
  t.X_OF.translation() = t.on_b.position + t.normal_offset * Fb.col(2);
  return t;
}

core::Json to_json(const FrameTransfer& t) {
  core::Json j;
  j["X_OF"] = core::pose_to_json(t.X_OF);
  j["source_face"] = t.on_a.face;
  j["source_barycentric"] = {t.on_a.barycentric[0], t.on_a.barycentric[1], t.on_a.barycentric[2]};
  j["source_distance"] = t.on_a.distance;
  j["mapped_face_vertices"] = {t.mapped_face[0], t.mapped_face[1], t.mapped_face[2]};
  j["target_face"] = t.on_b.face;
  j["target_barycentric"] = {t.on_b.barycentric[0], t.on_b.barycentric[1], t.on_b.barycentric[2]};
  j["snap_distance"] = t.on_b.distance;
  j["normal_offset"] = t.normal_offset;
  j["degenerate_image"] = t.degenerate_image;
  return j;
}

}  // namespace dexpbd::mapping
