// `dexpbd report`: collecting a work folder's stage outputs and reports into the JSON the HTML
// front end renders (apps/report/src/main.js). Missing stages become "not run"; unparseable
// files are InputErrors naming the file.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"

namespace dexpbd::app {

struct ReportDataOptions {
  std::filesystem::path workdir;
  std::filesystem::path scene;      ///< empty: run_summary.json's "scene", else none
  std::string datasets;             ///< --datasets as given (empty: the default search)
  std::filesystem::path graph;      ///< empty: relaxed.json, else strategy.json
  int max_demo_samples = 1500;      ///< per demonstration in the signal plots (stride above)
  int max_replay_samples = 400;     ///< of the simulated run in the 3D replay
  int max_mesh_faces = 8000;        ///< object meshes are decimated (vertex clustering) above
  int max_regions_per_item = 4000;  ///< position constraints per node/arc kept for the 3D view
  int max_validation_rows = 20000;  ///< rows of the validation table
};

/// The front end's data (the schema is what main.js reads; docs/report.md describes it).
/// `summary` receives the report's own figures (stages found, sizes) for --report.
core::Json collect_report_data(const ReportDataOptions& options, core::Json& summary);

/// Vertex-clustering decimation: snaps vertices to a grid, merges those in one cell (their
/// mean) and drops collapsed triangles; the cell shrinks until at most max_faces remain.
/// Returns flat positions (x, y, z per vertex) and flat triangle indices.
struct FlatMesh {
  std::vector<double> positions;
  std::vector<int> indices;
};
FlatMesh decimate_mesh(const std::vector<std::array<double, 3>>& vertices,
                       const std::vector<std::array<int, 3>>& faces, int max_faces);

}  // namespace dexpbd::app
