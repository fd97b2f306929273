// `dexpbd show`: a strategy graph's summary, its constraints, or Graphviz DOT (and SVG).
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

struct ShowArgs {
  std::string graph;
  std::string dot;
  std::string report;
  std::string list;  ///< "node:N" / "arc:N"
};

std::string type_line(const core::Json& by_type) {
  std::string out;
  for (const auto& [type, n] : by_type.items()) {
    out += (out.empty() ? "" : ", ") + std::to_string(n.get<int>()) + " " + type;
  }
  return out.empty() ? "none" : out;
}

bool dot_available() { return std::system("command -v dot >/dev/null 2>&1") == 0; }

void list_constraints(const std::vector<constraints::TaskConstraint>& list) {
  for (const constraints::TaskConstraint& c : list) {
    std::printf("  [%d] %s", c.id, c.name().c_str());
    if (c.relaxed_by > 0.0) std::printf("  (relaxed by %.4g)", c.relaxed_by);
    std::printf("\n");
  }
}

int run_show(const ShowArgs& args) {
  const constraints::StrategyGraph g = constraints::load_strategy_graph(args.graph);
  const core::Json counts = constraints::constraint_counts(g);
  if (!args.list.empty()) {
    const auto colon = args.list.find(':');
    const std::string kind = args.list.substr(0, colon);
    int index = -1;
    try {
      index = colon == std::string::npos ? -1 : std::stoi(args.list.substr(colon + 1));
    } catch (const std::exception&) {
    }
    if (kind == "node" && index >= 0 && index < static_cast<int>(g.nodes.size())) {
      std::printf("node %d (%s):\n", index, g.nodes[static_cast<std::size_t>(index)].name.c_str());
      list_constraints(g.nodes[static_cast<std::size_t>(index)].constraints);
    } else if (kind == "arc" && index >= 0 && index < static_cast<int>(g.arcs.size())) {
      const auto& a = g.arcs[static_cast<std::size_t>(index)];
      std::printf("arc %d (%d -> %d):\n", index, a.from, a.to);
      list_constraints(a.constraints);
    } else {
      throw InputError("--list " + args.list,
                       "expected node:N (0.." + std::to_string(g.nodes.size() - 1) +
                           ") or arc:N (0.." + std::to_string(g.arcs.size() - 1) + ")");
    }
    return kExitOk;
  }
  std::printf("%s: task %s, %s", args.graph.c_str(), g.task.c_str(), g.embodiment.kind.c_str());
  if (g.embodiment.kind == "robot") std::printf(" (%s)", g.embodiment.robot.c_str());
  std::printf(", %zu nodes, %zu arcs, %zu constraints, learned from %zu demonstrations\n",
              g.nodes.size(), g.arcs.size(), g.num_constraints(), g.demonstrations.size());
  std::printf("  by type: %s\n", type_line(counts["by_type"]).c_str());
  std::printf("  by region: %s\n", type_line(counts["by_region"]).c_str());
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    const auto& n = g.nodes[i];
    std::printf("  node %zu %-14s reached after [%.2f, %.2f] s: %s\n", i, n.name.c_str(),
                n.reached_after.min_s, n.reached_after.max_s,
                type_line(counts["nodes"][i]["by_type"]).c_str());
  }
  for (std::size_t i = 0; i < g.arcs.size(); ++i) {
    const auto& a = g.arcs[i];
    std::string held;
    for (const std::string& c : a.held_contacts) held += (held.empty() ? "" : ", ") + c;
    std::printf("  arc  %zu %d -> %d duration [%.2f, %.2f] s: %s; held contacts: %s\n", i, a.from,
                a.to, a.duration.min_s, a.duration.max_s,
                type_line(counts["arcs"][i]["by_type"]).c_str(),
                held.empty() ? "none" : held.c_str());
  }
  core::Json report = {{"graph", args.graph}, {"task", g.task}, {"constraints", counts}};
  if (!args.dot.empty()) {
    const std::string dot = constraints::to_dot(g);
    if (args.dot == "-") {
      std::fputs(dot.c_str(), stdout);
    } else {
      core::write_text_file_atomic(dot, args.dot);
      std::printf("wrote %s\n", args.dot.c_str());
      report["dot"] = args.dot;
      if (dot_available()) {
        const fs::path svg = fs::path(args.dot).replace_extension(".svg");
        const std::string cmd = "dot -Tsvg -o '" + svg.string() + "' '" + args.dot + "'";
        if (std::system(cmd.c_str()) != 0) {
          throw std::runtime_error("graphviz failed: " + cmd);
        }
        std::printf("wrote %s (graphviz)\n", svg.string().c_str());
        report["svg"] = svg.string();
      } else {
        std::printf("graphviz 'dot' not found: no SVG rendered\n");
      }
    }
  }
  write_report(args.report, "show", report);
  return kExitOk;
}

}  // namespace

void register_show(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<ShowArgs>();
  CLI::App* cmd = add_command(app, "show",
                              "Summarise a strategy graph (counts per node/arc and type), list "
                              "a node's or arc's constraints, or write Graphviz DOT",
                              slot, [args]() { return run_show(*args); });
  cmd->add_option("graph", args->graph, "Strategy graph file")->required();
  cmd->add_option("--dot", args->dot,
                  "Write Graphviz DOT to this file ('-': stdout); also renders <file>.svg when "
                  "graphviz is installed");
  cmd->add_option("--list", args->list, "List the constraints of node:N or arc:N");
  cmd->add_option("--report", args->report, "Write a JSON report");
}

}  // namespace dexpbd::app
