// `dexpbd rawlog export|import`: a demonstration as an MRPT rawlog for MRPT's viewers
// (RawLogViewer) and back, losslessly (docs/rawlog.md).
#include <cstdio>
#include <memory>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/capture/rawlog.hpp"

namespace dexpbd::app {
namespace {

struct RawlogArgs {
  std::string input;
  std::string output;
  std::string report;
};

core::Json demonstration_counts(const capture::Demonstration& d) {
  return {{"name", d.name},
          {"samples", d.num_samples()},
          {"hands", d.hands.size()},
          {"objects", d.objects.size()},
          {"contacts", d.contacts.size()}};
}

int run_export(const RawlogArgs& args) {
  const capture::Demonstration demo = capture::load_demonstration(args.input);
  capture::export_rawlog(demo, args.output);
  // What MRPT's own reader sees in the written file.
  const capture::RawlogSummary summary = capture::summarize_rawlog(args.output);
  std::size_t observations = 0;
  for (const auto& [name, count] : summary.observation_counts) observations += count;
  std::printf("rawlog export: %s -> %s: %zu samples, %zu records, %zu observations\n",
              args.input.c_str(), args.output.c_str(), demo.num_samples(), summary.records.size(),
              observations);
  write_report(args.report, "rawlog export",
               {{"input", args.input},
                {"output", args.output},
                {"demonstration", demonstration_counts(demo)},
                {"records", summary.records.size()},
                {"observations", summary.observation_counts}});
  return kExitOk;
}

int run_import(const RawlogArgs& args) {
  const capture::Demonstration demo = capture::import_rawlog(args.input);
  capture::save_demonstration(demo, args.output);
  std::printf("rawlog import: %s -> %s: %zu samples, %zu hands, %zu objects, %zu contacts\n",
              args.input.c_str(), args.output.c_str(), demo.num_samples(), demo.hands.size(),
              demo.objects.size(), demo.contacts.size());
  write_report(args.report, "rawlog import",
               {{"input", args.input},
                {"output", args.output},
                {"demonstration", demonstration_counts(demo)}});
  return kExitOk;
}

}  // namespace

void register_rawlog(CLI::App& app, CommandBody& slot) {
  CLI::App* rawlog = app.add_subcommand(
      "rawlog", "Convert demonstrations to and from MRPT rawlogs (RawLogViewer), losslessly");
  rawlog->require_subcommand(1);

  auto export_args = std::make_shared<RawlogArgs>();
  CLI::App* to_rawlog =
      add_command(*rawlog, "export", "Write a demonstration (JSON) as an MRPT rawlog (gzip)", slot,
                  [export_args]() { return run_export(*export_args); });
  to_rawlog->add_option("demonstration", export_args->input, "Demonstration file (demo.json)")
      ->required();
  to_rawlog->add_option("-o,--output", export_args->output, "Rawlog to write (.rawlog)")
      ->required();
  to_rawlog->add_option("--report", export_args->report, "Write a JSON report");

  auto import_args = std::make_shared<RawlogArgs>();
  CLI::App* from_rawlog = add_command(
      *rawlog, "import", "Read a rawlog written by `rawlog export` back into a demonstration", slot,
      [import_args]() { return run_import(*import_args); });
  from_rawlog->add_option("rawlog", import_args->input, "Rawlog file (.rawlog)")->required();
  from_rawlog->add_option("-o,--output", import_args->output, "Demonstration to write (demo.json)")
      ->required();
  from_rawlog->add_option("--report", import_args->report, "Write a JSON report");
}

}  // namespace dexpbd::app
