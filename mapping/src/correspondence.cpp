#include "dexpbd/mapping/correspondence.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <limits>
#include <random>

#include "dexpbd/core/error.hpp"
#include "methods.hpp"

namespace dexpbd::mapping {

std::string to_string(CorrespondenceMethod method) {
  return method == CorrespondenceMethod::kIntrinsic ? "intrinsic" : "extrinsic";
}

CorrespondenceMethod correspondence_method_from_string(const std::string& name,
                                                       const std::string& where) {
  if (name == "intrinsic") return CorrespondenceMethod::kIntrinsic;
  if (name == "extrinsic") return CorrespondenceMethod::kExtrinsic;
  throw InputError(
      where, "unknown correspondence method '" + name + "' (expected intrinsic or extrinsic)");
}

CorrespondenceMethod default_correspondence_method() { return CorrespondenceMethod::kExtrinsic; }

SurfaceMap compute_correspondence(const Surface& a, const Surface& b,
                                  const CorrespondenceOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  SurfaceMap map = options.method == CorrespondenceMethod::kIntrinsic
                       ? internal::intrinsic_correspondence(a, b, options.intrinsic, options.seed)
                       : internal::extrinsic_correspondence(a, b, options.extrinsic, options.seed);
  map.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  map.cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  return map;
}

core::Json to_json(const SurfaceMap& map, const std::string& source, const std::string& target) {
  core::Json j;
  j["format"] = "dexpbd-surface-map";
  j["schema_version"] = 1;
  j["method"] = to_string(map.method);
  j["source"] = source;
  j["target"] = target;
  j["source_vertices"] = map.target_vertex.size();
  j["target_vertices"] = map.target_vertices;
  j["seconds"] = map.seconds;
  j["cpu_seconds"] = map.cpu_seconds;
  j["details"] = map.details;
  j["target_vertex"] = map.target_vertex;
  return j;
}

SurfaceMap surface_map_from_json(const core::Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a JSON object");
  if (core::require_string(j, "format", where) != "dexpbd-surface-map")
    throw InputError(where, "field 'format': expected \"dexpbd-surface-map\"");
  if (core::require_number(j, "schema_version", where) != 1)
    throw InputError(where, "field 'schema_version': unsupported (expected 1)");
  SurfaceMap map;
  map.method = correspondence_method_from_string(core::require_string(j, "method", where),
                                                 where + ": method");
  const double nt = core::require_number(j, "target_vertices", where);
  if (nt < 1 || nt > std::numeric_limits<int>::max())
    throw InputError(where, "field 'target_vertices': expected a positive count");
  map.target_vertices = static_cast<int>(nt);
  const core::Json& tv = core::require_field(j, "target_vertex", where);
  if (!tv.is_array()) throw InputError(where, "field 'target_vertex': expected an array");
  map.target_vertex.reserve(tv.size());
  for (std::size_t i = 0; i < tv.size(); ++i) {
    if (!tv[i].is_number_integer() || tv[i].get<long long>() < 0 ||
        tv[i].get<long long>() >= map.target_vertices)
      throw InputError(where, "target_vertex[" + std::to_string(i) +
                                  "]: expected a vertex index in [0, target_vertices)");
    map.target_vertex.push_back(tv[i].get<int>());
  }
  const double ns = core::require_number(j, "source_vertices", where);
  if (ns != static_cast<double>(map.target_vertex.size()))
    throw InputError(where, "field 'source_vertices' differs from the length of target_vertex");
  if (j.contains("seconds") && j["seconds"].is_number()) map.seconds = j["seconds"].get<double>();
  if (j.contains("details")) map.details = j["details"];
  return map;
}

std::vector<int> farthest_point_samples(const core::TriangleMesh& mesh, int count,
                                        std::uint64_t seed) {
  const int n = static_cast<int>(mesh.vertices.size());
  count = std::clamp(count, 0, n);
  std::vector<int> out;
  if (count == 0) return out;
  std::mt19937_64 rng(seed);
  int current = static_cast<int>(std::uniform_int_distribution<int>(0, n - 1)(rng));
  std::vector<double> d(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  out.reserve(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    out.push_back(current);
    const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(current)];
    int next = 0;
    double far = -1.0;
    for (int i = 0; i < n; ++i) {
      double& di = d[static_cast<std::size_t>(i)];
      di = std::min(di, (mesh.vertices[static_cast<std::size_t>(i)] - c).squaredNorm());
      if (di > far) {
        far = di;
        next = i;
      }
    }
    current = next;
  }
  return out;
}

}  // namespace dexpbd::mapping
