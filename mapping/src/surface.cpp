#include "dexpbd/mapping/surface.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "dexpbd/core/error.hpp"

namespace dexpbd::mapping {

core::Json to_json(const SurfaceTopology& t) {
  core::Json j;
  j["manifold"] = t.manifold;
  j["vertices"] = t.vertices;
  j["edges"] = t.edges;
  j["faces"] = t.faces;
  j["components"] = t.components;
  j["boundary_loops"] = t.boundary_loops;
  j["euler_characteristic"] = t.euler_characteristic;
  j["genus"] = t.genus;
  if (!t.problem.empty()) j["problem"] = t.problem;
  return j;
}

namespace {

// Connected component of each face (faces sharing a vertex are connected).
std::vector<int> face_components(const core::TriangleMesh& m) {
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  };
  for (const Eigen::Vector3i& f : m.faces) {
    parent[static_cast<std::size_t>(find(f[0]))] = find(f[1]);
    parent[static_cast<std::size_t>(find(f[1]))] = find(f[2]);
  }
  std::vector<int> label(m.vertices.size(), -1), out;
  int next = 0;
  for (const Eigen::Vector3i& f : m.faces) {
    int& l = label[static_cast<std::size_t>(find(f[0]))];
    if (l < 0) l = next++;
    out.push_back(l);
  }
  return out;
}

}  // namespace

