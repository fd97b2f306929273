// Surface correspondence between two object meshes (docs/mapping.md): a vertex-to-vertex map
// from a source surface A to a target surface B, by an intrinsic method (functional maps on
// cotangent Laplace-Beltrami eigenfunctions, wave-kernel descriptors, an orientation-preserving
// term and ZoomOut refinement) or an extrinsic one (principal-axes + per-axis scale alignment,
// affine ICP, then a non-rigid ICP with a Laplacian-smoothed displacement field).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"
#include "dexpbd/mapping/surface.hpp"

namespace dexpbd::mapping {

enum class CorrespondenceMethod { kIntrinsic, kExtrinsic };
/// "intrinsic", "extrinsic".
std::string to_string(CorrespondenceMethod method);
/// InputError naming `where` and the valid names otherwise.
CorrespondenceMethod correspondence_method_from_string(const std::string& name,
                                                       const std::string& where);
/// The default method, chosen by the measured accuracy of `dexpbd bench correspond`
/// (docs/mapping.md).
CorrespondenceMethod default_correspondence_method();

struct IntrinsicOptions {
  int basis_size = 60;               ///< Laplace-Beltrami eigenfunctions computed per surface
  int initial_size = 20;             ///< size of the descriptor-based functional map
  int zoomout_step = 4;              ///< ZoomOut: basis growth per iteration
  int descriptors = 40;              ///< wave-kernel energies
  double wks_variance = 6.0;         ///< WKS sigma in units of the log-energy step
  double laplacian_weight = 1e-3;    ///< commutativity with the Laplacians
  double orientation_weight = 1e-1;  ///< commutativity with the orientation operators
  double descriptor_weight = 1.0;
  int samples = 1500;  ///< ZoomOut runs on this many farthest-point samples per surface
};

struct ExtrinsicOptions {
  bool per_axis_scale = true;  ///< normalise each principal axis to unit spread (else one scale)
  int candidate_icp_iterations = 8;
  int affine_iterations = 20;
  int candidate_samples = 400;
  int refined_candidates = 3;  ///< best orientations refined fully (lowest residual wins)
  /// Candidates whose fitted transforms (4x4, normalised coordinates) differ by less than this
  /// (Frobenius norm) from one already refined are skipped.
  double duplicate_tolerance = 0.05;
  /// Deformation-graph non-rigid ICP: nodes (farthest-point samples), iterations, stiffness
  /// (smoothness weight relative to the data term) annealed geometrically from start to end,
  /// rigidity (weight of |A_j - R_j|^2 relative to the smoothness term).
  int graph_nodes = 120;
  int graph_samples = 3000;  ///< vertices of each surface in the data term (<= 0: all)
  int nonrigid_iterations = 25;
  double stiffness_start = 10.0;
  double stiffness_end = 0.05;
  double rigidity = 1.0;
  /// Local non-rigid ICP after the graph: a per-vertex displacement smoothed by Laplacian passes
  /// annealed from smoothing_start to smoothing_end over local_iterations.
  int local_iterations = 8;
  int smoothing_start = 16;
  int smoothing_end = 2;
  double normal_agreement = 0.0;  ///< non-rigid pairs need normals with a larger dot product
  /// Final projection and residual: points compared offset along their normals by this many
  /// mean edge lengths (the other side of a thin part is then farther away).
  double normal_offset = 2.0;
};

struct CorrespondenceOptions {
  CorrespondenceMethod method = default_correspondence_method();
  IntrinsicOptions intrinsic;
  ExtrinsicOptions extrinsic;
  std::uint64_t seed = 1;  ///< sampling (farthest-point start, candidate subsets)
};

/// A map from the vertices of A to vertices of B.
struct SurfaceMap {
  CorrespondenceMethod method = CorrespondenceMethod::kExtrinsic;
  std::vector<int> target_vertex;             ///< per vertex of A, a vertex of B
  int target_vertices = 0;                    ///< number of vertices of B
  double seconds = 0.0;                       ///< wall time of the computation
  double cpu_seconds = 0.0;                   ///< processor time of the computation
  core::Json details = core::Json::object();  ///< method-specific diagnostics
};

/// Computes the map A -> B. Both surfaces come from prepare_surface.
SurfaceMap compute_correspondence(const Surface& a, const Surface& b,
                                  const CorrespondenceOptions& options = {});

/// The map file (docs/mapping.md#map-file): {"format": "dexpbd-surface-map", "schema_version",
/// "method", "source", "target", "source_vertices", "target_vertices", "target_vertex": [...]}.
core::Json to_json(const SurfaceMap& map, const std::string& source, const std::string& target);
/// InputError naming `where` on a malformed file.
SurfaceMap surface_map_from_json(const core::Json& j, const std::string& where);

// Building blocks, exposed for tests and the evaluation.

/// The first `count` Laplace-Beltrami eigenpairs W phi = lambda M phi (cotangent stiffness W,
/// lumped mass M; ascending, phi M-orthonormal), by Spectra's shift-invert generalised solver.
/// InputError naming `where` when it does not converge.
struct Eigenbasis {
  Eigen::VectorXd eigenvalues;
  Eigen::MatrixXd eigenvectors;  ///< vertices x count
  Eigen::VectorXd mass;          ///< lumped vertex areas, the surface scaled to unit area
};
Eigenbasis laplace_beltrami_basis(const core::TriangleMesh& mesh, int count,
                                  const std::string& where);

/// Farthest-point samples (Euclidean), starting from a seeded random vertex.
std::vector<int> farthest_point_samples(const core::TriangleMesh& mesh, int count,
                                        std::uint64_t seed);

}  // namespace dexpbd::mapping
