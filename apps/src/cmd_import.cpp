// `dexpbd import`: recording sessions (session.json, docs/session.md) or DexMV recordings ->
// synchronised demonstrations (docs/demonstration.md), one JSON file per input.
#include <cstdio>
#include <map>
#include <memory>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/progress.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/capture/dexmv.hpp"
#include "dexpbd/capture/import.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

struct ImportArgs {
  std::vector<std::string> inputs;
  std::string output;
  std::string report;
  std::string datasets;
  bool strict = false;
  bool lenient = false;
  double rate_hz = 0.0;
  double max_gap_s = 0.0;
  double contact_threshold = -1.0;
  int max_issues = 20;
  bool no_contacts = false;
};

enum class InputKind { kSession, kDexmv };

// A session file, a folder holding session.json, or a DexMV recording folder
// (hand_pose/ + object_pose/).
std::pair<InputKind, fs::path> classify(const fs::path& input) {
  if (fs::is_regular_file(input)) return {InputKind::kSession, input};
  if (fs::is_directory(input)) {
    if (fs::is_regular_file(input / "session.json")) {
      return {InputKind::kSession, input / "session.json"};
    }
    if (fs::is_directory(input / "hand_pose") && fs::is_directory(input / "object_pose")) {
      return {InputKind::kDexmv, input};
    }
    throw InputError(input.string(),
                     "a folder without session.json and not a DexMV recording (hand_pose/ and "
                     "object_pose/): expected a session file or a recording folder");
  }
  throw InputError(input.string(), "no such file or folder");
}

int run_import(const ImportArgs& args) {
  if (args.strict && args.lenient) {
    throw InputError("--strict/--lenient", "give at most one of them");
  }
  capture::ImportOptions options;
  options.parse.strict = !args.lenient;
  options.parse.max_issues = args.max_issues;
  if (args.rate_hz > 0.0) options.rate_hz = args.rate_hz;
  if (args.max_gap_s > 0.0) options.max_gap_s = args.max_gap_s;
  if (args.contact_threshold >= 0.0) options.contact_threshold = args.contact_threshold;
  options.contacts = !args.no_contacts;

  std::vector<std::pair<InputKind, fs::path>> inputs;
  for (const std::string& in : args.inputs) inputs.push_back(classify(in));
  const fs::path out_dir = args.output;
  fs::create_directories(out_dir);

  core::Json per_input = core::Json::array();
  std::map<std::string, std::string> written;  // demo name -> input
  Progress progress("import", static_cast<long>(inputs.size()), "recordings");
  long done = 0;
  for (const auto& [kind, path] : inputs) {
    const fs::path objects_root = resolve_objects_root(args.datasets, path);
    options.objects_root = objects_root;
    capture::Demonstration demo;
    if (kind == InputKind::kSession) {
      demo = capture::import_session_file(path, options);
    } else {
      capture::DexmvImportOptions dexmv;
      dexmv.objects_root = objects_root;
      if (options.contact_threshold) dexmv.contact_threshold = *options.contact_threshold;
      demo = capture::import_dexmv(path, dexmv);
    }
    if (const auto it = written.find(demo.name); it != written.end()) {
      throw InputError(path.string(), "demonstration name '" + demo.name +
                                          "' is also the name of " + it->second +
                                          "; outputs would overwrite each other");
    }
    written[demo.name] = path.string();
    const fs::path out = out_dir / (demo.name + ".json");
    capture::save_demonstration(demo, out);

    std::printf("%s: %zu samples (%.2f s at %g Hz), %zu hands, %zu objects, %zu contacts -> %s\n",
                demo.name.c_str(), demo.num_samples(), demo.num_samples() > 0 ? demo.t.back() : 0.0,
                demo.rate_hz, demo.hands.size(), demo.objects.size(), demo.contacts.size(),
                out.string().c_str());
    if (demo.import_report.contains("devices")) {
      for (const core::Json& d : demo.import_report["devices"]) {
        const int rejected = d.value("rejected", 0), repaired = d.value("repaired", 0),
                  gaps = d.value("gaps", 0);
        if (rejected + repaired + gaps == 0) continue;
        std::printf("  %s (%s): %d rejected, %d repaired, %d gaps\n",
                    d.value("device", std::string()).c_str(),
                    d.value("file", std::string()).c_str(), rejected, repaired, gaps);
      }
    }
    per_input.push_back({{"input", path.string()},
                         {"kind", kind == InputKind::kSession ? "session" : "dexmv"},
                         {"output", out.string()},
                         {"name", demo.name},
                         {"task", demo.task},
                         {"samples", demo.num_samples()},
                         {"hands", demo.hands.size()},
                         {"objects", demo.objects.size()},
                         {"contacts", demo.contacts.size()},
                         {"import_report", demo.import_report}});
    progress.update(++done, demo.name);
  }
  progress.finish();
  write_report(args.report, "import",
               {{"mode", options.parse.strict ? "strict" : "lenient"},
                {"output", out_dir.string()},
                {"demonstrations", per_input}});
  return kExitOk;
}

}  // namespace

void register_import(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* cmd = add_command(
      app, "import",
      "Import recording sessions (device logs, docs/session.md) or DexMV recordings into "
      "synchronised demonstrations: resampling onto one timeline, hand frames, contacts",
      slot, [args]() { return run_import(*args); });
  cmd->add_option("inputs", args->inputs,
                  "Session files, folders holding session.json, or DexMV recording folders")
      ->required();
  cmd->add_option("-o,--output", args->output, "Output folder (one <name>.json per input)")
      ->required();
  cmd->add_option("--report", args->report,
                  "Write a JSON report (per device: read, rejected, "
                  "repaired, gaps; the timeline; contacts)");
  cmd->add_flag("--strict", args->strict,
                "Stop at the first bad record or over-long gap, naming file and line (default)");
  cmd->add_flag("--lenient", args->lenient,
                "Reject bad records and mark gaps missing, counting them in the report");
  cmd->add_option("--max-issues", args->max_issues, "Messages kept per file in lenient mode")
      ->capture_default_str();
  cmd->add_option("--rate", args->rate_hz, "Timeline rate [Hz] (default: the session's, 25)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-gap", args->max_gap_s,
                  "Longest interval between samples that is interpolated [s] (default: the "
                  "session's, 0.2)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--contact-threshold", args->contact_threshold,
                  "Contact distance [m] (default: the session's, 0.005)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-contacts", args->no_contacts, "Skip contact computation");
  cmd->add_option("--datasets", args->datasets,
                  "Datasets or object library folder (default: the nearest datasets/objects "
                  "above each input, the working directory or the executable)");
}

}  // namespace dexpbd::app
