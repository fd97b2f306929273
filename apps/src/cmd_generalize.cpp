// `dexpbd problems` (test problems: the task's objects at random poses in its ranges, optional
// obstacles) and `dexpbd generalize` (the evolutionary search for the maximal constraint subset
// that solves the training problems, seed 003 section 7; docs/generalization.md).
#include <ompl/util/Console.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/progress.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/generalize/mpi_runner.hpp"
#include "dexpbd/generalize/planning_evaluator.hpp"
#include "dexpbd/generalize/problems.hpp"
#include "dexpbd/generalize/search.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------- problems

struct ProblemsArgs {
  std::string task = "spoon-lift";
  std::string datasets;
  std::string scene;
  std::string object;
  std::vector<std::string> carry;
  std::string output;
  std::string holdout_output;
  std::string report;
  int count = 10;
  int holdout_count = 0;
  bool obstacles = false;
  int max_obstacles = 2;
  std::uint64_t seed = 1;
};

// The bundled scene of a task: its objects where the synthesised demonstrations put them.
fs::path default_scene(const std::string& task, const std::string& datasets_option) {
  const fs::path datasets = resolve_objects_root(datasets_option, {}).parent_path();
  if (task == "spoon-lift") return datasets / "scenes" / "spoon_lift_synth.json";
  if (task == "bottle-open") return datasets / "scenes" / "bottle_open_synth.json";
  throw InputError("--task " + task, "no bundled scene for this task; pass --scene");
}

int run_problems(const ProblemsArgs& args) {
  const fs::path scene_path =
      args.scene.empty() ? default_scene(args.task, args.datasets) : fs::path(args.scene);
  const core::Scene base = core::load_scene(scene_path);
  const fs::path out_dir =
      fs::path(args.output).has_parent_path() ? fs::path(args.output).parent_path() : ".";
  generalize::ProblemGenerationOptions o;
  o.task = args.task;
  o.object = args.object;
  o.carried = args.carry;
  if (args.carry.empty() && args.task == "bottle-open") {
    // The cap sits on the bottle: every other object moves with the placed one.
    const std::string placed = args.object.empty() ? base.objects.front().name : args.object;
    for (const core::SceneObject& so : base.objects)
      if (so.name != placed) o.carried.push_back(so.name);
  }
  o.count = args.count;
  o.seed = args.seed;
  o.obstacles = args.obstacles;
  o.max_obstacles = args.max_obstacles;
  o.name_prefix = "train";
  const generalize::ProblemSet train = generalize::generate_problems(base, scene_path, out_dir, o);
  generalize::save_problems(train, args.output);
  core::Json report = {{"status", "ok"},
                       {"task", args.task},
                       {"base_scene", scene_path.string()},
                       {"seed", args.seed},
                       {"obstacles", args.obstacles},
                       {"training", {{"file", args.output}, {"count", args.count}}}};
  std::printf("%s: %d %s problems (seed %llu%s)\n", args.output.c_str(), args.count,
              args.task.c_str(), static_cast<unsigned long long>(args.seed),
              args.obstacles ? ", with obstacles" : "");
  if (args.holdout_count > 0) {
    if (args.holdout_output.empty()) throw InputError("--holdout", "needs --holdout-output FILE");
    // Held-out problems: their own generator stream (a different seed), other names.
    generalize::ProblemGenerationOptions h = o;
    h.count = args.holdout_count;
    h.seed = args.seed ^ 0x486F6C644F7574ULL;  // "HoldOut"
    h.name_prefix = "heldout";
    const fs::path hdir = fs::path(args.holdout_output).has_parent_path()
                              ? fs::path(args.holdout_output).parent_path()
                              : ".";
    const generalize::ProblemSet held = generalize::generate_problems(base, scene_path, hdir, h);
    generalize::save_problems(held, args.holdout_output);
    report["holdout"] = {
        {"file", args.holdout_output}, {"count", args.holdout_count}, {"seed", h.seed}};
    std::printf("%s: %d held-out problems\n", args.holdout_output.c_str(), args.holdout_count);
  } else if (!args.holdout_output.empty()) {
    throw InputError("--holdout-output", "needs --holdout N (N > 0)");
  }
  write_report(args.report, "problems", report);
  return kExitOk;
}

