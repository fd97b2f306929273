// Collision shapes: FCL geometry from a PlacedShape, bounding volumes, the convex hull used for
// convex meshes, the narrow phase wrappers and the standalone shape queries.
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "collision_internal.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::core {

using Eigen::Isometry3d;
using Eigen::Vector3d;

// ---------------------------------------------------------------------------------------------
// Convex hull: incremental (beneath-beyond) construction, farthest points first. The visible
// region of each new point is grown by breadth-first search over face adjacency from its most
// visible face, so the horizon is always one closed loop even when rounding makes the plane
// tests of distant faces disagree; points within eps of the hull are dropped.

namespace {

struct HullFace {
  std::array<int, 3> v;
  Vector3d n;
  double offset = 0.0;
  bool alive = true;
};

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

}  // namespace

TriangleMesh convex_hull(const std::vector<Vector3d>& points) {
  TriangleMesh hull;
  const int n = static_cast<int>(points.size());
  if (n < 4) return hull;
  Vector3d lo = points[0], hi = points[0];
  for (const Vector3d& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double scale = (hi - lo).maxCoeff();
  if (!(scale > 0.0) || !std::isfinite(scale)) return hull;
  const double eps = 1e-9 * scale;

  // Initial tetrahedron from extreme points.
  int i0 = 0;
  for (int i = 1; i < n; ++i)
    if (points[i].x() < points[i0].x()) i0 = i;
  int i1 = i0;
  double best = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = (points[i] - points[i0]).squaredNorm();
    if (d > best) best = d, i1 = i;
  }
  if (std::sqrt(best) <= eps) return hull;
  const Vector3d u01 = (points[i1] - points[i0]).normalized();
  int i2 = i0;
  best = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = u01.cross(points[i] - points[i0]).norm();
    if (d > best) best = d, i2 = i;
  }
  if (best <= eps) return hull;
  const Vector3d n012 = (points[i1] - points[i0]).cross(points[i2] - points[i0]).normalized();
  int i3 = i0;
  best = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = std::abs(n012.dot(points[i] - points[i0]));
    if (d > best) best = d, i3 = i;
  }
  if (best <= eps) return hull;

  std::vector<HullFace> faces;
  std::unordered_map<std::uint64_t, int> edge_face;  // directed edge -> face holding it
  const auto add_face = [&](int a, int b, int c) {
    HullFace f;
    f.v = {a, b, c};
    f.n = (points[b] - points[a]).cross(points[c] - points[a]).normalized();
    f.offset = f.n.dot(points[a]);
    const int id = static_cast<int>(faces.size());
    faces.push_back(f);
    edge_face[edge_key(a, b)] = id;
    edge_face[edge_key(b, c)] = id;
    edge_face[edge_key(c, a)] = id;
    return id;
  };
  const Vector3d interior = (points[i0] + points[i1] + points[i2] + points[i3]) / 4.0;
  {
    const std::array<std::array<int, 3>, 4> tet = {
        {{i0, i1, i2}, {i0, i3, i1}, {i1, i3, i2}, {i2, i3, i0}}};
    // Orient so that the interior point is behind every face.
    const Vector3d n_first = (points[i1] - points[i0]).cross(points[i2] - points[i0]);
    const bool flip = n_first.dot(interior - points[i0]) > 0.0;
    for (const auto& t : tet) {
      if (flip)
        add_face(t[0], t[2], t[1]);
      else
        add_face(t[0], t[1], t[2]);
    }
  }

  std::vector<int> order;
  order.reserve(n);
  for (int i = 0; i < n; ++i)
    if (i != i0 && i != i1 && i != i2 && i != i3) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return (points[a] - interior).squaredNorm() > (points[b] - interior).squaredNorm();
  });

  std::vector<int> alive_faces = {0, 1, 2, 3};
  std::vector<char> visible;
  std::vector<int> stack, visible_list;
  std::vector<std::pair<int, int>> horizon;
  for (const int pi : order) {
    const Vector3d& p = points[pi];
    int seed = -1;
    double seed_distance = eps;
    for (const int f : alive_faces) {
      const double d = faces[f].n.dot(p) - faces[f].offset;
      if (d > seed_distance) seed_distance = d, seed = f;
    }
    if (seed < 0) continue;
    visible.resize(faces.size(), 0);
    visible_list.clear();
    stack.assign(1, seed);
    visible[seed] = 1;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      visible_list.push_back(f);
      for (int e = 0; e < 3; ++e) {
        const int a = faces[f].v[e], b = faces[f].v[(e + 1) % 3];
        const int g = edge_face.at(edge_key(b, a));
        if (visible[g]) continue;
        if (faces[g].n.dot(p) - faces[g].offset > eps) {
          visible[g] = 1;
          stack.push_back(g);
        }
      }
    }
    horizon.clear();
    for (const int f : visible_list) {
      for (int e = 0; e < 3; ++e) {
        const int a = faces[f].v[e], b = faces[f].v[(e + 1) % 3];
        if (!visible[edge_face.at(edge_key(b, a))]) horizon.emplace_back(a, b);
      }
    }
    for (const int f : visible_list) {
      faces[f].alive = false;
      visible[f] = 0;
      for (int e = 0; e < 3; ++e) edge_face.erase(edge_key(faces[f].v[e], faces[f].v[(e + 1) % 3]));
    }
    std::erase_if(alive_faces, [&](int f) { return !faces[f].alive; });
    for (const auto& [a, b] : horizon) alive_faces.push_back(add_face(a, b, pi));
  }

  std::vector<int> remap(n, -1);
  for (const int f : alive_faces) {
    Eigen::Vector3i tri;
    for (int k = 0; k < 3; ++k) {
      int& r = remap[faces[f].v[k]];
      if (r < 0) {
        r = static_cast<int>(hull.vertices.size());
        hull.vertices.push_back(points[faces[f].v[k]]);
      }
      tri[k] = r;
    }
    hull.faces.push_back(tri);
  }
  return hull;
}

