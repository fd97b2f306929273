#include "dexpbd/generalize/search.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>
#include <set>
#include <thread>
#include <unordered_map>

#include "dexpbd/core/error.hpp"

namespace dexpbd::generalize {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kCheckpointFormat = "dexpbd.generalize.checkpoint";
constexpr int kCheckpointVersion = 1;

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

class ThreadRunner final : public BatchRunner {
 public:
  ThreadRunner(const StateEvaluator& evaluator, int threads)
      : evaluator_(evaluator),
        threads_(threads > 0 ? threads
                             : std::max(1, static_cast<int>(std::thread::hardware_concurrency()))) {
  }

  std::vector<ProblemOutcome> run(const std::vector<Job>& jobs) override {
    std::vector<ProblemOutcome> out(jobs.size());
    std::atomic<std::size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    const auto work = [&] {
      for (std::size_t i = next++; i < jobs.size(); i = next++) {
        try {
          out[i] = evaluator_.evaluate(jobs[i].active_ids, jobs[i].problem, jobs[i].seed);
        } catch (...) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = std::current_exception();
        }
      }
    };
    const int n = std::min<int>(threads_, static_cast<int>(std::max<std::size_t>(jobs.size(), 1)));
    if (n <= 1) {
      work();
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < n; ++t) pool.emplace_back(work);
      for (std::thread& t : pool) t.join();
    }
    if (error) std::rethrow_exception(error);
    return out;
  }
  std::string description() const override { return std::to_string(threads_) + " threads"; }

 private:
  const StateEvaluator& evaluator_;
  int threads_;
};

std::vector<int> active_ids(const std::vector<bool>& bits, const std::vector<int>& candidates) {
  std::vector<int> ids;
  for (std::size_t i = 0; i < bits.size(); ++i)
    if (bits[i]) ids.push_back(candidates[i]);
  return ids;
}

int count_bits(const std::vector<bool>& bits) {
  return static_cast<int>(std::count(bits.begin(), bits.end(), true));
}

void finish_state(EvaluatedState& s, int candidate_bits, const ObjectiveWeights& w) {
  s.set_bits = count_bits(s.bits);
  s.successes = 0;
  for (const ProblemOutcome& o : s.outcomes) s.successes += o.success ? 1 : 0;
  s.all_success = !s.outcomes.empty() && s.successes == static_cast<int>(s.outcomes.size());
  s.objective = objective(s.outcomes, s.set_bits, candidate_bits, w);
}

core::Json state_to_json(const EvaluatedState& s) {
  core::Json outcomes = core::Json::array();
  for (const ProblemOutcome& o : s.outcomes) outcomes.push_back(to_json(o));
  core::Json lineage = core::Json::array();
  for (const MutationRecord& m : s.lineage)
    lineage.push_back({m.iteration, m.constraint_id, m.set, m.failure_rate});
  return {{"bits", bits_to_hex(s.bits)}, {"objective", s.objective}, {"set_bits", s.set_bits},
          {"successes", s.successes},    {"outcomes", outcomes},     {"lineage", lineage}};
}

EvaluatedState state_from_json(const core::Json& j, std::size_t n, const std::string& where,
                               int candidate_bits, const ObjectiveWeights& w) {
  EvaluatedState s;
  s.bits = bits_from_hex(core::require_string(j, "bits", where), n, where + ".bits");
  const core::Json& os = core::require_field(j, "outcomes", where);
  for (std::size_t i = 0; i < os.size(); ++i)
    s.outcomes.push_back(
        problem_outcome_from_json(os[i], where + ".outcomes[" + std::to_string(i) + "]"));
  const core::Json& ls = core::require_field(j, "lineage", where);
  for (const core::Json& l : ls) {
    if (!l.is_array() || l.size() != 4) throw InputError(where + ".lineage", "expected [4]");
    s.lineage.push_back(
        MutationRecord{l[0].get<int>(), l[1].get<int>(), l[2].get<bool>(), l[3].get<double>()});
  }
  finish_state(s, candidate_bits, w);
  return s;
}

