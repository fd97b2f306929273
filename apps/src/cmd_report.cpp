// `dexpbd report WORKDIR -o report.html`: one self-contained HTML file (scripts, styles and
// data inlined) from a pipeline work folder's stage outputs and reports: summary, strategy
// graph, demonstrations, 3D view with replay, generalisation, planning and execution.
// docs/report.md.
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/core/error.hpp"
#include "report_data.hpp"
#include "report_html.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

struct ReportArgs {
  std::string workdir;
  std::string output;
  std::string report;
  std::string scene;
  std::string datasets;
  std::string graph;
  ReportDataOptions limits;
};

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

int run_report(const ReportArgs& args) {
  ReportDataOptions o = args.limits;
  o.workdir = args.workdir;
  o.scene = args.scene;
  o.datasets = args.datasets;
  o.graph = args.graph;
  if (o.max_demo_samples < 2 || o.max_replay_samples < 2 || o.max_mesh_faces < 100 ||
      o.max_regions_per_item < 0 || o.max_validation_rows < 0)
    throw InputError("report limits",
                     "--max-demo-samples and --max-replay-samples must be >= 2, "
                     "--max-mesh-faces >= 100, the others >= 0");
  core::Json summary = core::Json::object();
  core::Json data = collect_report_data(o, summary);
  data["meta"]["generated_utc"] = utc_now();
  data["meta"]["dexpbd_version"] = DEXPBD_VERSION;
  data["meta"]["libraries"] = report_libraries();

  std::string title =
      "dexpbd report: " + fs::absolute(o.workdir).lexically_normal().filename().string();
  if (data["graph"].is_object()) title += " (" + data["graph"]["task"].get<std::string>() + ")";
  const std::string html = render_report_html(data, title);
  const fs::path out(args.output);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  core::write_text_file_atomic(html, out);

  int present = 0;
  for (const core::Json& s : data["stages"]) present += s["present"].get<bool>() ? 1 : 0;
  std::printf("%s: %.2f MB, %d of %zu stage reports found", args.output.c_str(),
              static_cast<double>(html.size()) / 1e6, present, data["stages"].size());
  if (data["graph"].is_object())
    std::printf(", graph %zu nodes / %zu arcs", data["graph"]["nodes"].size(),
                data["graph"]["arcs"].size());
  std::printf(", %zu demonstrations%s\n", data["demos"].size(),
              data["scene3d"]["run"].is_null() ? "" : ", simulated run replay");
  for (const core::Json& w : data["warnings"])
    std::printf("  note: %s\n", w.get<std::string>().c_str());

  summary["workdir"] = args.workdir;
  summary["output"] = args.output;
  summary["bytes"] = html.size();
  summary["libraries"] = report_libraries();
  write_report(args.report, "report", summary);
  return kExitOk;
}

}  // namespace

void register_report(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = add_command(app, "report",
                              "Write one self-contained HTML report of a pipeline work folder "
                              "(stages, strategy graph, demonstrations, 3D view and replay, "
                              "generalisation, planning and execution)",
                              slot, [args]() { return run_report(*args); });
  cmd->add_option("workdir", args->workdir, "Work folder (what `dexpbd run` / `make demo` writes)")
      ->required();
  cmd->add_option("-o,--output", args->output, "HTML file to write")->required();
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--scene", args->scene,
                  "Scene of the plan and execution (default: run_summary.json's \"scene\")");
  cmd->add_option("--datasets", args->datasets,
                  "Datasets folder or its objects folder (default: the nearest one)");
  cmd->add_option("--graph", args->graph,
                  "Strategy graph to show (default: relaxed.json, else strategy.json)");
  cmd->add_option("--max-demo-samples", args->limits.max_demo_samples,
                  "Samples per demonstration plotted (every k-th above)")
      ->capture_default_str();
  cmd->add_option("--max-replay-samples", args->limits.max_replay_samples,
                  "Samples of the simulated run in the 3D replay")
      ->capture_default_str();
  cmd->add_option("--max-mesh-faces", args->limits.max_mesh_faces,
                  "Object meshes are decimated above this many triangles")
      ->capture_default_str();
  cmd->add_option("--max-regions", args->limits.max_regions_per_item,
                  "Position constraints per node/arc drawable in the 3D view")
      ->capture_default_str();
  cmd->add_option("--max-validation-rows", args->limits.max_validation_rows,
                  "Rows of the validation table (object and force rows first)")
      ->capture_default_str();
}

}  // namespace dexpbd::app
