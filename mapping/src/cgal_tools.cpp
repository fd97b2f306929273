// Every CGAL include of dexpbd lives here (CGAL's compile time is large): topology checks,
// heat-method geodesics, isotropic remeshing.
#include <CGAL/Heat_method_3/Surface_mesh_geodesic_distances_3.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>

#include <map>
#include <utility>

#include "dexpbd/core/error.hpp"
#include "dexpbd/mapping/surface.hpp"

namespace dexpbd::mapping {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

std::vector<std::vector<std::size_t>> soup_faces(const core::TriangleMesh& mesh) {
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(mesh.faces.size());
  for (const Eigen::Vector3i& f : mesh.faces)
    polygons.push_back({static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]),
                        static_cast<std::size_t>(f[2])});
  return polygons;
}

// Builds a Surface_mesh whose vertex i is mesh vertex i. False when a face cannot be added.
bool build_mesh(const core::TriangleMesh& mesh, Mesh& sm) {
  sm.clear();
  for (const Eigen::Vector3d& v : mesh.vertices) sm.add_vertex(Point(v.x(), v.y(), v.z()));
  for (const Eigen::Vector3i& f : mesh.faces) {
    const auto face = sm.add_face(Mesh::Vertex_index(static_cast<Mesh::size_type>(f[0])),
                                  Mesh::Vertex_index(static_cast<Mesh::size_type>(f[1])),
                                  Mesh::Vertex_index(static_cast<Mesh::size_type>(f[2])));
    if (face == Mesh::null_face()) return false;
  }
  return true;
}

std::string describe_non_manifold(const core::TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> undirected, directed;
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      ++undirected[{std::min(a, b), std::max(a, b)}];
      ++directed[{a, b}];
    }
  int over = 0, flipped = 0;
  for (const auto& [e, n] : undirected)
    if (n > 2) ++over;
  for (const auto& [e, n] : directed)
    if (n > 1) ++flipped;
  if (over > 0) return std::to_string(over) + " edges shared by more than two faces";
  if (flipped > 0)
    return std::to_string(flipped) +
           " edges used twice in the same direction (inconsistent "
           "face orientation)";
  return "a vertex whose faces form more than one fan (non-manifold vertex)";
}

}  // namespace

SurfaceTopology compute_topology(const core::TriangleMesh& mesh) {
  SurfaceTopology t;
  t.faces = static_cast<int>(mesh.faces.size());
  const auto polygons = soup_faces(mesh);
  Mesh sm;
  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons) || !build_mesh(mesh, sm)) {
    t.manifold = false;
    t.problem = describe_non_manifold(mesh);
    t.vertices = static_cast<int>(mesh.vertices.size());
    return t;
  }
  t.manifold = true;
  int used = 0;
  for (auto v : sm.vertices())
    if (!sm.is_isolated(v)) ++used;
  t.vertices = used;
  t.edges = static_cast<int>(sm.number_of_edges());
  auto fcc = sm.add_property_map<Mesh::Face_index, std::size_t>("f:cc", 0).first;
  t.components = static_cast<int>(PMP::connected_components(sm, fcc));
  std::vector<bool> seen(sm.number_of_halfedges(), false);
  for (auto h : sm.halfedges()) {
    if (!sm.is_border(h) || seen[static_cast<std::size_t>(h.idx())]) continue;
    ++t.boundary_loops;
    auto g = h;
    do {
      seen[static_cast<std::size_t>(g.idx())] = true;
      g = sm.next(g);
    } while (g != h);
  }
  t.euler_characteristic = t.vertices - t.edges + t.faces;
  t.genus = (2 * t.components - t.euler_characteristic - t.boundary_loops) / 2;
  return t;
}

core::TriangleMesh repair_non_manifold(const core::TriangleMesh& mesh, int& duplicated) {
  std::vector<Point> points;
  points.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  auto polygons = soup_faces(mesh);
  const std::size_t before = points.size();
  PMP::orient_polygon_soup(points, polygons);
  duplicated = static_cast<int>(points.size() - before);
  core::TriangleMesh out;
  out.vertices.reserve(points.size());
  for (const Point& p : points) out.vertices.emplace_back(p.x(), p.y(), p.z());
  for (const auto& f : polygons)
    out.faces.emplace_back(static_cast<int>(f[0]), static_cast<int>(f[1]), static_cast<int>(f[2]));
  return out;
}

struct GeodesicDistances::Impl {
  Mesh sm;
  using Method = CGAL::Heat_method_3::Surface_mesh_geodesic_distances_3<
      Mesh, CGAL::Heat_method_3::Intrinsic_Delaunay>;
  std::unique_ptr<Method> method;
};

GeodesicDistances::GeodesicDistances(const core::TriangleMesh& mesh)
    : impl_(std::make_unique<Impl>()) {
  if (!build_mesh(mesh, impl_->sm))
    throw InputError("geodesic distances", "mesh is not a 2-manifold");
  impl_->method = std::make_unique<Impl::Method>(impl_->sm);
}

GeodesicDistances::~GeodesicDistances() = default;

std::vector<double> GeodesicDistances::from(int source) const {
  DEXPBD_DEMAND(source >= 0 && static_cast<std::size_t>(source) < impl_->sm.number_of_vertices(),
                "geodesic source out of range");
  auto [vdm, created] = impl_->sm.add_property_map<Mesh::Vertex_index, double>("v:geodesic", 0.0);
  (void)created;
  impl_->method->clear_sources();
  impl_->method->add_source(Mesh::Vertex_index(static_cast<Mesh::size_type>(source)));
  impl_->method->estimate_geodesic_distances(vdm);
  std::vector<double> d(impl_->sm.number_of_vertices());
  for (auto v : impl_->sm.vertices()) d[static_cast<std::size_t>(v.idx())] = vdm[v];
  return d;
}

core::TriangleMesh remesh_isotropic(const core::TriangleMesh& mesh, double target_edge_length,
                                    int iterations) {
  Mesh sm;
  if (!build_mesh(mesh, sm)) throw InputError("remeshing", "mesh is not a 2-manifold");
  PMP::isotropic_remeshing(faces(sm), target_edge_length, sm,
                           CGAL::parameters::number_of_iterations(iterations));
  sm.collect_garbage();
  core::TriangleMesh out;
  out.vertices.reserve(sm.number_of_vertices());
  for (auto v : sm.vertices()) {
    const Point& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : sm.faces()) {
    Eigen::Vector3i t;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm))
      t[k++] = static_cast<int>(v.idx());
    out.faces.push_back(t);
  }
  return out;
}

}  // namespace dexpbd::mapping
