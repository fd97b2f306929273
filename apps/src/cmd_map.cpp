// `dexpbd correspond` (a surface map between two meshes), `dexpbd map` (a strategy graph mapped
// to new objects) and `dexpbd bench correspond` (the correspondence evaluation: deformed copies
// with known maps, landmark transfer between real pairs). docs/mapping.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/progress.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/mapping/evaluation.hpp"
#include "dexpbd/mapping/graph_mapping.hpp"
#include "dexpbd/simulation/settle.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

struct CorrespondArgs {
  std::string a, b, output, report, method;
  std::uint64_t seed = 1;
  bool require_genus_zero = false;
};

int run_correspond(const CorrespondArgs& args) {
  mapping::CorrespondenceOptions options;
  if (!args.method.empty())
    options.method = mapping::correspondence_method_from_string(args.method, "--method");
  options.seed = args.seed;
  mapping::SurfaceOptions surface;
  surface.require_genus_zero = args.require_genus_zero;
  const mapping::Surface a = mapping::prepare_surface(core::load_mesh(args.a), args.a, surface);
  const mapping::Surface b = mapping::prepare_surface(core::load_mesh(args.b), args.b, surface);
  for (const auto* s : {&a, &b})
    if (s->topology.genus != 0)
      std::fprintf(stderr, "dexpbd correspond: warning: %s has genus %d\n",
                   (s == &a ? args.a : args.b).c_str(), s->topology.genus);
  const mapping::SurfaceMap map = mapping::compute_correspondence(a, b, options);
  core::write_json_file_atomic(mapping::to_json(map, args.a, args.b), args.output);
  std::printf("%s -> %s: %s map of %zu -> %d vertices in %.2f s, written to %s\n", args.a.c_str(),
              args.b.c_str(), mapping::to_string(map.method).c_str(), map.target_vertex.size(),
              map.target_vertices, map.seconds, args.output.c_str());
  core::Json report;
  report["source"] = args.a;
  report["target"] = args.b;
  report["output"] = args.output;
  report["method"] = mapping::to_string(map.method);
  report["seed"] = args.seed;
  report["seconds"] = map.seconds;
  report["cpu_seconds"] = map.cpu_seconds;
  report["topology_source"] = mapping::to_json(a.topology);
  report["topology_target"] = mapping::to_json(b.topology);
  report["cleaning"] = {{"source_removed_faces", a.removed_faces},
                        {"target_removed_faces", b.removed_faces},
                        {"source_repaired", a.repaired},
                        {"source_duplicated_vertices", a.duplicated_vertices},
                        {"target_repaired", b.repaired},
                        {"target_duplicated_vertices", b.duplicated_vertices}};
  report["details"] = map.details;
  write_report(args.report, "correspond", report);
  return kExitOk;
}

struct MapArgs {
  std::string graph, output, report, method, datasets, scene, scene_output;
  std::vector<std::string> objects;
  std::uint64_t seed = 1;
  bool drop_missing_labels = false;
  bool settle = true;
};