Surface prepare_surface(const core::TriangleMesh& input, const std::string& where,
                        const SurfaceOptions& options) {
  if (input.faces.empty()) throw InputError(where, "mesh has no faces");
  Surface s;
  const int nv = static_cast<int>(input.vertices.size());
  std::vector<Eigen::Vector3i> faces;
  faces.reserve(input.faces.size());
  for (const Eigen::Vector3i& f : input.faces) {
    if ((f.array() < 0).any() || (f.array() >= nv).any())
      throw InputError(where, "face with a vertex index out of range");
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;
    const Eigen::Vector3d& a = input.vertices[static_cast<std::size_t>(f[0])];
    const Eigen::Vector3d& b = input.vertices[static_cast<std::size_t>(f[1])];
    const Eigen::Vector3d& c = input.vertices[static_cast<std::size_t>(f[2])];
    if ((b - a).cross(c - a).norm() <= 0.0) continue;
    faces.push_back(f);
  }
  s.removed_faces = static_cast<int>(input.faces.size() - faces.size());
  std::vector<int> remap(static_cast<std::size_t>(nv), -1);
  for (const Eigen::Vector3i& f : faces)
    for (int k = 0; k < 3; ++k) remap[static_cast<std::size_t>(f[k])] = 0;
  for (int v = 0; v < nv; ++v) {
    if (remap[static_cast<std::size_t>(v)] < 0) continue;
    remap[static_cast<std::size_t>(v)] = static_cast<int>(s.mesh.vertices.size());
    s.mesh.vertices.push_back(input.vertices[static_cast<std::size_t>(v)]);
  }
  s.removed_vertices = nv - static_cast<int>(s.mesh.vertices.size());
  for (Eigen::Vector3i f : faces) {
    for (int k = 0; k < 3; ++k) f[k] = remap[static_cast<std::size_t>(f[k])];
    s.mesh.faces.push_back(f);
  }
  if (s.mesh.faces.empty()) throw InputError(where, "mesh has no non-degenerate faces");
  s.topology = compute_topology(s.mesh);
  if (!s.topology.manifold && options.repair_non_manifold) {
    s.repaired = s.topology.problem;
    int duplicated = 0;
    core::TriangleMesh fixed = repair_non_manifold(s.mesh, duplicated);
    const SurfaceTopology t = compute_topology(fixed);
    if (t.manifold) {
      // Keep closed surfaces outward (the repair orients each component consistently).
      if (t.boundary_loops == 0 && fixed.volume() < 0.0)
        for (Eigen::Vector3i& f : fixed.faces) std::swap(f[1], f[2]);
      s.mesh = std::move(fixed);
      s.topology = t;
      s.duplicated_vertices = duplicated;
    }
  }
  if (!s.topology.manifold)
    throw InputError(where, "not a 2-manifold mesh (" + s.topology.problem +
                                "); correspondence needs a manifold surface");
  if (options.require_connected && s.topology.components > 1) {
    // A repair (or the scan) can leave slivers: keep the largest component when the others
    // hold less than `max_dropped_fraction` of the faces.
    const std::vector<int> comp = face_components(s.mesh);
    std::vector<int> count(
        static_cast<std::size_t>(*std::max_element(comp.begin(), comp.end()) + 1), 0);
    for (int c : comp) ++count[static_cast<std::size_t>(c)];
    const auto largest = std::max_element(count.begin(), count.end()) - count.begin();
    const int dropped =
        static_cast<int>(s.mesh.faces.size()) - count[static_cast<std::size_t>(largest)];
    if (dropped <= options.max_dropped_fraction * static_cast<double>(s.mesh.faces.size())) {
      core::TriangleMesh kept;
      std::vector<int> remap_v(s.mesh.vertices.size(), -1);
      for (std::size_t f = 0; f < s.mesh.faces.size(); ++f) {
        if (comp[f] != largest) continue;
        Eigen::Vector3i t = s.mesh.faces[f];
        for (int k = 0; k < 3; ++k) {
          int& r = remap_v[static_cast<std::size_t>(t[k])];
          if (r < 0) {
            r = static_cast<int>(kept.vertices.size());
            kept.vertices.push_back(s.mesh.vertices[static_cast<std::size_t>(t[k])]);
          }
          t[k] = r;
        }
        kept.faces.push_back(t);
      }
      s.mesh = std::move(kept);
      s.topology = compute_topology(s.mesh);
      s.dropped_component_faces = dropped;
      s.repaired += (s.repaired.empty() ? "" : "; ") + std::string("kept the largest component, ") +
                    std::to_string(dropped) + " faces of smaller ones dropped";
    }
  }
  if (options.require_connected && s.topology.components != 1)
    throw InputError(where, "mesh has " + std::to_string(s.topology.components) +
                                " connected components; expected one surface");
  if (options.require_genus_zero && s.topology.genus != 0)
    throw InputError(where, "surface has genus " + std::to_string(s.topology.genus) +
                                " (Euler characteristic " +
                                std::to_string(s.topology.euler_characteristic) +
                                "); a genus-zero surface is required");
  s.vertex_area.assign(s.mesh.vertices.size(), 0.0);
  for (const Eigen::Vector3i& f : s.mesh.faces) {
    const double area = 0.5 * (s.mesh.vertices[static_cast<std::size_t>(f[1])] -
                               s.mesh.vertices[static_cast<std::size_t>(f[0])])
                                  .cross(s.mesh.vertices[static_cast<std::size_t>(f[2])] -
                                         s.mesh.vertices[static_cast<std::size_t>(f[0])])
                                  .norm();
    s.area += area;
    for (int k = 0; k < 3; ++k) s.vertex_area[static_cast<std::size_t>(f[k])] += area / 3.0;
  }
  return s;
}

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                          Eigen::Vector3d& bary) {
  // Voronoi-region walk (Ericson, Real-Time Collision Detection, 5.1.5).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    bary = {1, 0, 0};
    return a;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) {
    bary = {0, 1, 0};
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    bary = {1 - v, v, 0};
    return a + v * ab;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) {
    bary = {0, 0, 1};
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    bary = {1 - w, 0, w};
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    bary = {0, 1 - w, w};
    return b + w * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  bary = {1 - v - w, v, w};
  return a + v * ab + w * ac;
}

SurfacePoint closest_surface_point(const core::TriangleMesh& mesh, const Eigen::Vector3d& p) {
  DEXPBD_DEMAND(!mesh.faces.empty(), "closest_surface_point on an empty mesh");
  SurfacePoint best;
  best.distance = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Eigen::Vector3i& t = mesh.faces[f];
    Eigen::Vector3d bary;
    const Eigen::Vector3d q =
        closest_point_on_triangle(p, mesh.vertices[static_cast<std::size_t>(t[0])],
                                  mesh.vertices[static_cast<std::size_t>(t[1])],
                                  mesh.vertices[static_cast<std::size_t>(t[2])], bary);
    const double d = (q - p).norm();
    if (d < best.distance) {
      best.distance = d;
      best.face = static_cast<int>(f);
      best.barycentric = bary;
      best.position = q;
    }
  }
  return best;
}