core::Json history_to_json(const std::vector<IterationRecord>& h) {
  core::Json a = core::Json::array();
  for (const IterationRecord& r : h)
    a.push_back({{"iteration", r.iteration},
                 {"best_objective", r.best_objective},
                 {"best_bits", r.best_bits},
                 {"best_successes", r.best_successes},
                 {"evaluations", r.evaluations},
                 {"elapsed_s", r.elapsed},
                 {"evaluations_per_s", r.evaluations_per_second}});
  return a;
}

// Strict order of the pool: objective, then more constraints, then the bits (deterministic).
bool better(const EvaluatedState& a, const EvaluatedState& b) {
  if (a.objective != b.objective) return a.objective > b.objective;
  if (a.set_bits != b.set_bits) return a.set_bits > b.set_bits;
  return a.bits > b.bits;
}

}  // namespace

std::unique_ptr<BatchRunner> make_thread_runner(const StateEvaluator& evaluator, int threads) {
  return std::make_unique<ThreadRunner>(evaluator, threads);
}

double objective(const std::vector<ProblemOutcome>& outcomes, int set_bits, int candidate_bits,
                 const ObjectiveWeights& w) {
  const double fraction = candidate_bits > 0
                              ? static_cast<double>(set_bits) / static_cast<double>(candidate_bits)
                              : 0.0;
  double sum = 0.0;
  for (const ProblemOutcome& o : outcomes)
    sum += w.bits * fraction + w.subgoal * o.subgoals_reached + w.success * (o.success ? 1.0 : 0.0);
  return sum;
}

std::vector<double> failure_rates(const EvaluatedState& state, const std::vector<int>& candidates) {
  std::unordered_map<int, std::size_t> index;
  for (std::size_t i = 0; i < candidates.size(); ++i) index[candidates[i]] = i;
  std::vector<double> attempts(candidates.size(), 0.0), failures(candidates.size(), 0.0);
  for (const ProblemOutcome& o : state.outcomes) {
    if (o.success) continue;
    for (const auto& [id, af] : o.statistics) {
      const auto it = index.find(id);
      if (it == index.end()) continue;
      attempts[it->second] += af.first;
      failures[it->second] += af.second;
    }
  }
  std::vector<double> rate(candidates.size(), 0.0);
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (state.bits[i] && attempts[i] > 0) rate[i] = failures[i] / attempts[i];
  return rate;
}

EvaluatedState mutate(const EvaluatedState& parent, const std::vector<int>& candidates,
                      const SearchOptions& options, int iteration, std::uint64_t rng_seed) {
  EvaluatedState child;
  child.bits = parent.bits;
  child.lineage = parent.lineage;
  std::mt19937_64 rng(rng_seed);
  if (!parent.all_success) {
    std::vector<double> w = failure_rates(parent, candidates);
    for (int k = 0; k < options.clear_bits; ++k) {
      std::vector<std::size_t> set;
      double total = 0.0;
      for (std::size_t i = 0; i < child.bits.size(); ++i) {
        if (!child.bits[i]) continue;
        set.push_back(i);
        total += w[i];
      }
      if (set.empty()) break;
      std::size_t pick = set.front();
      if (total > 0.0) {
        double u = std::uniform_real_distribution<double>(0.0, total)(rng);
        pick = set.back();
        for (std::size_t i : set) {
          if (w[i] <= 0.0) continue;
          if (u < w[i]) {
            pick = i;
            break;
          }
          u -= w[i];
        }
        // Rounding can leave u just above the last weight: take the last positive one.
        if (w[pick] <= 0.0)
          for (auto it = set.rbegin(); it != set.rend(); ++it)
            if (w[*it] > 0.0) {
              pick = *it;
              break;
            }
      } else {
        pick = set[std::uniform_int_distribution<std::size_t>(0, set.size() - 1)(rng)];
      }
      child.bits[pick] = false;
      child.lineage.push_back(MutationRecord{iteration, candidates[pick], false, w[pick]});
      w[pick] = 0.0;
    }
  } else {
    for (int k = 0; k < options.set_bits; ++k) {
      std::vector<std::size_t> cleared;
      for (std::size_t i = 0; i < child.bits.size(); ++i)
        if (!child.bits[i]) cleared.push_back(i);
      if (cleared.empty()) break;
      const std::size_t pick =
          cleared[std::uniform_int_distribution<std::size_t>(0, cleared.size() - 1)(rng)];
      child.bits[pick] = true;
      child.lineage.push_back(MutationRecord{iteration, candidates[pick], true, 0.0});
    }
  }
  child.set_bits = count_bits(child.bits);
  return child;
}

