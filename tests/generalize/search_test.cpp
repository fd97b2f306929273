// The generalisation search (generalize/search.hpp) with synthetic evaluators whose answers are
// known: the objective as documented, the mutation operator's probabilities against the
// statistics (chi-square with a fixed seed), the stop rules, the search finding the
// inconsistent constraints, thread-count independence, checkpoint/resume equality.
#include "dexpbd/generalize/search.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "dexpbd/core/error.hpp"

namespace dexpbd::generalize {
namespace {

namespace fs = std::filesystem;

// Problems solved iff no "bad" constraint is active; each active bad one costs a subgoal (one
// subgoal per bad constraint). The bad constraints fail 60 % of their projections, the others
// `noise` (in failed runs).
class SyntheticEvaluator final : public StateEvaluator {
 public:
  // `joint`: the bad constraints are only inconsistent together: while any of them is active no
  // subgoal is reached (one subgoal in all), so no single removal improves the objective.
  SyntheticEvaluator(std::set<int> bad, int problems, double noise = 0.05, bool joint = false)
      : bad_(std::move(bad)), problems_(problems), noise_(noise), joint_(joint) {}
  int problem_count() const override { return problems_; }
  ProblemOutcome evaluate(const std::vector<int>& active, int problem,
                          std::uint64_t seed) const override {
    ++calls;
    ProblemOutcome o;
    int bad_active = 0;
    for (int id : active) bad_active += bad_.count(id) ? 1 : 0;
    o.success = bad_active == 0;
    o.subgoals_total = joint_ ? 1 : static_cast<int>(bad_.size());
    o.subgoals_reached = joint_ ? (o.success ? 1 : 0) : o.subgoals_total - bad_active;
    // Statistics depend on the seed a little (like a planner's), never on the thread.
    const int attempts = 100 + static_cast<int>(seed % 7) + problem;
    for (int id : active) {
      const double rate = bad_.count(id) ? 0.6 : (o.success ? 0.0 : noise_);
      o.statistics[id] = {attempts, static_cast<int>(std::lround(rate * attempts))};
    }
    return o;
  }
  mutable std::atomic<int> calls{0};

 private:
  std::set<int> bad_;
  int problems_;
  double noise_;
  bool joint_;
};

std::vector<int> ids(int n) {
  std::vector<int> v;
  for (int i = 0; i < n; ++i) v.push_back(10 + 3 * i);  // ids need not be contiguous
  return v;
}

TEST(Objective, AsDocumented) {
  ProblemOutcome a, b;
  a.success = true;
  a.subgoals_reached = 3;
  b.success = false;
  b.subgoals_reached = 1;
  const ObjectiveWeights w{2.0, 0.5, 4.0};
  // Per problem: 2 * 6/8 + 0.5 * subgoals + 4 * success, summed.
  EXPECT_DOUBLE_EQ(objective({a, b}, 6, 8, w), (1.5 + 1.5 + 4.0) + (1.5 + 0.5 + 0.0));
  EXPECT_DOUBLE_EQ(objective({}, 6, 8, w), 0.0);
  // With the default weights one more subgoal on one problem outweighs every constraint.
  const ObjectiveWeights d;
  ProblemOutcome more = b, fewer = b;
  more.subgoals_reached = 2;
  fewer.subgoals_reached = 1;
  EXPECT_GT(objective({more}, 0, 100, d), objective({fewer}, 100, 100, d));
}

TEST(Mutation, ClearsBitsInProportionToTheirFailureRates) {
  const std::vector<int> cand = {1, 2, 3, 4, 5};
  EvaluatedState s;
  s.bits = {true, true, true, true, false};
  ProblemOutcome failed;
  failed.statistics = {
      {1, {100, 60}}, {2, {100, 30}}, {3, {100, 10}}, {4, {100, 0}}, {5, {50, 50}}};
  ProblemOutcome solved;  // solved problems' statistics do not count
  solved.success = true;
  solved.statistics = {{4, {100, 100}}};
  s.outcomes = {failed, solved};
  s.all_success = false;
  const std::vector<double> rates = failure_rates(s, cand);
  EXPECT_DOUBLE_EQ(rates[0], 0.6);
  EXPECT_DOUBLE_EQ(rates[3], 0.0);
  EXPECT_DOUBLE_EQ(rates[4], 0.0);  // not set: never cleared
  SearchOptions o;
  std::map<int, int> cleared;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const EvaluatedState c = mutate(s, cand, o, 1, 1000 + i);
    ASSERT_EQ(c.set_bits, 3);
    ASSERT_EQ(c.lineage.size(), 1u);
    EXPECT_FALSE(c.lineage[0].set);
    ++cleared[c.lineage[0].constraint_id];
  }
  EXPECT_EQ(cleared.count(4), 0u);
  EXPECT_EQ(cleared.count(5), 0u);
  // Chi-square against 0.6 : 0.3 : 0.1 normalised, 2 degrees of freedom: 13.8 is the 0.1 %
  // critical value.
  const double p[3] = {0.6, 0.3, 0.1};
  double chi2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double e = n * p[k];
    const double d = cleared[k + 1] - e;
    chi2 += d * d / e;
  }
  EXPECT_LT(chi2, 13.8) << cleared[1] << " " << cleared[2] << " " << cleared[3];
}

