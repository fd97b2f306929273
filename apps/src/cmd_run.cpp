// `dexpbd run`: the whole pipeline in one work folder (docs/run.md). Each stage is an ordinary
// dexpbd command line run in-process (run_command_line), so a stage does exactly what the
// command does by hand; its outputs and report stay in the work folder. A stage is redone only
// when its fingerprint (the command line, the content of its input files, the program) changed
// or --from names it or an earlier stage.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/json_io.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The order of the stages; --from takes one of these names.
const std::vector<std::string> kStageOrder = {"synth",    "import",     "learn", "relax",
                                              "problems", "generalize", "map",   "plan",
                                              "execute",  "report"};

struct RunArgs {
  std::string task;
  std::string output;
  unsigned long long seed = 1;
  std::string demos;  // recorded raw sessions (folders) instead of synthesised ones
  int synth_demos = 6;
  // Relaxation of frames on objects (the object localisation's uncertainty); default: twice the
  // synthesised camera's RMS noise when synthesising, 0 for recorded sessions.
  std::optional<double> object_margin;
  std::optional<double> object_orientation_deg;
  std::string from;
  std::vector<std::string> maps;
  bool map_drop_missing_labels = false;
  std::string scene;
  std::string datasets;
  int train = 4;
  int holdout = 4;
  bool no_generalize = false;
  int generalize_iterations = 2;
  int generalize_population = 2;
  double generalize_time_limit = 900.0;
  int threads = 0;
  std::string report;
};

// What the bundled data supports per task: the planning scene and which part of the learned
// graph `plan` takes (docs/run.md#tasks).
struct TaskPreset {
  std::string scene;   // relative to the datasets folder; empty: no planning scene bundled
  std::string select;  // constraint-name regex for plan/generalize
  int last_arc = -1;
  // With --map: the same hand frames relative to the contact frame on the object, which the
  // mapping transfers (the hand's relation to the old object's com or bowl frame is the old
  // geometry's); empty: `select`.
  std::string mapped_select;
};

std::optional<TaskPreset> preset_for(const std::string& task) {
  if (task == "spoon-lift") {
    return TaskPreset{
        "scenes/spoon_lift_synth.json",
        R"(^contact|^(position|orientation)\(right/wrist, spoon/com\)/box|)"
        R"(^position\(right/index_tip, spoon/bowl\)/box)",
        1,
        R"(^contact|^(position|orientation)\(right/wrist, spoon<>right\.index_distal\)/box|)"
        R"(^position\(right/index_tip, spoon<>right\.index_distal\)/box)"};
  }
  if (task == "bottle-open") {
    return TaskPreset{"scenes/bottle_open_synth.json",
                      R"(^contact|^(position|orientation)\(left/wrist, bottle/com\)/box)", 0, ""};
  }
  if (task == "bottle-fridge") return TaskPreset{};
  return std::nullopt;
}

struct Stage {
  std::string name;
  std::string what;                                   // one line for the table
  std::function<std::vector<std::string>()> command;  // dexpbd arguments, built when run
  std::vector<fs::path> inputs;                       // whose content decides a rerun
  std::vector<fs::path> outputs;                      // removed before, required after
  fs::path report;                                    // the stage's --report file
  std::vector<std::string> needs;                     // stages that must have succeeded
  std::string checkpoint;                             // --resume when this exists
  std::string unavailable;                            // why the stage cannot run here
};

// Content digest of a file, or of every file below a folder (relative path -> sha256).
core::Json digest(const fs::path& p) {
  if (fs::is_regular_file(p)) return capture::sha256_file(p);
  if (fs::is_directory(p)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::recursive_directory_iterator(p))
      if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    core::Json j = core::Json::object();
    for (const fs::path& f : files)
      j[fs::relative(f, p).generic_string()] = capture::sha256_file(f);
    return j;
  }
  return nullptr;  // missing
}

std::string program_digest() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec || !fs::is_regular_file(exe)) return "unknown";
  return capture::sha256_file(exe);
}