bool triangle_frame(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    Eigen::Matrix3d& R) {
  const Eigen::Vector3d e = b - a;
  const Eigen::Vector3d n = e.cross(c - a);
  const double scale = std::max({e.squaredNorm(), (c - a).squaredNorm(), (c - b).squaredNorm()});
  if (!(scale > 0.0) || n.norm() <= 1e-12 * scale) return false;
  const Eigen::Vector3d z = n.normalized();
  const Eigen::Vector3d x = (e - e.dot(z) * z).normalized();
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return true;
}

std::vector<Eigen::Vector3d> vertex_normals(const core::TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> n(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(f[0])];
    const Eigen::Vector3d w = (mesh.vertices[static_cast<std::size_t>(f[1])] - a)
                                  .cross(mesh.vertices[static_cast<std::size_t>(f[2])] - a);
    for (int k = 0; k < 3; ++k) n[static_cast<std::size_t>(f[k])] += w;
  }
  for (Eigen::Vector3d& v : n) {
    const double l = v.norm();
    v = l > 0.0 ? Eigen::Vector3d(v / l) : Eigen::Vector3d::UnitZ();
  }
  return n;
}

double mean_edge_length(const core::TriangleMesh& mesh) {
  double sum = 0.0;
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      sum += (mesh.vertices[static_cast<std::size_t>(f[k])] -
              mesh.vertices[static_cast<std::size_t>(f[(k + 1) % 3])])
                 .norm();
  return mesh.faces.empty() ? 0.0 : sum / (3.0 * static_cast<double>(mesh.faces.size()));
}

PointKdTree::PointKdTree(std::vector<Eigen::Vector3d> points) : points_(std::move(points)) {
  order_.resize(points_.size());
  std::iota(order_.begin(), order_.end(), 0);
  if (!points_.empty()) {
    nodes_.reserve(2 * points_.size() / 8 + 2);
    build(0, static_cast<int>(points_.size()));
  }
}

int PointKdTree::build(int begin, int end) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{begin, end, -1, 0.0, -1, -1});
  if (end - begin <= 8) return id;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (int i = begin; i < end; ++i) {
    lo = lo.cwiseMin(points_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
    hi = hi.cwiseMax(points_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int a, int b) {
                     const double pa = points_[static_cast<std::size_t>(a)][axis];
                     const double pb = points_[static_cast<std::size_t>(b)][axis];
                     return pa < pb || (pa == pb && a < b);
                   });
  const double split =
      points_[static_cast<std::size_t>(order_[static_cast<std::size_t>(mid)])][axis];
  const int left = build(begin, mid);
  const int right = build(mid, end);
  Node& node = nodes_[static_cast<std::size_t>(id)];
  node.axis = axis;
  node.split = split;
  node.left = left;
  node.right = right;
  return id;
}

void PointKdTree::search(int id, const Eigen::Vector3d& q, int& best, double& best_d2) const {
  const Node& node = nodes_[static_cast<std::size_t>(id)];
  if (node.axis < 0) {
    for (int i = node.begin; i < node.end; ++i) {
      const int k = order_[static_cast<std::size_t>(i)];
      const double d2 = (points_[static_cast<std::size_t>(k)] - q).squaredNorm();
      if (d2 < best_d2 || (d2 == best_d2 && k < best)) {
        best_d2 = d2;
        best = k;
      }
    }
    return;
  }
  const double diff = q[node.axis] - node.split;
  const int first = diff < 0.0 ? node.left : node.right;
  const int second = diff < 0.0 ? node.right : node.left;
  search(first, q, best, best_d2);
  if (diff * diff <= best_d2) search(second, q, best, best_d2);
}

int PointKdTree::nearest(const Eigen::Vector3d& q, double* squared_distance) const {
  DEXPBD_DEMAND(!points_.empty(), "nearest() on an empty kd-tree");
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  search(0, q, best, best_d2);
  if (squared_distance != nullptr) *squared_distance = best_d2;
  return best;
}

}  // namespace dexpbd::mapping