// The scene with the substituted objects (mapping::map_scene), settled on the table in Bullet
// unless --no-settle; written to args.scene_output with its paths relative to that file.
core::Json write_mapped_scene(const MapArgs& args,
                              const std::vector<mapping::ObjectSubstitution>& subs,
                              core::ObjectLibrary& objects) {
  const core::Scene scene = core::load_scene(args.scene);
  mapping::SceneMappingResult mapped = mapping::map_scene(scene, subs, objects, args.scene);
  core::Json report;
  report["scene"] = args.scene;
  report["output"] = args.scene_output;
  report["settled"] = args.settle;
  core::Json per_object = core::Json::array();
  if (args.settle) {
    const simulation::WorldDescription description =
        simulation::describe_scene(mapped.scene, objects);
    const simulation::SettleOptions options;
    simulation::SettleResult settled;
    try {
      settled = simulation::settle_objects(description, mapped.substituted, options);
    } catch (const InputError& e) {
      throw InputError(args.scene, std::string("--scene: ") + e.what());
    }
    for (const simulation::SettledObject& o : settled.objects) {
      if (!o.on_table || !o.at_rest)
        throw InputError(
            args.scene + ": object '" + o.name + "'",
            std::string("the substituted object does not come to rest on the table (") +
                (o.on_table ? "still moving" : "it falls off") + " after " +
                std::to_string(settled.simulated_time) +
                " s simulated); give the scene a pose for it, or --no-settle");
      for (core::SceneObject& so : mapped.scene.objects)
        if (so.name == o.name) so.X_WO = o.X_WO;
      per_object.push_back({{"name", o.name},
                            {"X_WO_substituted", core::pose_to_json(o.X_WO_given)},
                            {"X_WO", core::pose_to_json(o.X_WO)},
                            {"lift_m", o.lift},
                            {"rest_after_s", o.rest_after},
                            {"settle_translation_m", o.translation},
                            {"settle_rotation_rad", o.rotation}});
      std::printf(
          "  %s: settled on the table after %.2f s (dropped from %.1f mm, moved %.1f mm, "
          "turned %.1f deg)\n",
          o.name.c_str(), o.rest_after, 1000.0 * options.clearance, 1000.0 * o.translation,
          o.rotation * 180.0 / M_PI);
    }
    report["simulated_seconds"] = settled.simulated_time;
    report["rest_speed_m_per_s"] = options.rest_speed;
    report["rest_time_s"] = options.rest_time;
  } else {
    for (const std::string& name : mapped.substituted)
      per_object.push_back(
          {{"name", name}, {"X_WO", core::pose_to_json(mapped.scene.find_object(name)->X_WO)}});
  }
  report["objects"] = per_object;
  // Paths in the scene are relative to its folder: re-express them for the output's.
  const fs::path out_dir = fs::absolute(args.scene_output).parent_path();
  const auto rebase = [&](const fs::path& p) {
    return fs::absolute(mapped.scene.resolve(p)).lexically_normal().lexically_proximate(out_dir);
  };
  if (mapped.scene.robot) mapped.scene.robot->model = rebase(mapped.scene.robot->model);
  for (core::SceneObstacle& o : mapped.scene.obstacles)
    if (!o.mesh.empty()) o.mesh = rebase(o.mesh);
  core::save_scene(mapped.scene, args.scene_output);
  std::printf("mapped scene written to %s\n", args.scene_output.c_str());
  return report;
}

int run_map(const MapArgs& args) {
  if (args.scene.empty() != args.scene_output.empty())
    throw InputError(args.scene.empty() ? "--scene-output" : "--scene",
                     "--scene and --scene-output go together");
  std::vector<mapping::ObjectSubstitution> subs;
  for (const std::string& o : args.objects)
    subs.push_back(mapping::parse_substitution(o, "--object " + o));
  const constraints::StrategyGraph graph = constraints::load_strategy_graph(args.graph);
  core::ObjectLibrary objects(
      resolve_objects_root(args.datasets, fs::path(args.graph).parent_path()));
  mapping::GraphMappingOptions options;
  if (!args.method.empty())
    options.correspondence.method =
        mapping::correspondence_method_from_string(args.method, "--method");
  options.correspondence.seed = args.seed;
  options.drop_missing_labels = args.drop_missing_labels;
  mapping::GraphMappingResult result =
      mapping::map_strategy_graph(graph, subs, objects, options, args.graph);
  result.graph.provenance["mapping"]["command"] = "dexpbd map";
  result.graph.provenance["mapping"]["input"] = args.graph;
  constraints::save_strategy_graph(result.graph, args.output);
  std::printf("%s: %zu -> %zu constraints, %d dropped, written to %s\n", args.graph.c_str(),
              graph.num_constraints(), result.graph.num_constraints(),
              result.report["dropped_constraints"].get<int>(), args.output.c_str());
  core::Json report = result.report;
  if (!args.scene.empty()) report["scene"] = write_mapped_scene(args, subs, objects);
  report["graph"] = args.graph;
  report["output"] = args.output;
  report["seed"] = args.seed;
  write_report(args.report, "map", report);
  return kExitOk;
}

struct BenchArgs {
  std::vector<std::string> methods = {"intrinsic", "extrinsic"};
  std::vector<std::string> objects;  // default: every object with a mesh.ply (no generated ones)
  std::vector<std::string> deformations = {"scale", "bend", "remesh"};
  std::string report, datasets;
  int samples = 200;
  std::uint64_t seed = 1;
  bool real_pairs = true;
};