std::uint64_t evaluation_seed(std::uint64_t search_seed, const std::vector<bool>& bits,
                              int problem) {
  std::uint64_t h = splitmix(search_seed ^ 0x5851F42D4C957F2DULL);
  std::uint64_t word = 0;
  for (std::size_t i = 0; i < bits.size(); ++i) {
    if (bits[i]) word |= 1ULL << (i % 64);
    if (i % 64 == 63 || i + 1 == bits.size()) {
      h = splitmix(h ^ word);
      word = 0;
    }
  }
  h = splitmix(h ^ static_cast<std::uint64_t>(bits.size()));
  return splitmix(h ^ (static_cast<std::uint64_t>(problem) + 1)) % 4294967291ULL + 1;
}

EvaluatedState evaluate_state(const std::vector<bool>& bits, const std::vector<int>& candidates,
                              BatchRunner& runner, int problem_count,
                              const SearchOptions& options) {
  std::vector<Job> jobs;
  const std::vector<int> ids = active_ids(bits, candidates);
  for (int p = 0; p < problem_count; ++p)
    jobs.push_back(Job{ids, p, evaluation_seed(options.seed, bits, p)});
  EvaluatedState s;
  s.bits = bits;
  s.outcomes = runner.run(jobs);
  finish_state(s, static_cast<int>(candidates.size()), options.weights);
  return s;
}