// ---------------------------------------------------------------------------------------------
// Shapes

namespace {

std::shared_ptr<internal::FclGeometry> make_convex_geometry(const TriangleMesh& hull) {
  auto vertices = std::make_shared<std::vector<Vector3d>>(hull.vertices);
  auto face_list = std::make_shared<std::vector<int>>();
  face_list->reserve(hull.faces.size() * 4);
  for (const Eigen::Vector3i& f : hull.faces) {
    face_list->push_back(3);
    face_list->push_back(f[0]);
    face_list->push_back(f[1]);
    face_list->push_back(f[2]);
  }
  auto geometry = std::make_shared<internal::FclGeometry>();
  geometry->geometry =
      std::make_shared<fcl::Convexd>(vertices, static_cast<int>(hull.faces.size()), face_list);
  return geometry;
}

std::shared_ptr<internal::FclGeometry> make_bvh_geometry(const TriangleMesh& mesh) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.faces.size());
  for (const Eigen::Vector3i& f : mesh.faces)
    triangles.emplace_back(static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]),
                           static_cast<std::size_t>(f[2]));
  bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(mesh.vertices.size()));
  bvh->addSubModel(mesh.vertices, triangles);
  bvh->endModel();
  auto geometry = std::make_shared<internal::FclGeometry>();
  geometry->geometry = bvh;
  geometry->is_bvh = true;
  return geometry;
}

void set_vertex_bounds(CollisionShape& shape, const std::vector<Vector3d>& vertices) {
  Vector3d lo = vertices.front(), hi = vertices.front();
  for (const Vector3d& v : vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  shape.p_GC = 0.5 * (lo + hi);
  shape.half_extents = 0.5 * (hi - lo);
  double r2 = 0.0;
  for (const Vector3d& v : vertices) r2 = std::max(r2, (v - shape.p_GC).squaredNorm());
  shape.radius = std::sqrt(r2);
  shape.p_BS = shape.X_BG * shape.p_GC;
}

// Relative volume difference below which a mesh counts as convex (scan noise, rounding).
constexpr double kConvexVolumeTolerance = 1e-3;

void require_positive(double value, const char* what, const std::string& where) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw InputError(where, std::string(what) + " must be positive and finite (got " +
                                std::to_string(value) + ")");
}

}  // namespace