// -------------------------------------------------------------------------------- generalize

struct GeneralizeArgs {
  std::string graph;
  std::string tests;
  std::string holdout;
  std::string output;
  std::string report;
  std::string active_output;
  std::string datasets;
  std::string active;
  std::string select;
  std::string keep;
  std::string checkpoint;
  bool resume = false;
  bool mpi = false;
  int threads = 0;
  int population = 4;
  std::string selection = "walk";
  int max_iterations = 200;
  int stall = 20;
  double time_limit = 4 * 3600.0;
  int clear_bits = 1;
  int set_bits = 1;
  std::vector<double> weights = {0.5, 1.0, 1.0};
  int first_arc = 0;
  int last_arc = -1;
  int tree_iterations = 1500;
  int goals = 3;
  int rounds = 6;
  int backtracks = 4;
  std::uint64_t seed = 1;
};

std::string location_of(const constraints::StrategyGraph& g, int id) {
  for (std::size_t i = 0; i < g.nodes.size(); ++i)
    for (const constraints::TaskConstraint& c : g.nodes[i].constraints)
      if (c.id == id) return "node " + std::to_string(i) + " " + g.nodes[i].name;
  for (std::size_t i = 0; i < g.arcs.size(); ++i)
    for (const constraints::TaskConstraint& c : g.arcs[i].constraints)
      if (c.id == id)
        return "arc " + std::to_string(i) + " " + std::to_string(g.arcs[i].from) + "->" +
               std::to_string(g.arcs[i].to);
  return "?";
}

core::Json outcome_summary(const generalize::EvaluatedState& s) {
  core::Json per = core::Json::array();
  for (const generalize::ProblemOutcome& o : s.outcomes)
    per.push_back({{"success", o.success},
                   {"subgoals_reached", o.subgoals_reached},
                   {"subgoals_total", o.subgoals_total},
                   {"planning_time_s", o.planning_time},
                   {"hit_time_limit", o.hit_time_limit},
                   {"message", o.message}});
  const double n = static_cast<double>(s.outcomes.size());
  return {{"constraints", s.set_bits},     {"successes", s.successes},
          {"problems", s.outcomes.size()}, {"success_rate", n > 0 ? s.successes / n : 0.0},
          {"objective", s.objective},      {"per_problem", per}};
}

core::Json counts_by(const constraints::StrategyGraph& g, const std::set<int>& ids) {
  std::map<std::string, int> type, where;
  for (std::size_t i = 0; i < g.nodes.size(); ++i)
    for (const constraints::TaskConstraint& c : g.nodes[i].constraints)
      if (ids.count(c.id)) {
        ++type[constraints::to_string(c.type())];
        ++where["node " + std::to_string(i)];
      }
  for (std::size_t i = 0; i < g.arcs.size(); ++i)
    for (const constraints::TaskConstraint& c : g.arcs[i].constraints)
      if (ids.count(c.id)) {
        ++type[constraints::to_string(c.type())];
        ++where["arc " + std::to_string(i)];
      }
  return {{"total", ids.size()}, {"by_type", type}, {"by_node_arc", where}};
}