const std::vector<std::pair<std::string, std::string>> kRealPairs = {
    {"031_spoon", "033_spatula"},
    {"031_spoon", "030_fork"},
    {"065-a_cups", "065-j_cups"},
    {"006_mustard_bottle", "021_bleach_cleanser"}};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int run_bench_correspond(const BenchArgs& args) {
  std::vector<mapping::CorrespondenceMethod> methods;
  for (const std::string& m : args.methods)
    methods.push_back(mapping::correspondence_method_from_string(m, "--methods " + m));
  std::vector<mapping::Deformation> deformations;
  for (const std::string& d : args.deformations) {
    if (d == "scale")
      deformations.push_back(mapping::Deformation::kNonUniformScale);
    else if (d == "bend")
      deformations.push_back(mapping::Deformation::kBend);
    else if (d == "remesh")
      deformations.push_back(mapping::Deformation::kRemesh);
    else
      throw InputError("--deformations " + d, "expected scale, bend or remesh");
  }
  if (args.samples <= 0) throw InputError("--samples", "must be > 0");
  core::ObjectLibrary library(resolve_objects_root(args.datasets));
  std::vector<std::string> ids = args.objects;
  if (ids.empty())
    for (const std::string& id : library.ids())
      if (fs::exists(library.root() / id / "mesh.ply") && id.rfind("cap_", 0) != 0)
        ids.push_back(id);

  std::vector<double> thresholds;
  for (int i = 0; i <= 25; ++i) thresholds.push_back(0.01 * i);
  const long total = static_cast<long>(ids.size() * deformations.size() * methods.size() +
                                       (args.real_pairs ? kRealPairs.size() * methods.size() : 0));
  Progress progress("bench correspond", total, "pairs");
  long done = 0;
  core::Json per_pair = core::Json::array();
  core::Json symmetry_report = core::Json::array();
  std::vector<std::string> symmetry_lines;
  const mapping::SymmetryOptions symmetry_options;
  // Errors per method and deformation: strict (against the true map) and symmetry-aware
  // (against the best of the true map and its symmetric counterparts, chosen per map).
  std::vector<std::vector<std::vector<double>>> strict_errors(
      methods.size(), std::vector<std::vector<double>>(deformations.size()));
  auto aware_errors = strict_errors;
  std::vector<std::vector<double>> all_errors(methods.size()), all_aware(methods.size());
  std::vector<std::vector<double>> seconds(methods.size()), cpu(methods.size());
  core::Json skipped = core::Json::array();
  for (const std::string& id : ids) {
    const auto object = library.get(id);
    mapping::Surface a;
    try {
      a = mapping::prepare_surface(*object->mesh, id, {});
    } catch (const InputError& e) {
      // e.g. a scan of several pieces (022_windex_bottle): listed, not evaluated.
      skipped.push_back({{"object", id}, {"reason", e.what()}});
      std::fprintf(stderr, "skipped: %s\n", e.what());
      done += static_cast<long>(deformations.size() * methods.size());
      continue;
    }
    // The source's rigid self-symmetries (docs/mapping.md#symmetry), once per object.
    const std::clock_t symmetry_start = std::clock();
    const mapping::SymmetryDetection symmetry =
        mapping::detect_self_symmetries(a.mesh, symmetry_options);
    const double symmetry_cpu = static_cast<double>(std::clock() - symmetry_start) / CLOCKS_PER_SEC;
    std::vector<std::vector<int>> sigmas;
    for (int i : symmetry.accepted)
      sigmas.push_back(symmetry.candidates[static_cast<std::size_t>(i)].vertex_map);
    {
      core::Json sj;
      sj["object"] = id;
      sj["accepted"] = symmetry.accepted.size();
      sj["residual_threshold"] = symmetry_options.residual_threshold;
      sj["moments"] = {symmetry.moments[0], symmetry.moments[1], symmetry.moments[2]};
      sj["round_axes"] = symmetry.round_axes;
      sj["cpu_seconds"] = symmetry_cpu;
      core::Json list = core::Json::array();
      for (const mapping::SelfSymmetry& c : symmetry.candidates)
        list.push_back({{"candidate", c.candidate},
                        {"start_residual", c.start_residual},
                        {"residual", c.residual},
                        {"angle_deg", c.angle * 180.0 / M_PI},
                        {"accepted", c.accepted},
                        {"rejection", c.rejection}});
      sj["candidates"] = list;
      symmetry_report.push_back(sj);
      const double rejected = symmetry.best_rejected_residual();
      char buf[320];
      std::snprintf(buf, sizeof buf,
                    "%-22s %2zu of %2zu accepted  accepted residual <= %.5f  lowest rejected "
                    "%.5f  round axes %zu  %.2f s cpu",
                    id.c_str(), symmetry.accepted.size(), symmetry.candidates.size(),
                    symmetry.worst_accepted_residual(), std::isinf(rejected) ? 0.0 : rejected,
                    symmetry.round_axes.size(), symmetry_cpu);
      symmetry_lines.push_back(buf);
    }
    for (std::size_t d = 0; d < deformations.size(); ++d) {
      const mapping::DeformedCopy copy =
          mapping::deform(a.mesh, deformations[d], args.seed + 1000 * d);
      const mapping::Surface b = mapping::prepare_surface(copy.mesh, id + " (deformed)", {});
      const std::vector<int> samples =
          mapping::farthest_point_samples(a.mesh, args.samples, args.seed);
      for (std::size_t m = 0; m < methods.size(); ++m) {
        mapping::CorrespondenceOptions options;
        options.method = methods[m];
        options.seed = args.seed;
        const mapping::SurfaceMap map = mapping::compute_correspondence(a, b, options);
        const mapping::SymmetryAwareErrors evaluated = mapping::symmetry_aware_geodesic_errors(
            map, copy.true_target_vertex, b.mesh, samples, sigmas);
        const std::vector<double>& errors = evaluated.strict;
        const std::vector<double> curve = mapping::error_curve(errors, thresholds);
        const std::vector<double> aware = mapping::error_curve(evaluated.symmetric, thresholds);
        all_errors[m].insert(all_errors[m].end(), errors.begin(), errors.end());
        all_aware[m].insert(all_aware[m].end(), evaluated.symmetric.begin(),
                            evaluated.symmetric.end());
        strict_errors[m][d].insert(strict_errors[m][d].end(), errors.begin(), errors.end());
        aware_errors[m][d].insert(aware_errors[m][d].end(), evaluated.symmetric.begin(),
                                  evaluated.symmetric.end());
        seconds[m].push_back(map.seconds);
        cpu[m].push_back(map.cpu_seconds);
        core::Json r;
        r["object"] = id;
        r["deformation"] = mapping::to_string(deformations[d]);
        r["method"] = mapping::to_string(methods[m]);
        r["vertices"] = {a.mesh.vertices.size(), b.mesh.vertices.size()};
        r["seconds"] = map.seconds;
        r["cpu_seconds"] = map.cpu_seconds;
        r["under_0.05"] = curve[5];
        r["under_0.25"] = curve[25];
        r["mean_error"] = std::accumulate(errors.begin(), errors.end(), 0.0) / errors.size();
        r["curve"] = curve;
        r["accepted_symmetries"] = sigmas.size();
        r["symmetry_aware"] = {
            {"under_0.05", aware[5]},
            {"under_0.25", aware[25]},
            {"mean_error",
             evaluated.mean_errors.empty()
                 ? 0.0
                 : *std::min_element(evaluated.mean_errors.begin(), evaluated.mean_errors.end())},
            {"truth", evaluated.chosen < 0
                          ? std::string("identity")
                          : symmetry
                                .candidates[static_cast<std::size_t>(
                                    symmetry.accepted[static_cast<std::size_t>(evaluated.chosen)])]
                                .candidate},
            {"curve", aware}};
        per_pair.push_back(r);
        progress.update(++done, id + " " + mapping::to_string(deformations[d]));
        if (!progress.enabled())
          std::fprintf(stderr,
                       "%-22s %-7s %-9s <0.05 %5.1f%%  <0.25 %5.1f%%  symmetry-aware <0.05 "
                       "%5.1f%%  %.2f s\n",
                       id.c_str(), mapping::to_string(deformations[d]).c_str(),
                       mapping::to_string(methods[m]).c_str(), 100 * curve[5], 100 * curve[25],
                       100 * aware[5], map.seconds);
      }
    }
  }
  core::Json real = core::Json::array();
  std::vector<std::vector<double>> landmark_mm(methods.size());
  if (args.real_pairs) {
    for (const auto& [ida, idb] : kRealPairs) {
      const auto oa = library.get(ida), ob = library.get(idb);
      const mapping::Surface a = mapping::prepare_surface(*oa->mesh, ida, {});
      const mapping::Surface b = mapping::prepare_surface(*ob->mesh, idb, {});
      const auto la = mapping::load_landmarks(oa->directory / "landmarks.json");
      const auto lb = mapping::load_landmarks(ob->directory / "landmarks.json");
      for (std::size_t m = 0; m < methods.size(); ++m) {
        mapping::CorrespondenceOptions options;
        options.method = methods[m];
        options.seed = args.seed;
        const mapping::SurfaceMap map = mapping::compute_correspondence(a, b, options);
        const auto errors = mapping::landmark_errors(map, a.mesh, b.mesh, la, lb);
        core::Json r;
        r["source"] = ida;
        r["target"] = idb;
        r["method"] = mapping::to_string(methods[m]);
        r["seconds"] = map.seconds;
        core::Json e = core::Json::object();
        double sum = 0.0;
        for (const auto& [name, err] : errors) {
          e[name] = err * 1000.0;
          sum += err * 1000.0;
          landmark_mm[m].push_back(err * 1000.0);
        }
        r["landmark_error_mm"] = e;
        r["mean_landmark_error_mm"] = errors.empty() ? 0.0 : sum / errors.size();
        real.push_back(r);
        progress.update(++done, ida + " -> " + idb);
        if (!progress.enabled())
          std::fprintf(stderr, "%s -> %s %-9s mean landmark error %.1f mm  %.2f s\n", ida.c_str(),
                       idb.c_str(), mapping::to_string(methods[m]).c_str(),
                       errors.empty() ? 0.0 : sum / errors.size(), map.seconds);
      }
    }
  }
  progress.finish();
  std::printf(
      "self-symmetries (residual: mean nearest-surface distance / sqrt(area), threshold "
      "%.4f)\n",
      symmetry_options.residual_threshold);
  for (const std::string& line : symmetry_lines) std::printf("  %s\n", line.c_str());
  // Per deformation, then overall: fraction under 0.05 / under 0.25, strict and symmetry-aware.
  std::printf("%-10s %-15s", "method", "truth");
  for (mapping::Deformation d : deformations)
    std::printf(" %15s", (mapping::to_string(d) + " <.05/<.25").c_str());
  std::printf(" %8s %8s\n", "all<0.05", "all<0.25");
  for (std::size_t m = 0; m < methods.size(); ++m)
    for (int aware = 0; aware < 2; ++aware) {
      std::printf("%-10s %-15s", mapping::to_string(methods[m]).c_str(),
                  aware ? "symmetry-aware" : "strict");
      for (std::size_t d = 0; d < deformations.size(); ++d) {
        const auto c =
            mapping::error_curve(aware ? aware_errors[m][d] : strict_errors[m][d], thresholds);
        std::printf("   %5.1f%%/%5.1f%%", 100 * c[5], 100 * c[25]);
      }
      const auto c = mapping::error_curve(aware ? all_aware[m] : all_errors[m], thresholds);
      std::printf(" %7.1f%% %7.1f%%\n", 100 * c[5], 100 * c[25]);
    }
  core::Json summary = core::Json::array();
  std::printf("%-10s %10s %10s %10s %12s %12s %12s %14s\n", "method", "<0.05", "<0.25", "sym <0.05",
              "median [s]", "max [s]", "median cpu", "landmarks [mm]");
  for (std::size_t m = 0; m < methods.size(); ++m) {
    const std::vector<double> curve = mapping::error_curve(all_errors[m], thresholds);
    const double max_s =
        seconds[m].empty() ? 0.0 : *std::max_element(seconds[m].begin(), seconds[m].end());
    const double lm = landmark_mm[m].empty()
                          ? 0.0
                          : std::accumulate(landmark_mm[m].begin(), landmark_mm[m].end(), 0.0) /
                                landmark_mm[m].size();
    core::Json s;
    s["method"] = mapping::to_string(methods[m]);
    s["points"] = all_errors[m].size();
    s["under_0.05"] = curve[5];
    s["under_0.25"] = curve[25];
    s["curve"] = curve;
    const std::vector<double> aware = mapping::error_curve(all_aware[m], thresholds);
    s["symmetry_aware"] = {{"under_0.05", aware[5]}, {"under_0.25", aware[25]}, {"curve", aware}};
    core::Json per_deformation = core::Json::object();
    for (std::size_t d = 0; d < deformations.size(); ++d) {
      const auto cs = mapping::error_curve(strict_errors[m][d], thresholds);
      const auto ca = mapping::error_curve(aware_errors[m][d], thresholds);
      per_deformation[mapping::to_string(deformations[d])] = {
          {"strict", {{"under_0.05", cs[5]}, {"under_0.25", cs[25]}}},
          {"symmetry_aware", {{"under_0.05", ca[5]}, {"under_0.25", ca[25]}}}};
    }
    s["per_deformation"] = per_deformation;
    s["median_seconds"] = median(seconds[m]);
    s["median_cpu_seconds"] = median(cpu[m]);
    s["max_seconds"] = max_s;
    s["mean_landmark_error_mm"] = lm;
    summary.push_back(s);
    std::printf("%-10s %9.1f%% %9.1f%% %9.1f%% %12.2f %12.2f %12.2f %14.1f\n",
                mapping::to_string(methods[m]).c_str(), 100 * curve[5], 100 * curve[25],
                100 * aware[5], median(seconds[m]), max_s, median(cpu[m]), lm);
  }
  core::Json report;
  report["thresholds"] = thresholds;
  report["samples_per_pair"] = args.samples;
  report["seed"] = args.seed;
  report["default_method"] = mapping::to_string(mapping::default_correspondence_method());
  report["summary"] = summary;
  report["symmetry"] = {{"procedure", "docs/mapping.md#symmetry (mapping::detect_self_symmetries)"},
                        {"residual_threshold", symmetry_options.residual_threshold},
                        {"round_tolerance", symmetry_options.round_tolerance},
                        {"turns", symmetry_options.turns},
                        {"objects", symmetry_report}};
  report["deformation_pairs"] = per_pair;
  report["skipped_objects"] = skipped;
  report["real_pairs"] = real;
  write_report(args.report, "bench correspond", report);
  return kExitOk;
}

}  // namespace

