// `dexpbd synth`: the simulated sensory environment. A scripted teacher performs a task and
// simulated devices record it: raw device logs, a session file and the ground truth per
// demonstration (docs/synth.md).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/progress.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

struct SynthArgs {
  std::string task;
  int demos = 6;
  std::uint64_t seed = 1;
  std::string output;
  std::string datasets;
  std::string report;
  double rate_hz = 25.0;
};

fs::path objects_root(const std::string& datasets) { return resolve_objects_root(datasets); }

int run_synth(const SynthArgs& args) {
  capture::synth::SynthOptions options;
  options.task = args.task;
  options.demos = args.demos;
  options.seed = args.seed;
  options.rate_hz = args.rate_hz;
  // Argument errors first (before touching the file system).
  const auto& names = capture::synth::task_names();
  if (std::find(names.begin(), names.end(), args.task) == names.end()) {
    std::string known;
    for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
    throw InputError("--task " + args.task, "unknown task (known: " + known + ")");
  }
  if (args.demos < 1) {
    throw InputError("--demos " + std::to_string(args.demos), "expected at least 1");
  }
  if (!(args.rate_hz > 0.0)) {
    throw InputError("--rate " + std::to_string(args.rate_hz), "expected a positive rate");
  }
  options.objects_root = objects_root(args.datasets);
  const fs::path out_dir(args.output);

  Progress progress("synth " + args.task, args.demos, "demos");
  core::Json listed = core::Json::array();
  const auto on_demo = [&](const capture::synth::SynthDemo& demo, int done) {
    if (progress.enabled()) std::fprintf(stderr, "\r\033[K");
    std::printf("%s: %.2f s, %zu files in %s\n", demo.name.c_str(), demo.duration_s,
                demo.files.size(), demo.directory.string().c_str());
    std::fflush(stdout);
    core::Json files = core::Json::array();
    for (const fs::path& f : demo.files) files.push_back(f.string());
    listed.push_back({{"name", demo.name},
                      {"directory", demo.directory.string()},
                      {"session", demo.session.string()},
                      {"ground_truth", demo.ground_truth.string()},
                      {"truth_demo", demo.truth_demo.string()},
                      {"duration_s", demo.duration_s},
                      {"files", files}});
    progress.update(done, demo.name);
  };
  capture::synth::synthesize(options, out_dir, on_demo);
  progress.finish();
  write_report(args.report, "synth",
               {{"status", "ok"},
                {"task", args.task},
                {"demos", listed},
                {"seed", args.seed},
                {"rate_hz", args.rate_hz},
                {"output", out_dir.string()},
                {"objects_root", options.objects_root.string()}});
  return kExitOk;
}

}  // namespace

void register_synth(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = add_command(app, "synth",
                              "Simulate demonstrations: a scripted teacher performs a task, "
                              "simulated glove, tracker, tactile and vision devices record it "
                              "(raw logs, session.json, ground truth)",
                              slot, [args]() { return run_synth(*args); });
  cmd->add_option("--task", args->task, "Task: spoon-lift, bottle-open or bottle-fridge")
      ->required();
  cmd->add_option("--demos", args->demos, "Number of demonstrations")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed (demo i uses its own generator from (seed, i))")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output, "Output folder (one subfolder per demonstration)")
      ->required();
  cmd->add_option("--rate", args->rate_hz, "Ground-truth / import timeline rate [Hz]")
      ->capture_default_str();
  cmd->add_option("--datasets", args->datasets,
                  "datasets folder or its objects folder (default: the nearest "
                  "datasets/objects above the working directory or the executable)");
  cmd->add_option("--report", args->report, "Write a JSON report");
}

}  // namespace dexpbd::app