// Key figures of a stage's report for the summary table (fields documented per command).
core::Json figures_of(const std::string& stage, const core::Json& r) {
  core::Json f = core::Json::object();
  const auto copy = [&](const char* key, const core::Json& v) {
    if (!v.is_null()) f[key] = v;
  };
  const auto at = [&](std::initializer_list<const char*> path) -> core::Json {
    const core::Json* j = &r;
    for (const char* k : path) {
      if (!j->is_object() || !j->contains(k)) return nullptr;
      j = &(*j)[k];
    }
    return *j;
  };
  if (stage == "synth") {
    copy("demonstrations", r.contains("demos") ? core::Json(r["demos"].size()) : core::Json());
  } else if (stage == "import") {
    copy("demonstrations",
         r.contains("demonstrations") ? core::Json(r["demonstrations"].size()) : core::Json());
  } else if (stage == "learn") {
    copy("segments", at({"segment_count"}));
    copy("constraints", at({"constraints", "total"}));
    copy("demonstrations_kept", r.contains("demonstrations_kept")
                                    ? core::Json(r["demonstrations_kept"].size())
                                    : core::Json());
  } else if (stage == "relax") {
    copy("constraints", at({"constraints_after", "total"}));
    copy("dropped", at({"dropped_count"}));
  } else if (stage == "problems") {
    copy("training", at({"training", "count"}));
    copy("held_out", at({"holdout", "count"}));
  } else if (stage == "generalize") {
    copy("constraints_before", at({"constraints", "before", "total"}));
    copy("constraints_after", at({"constraints", "after", "total"}));
    copy("training_success_before", at({"training", "before", "success_rate"}));
    copy("training_success_after", at({"training", "after", "success_rate"}));
    copy("held_out_success_before", at({"holdout", "before", "success_rate"}));
    copy("held_out_success_after", at({"holdout", "after", "success_rate"}));
    copy("iterations", at({"iterations"}));
    copy("stop_reason", at({"stop_reason"}));
  } else if (stage == "map") {
    copy("constraints_before", at({"constraints_before"}));
    copy("constraints_after", at({"constraints_after"}));
    copy("dropped", at({"dropped_constraints"}));
  } else if (stage == "plan") {
    copy("success", at({"success"}));
    copy("subgoals_reached", at({"subgoals_reached"}));
    copy("planning_time_s", at({"planning_time_s"}));
    copy("check_ok", at({"check", "ok"}));
  } else if (stage == "execute") {
    copy("success", at({"success"}));
    copy("attempts", r.contains("attempts") ? core::Json(r["attempts"].size()) : core::Json());
    if (r.contains("attempts") && !r["attempts"].empty()) {
      const core::Json& last = r["attempts"].back();
      if (last.contains("object_constraints"))
        copy("object_constraints", last["object_constraints"]);
      if (last.contains("object_violated")) copy("object_violated", last["object_violated"]);
    }
  } else if (stage == "report") {
    copy("output", at({"output"}));
  }
  return f;
}

std::string figures_text(const core::Json& f) {
  std::string s;
  for (auto it = f.begin(); it != f.end(); ++it) {
    if (!s.empty()) s += ", ";
    const core::Json& v = it.value();
    std::string text;
    if (v.is_number_float()) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.3g", v.get<double>());
      text = buf;
    } else if (v.is_string()) {
      text = v.get<std::string>();
    } else {
      text = v.dump();
    }
    s += it.key() + " " + text;
  }
  return s;
}

struct StageRecord {
  std::string name;
  std::string status;  // ran, failed, cached, cached-failed, skipped, unavailable, error
  int exit_code = 0;
  double seconds = 0.0;
  std::string note;
  core::Json figures = core::Json::object();
  std::vector<std::string> outputs;
};

core::Json to_json(const StageRecord& s) {
  return {{"name", s.name},       {"status", s.status}, {"exit_code", s.exit_code},
          {"seconds", s.seconds}, {"note", s.note},     {"figures", s.figures},
          {"outputs", s.outputs}};
}