int run_generalize(const GeneralizeArgs& args) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  if (args.weights.size() != 3)
    throw InputError("--weights", "expected three numbers: bits,subgoal,success");
  const constraints::StrategyGraph graph = constraints::load_strategy_graph(args.graph);
  const generalize::ProblemSet train = generalize::load_problems(args.tests);
  std::optional<generalize::ProblemSet> held;
  if (!args.holdout.empty()) held = generalize::load_problems(args.holdout);
  core::ObjectLibrary objects(
      resolve_objects_root(args.datasets, train.base_scene_path().parent_path()));

  // Candidates: the constraints the search decides on, in id order: those selected (all by
  // default) among the constraints planning the arcs first..last uses (the arcs, their target
  // nodes and the next arc, whose start-independent constraints count at the last goal).
  // Constraints outside that range are not searched over and stay in the output unchanged.
  const int last = args.last_arc < 0 ? static_cast<int>(graph.arcs.size()) - 1 : args.last_arc;
  if (args.first_arc < 0 || args.first_arc > last || last >= static_cast<int>(graph.arcs.size()))
    throw InputError("--first-arc/--last-arc",
                     "outside the graph's " + std::to_string(graph.arcs.size()) + " arcs");
  std::set<int> in_range;
  for (int a = args.first_arc; a <= std::min(last + 1, static_cast<int>(graph.arcs.size()) - 1);
       ++a) {
    for (const constraints::TaskConstraint& c : graph.arcs[a].constraints) in_range.insert(c.id);
    if (a <= last)
      for (const constraints::TaskConstraint& c : graph.nodes[graph.arcs[a].to].constraints)
        in_range.insert(c.id);
  }
  const std::optional<std::set<int>> selected = select_constraints(graph, args.active, args.select);
  // --keep: constraints of the range that always take part in planning and are never removed
  // (e.g. the contacts that make the task: a planning-only test cannot tell they matter).
  std::optional<std::regex> keep_re;
  if (!args.keep.empty()) {
    try {
      keep_re = std::regex(args.keep, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw InputError("--keep " + args.keep, std::string("not a regular expression: ") + e.what());
    }
  }
  std::vector<int> candidates, outside, fixed;
  for (const constraints::TaskConstraint* c : graph.all_constraints()) {
    if (!in_range.count(c->id))
      outside.push_back(c->id);
    else if (keep_re && std::regex_search(c->name(), *keep_re))
      fixed.push_back(c->id);
    else if (!selected || selected->count(c->id))
      candidates.push_back(c->id);
  }
  if (keep_re && fixed.empty())
    throw InputError("--keep " + args.keep, "matches no constraint of the planned arcs");
  std::sort(candidates.begin(), candidates.end());
  std::sort(fixed.begin(), fixed.end());
  if (candidates.empty())
    throw InputError("--select/--active", "no constraint of the planned arcs selected");

  generalize::PlanningEvaluatorOptions eo;
  eo.planning.first_arc = args.first_arc;
  eo.planning.last_arc = args.last_arc;
  eo.planning.cbirrt.max_iterations = args.tree_iterations;
  eo.planning.goals_per_round = args.goals;
  eo.planning.goal_rounds = args.rounds;
  eo.planning.max_backtracks = args.backtracks;
  eo.always_active = fixed;
  const generalize::PlanningEvaluator train_eval(graph, train, objects, eo);
  std::optional<generalize::PlanningEvaluator> held_eval;
  if (held) held_eval.emplace(graph, *held, objects, eo);

  generalize::SearchOptions so;
  so.population = args.population;
  so.fixed_ids = fixed;
  so.selection =
      args.selection == "plus" ? generalize::Selection::plus : generalize::Selection::walk;
  so.max_iterations = args.max_iterations;
  so.stall_iterations = args.stall;
  so.time_limit = args.time_limit;
  so.clear_bits = args.clear_bits;
  so.set_bits = args.set_bits;
  so.weights = {args.weights[0], args.weights[1], args.weights[2]};
  so.seed = args.seed;
  so.checkpoint = args.checkpoint;
  so.resume = args.resume;

  // Runners: threads, or MPI ranks (rank 0 searches, the others plan).
  std::unique_ptr<generalize::MpiSession> mpi;
  if (args.mpi) {
    mpi = std::make_unique<generalize::MpiSession>();
    if (mpi->rank() > 0) {
      // A worker plans the training and held-out jobs: problem indices past the training set
      // refer to the held-out set (see HeldOrTrain below).
      struct Both final : generalize::StateEvaluator {
        const generalize::StateEvaluator& a;
        const generalize::StateEvaluator* b;
        Both(const generalize::StateEvaluator& x, const generalize::StateEvaluator* y)
            : a(x), b(y) {}
        int problem_count() const override {
          return a.problem_count() + (b ? b->problem_count() : 0);
        }
        generalize::ProblemOutcome evaluate(const std::vector<int>& ids, int p,
                                            std::uint64_t s) const override {
          return p < a.problem_count() ? a.evaluate(ids, p, s)
                                       : b->evaluate(ids, p - a.problem_count(), s);
        }
      } both(train_eval, held_eval ? &*held_eval : nullptr);
      generalize::serve_mpi_jobs(*mpi, both, args.threads);
      return kExitOk;
    }
  }
  // Held-out jobs go through the same runner, offset past the training problems.
  struct Offset final : generalize::BatchRunner {
    generalize::BatchRunner& inner;
    int offset;
    Offset(generalize::BatchRunner& r, int o) : inner(r), offset(o) {}
    std::vector<generalize::ProblemOutcome> run(const std::vector<generalize::Job>& jobs) override {
      std::vector<generalize::Job> js = jobs;
      for (generalize::Job& j : js) j.problem += offset;
      return inner.run(js);
    }
    std::string description() const override { return inner.description(); }
  };
  std::unique_ptr<generalize::BatchRunner> train_runner, held_runner_threads;
  if (mpi) {
    train_runner = generalize::make_mpi_runner(*mpi, std::max(1, args.threads));
  } else {
    train_runner = generalize::make_thread_runner(train_eval, args.threads);
    if (held_eval) held_runner_threads = generalize::make_thread_runner(*held_eval, args.threads);
  }

  const int n_train = train_eval.problem_count();
  Progress progress("generalize", args.max_iterations, "iterations");
  so.on_iteration = [&](const generalize::IterationRecord& r) {
    char detail[160];
    std::snprintf(detail, sizeof detail,
                  "best %.3f, %d/%zu constraints, %d/%d solved, %.2f plans/s", r.best_objective,
                  r.best_bits, candidates.size(), r.best_successes, n_train,
                  r.evaluations_per_second);
    progress.update(r.iteration, detail);
  };
  const generalize::SearchResult result =
      generalize::run_search(candidates, *train_runner, n_train, so);
  progress.finish();

  // Held-out success of the over-specialised (all candidates) and the generalised state.
  core::Json held_report;
  if (held_eval) {
    std::unique_ptr<Offset> offset;
    generalize::BatchRunner* runner = held_runner_threads.get();
    if (mpi) {
      offset = std::make_unique<Offset>(*train_runner, n_train);
      runner = offset.get();
    }
    const int n_held = held_eval->problem_count();
    const generalize::EvaluatedState before =
        generalize::evaluate_state(result.initial.bits, candidates, *runner, n_held, so);
    const generalize::EvaluatedState after =
        generalize::evaluate_state(result.best.bits, candidates, *runner, n_held, so);
    held_report = {{"file", args.holdout},
                   {"before", outcome_summary(before)},
                   {"after", outcome_summary(after)}};
  }
  train_runner.reset();  // stops MPI workers

  std::vector<int> kept;
  std::set<int> kept_set, all_set(candidates.begin(), candidates.end());
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (result.best.bits[i]) {
      kept.push_back(candidates[i]);
      kept_set.insert(candidates[i]);
    }
  std::vector<int> output_ids = kept;
  output_ids.insert(output_ids.end(), fixed.begin(), fixed.end());
  output_ids.insert(output_ids.end(), outside.begin(), outside.end());
  constraints::StrategyGraph general = generalize::filter_constraints(graph, output_ids);
  if (result.finished) constraints::save_strategy_graph(general, args.output);
  if (!args.active_output.empty() && result.finished)
    core::write_json_file_atomic({{"active", output_ids}}, args.active_output);

  // Removed constraints with the statistics that removed them (the best state's lineage).
  std::map<int, generalize::MutationRecord> last_clear;
  for (const generalize::MutationRecord& m : result.best.lineage)
    if (!m.set) last_clear[m.constraint_id] = m;
  std::map<int, std::string> names;
  for (const constraints::TaskConstraint* c : graph.all_constraints()) names[c->id] = c->name();
  core::Json removed = core::Json::array();
  for (int id : candidates) {
    if (kept_set.count(id)) continue;
    core::Json r = {{"id", id}, {"name", names[id]}, {"where", location_of(graph, id)}};
    if (const auto it = last_clear.find(id); it != last_clear.end())
      r["removed"] = {{"iteration", it->second.iteration},
                      {"failure_rate", it->second.failure_rate}};
    removed.push_back(r);
  }
  core::Json history = core::Json::array();
  for (const generalize::IterationRecord& h : result.history)
    history.push_back({{"iteration", h.iteration},
                       {"best_objective", h.best_objective},
                       {"best_constraints", h.best_bits},
                       {"best_successes", h.best_successes},
                       {"evaluations", h.evaluations},
                       {"elapsed_s", h.elapsed}});

  const auto rate = [](const generalize::EvaluatedState& s) {
    return s.outcomes.empty() ? 0.0 : double(s.successes) / double(s.outcomes.size());
  };
  std::printf("%s: %d -> %zu constraints after %d iterations (%s), %d plans in %.1f s (%s)\n",
              args.output.c_str(), static_cast<int>(candidates.size()), kept.size(),
              result.iterations, result.stop_reason.c_str(), result.evaluations, result.wall_time,
              train_runner ? "" : (mpi ? "MPI" : "threads"));
  std::printf("  training success: %.0f%% before, %.0f%% after (%zu problems)\n",
              100 * rate(result.initial), 100 * rate(result.best), result.initial.outcomes.size());
  if (held_eval)
    std::printf("  held-out success: %.0f%% before, %.0f%% after (%d problems)\n",
                100 * held_report["before"]["success_rate"].get<double>(),
                100 * held_report["after"]["success_rate"].get<double>(),
                held_eval->problem_count());
  if (result.time_limited_outcomes > 0)
    std::printf(
        "  note: %d planning runs stopped on a wall-clock safety limit; such runs depend "
        "on machine speed (raise the limits or lower --tree-iterations)\n",
        result.time_limited_outcomes);

  core::Json report;
  report["status"] = result.finished ? "ok" : "aborted";
  report["graph"] = args.graph;
  report["output"] = args.output;
  report["seed"] = args.seed;
  report["runner"] = mpi ? "mpi" : "threads";
  report["ranks"] = mpi ? mpi->size() : 1;
  report["threads"] = args.threads;
  report["stop_reason"] = result.stop_reason;
  report["iterations"] = result.iterations;
  report["evaluations"] = result.evaluations;
  report["wall_time_s"] = result.wall_time;
  report["evaluations_per_s"] = result.wall_time > 0 ? result.evaluations / result.wall_time : 0.0;
  report["time_limited_outcomes"] = result.time_limited_outcomes;
  core::Json fixed_json = core::Json::array();
  for (const int id : fixed) fixed_json.push_back({{"id", id}, {"name", names[id]}});
  report["kept_fixed"] = fixed_json;
  report["options"] = {{"population", so.population},
                       {"selection", args.selection},
                       {"max_iterations", so.max_iterations},
                       {"stall_iterations", so.stall_iterations},
                       {"time_limit_s", so.time_limit},
                       {"clear_bits", so.clear_bits},
                       {"set_bits", so.set_bits},
                       {"weights",
                        {{"bits", so.weights.bits},
                         {"subgoal", so.weights.subgoal},
                         {"success", so.weights.success}}},
                       {"tree_iterations", args.tree_iterations},
                       {"first_arc", args.first_arc},
                       {"last_arc", args.last_arc}};
  report["constraints"] = {{"before", counts_by(graph, all_set)},
                           {"after", counts_by(graph, kept_set)}};
  report["kept"] = kept;
  report["outside_planned_arcs"] = outside.size();
  report["removed"] = removed;
  report["objective_per_iteration"] = history;
  report["training"] = {{"file", args.tests},
                        {"before", outcome_summary(result.initial)},
                        {"after", outcome_summary(result.best)}};
  if (held_eval) report["holdout"] = held_report;
  write_report(args.report, "generalize", report);
  return result.finished ? kExitOk : kExitFailure;
}

}  // namespace

