// `dexpbd learn`: demonstrations of one task -> strategy graph (docs/learning.md).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/progress.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/constraints/learn.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

struct LearnArgs {
  std::vector<std::string> inputs;
  std::string output;
  std::string report;
  std::string datasets;
  std::string regions = "box,sphere,cylinder,cone_cut";
  std::vector<std::string> hands;
  std::string names;
  bool no_start_frames = false;
  bool no_world_frame = false;
  bool keep_rigid_pairs = false;
  bool no_hull_reduction = false;
  double contact_fraction = 0.95;
  double min_segment_s = -1.0;
  int threads = 0;
};

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

constraints::RegionType region_type(const std::string& name) {
  for (auto t : {constraints::RegionType::kBox, constraints::RegionType::kSphere,
                 constraints::RegionType::kCylinder, constraints::RegionType::kConeCut}) {
    if (name == constraints::to_string(t)) return t;
  }
  throw InputError("--regions " + name, "unknown region type (box, sphere, cylinder, cone_cut)");
}

// Demonstration files: the inputs themselves, or the *.json files of input folders (sorted).
std::vector<fs::path> demonstration_files(const std::vector<std::string>& inputs) {
  std::vector<fs::path> files;
  for (const std::string& input : inputs) {
    const fs::path p(input);
    if (fs::is_directory(p)) {
      std::vector<fs::path> in_dir;
      for (const auto& e : fs::directory_iterator(p)) {
        if (e.is_regular_file() && e.path().extension() == ".json") in_dir.push_back(e.path());
      }
      std::sort(in_dir.begin(), in_dir.end());
      if (in_dir.empty()) throw InputError(input, "folder holds no demonstration (*.json) files");
      files.insert(files.end(), in_dir.begin(), in_dir.end());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      throw InputError(input, "no such file or folder");
    }
  }
  return files;
}

int run_learn(const LearnArgs& args) {
  constraints::LearnOptions options;
  options.regions.clear();
  for (const std::string& r : split_list(args.regions)) options.regions.push_back(region_type(r));
  if (options.regions.empty()) throw InputError("--regions", "expected at least one region type");
  options.hands = args.hands;
  options.node_names = split_list(args.names);
  options.start_frames = !args.no_start_frames;
  options.world_frame = !args.no_world_frame;
  options.skip_rigid_pairs = !args.keep_rigid_pairs;
  options.hull_reduction = !args.no_hull_reduction;
  if (!(args.contact_fraction > 0.0 && args.contact_fraction <= 1.0)) {
    throw InputError("--contact-fraction", "expected a fraction in (0, 1]");
  }
  options.segment.contacts.min_fraction = args.contact_fraction;
  if (args.min_segment_s >= 0.0) options.segmentation.min_segment_s = args.min_segment_s;
  options.segmentation.validate();
  if (args.threads < 0) throw InputError("--threads", "expected >= 0 (0: all cores)");
  options.threads = args.threads;

  const std::vector<fs::path> files = demonstration_files(args.inputs);
  std::vector<capture::Demonstration> demos;
  for (const fs::path& f : files) demos.push_back(capture::load_demonstration(f));
  core::ObjectLibrary objects(resolve_objects_root(args.datasets, files.front().parent_path()));

  std::unique_ptr<Progress> progress;
  const auto on_progress = [&](std::size_t done, std::size_t total) {
    if (!progress)
      progress = std::make_unique<Progress>("learn: fitting", static_cast<long>(total), "fits");
    progress->update(static_cast<long>(done));
  };
  const constraints::LearnResult result =
      constraints::learn_strategy(demos, objects, options, on_progress);
  if (progress) progress->finish();

  constraints::StrategyGraph graph = result.graph;
  core::Json inputs = core::Json::array();
  for (const fs::path& f : files) {
    inputs.push_back({{"path", f.string()}, {"sha256", capture::sha256_file(f)}});
  }
  graph.provenance["inputs"] = inputs;
  constraints::save_strategy_graph(graph, args.output);

  const auto& consistency = result.segmentation.consistency;
  std::printf("%s: %zu of %zu demonstrations kept, %d segments\n", graph.task.c_str(),
              consistency.kept.size(), demos.size(), consistency.segment_count);
  for (const auto& r : consistency.rejected) {
    std::printf("  rejected %s: %s\n", r.name.c_str(), r.reason.c_str());
  }
  for (const auto& s : result.segments) {
    std::string contacts;
    for (const std::string& c : s.contacts) contacts += (contacts.empty() ? "" : ", ") + c;
    std::printf("  segment %d: %zu frames, node %d + arc %d constraints; contacts: %s\n", s.index,
                s.frames.size(), s.node_constraints, s.arc_constraints,
                contacts.empty() ? "none" : contacts.c_str());
  }
  const core::Json counts = constraints::constraint_counts(graph);
  std::printf("%s: %zu constraints (nodes %zu, arcs %zu) in %.2f s\n", args.output.c_str(),
              counts["total"].get<std::size_t>(), counts["nodes_total"].get<std::size_t>(),
              counts["arcs_total"].get<std::size_t>(),
              result.seconds_segmentation + result.seconds_constraints);
  core::Json report = constraints::to_json(result);
  report["status"] = "ok";
  report["output"] = args.output;
  report["inputs"] = inputs;
  write_report(args.report, "learn", report);
  return kExitOk;
}

}  // namespace

void register_learn(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<LearnArgs>();
  CLI::App* cmd = add_command(app, "learn",
                              "Learn a strategy graph from demonstrations of one task: "
                              "segmentation, frames, task constraints fitted to regions",
                              slot, [args]() { return run_learn(*args); });
  cmd->add_option("inputs", args->inputs,
                  "Demonstration files (dexpbd import output) or folders of them")
      ->required();
  cmd->add_option("-o,--output", args->output, "Strategy graph file to write (JSON)")->required();
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--regions", args->regions,
                  "Region types of the position/orientation constraints (comma list)")
      ->capture_default_str();
  cmd->add_option("--hands", args->hands, "Only these hands' frames (default: all)");
  cmd->add_option("--names", args->names, "Subgoal names, one per segment (comma list)");
  cmd->add_flag("--no-start-frames", args->no_start_frames,
                "Leave the start frames out of the extended frame set");
  cmd->add_flag("--no-world-frame", args->no_world_frame,
                "Leave the world frame out of the extended frame set");
  cmd->add_flag("--keep-rigid-pairs", args->keep_rigid_pairs,
                "Also constrain frame pairs fixed on one rigid body (constant transforms)");
  cmd->add_flag("--no-hull-reduction", args->no_hull_reduction,
                "Fit regions to all samples rather than their convex hull's vertices (same "
                "containment, slower)");
  cmd->add_option("--contact-fraction", args->contact_fraction,
                  "A contact makes contact frames when held in this fraction of a segment")
      ->capture_default_str();
  cmd->add_option("--min-segment", args->min_segment_s,
                  "Shortest segment [s] (default: the segmentation default)");
  cmd->add_option("--threads", args->threads, "Fitting threads (0: all cores)")
      ->capture_default_str();
  cmd->add_option("--datasets", args->datasets,
                  "datasets folder or its objects folder (default: the nearest one)");
}

}  // namespace dexpbd::app