int run_pipeline(const RunArgs& args) {
  const auto preset = preset_for(args.task);
  if (!preset) {
    throw InputError("--task " + args.task,
                     "unknown task (spoon-lift, bottle-open, bottle-fridge)");
  }
  if (!args.from.empty() &&
      std::find(kStageOrder.begin(), kStageOrder.end(), args.from) == kStageOrder.end()) {
    std::string names;
    for (const std::string& n : kStageOrder) names += (names.empty() ? "" : ", ") + n;
    throw InputError("--from " + args.from, "unknown stage (" + names + ")");
  }
  if (args.synth_demos < 1) throw InputError("--synth-demos", "expected at least 1");
  if (args.train < 1) throw InputError("--train", "expected at least 1 training problem");
  if (args.holdout < 0) throw InputError("--holdout", "expected >= 0");
  if (!args.demos.empty() && !fs::is_directory(args.demos)) {
    throw InputError(args.demos, "--demos: no such folder of recorded sessions");
  }
  const fs::path W(args.output);
  fs::create_directories(W);
  const fs::path objects_root = resolve_objects_root(args.datasets);
  const fs::path datasets = objects_root.parent_path();
  fs::path scene = args.scene;
  if (scene.empty() && !preset->scene.empty()) scene = datasets / preset->scene;
  if (!scene.empty() && !fs::is_regular_file(scene))
    throw InputError(scene.string(), "no such scene file");
  const std::string seed = std::to_string(args.seed);
  const std::string ds = datasets.string();

  // ---- stages
  std::vector<Stage> stages;
  const fs::path raw = args.demos.empty() ? W / "raw" : fs::path(args.demos);
  if (args.demos.empty()) {
    stages.push_back({"synth",
                      "synthesise demonstrations (simulated rig: raw device logs)",
                      [=] {
                        return std::vector<std::string>{"synth",
                                                        "--task",
                                                        args.task,
                                                        "--demos",
                                                        std::to_string(args.synth_demos),
                                                        "--seed",
                                                        seed,
                                                        "-o",
                                                        raw.string(),
                                                        "--datasets",
                                                        ds,
                                                        "--report",
                                                        (W / "synth_report.json").string()};
                      },
                      {},
                      {raw},
                      W / "synth_report.json",
                      {},
                      "",
                      ""});
  }
  stages.push_back(
      {"import",
       "import and synchronise the device logs",
       [=] {
         std::vector<std::string> a = {"import"};
         std::vector<std::string> sessions;
         for (const auto& e : fs::directory_iterator(raw))
           if (e.is_directory()) sessions.push_back(e.path().string());
         std::sort(sessions.begin(), sessions.end());
         if (sessions.empty()) throw InputError(raw.string(), "holds no recorded session folders");
         a.insert(a.end(), sessions.begin(), sessions.end());
         for (const std::string& s :
              {std::string("-o"), (W / "demos").string(), std::string("--datasets"), ds,
               std::string("--report"), (W / "import_report.json").string()})
           a.push_back(s);
         return a;
       },
       {raw},
       {W / "demos"},
       W / "import_report.json",
       args.demos.empty() ? std::vector<std::string>{"synth"} : std::vector<std::string>{},
       "",
       ""});
  stages.push_back({"learn",
                    "segment and learn the strategy graph",
                    [=] {
                      return std::vector<std::string>{
                          "learn",      (W / "demos").string(),
                          "-o",         (W / "strategy.json").string(),
                          "--datasets", ds,
                          "--report",   (W / "learn_report.json").string()};
                    },
                    {W / "demos"},
                    {W / "strategy.json"},
                    W / "learn_report.json",
                    {"import"},
                    "",
                    ""});
  const auto number = [](double x) {  // round-trip exact
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", x);
    return std::string(text);
  };
  const capture::synth::SensorOptions camera;  // the synthesised rig's (docs/relaxation.md)
  const double object_margin =
      args.object_margin.value_or(args.demos.empty() ? 2.0 * camera.vision_position_noise_m : 0.0);
  const double object_orientation_deg = args.object_orientation_deg.value_or(
      args.demos.empty() ? 2.0 * camera.vision_angle_noise_rad * 180.0 / std::numbers::pi : 0.0);
  stages.push_back({"relax",
                    "relax for the robot (human-to-robot correspondence)",
                    [=] {
                      return std::vector<std::string>{"relax",
                                                      (W / "strategy.json").string(),
                                                      "-o",
                                                      (W / "relaxed.json").string(),
                                                      "--object-margin",
                                                      number(object_margin),
                                                      "--object-orientation-margin",
                                                      number(object_orientation_deg),
                                                      "--seed",
                                                      seed,
                                                      "--datasets",
                                                      ds,
                                                      "--report",
                                                      (W / "relax_report.json").string()};
                    },
                    {W / "strategy.json"},
                    {W / "relaxed.json"},
                    W / "relax_report.json",
                    {"learn"},
                    "",
                    ""});
  const std::string no_scene =
      "no planning scene or placement ranges are bundled for " + args.task + " (docs/run.md)";
  const bool plannable = !scene.empty();
  stages.push_back({"problems",
                    "training and held-out test problems",
                    [=] {
                      std::vector<std::string> a = {"problems",
                                                    "--task",
                                                    args.task,
                                                    "--scene",
                                                    scene.string(),
                                                    "--count",
                                                    std::to_string(args.train),
                                                    "--seed",
                                                    seed,
                                                    "-o",
                                                    (W / "train.json").string(),
                                                    "--datasets",
                                                    ds,
                                                    "--report",
                                                    (W / "problems_report.json").string()};
                      if (args.holdout > 0) {
                        for (const std::string& s :
                             {std::string("--holdout"), std::to_string(args.holdout),
                              std::string("--holdout-output"), (W / "held.json").string()})
                          a.push_back(s);
                      }
                      return a;
                    },
                    {scene},
                    {W / "train.json", W / "held.json"},
                    W / "problems_report.json",
                    {},
                    "",
                    plannable ? "" : no_scene});
  // The graph planned and validated: the relaxed graph (mapped with --map; constraint ids are
  // kept by both), planned with the generalised constraint set (--active) or the task's
  // selection (its mapped variant with --map); validation checks every constraint of that graph,
  // object ones included (but those describing a substituted object's old geometry).
  const bool generalise = !args.no_generalize;
  const std::string select =
      !args.maps.empty() && !preset->mapped_select.empty() ? preset->mapped_select : preset->select;
  const fs::path general = W / "general.json";
  const fs::path active = W / "general_active.json";
  const fs::path relaxed = W / "relaxed.json";
  stages.push_back(
      {"generalize",
       "evolutionary search for the maximal constraint subset",
       [=] {
         std::vector<std::string> a = {
             "generalize", relaxed.string(), "--tests",         (W / "train.json").string(),
             "-o",         general.string(), "--active-output", active.string(),
             "--select",   select,           "--last-arc",      std::to_string(preset->last_arc)};
         const std::vector<std::string> rest = {
             "--population",     std::to_string(args.generalize_population),
             "--max-iterations", std::to_string(args.generalize_iterations),
             "--time-limit",     std::to_string(args.generalize_time_limit),
             "--threads",        std::to_string(args.threads),
             "--seed",           seed,
             "--checkpoint",     (W / "generalize_checkpoint.json").string(),
             "--datasets",       ds,
             "--report",         (W / "generalize_report.json").string()};
         a.insert(a.end(), rest.begin(), rest.end());
         if (args.holdout > 0) {
           a.push_back("--holdout");
           a.push_back((W / "held.json").string());
         }
         return a;
       },
       {relaxed, W / "train.json", W / "held.json"},
       {general, active},
       W / "generalize_report.json",
       {"relax", "problems"},
       (W / "generalize_checkpoint.json").string(),
       !plannable ? no_scene : (generalise ? "" : "--no-generalize")});
  fs::path graph_for_plan = relaxed;
  fs::path plan_scene = scene;
  if (!args.maps.empty()) {
    graph_for_plan = W / "mapped.json";
    plan_scene = W / "scene_mapped.json";
  }
  for (const std::string& m : args.maps) {
    const auto eq = m.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
      throw InputError("--map " + m, "expected OLD=NEW object ids (e.g. 031_spoon=033_spatula)");
  }
  stages.push_back({"map",
                    "map the strategy to another object (surface correspondence)",
                    [=] {
                      // `dexpbd map --scene` also writes the planning scene: the new objects with
                      // their com frames where the old ones' were, settled on the table in Bullet.
                      std::vector<std::string> a = {"map", relaxed.string()};
                      for (const std::string& m : args.maps) {
                        a.push_back("--object");
                        a.push_back(m);
                      }
                      const std::vector<std::string> rest = {"-o",
                                                             graph_for_plan.string(),
                                                             "--seed",
                                                             seed,
                                                             "--datasets",
                                                             ds,
                                                             "--report",
                                                             (W / "map_report.json").string(),
                                                             "--scene",
                                                             scene.string(),
                                                             "--scene-output",
                                                             plan_scene.string()};
                      a.insert(a.end(), rest.begin(), rest.end());
                      if (args.map_drop_missing_labels) a.push_back("--drop-missing-labels");
                      return a;
                    },
                    {relaxed, scene},
                    {graph_for_plan, plan_scene},
                    W / "map_report.json",
                    {"relax"},
                    "",
                    args.maps.empty() ? "no --map given" : (plannable ? "" : no_scene)});
  std::vector<std::string> plan_needs = {args.maps.empty() ? "relax" : "map"};
  if (generalise) plan_needs.push_back("generalize");
  std::vector<fs::path> plan_inputs = {graph_for_plan, plan_scene};
  if (generalise) plan_inputs.push_back(active);
  stages.push_back(
      {"plan",
       "plan the strategy on the robot (CBiRRT, arc after arc)",
       [=] {
         std::vector<std::string> a = {
             "plan",       graph_for_plan.string(),          "--scene",    plan_scene.string(),
             "--last-arc", std::to_string(preset->last_arc), "--seed",     seed,
             "-o",         (W / "plan.json").string(),       "--datasets", ds,
             "--report",   (W / "plan_report.json").string()};
         fs::path active_for_plan = active;
         if (generalise && !args.maps.empty()) {
           // Constraints the mapping dropped (labels the new object lacks) leave the set.
           std::set<int> ids;
           const core::Json g = core::read_json_file(graph_for_plan);
           for (const char* part : {"nodes", "arcs"})
             for (const core::Json& e : g.at(part))
               for (const core::Json& c : e.at("constraints")) ids.insert(c.at("id").get<int>());
           core::Json kept = core::Json::array();
           // (A named copy: a range-for over a temporary's member would dangle.)
           const core::Json generalised = core::read_json_file(active);
           for (const core::Json& id : generalised.at("active"))
             if (ids.count(id.get<int>())) kept.push_back(id);
           active_for_plan = W / "mapped_active.json";
           core::write_json_file_atomic({{"active", kept}}, active_for_plan);
         }
         a.push_back(generalise ? "--active" : "--select");
         a.push_back(generalise ? active_for_plan.string() : select);
         return a;
       },
       plan_inputs,
       {W / "plan.json"},
       W / "plan_report.json",
       plan_needs,
       "",
       plannable ? "" : no_scene});
  stages.push_back({"execute",
                    "execute in Bullet and validate the object constraints",
                    [=] {
                      return std::vector<std::string>{"execute",
                                                      (W / "plan.json").string(),
                                                      "--graph",
                                                      graph_for_plan.string(),
                                                      "--scene",
                                                      plan_scene.string(),
                                                      "--max-attempts",
                                                      "3",
                                                      "--record-every",
                                                      "10",
                                                      "-o",
                                                      (W / "run").string(),
                                                      "--datasets",
                                                      ds,
                                                      "--report",
                                                      (W / "execute_report.json").string()};
                    },
                    {W / "plan.json", graph_for_plan, plan_scene},
                    {W / "run"},
                    W / "execute_report.json",
                    {"plan"},
                    "",
                    plannable ? "" : no_scene});

  // ---- state of earlier runs
  const fs::path state_path = W / "run_state.json";
  core::Json state = {
      {"format", "dexpbd.run_state"}, {"version", 1}, {"stages", core::Json::object()}};
  if (fs::exists(state_path)) {
    const core::Json old = core::read_json_file(state_path);
    if (old.value("format", "") != "dexpbd.run_state") {
      throw InputError(state_path.string(), "not a dexpbd run state (format dexpbd.run_state)");
    }
    state = old;
  }
  const std::string program = program_digest();
  const auto rank = [](const std::string& n) {
    return std::find(kStageOrder.begin(), kStageOrder.end(), n) - kStageOrder.begin();
  };

  std::map<std::string, StageRecord> done;
  std::vector<StageRecord> records;
  const auto t_run = Clock::now();
  int exit_code = kExitOk;
  bool stopped = false;
  const bool tty = isatty(fileno(stderr)) != 0;
  const std::size_t n_stages = stages.size() + 1;  // + the report
  std::size_t index = 0;
  for (const Stage& st : stages) {
    ++index;
    StageRecord rec;
    rec.name = st.name;
    for (const fs::path& o : st.outputs) rec.outputs.push_back(o.string());
    const auto finish = [&] {
      done[rec.name] = rec;
      records.push_back(rec);
    };
    if (stopped) {
      rec.status = "skipped";
      rec.note = "the run stopped on bad input";
      finish();
      continue;
    }
    if (!st.unavailable.empty()) {
      rec.status = "unavailable";
      rec.note = st.unavailable;
      finish();
      continue;
    }
    std::string missing;
    for (const std::string& n : st.needs) {
      const auto it = done.find(n);
      if (it == done.end() || (it->second.status != "ran" && it->second.status != "cached"))
        missing += (missing.empty() ? "" : ", ") + n;
    }
    if (!missing.empty()) {
      rec.status = "skipped";
      rec.note = "needs " + missing;
      finish();
      continue;
    }
    const std::vector<std::string> command = st.command();
    core::Json inputs = core::Json::object();
    for (const fs::path& p : st.inputs) inputs[p.string()] = digest(p);
    const core::Json fingerprint = {{"command", command}, {"inputs", inputs}, {"program", program}};
    const core::Json& prev =
        state["stages"].contains(st.name) ? state["stages"][st.name] : core::Json(nullptr);
    bool outputs_exist = true;
    for (const fs::path& o : st.outputs) {
      // held.json only exists with --holdout
      if (o.filename() == "held.json" && args.holdout == 0) continue;
      outputs_exist = outputs_exist && fs::exists(o);
    }
    const bool forced = !args.from.empty() && rank(st.name) >= rank(args.from);
    if (!forced && prev.is_object() && prev.value("finished", false) &&
        prev["fingerprint"] == fingerprint && outputs_exist) {
      rec.exit_code = prev.value("exit_code", 0);
      rec.status = rec.exit_code == kExitOk ? "cached" : "cached-failed";
      rec.seconds = prev.value("seconds", 0.0);
      rec.note = "inputs unchanged";
      if (fs::exists(st.report)) rec.figures = figures_of(st.name, core::read_json_file(st.report));
      if (rec.exit_code != kExitOk) exit_code = kExitFailure;
      std::fprintf(stderr, "[%zu/%zu] %s: inputs unchanged, kept (%s)\n", index, n_stages,
                   st.name.c_str(), figures_text(rec.figures).c_str());
      finish();
      continue;
    }
    // A search interrupted with the same fingerprint resumes from its checkpoint.
    std::vector<std::string> argv = {"dexpbd"};
    argv.insert(argv.end(), command.begin(), command.end());
    const bool resume = !st.checkpoint.empty() && fs::exists(st.checkpoint) && prev.is_object() &&
                        !prev.value("finished", false) && prev["fingerprint"] == fingerprint &&
                        !forced;
    if (resume) {
      argv.push_back("--resume");
    } else {
      if (!st.checkpoint.empty()) fs::remove(st.checkpoint);
      for (const fs::path& o : st.outputs) fs::remove_all(o);
    }
    fs::remove(st.report);  // figures come from this run's report only
    state["stages"][st.name] = {{"fingerprint", fingerprint}, {"finished", false}};
    core::write_json_file_atomic(state, state_path);
    std::fprintf(stderr, "[%zu/%zu] %s: %s%s\n", index, n_stages, st.name.c_str(), st.what.c_str(),
                 resume ? " (resuming from its checkpoint)" : "");
    std::string line;
    for (std::size_t i = 1; i < argv.size(); ++i) {
      const bool quote = argv[i].find_first_of(" ()|^\\*?<>") != std::string::npos;
      line += (i > 1 ? " " : "") + (quote ? "'" + argv[i] + "'" : argv[i]);
    }
    std::fprintf(stderr, "  dexpbd %s\n", line.c_str());
    std::fflush(stdout);
    const auto t0 = Clock::now();
    rec.exit_code = run_command_line(argv);
    std::fflush(stdout);
    rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    if (fs::exists(st.report)) {
      try {
        rec.figures = figures_of(st.name, core::read_json_file(st.report));
      } catch (const std::exception& e) {
        rec.note = std::string("report unreadable: ") + e.what();
      }
    }
    if (rec.exit_code == kExitOk) {
      rec.status = "ran";
    } else if (rec.exit_code == kExitFailure) {
      rec.status = "failed";
      exit_code = kExitFailure;
    } else {
      rec.status = "error";
      rec.note = "bad input (see the message above); the run stops";
      exit_code = kExitBadInput;
      stopped = true;
    }
    if (rec.exit_code != kExitBadInput) {
      state["stages"][st.name] = {{"fingerprint", fingerprint},
                                  {"finished", true},
                                  {"exit_code", rec.exit_code},
                                  {"seconds", rec.seconds}};
    } else {
      state["stages"].erase(st.name);
    }
    core::write_json_file_atomic(state, state_path);
    if (tty) {
      std::fprintf(stderr, "[%zu/%zu] %s: %s in %.1f s%s%s\n", index, n_stages, st.name.c_str(),
                   rec.status.c_str(), rec.seconds, rec.figures.empty() ? "" : " — ",
                   figures_text(rec.figures).c_str());
    }
    finish();
  }

  // ---- summary, then the HTML report of everything in the folder (always redone: cheap)
  const double total = std::chrono::duration<double>(Clock::now() - t_run).count();
  const auto summary_json = [&](const std::vector<StageRecord>& rs, double seconds) {
    core::Json stages_json = core::Json::array();
    for (const StageRecord& r : rs) stages_json.push_back(to_json(r));
    return core::Json{{"format", "dexpbd.run_summary"},
                      {"version", 1},
                      {"task", args.task},
                      {"seed", args.seed},
                      {"work", W.string()},
                      {"scene", plan_scene.string()},
                      {"graph", graph_for_plan.string()},
                      {"demos", raw.string()},
                      {"map", args.maps},
                      {"stages", stages_json},
                      {"seconds", seconds}};
  };
  core::write_json_file_atomic(summary_json(records, total), W / "run_summary.json");
  {
    ++index;
    StageRecord rec;
    rec.name = "report";
    rec.outputs = {(W / "report.html").string()};
    if (stopped) {
      rec.status = "skipped";
      rec.note = "the run stopped on bad input";
    } else {
      std::fprintf(stderr, "[%zu/%zu] report: the HTML report of the work folder\n", index,
                   n_stages);
      const auto t0 = Clock::now();
      rec.exit_code =
          run_command_line({"dexpbd", "report", W.string(), "-o", (W / "report.html").string(),
                            "--datasets", ds, "--report", (W / "report_report.json").string()});
      rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      rec.status = rec.exit_code == kExitOk ? "ran" : "failed";
      if (rec.exit_code != kExitOk) exit_code = std::max(exit_code, kExitFailure);
      if (fs::exists(W / "report_report.json"))
        rec.figures = figures_of("report", core::read_json_file(W / "report_report.json"));
    }
    records.push_back(rec);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t_run).count();
  const core::Json summary = summary_json(records, seconds);
  core::write_json_file_atomic(summary, W / "run_summary.json");

  std::printf("\n%-11s %-13s %8s  %s\n", "stage", "status", "time", "key figures");
  for (const StageRecord& r : records) {
    char t[32];
    if (r.status == "ran" || r.status == "failed" || r.status == "cached" ||
        r.status == "cached-failed") {
      std::snprintf(t, sizeof t, "%.1f s", r.seconds);
    } else {
      std::snprintf(t, sizeof t, "-");
    }
    std::string text = figures_text(r.figures);
    if (!r.note.empty() && r.status != "ran") text += (text.empty() ? "" : "; ") + r.note;
    std::printf("%-11s %-13s %8s  %s\n", r.name.c_str(), r.status.c_str(), t, text.c_str());
  }
  std::printf("%s: %s in %.1f s (summary: %s)\n", args.task.c_str(),
              exit_code == kExitOk ? "every stage succeeded" : "some stages failed", seconds,
              (W / "run_summary.json").string().c_str());
  core::Json report = summary;
  report["status"] = exit_code == kExitOk ? "ok" : (exit_code == kExitFailure ? "failed" : "error");
  write_report(args.report, "run", report);
  return exit_code;
}

}  // namespace