TEST(Mutation, UniformWithoutStatisticsAndSetsAfterSuccess) {
  const std::vector<int> cand = {1, 2, 3, 4};
  EvaluatedState s;
  s.bits = {true, true, false, false};
  s.outcomes = {ProblemOutcome{}};  // failed, no projection statistics
  SearchOptions o;
  std::map<int, int> cleared;
  for (int i = 0; i < 4000; ++i) ++cleared[mutate(s, cand, o, 1, i).lineage.back().constraint_id];
  EXPECT_EQ(cleared.size(), 2u);
  EXPECT_NEAR(cleared[1] / 4000.0, 0.5, 0.05);
  // After a success: one cleared bit set, uniformly.
  s.all_success = true;
  s.outcomes[0].success = true;
  std::map<int, int> set;
  for (int i = 0; i < 4000; ++i) {
    const EvaluatedState c = mutate(s, cand, o, 1, i);
    EXPECT_EQ(c.set_bits, 3);
    EXPECT_TRUE(c.lineage.back().set);
    ++set[c.lineage.back().constraint_id];
  }
  EXPECT_EQ(set.size(), 2u);
  EXPECT_NEAR(set[3] / 4000.0, 0.5, 0.05);
  // clear_bits = 2 clears two distinct bits.
  s.all_success = false;
  s.outcomes[0].success = false;
  o.clear_bits = 2;
  EXPECT_EQ(mutate(s, cand, o, 1, 7).set_bits, 0);
}

TEST(Search, FindsTheInconsistentConstraintsAndStops) {
  const std::vector<int> cand = ids(12);
  const SyntheticEvaluator eval({cand[3], cand[8]}, 3);
  const auto runner = make_thread_runner(eval, 2);
  SearchOptions o;
  o.population = 4;
  o.seed = 5;
  const SearchResult r = run_search(cand, *runner, eval.problem_count(), o);
  EXPECT_FALSE(r.initial.all_success);
  EXPECT_TRUE(r.best.all_success);
  EXPECT_EQ(r.best.set_bits, 10);
  EXPECT_FALSE(r.best.bits[3]);
  EXPECT_FALSE(r.best.bits[8]);
  EXPECT_EQ(r.stop_reason, "stall");
  // The best did not change during the last 20 iterations.
  ASSERT_GE(r.history.size(), 21u);
  const IterationRecord& last = r.history.back();
  const IterationRecord& before = r.history[r.history.size() - 21];
  EXPECT_EQ(before.best_objective, last.best_objective);
  EXPECT_LT(r.history[r.history.size() - 22].best_objective, last.best_objective);
  // The removals in the best state's lineage name the bad constraints with their failure rate.
  std::set<int> removed;
  for (const MutationRecord& m : r.best.lineage)
    if (!m.set) removed.insert(m.constraint_id);
  EXPECT_TRUE(removed.count(cand[3]) && removed.count(cand[8]));
  // States are planned once: fewer planning runs than iterations x population x problems.
  EXPECT_LT(r.evaluations, static_cast<int>(r.history.size()) * 4 * 3);
  EXPECT_EQ(r.evaluations, eval.calls.load());
}