void register_problems(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<ProblemsArgs>();
  CLI::App* cmd = add_command(
      app, "problems",
      "Test problems for generalisation: the task's objects at random poses in its ranges "
      "(optionally with obstacles), training and held-out sets",
      slot, [args]() { return run_problems(*args); });
  cmd->add_option("--task", args->task, "spoon-lift or bottle-open (placement ranges)")
      ->capture_default_str();
  cmd->add_option("--scene", args->scene, "Base scene (default: the task's bundled scene)");
  cmd->add_option("--object", args->object, "Object instance to place (default: the first)");
  cmd->add_option("--carry", args->carry,
                  "Instances moved rigidly with the placed one (bottle-open default: the others)");
  cmd->add_option("--count", args->count, "Training problems")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed")->capture_default_str();
  cmd->add_flag("--obstacles", args->obstacles, "Random box obstacles on the table");
  cmd->add_option("--max-obstacles", args->max_obstacles, "Obstacles per problem (1..N)")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output, "Training problem file")->required();
  cmd->add_option("--holdout", args->holdout_count, "Held-out problems (own seed stream)");
  cmd->add_option("--holdout-output", args->holdout_output, "Held-out problem file");
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--datasets", args->datasets, "Datasets folder (default: found)");
}

void register_generalize(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<GeneralizeArgs>();
  CLI::App* cmd = add_command(
      app, "generalize",
      "Evolutionary search for the maximal constraint subset that solves the training "
      "problems (planning every state); the generalised graph and a before/after report",
      slot, [args]() { return run_generalize(*args); });
  cmd->add_option("graph", args->graph, "Relaxed strategy graph")->required();
  cmd->add_option("--tests", args->tests, "Training problems (dexpbd problems)")->required();
  cmd->add_option("--holdout", args->holdout, "Held-out problems: success before/after");
  cmd->add_option("-o,--output", args->output, "Generalised strategy graph")->required();
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--active-output", args->active_output,
                  "Also write the kept ids as {\"active\": [ids]} (dexpbd plan --active)");
  cmd->add_option("--select", args->select,
                  "Search over the constraints whose name matches (others are left out)");
  cmd->add_option("--active", args->active, "Search over the ids of this {\"active\"} file");
  cmd->add_option("--keep", args->keep,
                  "Constraints whose name matches always take part and are never removed (e.g. "
                  "'^contact\\(right')");
  cmd->add_option("--population", args->population, "States per iteration")->capture_default_str();
  cmd->add_option("--selection", args->selection,
                  "walk: every state moves to its mutant, the best is kept aside (the seed's); "
                  "plus: the best states of parents and children survive")
      ->check(CLI::IsMember({"walk", "plus"}))
      ->capture_default_str();
  cmd->add_option("--max-iterations", args->max_iterations, "Iteration limit")
      ->capture_default_str();
  cmd->add_option("--stall", args->stall, "Stop when the best has not changed this long")
      ->capture_default_str();
  cmd->add_option("--time-limit", args->time_limit, "Wall-clock limit [s]")->capture_default_str();
  cmd->add_option("--clear-bits", args->clear_bits, "Bits cleared per mutation after a failure")
      ->capture_default_str();
  cmd->add_option("--set-bits", args->set_bits, "Bits set per mutation after a success")
      ->capture_default_str();
  cmd->add_option("--weights", args->weights, "Objective weights: bits subgoal success")
      ->expected(3)
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Planning threads (0: all cores)")
      ->capture_default_str();
  cmd->add_flag("--mpi", args->mpi, "Run under mpirun: rank 0 searches, the others plan");
  cmd->add_option("--checkpoint", args->checkpoint, "Search state, written every iteration");
  cmd->add_flag("--resume", args->resume, "Continue from --checkpoint");
  cmd->add_option("--first-arc", args->first_arc, "First arc planned")->capture_default_str();
  cmd->add_option("--last-arc", args->last_arc, "Last arc planned (-1: the last)")
      ->capture_default_str();
  cmd->add_option("--tree-iterations", args->tree_iterations,
                  "Iterations per tree search (the reproducible budget)")
      ->capture_default_str();
  cmd->add_option("--goals", args->goals, "Goals per goal round")->capture_default_str();
  cmd->add_option("--rounds", args->rounds, "Goal rounds per arc")->capture_default_str();
  cmd->add_option("--backtracks", args->backtracks, "Backtracks per run")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed")->capture_default_str();
  cmd->add_option("--datasets", args->datasets, "Object library folder");
}

}  // namespace dexpbd::app
