// Evaluation of surface maps (docs/mapping.md#evaluation): deformed copies of a mesh with a known
// true map (non-uniform scaling, bending, remeshing with vertex perturbation, each followed by a
// rigid motion), the Princeton-protocol error curve (geodesic error on the target over the
// square root of its area), and semantic landmarks (datasets/objects/<id>/landmarks.json).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/mapping/correspondence.hpp"

namespace dexpbd::mapping {

enum class Deformation { kNonUniformScale, kBend, kRemesh };
/// "scale", "bend", "remesh".
std::string to_string(Deformation deformation);

/// A deformed copy of a source mesh and the true map source vertex -> copy vertex.
struct DeformedCopy {
  Deformation deformation = Deformation::kNonUniformScale;
  core::TriangleMesh mesh;
  std::vector<int> true_target_vertex;
  Eigen::Isometry3d rigid_motion = Eigen::Isometry3d::Identity();  ///< applied last
};

struct DeformationOptions {
  Eigen::Vector3d scale = {1.3, 0.8, 1.1};  ///< per principal axis (scaling)
  double bend_angle = 0.6;                  ///< [rad] total turn along the longest axis (bending)
  double remesh_edge_factor = 1.0;          ///< target edge length / the source's mean edge length
  double perturbation = 0.25;  ///< tangential vertex noise, fraction of the edge length
  bool rigid_motion = true;    ///< a random rotation (any axis) and translation afterwards
};

/// Deterministic for a seed. The true map of scaling and bending is the identity on vertex
/// indices; for remeshing it is the copy's vertex nearest to each source vertex.
DeformedCopy deform(const core::TriangleMesh& mesh, Deformation deformation, std::uint64_t seed,
                    const DeformationOptions& options = {});

/// Normalised geodesic errors on B of `map` at the given source vertices: d_B(predicted, true)
/// / sqrt(area of B).
std::vector<double> geodesic_errors(const SurfaceMap& map, const std::vector<int>& true_target,
                                    const core::TriangleMesh& b,
                                    const std::vector<int>& source_vertices);

/// Fraction of errors <= each threshold (the Princeton-protocol curve).
std::vector<double> error_curve(const std::vector<double>& errors,
                                const std::vector<double>& thresholds);

/// A named point on an object's surface, in its frame O [m].
struct Landmark {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::string description;
};

/// The landmarks of an object by the deterministic procedure of docs/mapping.md#landmarks (from
/// its mesh and its measured labelled frames): utensils: handle_end, tip, head_centre, head_left,
/// head_right; cups and mugs: rim_front, rim_back, rim_left, rim_right, bottom_centre; bottles:
/// opening_centre, bottom_centre, body_front, body_back, body_left, body_right. InputError for
/// other shape classes.
std::vector<Landmark> compute_landmarks(const core::ObjectModel& object,
                                        core::ObjectShapeClass shape_class);

core::Json landmarks_to_json(const std::string& object_id, const std::vector<Landmark>& landmarks);
/// InputError naming the file and element.
std::vector<Landmark> load_landmarks(const std::filesystem::path& path);

/// Transfer error of each landmark present in both lists: the source landmark's nearest vertex
/// mapped to B, against B's landmark [m]. Pairs (name, error).
std::vector<std::pair<std::string, double>> landmark_errors(const SurfaceMap& map,
                                                            const core::TriangleMesh& a,
                                                            const core::TriangleMesh& b,
                                                            const std::vector<Landmark>& on_a,
                                                            const std::vector<Landmark>& on_b);

}  // namespace dexpbd::mapping