TEST(Search, WalkRemovesConstraintsThatAreOnlyInconsistentTogether) {
  // Three constraints that must all go before anything plans: every single removal lowers the
  // objective (one bit fewer, no subgoal gained). The seed's walk keeps removing along each
  // state's own line and finds the 9-constraint solution; (mu + lambda) never accepts the first
  // step and stalls at the initial state.
  const std::vector<int> cand = ids(12);
  const SyntheticEvaluator eval({cand[2], cand[5], cand[9]}, 2, 0.05, true);
  const auto runner = make_thread_runner(eval, 2);
  SearchOptions o;
  o.population = 2;
  o.seed = 3;
  const SearchResult walk = run_search(cand, *runner, eval.problem_count(), o);
  EXPECT_FALSE(walk.initial.all_success);
  EXPECT_TRUE(walk.best.all_success);
  EXPECT_EQ(walk.best.set_bits, 9);
  EXPECT_FALSE(walk.best.bits[2] || walk.best.bits[5] || walk.best.bits[9]);
  EXPECT_EQ(walk.stop_reason, "stall");

  o.selection = Selection::plus;
  const SearchResult plus = run_search(cand, *runner, eval.problem_count(), o);
  EXPECT_FALSE(plus.best.all_success);
  EXPECT_EQ(plus.best.bits, plus.initial.bits);
  EXPECT_EQ(plus.stop_reason, "stall");
}

TEST(Search, StopsAtTheIterationLimitAndAtOptimum) {
  const std::vector<int> cand = ids(6);
  const SyntheticEvaluator eval({cand[0]}, 2);
  const auto runner = make_thread_runner(eval, 1);
  SearchOptions o;
  o.max_iterations = 3;
  const SearchResult r = run_search(cand, *runner, 2, o);
  EXPECT_EQ(r.stop_reason, "iterations");
  EXPECT_EQ(r.iterations, 3);
  // Nothing inconsistent: the full set solves every problem, nothing to do.
  const SyntheticEvaluator none({}, 2);
  const auto r2 = make_thread_runner(none, 1);
  const SearchResult s = run_search(cand, *r2, 2, SearchOptions{});
  EXPECT_EQ(s.stop_reason, "optimum");
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(s.best.set_bits, 6);
}

TEST(Search, SameResultForAnyThreadCount) {
  const std::vector<int> cand = ids(20);
  const SyntheticEvaluator eval({cand[1], cand[7], cand[15]}, 4, 0.2);
  SearchOptions o;
  o.population = 3;
  o.seed = 11;
  const auto one = make_thread_runner(eval, 1);
  const auto four = make_thread_runner(eval, 4);
  const SearchResult a = run_search(cand, *one, 4, o);
  const SearchResult b = run_search(cand, *four, 4, o);
  EXPECT_EQ(a.best.bits, b.best.bits);
  EXPECT_EQ(a.iterations, b.iterations);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t i = 0; i < a.history.size(); ++i)
    EXPECT_EQ(a.history[i].best_objective, b.history[i].best_objective);
  // Another seed takes another path (different lineage or length).
  o.seed = 12;
  const SearchResult c = run_search(cand, *one, 4, o);
  const auto trace = [](const SearchResult& r) {
    std::vector<std::pair<int, int>> t;
    for (const MutationRecord& m : r.best.lineage) t.emplace_back(m.iteration, m.constraint_id);
    return t;
  };
  EXPECT_EQ(trace(a), trace(b));
  EXPECT_NE(trace(c), trace(a));
}