namespace {

void validate(const std::vector<int>& candidates, int problem_count, const SearchOptions& o) {
  const std::string where = "generalize options";
  if (candidates.empty()) throw InputError(where, "no candidate constraints to search over");
  if (std::set<int>(candidates.begin(), candidates.end()).size() != candidates.size())
    throw InputError(where, "duplicate candidate constraint ids");
  if (problem_count <= 0) throw InputError(where, "no training problems");
  if (o.population < 1) throw InputError(where, "population must be >= 1");
  if (o.max_iterations < 1) throw InputError(where, "max_iterations must be >= 1");
  if (o.stall_iterations < 1) throw InputError(where, "stall_iterations must be >= 1");
  if (!(o.time_limit > 0.0)) throw InputError(where, "time_limit must be > 0 [s]");
  if (o.clear_bits < 1 || o.set_bits < 1)
    throw InputError(where, "clear_bits and set_bits must be >= 1");
  if (o.resume && o.checkpoint.empty()) throw InputError(where, "resume needs a checkpoint file");
}

struct SearchData {
  int iteration = 0;
  int stall = 0;
  double elapsed_before = 0.0;  // [s] of earlier runs (resume)
  int evaluations = 0;
  int time_limited = 0;
  EvaluatedState initial, best;
  std::vector<EvaluatedState> population;
  std::vector<IterationRecord> history;
};

core::Json options_fingerprint(const std::vector<int>& candidates, int problem_count,
                               const SearchOptions& o) {
  return {{"candidates", candidates},
          {"fixed", o.fixed_ids},
          {"problems", problem_count},
          {"seed", o.seed},
          {"population", o.population},
          {"selection", o.selection == Selection::walk ? "walk" : "plus"},
          {"clear_bits", o.clear_bits},
          {"set_bits", o.set_bits},
          {"weights", {o.weights.bits, o.weights.subgoal, o.weights.success}}};
}

void write_checkpoint(const SearchData& d, const std::vector<int>& candidates, int problem_count,
                      const SearchOptions& o, double elapsed) {
  core::Json population = core::Json::array();
  for (const EvaluatedState& s : d.population) population.push_back(state_to_json(s));
  const core::Json j = {{"format", kCheckpointFormat},
                        {"version", kCheckpointVersion},
                        {"fingerprint", options_fingerprint(candidates, problem_count, o)},
                        {"iteration", d.iteration},
                        {"stall", d.stall},
                        {"elapsed_s", elapsed},
                        {"evaluations", d.evaluations},
                        {"time_limited_outcomes", d.time_limited},
                        {"initial", state_to_json(d.initial)},
                        {"best", state_to_json(d.best)},
                        {"population", population},
                        {"history", history_to_json(d.history)}};
  core::write_json_file_atomic(j, o.checkpoint);
}

using core::require_field;

SearchData read_checkpoint(const std::vector<int>& candidates, int problem_count,
                           const SearchOptions& o) {
  const std::string file = o.checkpoint.string();
  const core::Json j = core::read_json_file(o.checkpoint);
  if (!j.is_object() || j.value("format", "") != kCheckpointFormat)
    throw InputError(file, std::string("not a ") + kCheckpointFormat + " file");
  if (j.value("version", 0) != kCheckpointVersion)
    throw InputError(file + ": version", "expected " + std::to_string(kCheckpointVersion));
  if (core::require_field(j, "fingerprint", file) !=
      options_fingerprint(candidates, problem_count, o))
    throw InputError(file + ": fingerprint",
                     "the checkpoint was written by a search with other candidates, problems, "
                     "kept constraints, seed, population, selection, mutation sizes or weights");
  const int n = static_cast<int>(candidates.size());
  SearchData d;
  d.iteration = require_field(j, "iteration", file).get<int>();
  d.stall = require_field(j, "stall", file).get<int>();
  d.elapsed_before = require_field(j, "elapsed_s", file).get<double>();
  d.evaluations = require_field(j, "evaluations", file).get<int>();
  d.time_limited = require_field(j, "time_limited_outcomes", file).get<int>();
  d.initial = state_from_json(require_field(j, "initial", file), candidates.size(),
                              file + ": initial", n, o.weights);
  d.best = state_from_json(require_field(j, "best", file), candidates.size(), file + ": best", n,
                           o.weights);
  const core::Json& pop = require_field(j, "population", file);
  for (std::size_t i = 0; i < pop.size(); ++i)
    d.population.push_back(state_from_json(
        pop[i], candidates.size(), file + ": population[" + std::to_string(i) + "]", n, o.weights));
  for (const core::Json& h : require_field(j, "history", file))
    d.history.push_back(
        IterationRecord{h.at("iteration").get<int>(), h.at("best_objective").get<double>(),
                        h.at("best_bits").get<int>(), h.at("best_successes").get<int>(),
                        h.at("evaluations").get<int>(), h.at("elapsed_s").get<double>(),
                        h.at("evaluations_per_s").get<double>()});
  return d;
}

}  // namespace