void register_correspond(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<CorrespondArgs>();
  CLI::App* cmd = add_command(app, "correspond",
                              "Surface correspondence between two meshes (vertex map A -> B)", slot,
                              [args]() { return run_correspond(*args); });
  cmd->add_option("a", args->a, "Source mesh (PLY, OBJ, STL, ...)")->required();
  cmd->add_option("b", args->b, "Target mesh")->required();
  cmd->add_option("-o,--output", args->output, "Map file (JSON)")->required();
  cmd->add_option("--method", args->method,
                  "intrinsic or extrinsic (default: " +
                      mapping::to_string(mapping::default_correspondence_method()) + ")");
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--seed", args->seed, "Seed of the sampling")->capture_default_str();
  cmd->add_flag("--require-genus-zero", args->require_genus_zero,
                "Reject surfaces of genus other than zero");
}

void register_map(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<MapArgs>();
  CLI::App* cmd = add_command(
      app, "map",
      "Map a strategy graph to new objects: labelled frames by label, contact frames through a "
      "surface correspondence",
      slot, [args]() { return run_map(*args); });
  cmd->add_option("graph", args->graph, "Strategy graph")->required();
  cmd->add_option("--object", args->objects, "OLD=NEW object ids (e.g. 031_spoon=033_spatula)")
      ->required();
  cmd->add_option("-o,--output", args->output, "Mapped strategy graph")->required();
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--method", args->method, "Correspondence method: intrinsic or extrinsic");
  cmd->add_option("--seed", args->seed, "Seed of the correspondence")->capture_default_str();
  cmd->add_option("--datasets", args->datasets, "datasets folder (default: the nearest one)");
  cmd->add_flag("--drop-missing-labels", args->drop_missing_labels,
                "Drop constraints on labels the new object lacks (default: an error)");
  cmd->add_option("--scene", args->scene,
                  "Also map this scene: the new objects with their com frames where the old "
                  "ones' were, settled on the table (needs --scene-output)");
  cmd->add_option("--scene-output", args->scene_output, "The mapped scene (with --scene)");
  cmd->add_flag("!--no-settle", args->settle,
                "Keep the substituted poses (default: settle the new objects on the table in "
                "Bullet)");
}

void register_bench_correspond(CLI::App& bench, CommandBody& slot) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = add_command(
      bench, "correspond",
      "Surface correspondence on deformed copies of the YCB meshes (Princeton curve) and "
      "landmark transfer between real pairs",
      slot, [args]() { return run_bench_correspond(*args); });
  cmd->add_option("--methods,--method", args->methods, "intrinsic and/or extrinsic")
      ->capture_default_str();
  cmd->add_option("--objects", args->objects, "Object ids (default: every YCB object)");
  cmd->add_option("--deformations", args->deformations, "scale, bend, remesh")
      ->capture_default_str();
  cmd->add_option("--samples", args->samples, "Evaluated source vertices per pair")
      ->capture_default_str();
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--seed", args->seed, "Seed of deformations and sampling")->capture_default_str();
  cmd->add_option("--datasets", args->datasets, "datasets folder (default: the nearest one)");
  cmd->add_flag("!--no-real-pairs", args->real_pairs, "Skip the landmark evaluation");
}

}  // namespace dexpbd::app