CollisionShape make_collision_shape(const PlacedShape& placed, MeshCollisionMode mode,
                                    const std::string& where_in) {
  const Shape& s = placed.shape;
  std::string where = where_in;
  if (where.empty())
    where = s.mesh_path.empty() ? "collision shape '" + placed.name + "'" : s.mesh_path.string();
  CollisionShape shape;
  shape.name = placed.name.empty() ? to_string(s.kind) : placed.name;
  shape.kind = s.kind;
  shape.X_BG = placed.X_BG;
  auto geometry = std::make_shared<internal::FclGeometry>();
  switch (s.kind) {
    case ShapeKind::kBox:
      for (int i = 0; i < 3; ++i) require_positive(s.box_size[i], "box size", where);
      geometry->geometry = std::make_shared<fcl::Boxd>(s.box_size);
      shape.half_extents = 0.5 * s.box_size;
      shape.radius = shape.half_extents.norm();
      break;
    case ShapeKind::kSphere:
      require_positive(s.radius, "sphere radius", where);
      geometry->geometry = std::make_shared<fcl::Sphered>(s.radius);
      shape.half_extents = Vector3d::Constant(s.radius);
      shape.radius = s.radius;
      break;
    case ShapeKind::kCylinder:
      require_positive(s.radius, "cylinder radius", where);
      require_positive(s.length, "cylinder length", where);
      geometry->geometry = std::make_shared<fcl::Cylinderd>(s.radius, s.length);
      shape.half_extents = Vector3d(s.radius, s.radius, 0.5 * s.length);
      shape.radius = std::hypot(s.radius, 0.5 * s.length);
      break;
    case ShapeKind::kCapsule:
      require_positive(s.radius, "capsule radius", where);
      if (!(s.length >= 0.0) || !std::isfinite(s.length))
        throw InputError(where, "capsule length must be >= 0 and finite");
      geometry->geometry = std::make_shared<fcl::Capsuled>(s.radius, s.length);
      shape.half_extents = Vector3d(s.radius, s.radius, 0.5 * s.length + s.radius);
      shape.radius = 0.5 * s.length + s.radius;
      break;
    case ShapeKind::kMesh: {
      if (!s.mesh || s.mesh->faces.empty() || s.mesh->vertices.empty())
        throw InputError(where, "collision mesh is missing or has no triangles");
      for (const Eigen::Vector3i& f : s.mesh->faces)
        for (int k = 0; k < 3; ++k)
          if (f[k] < 0 || f[k] >= static_cast<int>(s.mesh->vertices.size()))
            throw InputError(where, "collision mesh face refers to a missing vertex");
      TriangleMesh hull = convex_hull(s.mesh->vertices);
      // A closed mesh that fills its hull is convex whatever its flag says (URDF meshes
      // carry no flag); GJK on the hull is much faster than a BVH traversal.
      const bool fills_hull = !hull.faces.empty() && std::abs(s.mesh->volume() - hull.volume()) <=
                                                         kConvexVolumeTolerance * hull.volume();
      if (!s.mesh_is_convex && mode == MeshCollisionMode::kBvh && !fills_hull) hull = {};
      if (!hull.faces.empty()) {
        geometry = make_convex_geometry(hull);
        set_vertex_bounds(shape, hull.vertices);
      } else {
        // Flat meshes have no volume to hull; their triangles still collide as a BVH.
        geometry = make_bvh_geometry(*s.mesh);
        shape.convex = false;
        set_vertex_bounds(shape, s.mesh->vertices);
      }
      break;
    }
  }
  if (s.kind != ShapeKind::kMesh) shape.p_BS = shape.X_BG.translation();
  geometry->geometry->computeLocalAABB();
  shape.geometry = std::move(geometry);
  return shape;
}

// ---------------------------------------------------------------------------------------------
// Narrow phase