TEST(Search, ResumedRunEqualsUninterruptedRun) {
  const fs::path dir = fs::temp_directory_path() / "dexpbd_search_test";
  fs::create_directories(dir);
  const fs::path ckpt = dir / "checkpoint.json";
  fs::remove(ckpt);
  const std::vector<int> cand = ids(16);
  const SyntheticEvaluator eval({cand[2], cand[9]}, 3, 0.1);
  const auto runner = make_thread_runner(eval, 2);
  SearchOptions o;
  o.population = 3;
  o.seed = 3;
  const SearchResult full = run_search(cand, *runner, 3, o);

  o.checkpoint = ckpt;
  o.abort_after_iterations = 4;  // as if killed after the 4th checkpoint
  const SearchResult part = run_search(cand, *runner, 3, o);
  EXPECT_FALSE(part.finished);
  EXPECT_EQ(part.iterations, 4);
  ASSERT_TRUE(fs::exists(ckpt));
  o.abort_after_iterations = 0;
  o.resume = true;
  const SearchResult resumed = run_search(cand, *runner, 3, o);
  EXPECT_TRUE(resumed.finished);
  EXPECT_EQ(resumed.best.bits, full.best.bits);
  EXPECT_EQ(resumed.iterations, full.iterations);
  EXPECT_EQ(resumed.stop_reason, full.stop_reason);
  ASSERT_EQ(resumed.history.size(), full.history.size());
  for (std::size_t i = 0; i < full.history.size(); ++i)
    EXPECT_EQ(resumed.history[i].best_objective, full.history[i].best_objective);

  // A checkpoint of another search is refused.
  SearchOptions other = o;
  other.seed = 4;
  EXPECT_THROW(run_search(cand, *runner, 3, other), InputError);
  fs::remove_all(dir);
}

TEST(Search, InputErrors) {
  const SyntheticEvaluator eval({}, 1);
  const auto runner = make_thread_runner(eval, 1);
  EXPECT_THROW(run_search({}, *runner, 1, SearchOptions{}), InputError);
  EXPECT_THROW(run_search({1, 1}, *runner, 1, SearchOptions{}), InputError);
  SearchOptions o;
  o.population = 0;
  EXPECT_THROW(run_search({1}, *runner, 1, o), InputError);
  o = SearchOptions{};
  o.resume = true;  // no checkpoint file named
  EXPECT_THROW(run_search({1}, *runner, 1, o), InputError);
}

TEST(Bits, HexRoundTripAndErrors) {
  std::vector<bool> b(13, false);
  b[0] = b[5] = b[12] = true;
  EXPECT_EQ(bits_from_hex(bits_to_hex(b), 13, "t"), b);
  EXPECT_THROW(bits_from_hex("00", 13, "t"), InputError);
  EXPECT_THROW(bits_from_hex("000g", 13, "t"), InputError);
  EXPECT_THROW(bits_from_hex("000f", 13, "t"), InputError);  // bits past 13 set
  // The evaluation seed depends on the bits and the problem, not on anything else.
  std::vector<bool> c = b;
  c[5] = false;
  EXPECT_EQ(evaluation_seed(1, b, 0), evaluation_seed(1, b, 0));
  EXPECT_NE(evaluation_seed(1, b, 0), evaluation_seed(1, c, 0));
  EXPECT_NE(evaluation_seed(1, b, 0), evaluation_seed(1, b, 1));
  EXPECT_NE(evaluation_seed(1, b, 0), evaluation_seed(2, b, 0));
}

}  // namespace
}  // namespace dexpbd::generalize
