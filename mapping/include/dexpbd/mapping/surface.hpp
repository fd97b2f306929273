// Surfaces for correspondence (docs/mapping.md): a cleaned triangle mesh with its topology
// checked (closed/bounded 2-manifold, genus, components), nearest-surface-point queries with
// barycentric coordinates, and per-face local frames.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/mesh.hpp"

namespace dexpbd::mapping {

/// Topology of a triangle mesh (computed with CGAL, src/cgal_tools.cpp).
struct SurfaceTopology {
  bool manifold = false;  ///< every edge has 1 or 2 faces, every vertex one fan, orientable
  int vertices = 0, edges = 0, faces = 0;
  int components = 0;
  int boundary_loops = 0;
  int euler_characteristic = 0;  ///< V - E + F
  int genus = 0;                 ///< (2 C - chi - b) / 2, summed over components
  std::string problem;           ///< why it is not manifold (empty when it is)
};
core::Json to_json(const SurfaceTopology& topology);

/// CGAL-backed check (polygon-soup manifoldness, then a Surface_mesh: components, borders).
SurfaceTopology compute_topology(const core::TriangleMesh& mesh);

/// Makes a triangle soup a 2-manifold by CGAL's orient_polygon_soup: vertices on non-manifold
/// edges and vertices are duplicated (`duplicated` counts them), faces reoriented consistently.
/// Vertex i < mesh.num_vertices() keeps its position.
core::TriangleMesh repair_non_manifold(const core::TriangleMesh& mesh, int& duplicated);

struct SurfaceOptions {
  /// Non-manifold input (e.g. a scan whose coincident vertices were welded into an edge with
  /// four faces) is repaired by repair_non_manifold and reported; when false it is an InputError.
  bool repair_non_manifold = true;
  /// A genus other than zero is an InputError only when set
  /// (both correspondence methods work on any closed or bounded 2-manifold; several YCB scans
  /// have small scan handles, docs/mapping.md).
  bool require_genus_zero = false;
  /// A single connected component is required (the maps are computed per surface); smaller
  /// components holding at most this fraction of the faces are dropped (and reported).
  bool require_connected = true;
  double max_dropped_fraction = 0.01;
};

/// A mesh prepared for correspondence: unreferenced vertices and degenerate faces (repeated
/// indices, zero area) removed, topology checked.
struct Surface {
  core::TriangleMesh mesh;
  SurfaceTopology topology;
  int removed_faces = 0, removed_vertices = 0;
  int duplicated_vertices = 0;      ///< by the non-manifold repair (0: the input was manifold)
  int dropped_component_faces = 0;  ///< faces of small extra components removed
  std::string repaired;             ///< what the repair fixed (empty: nothing)
  double area = 0.0;                ///< [m^2]
  std::vector<double> vertex_area;  ///< lumped (one third of the adjacent faces' area)
};

/// Cleans and checks; InputError naming `where` for a non-manifold, empty or (with the option)
/// non-genus-zero or disconnected mesh.
Surface prepare_surface(const core::TriangleMesh& mesh, const std::string& where,
                        const SurfaceOptions& options = {});

/// A point on a triangle: face index and barycentric coordinates (sum 1, all >= 0).
struct SurfacePoint {
  int face = -1;
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double distance = 0.0;  ///< from the query point [m]
};

/// Closest point of triangle (a, b, c) to p, with its barycentric coordinates.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                          Eigen::Vector3d& barycentric);

/// Nearest point on the mesh (exact, over all faces; ties go to the lower face index).
/// Precondition: at least one face.
SurfacePoint closest_surface_point(const core::TriangleMesh& mesh, const Eigen::Vector3d& p);

/// Local frame of a triangle (a, b, c): x along b - a, z the unit normal (counter-clockwise),
/// y = z x x. Returns false for a degenerate triangle (R untouched).
bool triangle_frame(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    Eigen::Matrix3d& R);

/// Unit vertex normals (area-weighted face normals).
std::vector<Eigen::Vector3d> vertex_normals(const core::TriangleMesh& mesh);

/// Exact nearest-neighbour search over 3D points (a kd-tree; deterministic ties: lower index).
class PointKdTree {
 public:
  PointKdTree() = default;
  explicit PointKdTree(std::vector<Eigen::Vector3d> points);
  /// Index of the nearest point; precondition: not empty.
  int nearest(const Eigen::Vector3d& q, double* squared_distance = nullptr) const;
  std::size_t size() const { return points_.size(); }
  const Eigen::Vector3d& point(int i) const { return points_[static_cast<std::size_t>(i)]; }

 private:
  struct Node {
    int begin = 0, end = 0;  // leaf range in order_
    int axis = -1;           // -1: leaf
    double split = 0.0;
    int left = -1, right = -1;
  };
  int build(int begin, int end);
  void search(int node, const Eigen::Vector3d& q, int& best, double& best_d2) const;
  std::vector<Eigen::Vector3d> points_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

/// Exact geodesic distances on a mesh by the heat method (CGAL Heat_method_3, intrinsic
/// Delaunay). Construction factorises once; each query solves two sparse systems.
class GeodesicDistances {
 public:
  explicit GeodesicDistances(const core::TriangleMesh& mesh);
  ~GeodesicDistances();
  GeodesicDistances(const GeodesicDistances&) = delete;
  GeodesicDistances& operator=(const GeodesicDistances&) = delete;
  /// Distance from `source` to every vertex [m].
  std::vector<double> from(int source) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Isotropic remeshing (CGAL Polygon_mesh_processing::isotropic_remeshing) to a target edge
/// length [m], keeping borders. Used to build the remeshed copies of the evaluation.
core::TriangleMesh remesh_isotropic(const core::TriangleMesh& mesh, double target_edge_length,
                                    int iterations = 3);

/// Mean edge length [m].
double mean_edge_length(const core::TriangleMesh& mesh);

}  // namespace dexpbd::mapping