namespace internal {

Narrowphase::Narrowphase() {
  contact_request.enable_contact = true;
  contact_request.num_max_contacts = 64;
  distance_request.enable_nearest_points = true;
  distance_request.enable_signed_distance = false;
  // libccd's GJK distance overestimates in near-degenerate configurations (e.g. two boxes
  // with an edge parallel to a face: 0.94 for 0.79 m; FCL issue #508), which would break the
  // certificates of check_motion. FCL's own GJK at 1e-8 stays within 2e-7 m of exact
  // distances in our tests. Boolean checks keep libccd's MPR, which agreed on every sample
  // and is three times faster.
  distance_request.gjk_solver_type = fcl::GST_INDEP;
  distance_request.distance_tolerance = 1e-8;
}

namespace {

// FCL expects the BVH first in mixed shape/BVH pairs (it swaps internally otherwise, without
// telling which contact side is which); we order the pair ourselves and map results back.
bool must_swap(const CollisionShape& a, const CollisionShape& b) {
  return !a.geometry->is_bvh && b.geometry->is_bvh;
}

}  // namespace

bool narrow_collide(Narrowphase& np, const CollisionShape& a, const Isometry3d& X_WGa,
                    const CollisionShape& b, const Isometry3d& X_WGb) {
  np.collision_result.clear();
  if (must_swap(a, b))
    fcl::collide(b.geometry->geometry.get(), X_WGb, a.geometry->geometry.get(), X_WGa,
                 np.boolean_request, np.collision_result);
  else
    fcl::collide(a.geometry->geometry.get(), X_WGa, b.geometry->geometry.get(), X_WGb,
                 np.boolean_request, np.collision_result);
  return np.collision_result.isCollision();
}

ShapeContact narrow_contact(Narrowphase& np, const CollisionShape& a, const Isometry3d& X_WGa,
                            const CollisionShape& b, const Isometry3d& X_WGb) {
  ShapeContact contact;
  np.collision_result.clear();
  const bool swap = must_swap(a, b);
  if (swap)
    fcl::collide(b.geometry->geometry.get(), X_WGb, a.geometry->geometry.get(), X_WGa,
                 np.contact_request, np.collision_result);
  else
    fcl::collide(a.geometry->geometry.get(), X_WGa, b.geometry->geometry.get(), X_WGb,
                 np.contact_request, np.collision_result);
  const std::size_t count = np.collision_result.numContacts();
  if (count == 0) return contact;
  contact.colliding = true;
  contact.penetration_depth = -1.0;
  for (std::size_t i = 0; i < count; ++i) {
    const fcl::Contactd& c = np.collision_result.getContact(i);
    if (c.penetration_depth > contact.penetration_depth) {
      contact.penetration_depth = c.penetration_depth;
      contact.p_W = c.pos;
      const double norm = c.normal.norm();
      contact.nhat_AB_W = norm > 0.0 ? Vector3d(c.normal / norm) : Vector3d::UnitZ();
    }
  }
  contact.penetration_depth = std::max(0.0, contact.penetration_depth);
  if (swap) contact.nhat_AB_W = -contact.nhat_AB_W;
  return contact;
}

ShapeDistance narrow_distance(Narrowphase& np, const CollisionShape& a, const Isometry3d& X_WGa,
                              const CollisionShape& b, const Isometry3d& X_WGb) {
  ShapeDistance out;
  narrow_distance_below(np, a, X_WGa, b, X_WGb, std::numeric_limits<double>::infinity(), out);
  return out;
}

bool narrow_distance_below(Narrowphase& np, const CollisionShape& a, const Isometry3d& X_WGa,
                           const CollisionShape& b, const Isometry3d& X_WGb, double upper,
                           ShapeDistance& out) {
  np.distance_result.clear();
  // FCL prunes its BVH traversal against the best distance held in the result.
  if (upper < np.distance_result.min_distance) np.distance_result.min_distance = upper;
  const bool swap = must_swap(a, b);
  if (swap)
    fcl::distance(b.geometry->geometry.get(), X_WGb, a.geometry->geometry.get(), X_WGa,
                  np.distance_request, np.distance_result);
  else
    fcl::distance(a.geometry->geometry.get(), X_WGa, b.geometry->geometry.get(), X_WGb,
                  np.distance_request, np.distance_result);
  const double d = np.distance_result.min_distance;
  if (d >= upper) return false;
  // FCL 0.7 reports nearest points in world, in the order the geometries were passed (meshes
  // first, see must_swap) -- except for mesh-sphere pairs, whose dedicated sphere-triangle
  // routine reports each point in its own geometry's frame (checked for both GJK solvers).
  Vector3d first = np.distance_result.nearest_points[0];
  Vector3d second = np.distance_result.nearest_points[1];
  const auto is_sphere = [](const CollisionShape& s) {
    return s.geometry->geometry->getNodeType() == fcl::GEOM_SPHERE;
  };
  if (a.geometry->is_bvh != b.geometry->is_bvh && (is_sphere(a) || is_sphere(b))) {
    first = (swap ? X_WGb : X_WGa) * first;
    second = (swap ? X_WGa : X_WGb) * second;
  }
  out.p_WA = swap ? second : first;
  out.p_WB = swap ? first : second;
  if (d > 0.0) {
    out.distance = d;
    return true;
  }
  // FCL reports -1 (GJK) or 0 (BVH triangles) for overlapping shapes: take the penetration
  // from the contacts instead.
  const ShapeContact contact = narrow_contact(np, a, X_WGa, b, X_WGb);
  if (!contact.colliding) {
    out.distance = 0.0;
    return true;
  }
  out.distance = -contact.penetration_depth;
  const Vector3d half = 0.5 * contact.penetration_depth * contact.nhat_AB_W;
  out.p_WA = contact.p_W + half;
  out.p_WB = contact.p_W - half;
  return true;
}

bool boxes_overlap(const Isometry3d& X_WGa, const Vector3d& p_GCa, const Vector3d& ha,
                   const Isometry3d& X_WGb, const Vector3d& p_GCb, const Vector3d& hb,
                   double margin) {
  const Eigen::Matrix3d& Ra = X_WGa.linear();
  const Eigen::Matrix3d R = Ra.transpose() * X_WGb.linear();  // R(i, j) = A_i . B_j
  const Vector3d t = Ra.transpose() * (X_WGb * p_GCb - X_WGa * p_GCa);
  const Vector3d a = ha.array() + margin;
  const Vector3d& b = hb;
  const Eigen::Matrix3d absR = R.cwiseAbs().array() + 1e-12;
  for (int i = 0; i < 3; ++i)
    if (std::abs(t[i]) > a[i] + b.dot(absR.row(i))) return false;
  for (int j = 0; j < 3; ++j)
    if (std::abs(t.dot(R.col(j))) > a.dot(absR.col(j)) + b[j]) return false;
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = a[i1] * absR(i2, j) + a[i2] * absR(i1, j);
      const double rb = b[j1] * absR(i, j2) + b[j2] * absR(i, j1);
      if (std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j)) > ra + rb) return false;
    }
  }
  return true;
}