SearchResult run_search(const std::vector<int>& candidates, BatchRunner& runner, int problem_count,
                        const SearchOptions& o) {
  validate(candidates, problem_count, o);
  const auto t0 = Clock::now();
  const int n = static_cast<int>(candidates.size());
  SearchData d;
  const auto elapsed = [&] {
    return d.elapsed_before + std::chrono::duration<double>(Clock::now() - t0).count();
  };
  // Evaluations of this call, by bits: a state is planned once (its runs are deterministic).
  std::map<std::vector<bool>, std::vector<ProblemOutcome>> cache;

  if (o.resume && fs::exists(o.checkpoint)) {
    d = read_checkpoint(candidates, problem_count, o);
  } else {
    d.initial = evaluate_state(std::vector<bool>(candidates.size(), true), candidates, runner,
                               problem_count, o);
    d.evaluations += problem_count;
    for (const ProblemOutcome& x : d.initial.outcomes) d.time_limited += x.hit_time_limit;
    d.best = d.initial;
    d.population = {d.initial};
  }
  for (const EvaluatedState& s : d.population) cache[s.bits] = s.outcomes;

  SearchResult r;
  r.candidates = candidates;
  int iterations_this_call = 0;
  while (true) {
    if (d.best.all_success && d.best.set_bits == n) {
      r.stop_reason = "optimum";  // every candidate kept and every problem solved
      break;
    }
    if (d.iteration >= o.max_iterations) {
      r.stop_reason = "iterations";
      break;
    }
    if (d.stall >= o.stall_iterations) {
      r.stop_reason = "stall";
      break;
    }
    if (elapsed() >= o.time_limit) {
      r.stop_reason = "time";
      break;
    }
    if (o.abort_after_iterations > 0 && iterations_this_call >= o.abort_after_iterations) {
      r.stop_reason = "aborted";
      break;
    }
    ++d.iteration;
    ++iterations_this_call;

    // Offspring: `population` children, round robin over the parents, each mutation with its
    // own generator seeded from (seed, iteration, child).
    std::vector<EvaluatedState> children;
    for (int k = 0; k < o.population; ++k) {
      const EvaluatedState& parent =
          d.population[static_cast<std::size_t>(k) % d.population.size()];
      const std::uint64_t s = splitmix(
          splitmix(o.seed) ^ splitmix(static_cast<std::uint64_t>(d.iteration) * 1000003ULL + k));
      children.push_back(mutate(parent, candidates, o, d.iteration, s));
    }
    // Plan the children not seen before (one job per problem), all in one batch.
    std::vector<Job> jobs;
    std::vector<std::vector<bool>> pending;
    for (const EvaluatedState& c : children) {
      if (cache.count(c.bits) || std::find(pending.begin(), pending.end(), c.bits) != pending.end())
        continue;
      pending.push_back(c.bits);
      const std::vector<int> ids = active_ids(c.bits, candidates);
      for (int p = 0; p < problem_count; ++p)
        jobs.push_back(Job{ids, p, evaluation_seed(o.seed, c.bits, p)});
    }
    const std::vector<ProblemOutcome> outcomes = runner.run(jobs);
    for (std::size_t i = 0; i < pending.size(); ++i) {
      std::vector<ProblemOutcome> os(outcomes.begin() + static_cast<long>(i) * problem_count,
                                     outcomes.begin() + static_cast<long>(i + 1) * problem_count);
      for (const ProblemOutcome& x : os) d.time_limited += x.hit_time_limit;
      cache[pending[i]] = std::move(os);
    }
    d.evaluations += static_cast<int>(jobs.size());
    for (EvaluatedState& c : children) {
      c.outcomes = cache.at(c.bits);
      finish_state(c, n, o.weights);
    }

    const EvaluatedState* best_child = nullptr;
    for (const EvaluatedState& c : children)
      if (best_child == nullptr || better(c, *best_child)) best_child = &c;
    const bool improved = best_child->bits != d.best.bits && better(*best_child, d.best);
    if (improved) d.best = *best_child;
    if (o.selection == Selection::walk) {
      // Every state moves to its mutant (child k is the mutant of state k mod size).
      d.population = std::move(children);
    } else {
      // (mu + lambda) selection of distinct states.
      std::vector<EvaluatedState> pool = d.population;
      pool.insert(pool.end(), children.begin(), children.end());
      std::stable_sort(pool.begin(), pool.end(), better);
      std::vector<EvaluatedState> next;
      for (EvaluatedState& s : pool) {
        if (static_cast<int>(next.size()) >= o.population) break;
        bool seen = false;
        for (const EvaluatedState& t : next) seen = seen || t.bits == s.bits;
        if (!seen) next.push_back(std::move(s));
      }
      d.population = std::move(next);
    }
    d.stall = improved ? 0 : d.stall + 1;
    const double t = elapsed();
    IterationRecord rec{d.iteration,
                        d.best.objective,
                        d.best.set_bits,
                        d.best.successes,
                        d.evaluations,
                        t,
                        t > 0 ? d.evaluations / t : 0.0};
    d.history.push_back(rec);
    if (!o.checkpoint.empty()) write_checkpoint(d, candidates, problem_count, o, t);
    if (o.on_iteration) o.on_iteration(rec);
  }
  r.initial = d.initial;
  r.best = d.best;
  r.history = d.history;
  r.iterations = d.iteration;
  r.evaluations = d.evaluations;
  r.time_limited_outcomes = d.time_limited;
  r.wall_time = elapsed();
  r.finished = r.stop_reason != "aborted";
  return r;
}

