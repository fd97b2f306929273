// The generalisation search (seed 003, section 7.1): an evolutionary search over subsets of a
// strategy graph's task constraints for the maximal subset with which the robot solves the test
// problems. A state is a bit vector over the candidate constraints (bit set = the constraint
// takes part in planning); evaluating it plans the graph with those constraints on every
// training problem. Mutation is guided by the planner's per-constraint projection statistics.
// docs/generalization.md.
//
// Small interfaces: the search only sees a `StateEvaluator` (plans one state on one problem)
// through a `BatchRunner` (threads or MPI ranks); both are replaceable in tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"

namespace dexpbd::generalize {

/// The outcome of planning one state on one problem.
struct ProblemOutcome {
  bool success = false;
  int subgoals_reached = 0;
  int subgoals_total = 0;
  double planning_time = 0.0;  ///< [s] (informational; not part of the objective)
  /// The planner stopped on a wall-clock limit: such an outcome depends on machine speed, so
  /// a search containing one is not reproducible (counted in the result).
  bool hit_time_limit = false;
  std::string message;
  /// Per constraint id: projection attempts and failures (the planner's statistics).
  std::map<int, std::pair<int, int>> statistics;
};

/// Plans the graph with a set of active constraints on one problem. Must be deterministic in
/// (active, problem, seed) and safe to call from several threads at once.
class StateEvaluator {
 public:
  virtual ~StateEvaluator() = default;
  virtual int problem_count() const = 0;
  virtual ProblemOutcome evaluate(const std::vector<int>& active_ids, int problem,
                                  std::uint64_t seed) const = 0;
};

/// One planning job of a batch.
struct Job {
  std::vector<int> active_ids;
  int problem = 0;
  std::uint64_t seed = 0;
};

/// Runs a batch of jobs; results in job order.
class BatchRunner {
 public:
  virtual ~BatchRunner() = default;
  virtual std::vector<ProblemOutcome> run(const std::vector<Job>& jobs) = 0;
  virtual std::string description() const = 0;
};

/// Jobs on `threads` threads (0 = all hardware threads) of this process.
std::unique_ptr<BatchRunner> make_thread_runner(const StateEvaluator& evaluator, int threads);

/// Objective weights (docs/generalization.md#objective). Per problem:
///   bits * (set bits / candidate bits) + subgoal * subgoals reached + success * (0 or 1),
/// summed over the problems. With the defaults (0.5, 1, 1), one more subgoal reached on one
/// problem outweighs any number of constraints, and among states that plan equally far the one
/// with more constraints wins.
struct ObjectiveWeights {
  double bits = 0.5;
  double subgoal = 1.0;
  double success = 1.0;
};

/// How the next population is formed from the current one and its children.
enum class Selection {
  /// The seed's scheme (section 7.1, Fig. 13): every state is replaced by its mutant, so a
  /// failing state keeps losing constraints until it plans, and a planning one keeps gaining
  /// them; the best state ever evaluated is kept aside (the result). Several constraints that
  /// are only inconsistent together can be removed one after another although no single
  /// removal improves the objective.
  walk,
  /// (mu + lambda): the best `population` distinct states of parents and children survive.
  /// Never loses its best state but stalls when no single mutation improves the objective.
  plus,
};

struct SearchOptions {
  int population = 4;  ///< states kept per iteration (>= 1)
  Selection selection = Selection::walk;
  int max_iterations = 200;        ///< iteration limit (>= 1)
  int stall_iterations = 20;       ///< stop when the best state has not changed this long
  double time_limit = 4 * 3600.0;  ///< [s] wall clock (checked between iterations)
  ObjectiveWeights weights;
  /// Bits cleared per mutation after a failure / set after a success (the seed: 1 and 1).
  int clear_bits = 1;
  int set_bits = 1;
  std::uint64_t seed = 1;
  /// Ids planned in every state besides the candidates (not searched over); only part of the
  /// checkpoint's fingerprint here (the evaluator adds them to every run).
  std::vector<int> fixed_ids;
  /// Written atomically after every iteration when not empty; `resume` continues from it.
  std::filesystem::path checkpoint;
  bool resume = false;
  /// Called after every iteration (progress line).
  std::function<void(const struct IterationRecord&)> on_iteration;
  /// Stops after this many iterations of this call without finishing the search (tests of
  /// the checkpoint: simulates a kill; 0 = never).
  int abort_after_iterations = 0;
};

/// A mutation in a state's lineage.
struct MutationRecord {
  int iteration = 0;
  int constraint_id = 0;
  bool set = false;           ///< true: bit set after a success; false: cleared after a failure
  double failure_rate = 0.0;  ///< the constraint's failed-projection fraction that chose it
};

/// A state and its evaluation.
struct EvaluatedState {
  std::vector<bool> bits;  ///< over the candidates, in candidate order
  std::vector<ProblemOutcome> outcomes;
  double objective = 0.0;
  int set_bits = 0;
  bool all_success = false;
  int successes = 0;
  std::vector<MutationRecord> lineage;
};

struct IterationRecord {
  int iteration = 0;
  double best_objective = 0.0;
  int best_bits = 0;
  int best_successes = 0;
  int evaluations = 0;   ///< planning runs so far (all iterations, cache misses)
  double elapsed = 0.0;  ///< [s]
  double evaluations_per_second = 0.0;
};

struct SearchResult {
  std::vector<int> candidates;  ///< constraint ids, bit order
  EvaluatedState initial;       ///< all candidates set
  EvaluatedState best;
  std::vector<IterationRecord> history;
  std::string stop_reason;  ///< "stall", "iterations", "time", "optimum", "aborted"
  int iterations = 0;
  int evaluations = 0;
  int time_limited_outcomes = 0;
  double wall_time = 0.0;
  bool finished = false;  ///< false only when aborted (abort_after_iterations)
};

/// The objective of a state's outcomes (documented above).
double objective(const std::vector<ProblemOutcome>& outcomes, int set_bits, int candidate_bits,
                 const ObjectiveWeights& weights);

/// Failed-projection fraction per set candidate bit, over the failed problems' runs (zero for
/// a constraint that took part without failing or did not take part).
std::vector<double> failure_rates(const EvaluatedState& state, const std::vector<int>& candidates);

/// The mutation operator: after a failure (some problem not solved), clears `clear_bits` set
/// bits, each drawn with probability proportional to its failure rate (uniformly among the set
/// bits when none failed a projection); after a success, sets `set_bits` cleared bits drawn
/// uniformly. Appends the mutations to the lineage. Deterministic in rng.
EvaluatedState mutate(const EvaluatedState& parent, const std::vector<int>& candidates,
                      const SearchOptions& options, int iteration, std::uint64_t rng_seed);

/// The seed of a planning run: a hash of the search seed, the state's bits and the problem, so a
/// state is planned the same way whenever, wherever (thread, rank) it is evaluated.
std::uint64_t evaluation_seed(std::uint64_t search_seed, const std::vector<bool>& bits,
                              int problem);

/// Runs the search over `candidates` (constraint ids). InputError for empty candidates or
/// invalid options, or a checkpoint that does not match (other candidates, seed, population).
SearchResult run_search(const std::vector<int>& candidates, BatchRunner& runner, int problem_count,
                        const SearchOptions& options);

/// Plans the state `bits` (over candidates) on every problem of `runner` (e.g. the held-out
/// set): success count and outcomes.
EvaluatedState evaluate_state(const std::vector<bool>& bits, const std::vector<int>& candidates,
                              BatchRunner& runner, int problem_count, const SearchOptions& options);

/// JSON forms (reports, checkpoints).
core::Json to_json(const ProblemOutcome& outcome);
ProblemOutcome problem_outcome_from_json(const core::Json& j, const std::string& where);
std::string bits_to_hex(const std::vector<bool>& bits);
std::vector<bool> bits_from_hex(const std::string& hex, std::size_t size, const std::string& where);

}  // namespace dexpbd::generalize