double shape_pair_lower_bound(const CollisionShape& a, const Isometry3d& X_WGa,
                              const Vector3d& p_WSa, const CollisionShape& b,
                              const Isometry3d& X_WGb, const Vector3d& p_WSb) {
  const double spheres = (p_WSa - p_WSb).norm() - a.radius - b.radius;
  const double sphere_a_box_b = point_box_distance(p_WSa, X_WGb, b.p_GC, b.half_extents) - a.radius;
  const double sphere_b_box_a = point_box_distance(p_WSb, X_WGa, a.p_GC, a.half_extents) - b.radius;
  return std::max({spheres, sphere_a_box_b, sphere_b_box_a});
}

bool shape_pair_collides(Narrowphase& np, const CollisionShape& a, const Isometry3d& X_WGa,
                         const Vector3d& p_WSa, const CollisionShape& b, const Isometry3d& X_WGb,
                         const Vector3d& p_WSb, double padding, int* narrowphase_calls) {
  if (!spheres_overlap(p_WSa, a.radius, p_WSb, b.radius, padding)) return false;
  if (!boxes_overlap(X_WGa, a.p_GC, a.half_extents, X_WGb, b.p_GC, b.half_extents, padding))
    return false;
  if (padding <= 0.0) {
    // The bounding box of a box and the bounding sphere of a sphere are the shapes
    // themselves, so the tests above were exact.
    if (a.kind == ShapeKind::kBox && b.kind == ShapeKind::kBox) return true;
    if (a.kind == ShapeKind::kSphere && b.kind == ShapeKind::kSphere) return true;
    if (narrowphase_calls) ++*narrowphase_calls;
    return narrow_collide(np, a, X_WGa, b, X_WGb);
  }
  if (narrowphase_calls) ++*narrowphase_calls;
  if (narrow_collide(np, a, X_WGa, b, X_WGb)) return true;
  if (narrowphase_calls) ++*narrowphase_calls;
  return narrow_distance(np, a, X_WGa, b, X_WGb).distance < padding;
}

}  // namespace internal

// ---------------------------------------------------------------------------------------------
// Standalone queries

bool shapes_collide(const CollisionShape& a, const Isometry3d& X_WA, const CollisionShape& b,
                    const Isometry3d& X_WB) {
  internal::Narrowphase np;
  const Isometry3d X_WGa = X_WA * a.X_BG, X_WGb = X_WB * b.X_BG;
  return internal::shape_pair_collides(np, a, X_WGa, X_WA * a.p_BS, b, X_WGb, X_WB * b.p_BS, 0.0,
                                       nullptr);
}

ShapeContact penetration_depth(const CollisionShape& a, const Isometry3d& X_WA,
                               const CollisionShape& b, const Isometry3d& X_WB) {
  internal::Narrowphase np;
  const Isometry3d X_WGa = X_WA * a.X_BG, X_WGb = X_WB * b.X_BG;
  if (!internal::spheres_overlap(X_WA * a.p_BS, a.radius, X_WB * b.p_BS, b.radius, 0.0)) return {};
  return internal::narrow_contact(np, a, X_WGa, b, X_WGb);
}

ShapeDistance shape_distance(const CollisionShape& a, const Isometry3d& X_WA,
                             const CollisionShape& b, const Isometry3d& X_WB) {
  internal::Narrowphase np;
  return internal::narrow_distance(np, a, X_WA * a.X_BG, b, X_WB * b.X_BG);
}

std::optional<ShapeDistance> shape_distance_below(const CollisionShape& a, const Isometry3d& X_WA,
                                                  const CollisionShape& b, const Isometry3d& X_WB,
                                                  double upper) {
  internal::Narrowphase np;
  ShapeDistance out;
  if (!internal::narrow_distance_below(np, a, X_WA * a.X_BG, b, X_WB * b.X_BG, upper, out)) {
    return std::nullopt;
  }
  return out;
}

}  // namespace dexpbd::core