core::Json to_json(const ProblemOutcome& o) {
  core::Json stats = core::Json::array();
  for (const auto& [id, af] : o.statistics) stats.push_back({id, af.first, af.second});
  return {{"success", o.success},
          {"subgoals_reached", o.subgoals_reached},
          {"subgoals_total", o.subgoals_total},
          {"planning_time_s", o.planning_time},
          {"hit_time_limit", o.hit_time_limit},
          {"message", o.message},
          {"statistics", stats}};
}

ProblemOutcome problem_outcome_from_json(const core::Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected an object");
  ProblemOutcome o;
  try {
    o.success = j.at("success").get<bool>();
    o.subgoals_reached = j.at("subgoals_reached").get<int>();
    o.subgoals_total = j.at("subgoals_total").get<int>();
    o.planning_time = j.at("planning_time_s").get<double>();
    o.hit_time_limit = j.at("hit_time_limit").get<bool>();
    o.message = j.at("message").get<std::string>();
    for (const core::Json& s : j.at("statistics"))
      o.statistics[s.at(0).get<int>()] = {s.at(1).get<int>(), s.at(2).get<int>()};
  } catch (const core::Json::exception& e) {
    throw InputError(where, std::string("malformed planning outcome: ") + e.what());
  }
  return o;
}

std::string bits_to_hex(const std::vector<bool>& bits) {
  static const char* kDigits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < bits.size(); i += 4) {
    int v = 0;
    for (std::size_t b = 0; b < 4 && i + b < bits.size(); ++b) v |= bits[i + b] ? (1 << b) : 0;
    s.push_back(kDigits[v]);
  }
  return s;
}

std::vector<bool> bits_from_hex(const std::string& hex, std::size_t size,
                                const std::string& where) {
  if (hex.size() != (size + 3) / 4)
    throw InputError(where, "expected " + std::to_string((size + 3) / 4) + " hex digits for " +
                                std::to_string(size) + " bits, got " + std::to_string(hex.size()));
  std::vector<bool> bits(size, false);
  for (std::size_t k = 0; k < hex.size(); ++k) {
    const char c = hex[k];
    int v;
    if (c >= '0' && c <= '9')
      v = c - '0';
    else if (c >= 'a' && c <= 'f')
      v = c - 'a' + 10;
    else
      throw InputError(where, std::string("not a hex digit: '") + c + "'");
    for (std::size_t b = 0; b < 4; ++b) {
      const std::size_t i = 4 * k + b;
      if (i < size) {
        bits[i] = (v >> b) & 1;
      } else if ((v >> b) & 1) {
        throw InputError(where, "bits beyond the candidate count are set");
      }
    }
  }
  return bits;
}

}  // namespace dexpbd::generalize