void register_run(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = add_command(
      app, "run",
      "The whole pipeline in one work folder: synthesise (or --demos) -> import -> learn -> "
      "relax -> test problems -> generalise -> (--map) map -> plan -> execute in Bullet -> "
      "report. Stages whose inputs did not change are kept; --from reruns from a stage",
      slot, [args]() { return run_pipeline(*args); });
  cmd->add_option("--task", args->task, "spoon-lift, bottle-open or bottle-fridge")->required();
  cmd->add_option("-o,--output", args->output, "Work folder (every stage's output and report)")
      ->required();
  cmd->add_option("--seed", args->seed, "Seed of every random stage")->capture_default_str();
  cmd->add_option("--demos", args->demos,
                  "Folder of recorded sessions (one subfolder each) instead of synthesised ones");
  cmd->add_option("--synth-demos", args->synth_demos, "Synthesised demonstrations")
      ->capture_default_str();
  cmd->add_option("--object-margin", args->object_margin,
                  "Relaxation of frames on objects: the object localisation's uncertainty [m] "
                  "(default: twice the synthesised camera's RMS noise, 0 with --demos)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--object-orientation-margin", args->object_orientation_deg,
                  "The same for orientations [deg] (default: twice the synthesised camera's, 0 "
                  "with --demos)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--from", args->from,
                  "Rerun from this stage: synth, import, learn, relax, problems, generalize, map, "
                  "plan, execute");
  cmd->add_option("--map", args->maps,
                  "OLD=NEW object ids: plan and execute with NEW (e.g. "
                  "031_spoon=033_spatula)");
  cmd->add_flag("--map-drop-missing-labels", args->map_drop_missing_labels,
                "map: drop constraints on frame labels the new object lacks (default: an error)");
  cmd->add_option("--scene", args->scene, "Planning scene (default: the task's bundled one)");
  cmd->add_option("--datasets", args->datasets, "datasets folder (default: the nearest one)");
  cmd->add_option("--train", args->train, "Training problems")->capture_default_str();
  cmd->add_option("--holdout", args->holdout, "Held-out problems")->capture_default_str();
  cmd->add_flag("--no-generalize", args->no_generalize,
                "Plan the relaxed graph's selected constraints instead of a generalised graph");
  cmd->add_option("--generalize-iterations", args->generalize_iterations,
                  "Iteration limit of the search")
      ->capture_default_str();
  cmd->add_option("--generalize-population", args->generalize_population, "States per iteration")
      ->capture_default_str();
  cmd->add_option("--generalize-time-limit", args->generalize_time_limit,
                  "Wall-clock limit of the search [s]")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads (0: all cores)")->capture_default_str();
  cmd->add_option("--report", args->report, "Write a JSON report (the run summary)");
}

}  // namespace dexpbd::app
