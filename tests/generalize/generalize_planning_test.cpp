// The generalisation with real planning (generalize/planning_evaluator.hpp) on a hand-written
// strategy graph with a known answer, in the bundled table scene: the right wrist is to reach a
// pose next to the mustard bottle (three consistent constraints: two position regions relative
// to the bottle, the orientation in the world) and also holds an incidental position constraint
// relative to the spoon, as if learned from demonstrations where the spoon never moved. In the
// test problems the bottle moves a little and the spoon 15-20 cm, so the spoon constraint is
// inconsistent with the others: the search must remove it and keep the three others, and the
// held-out success must rise from 0 to all. Also: thread-count independence with planning, the
// command line (`dexpbd problems`/`generalize`) under kill -9 + --resume and under mpirun.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/se3.hpp"
#include "dexpbd/generalize/planning_evaluator.hpp"
#include "dexpbd/generalize/problems.hpp"
#include "dexpbd/generalize/search.hpp"
#include "known_world.hpp"

namespace dexpbd::generalize {
namespace {

namespace fs = std::filesystem;
using known::kSpoonConstraint;
using known::World;
using known::world;

PlanningEvaluatorOptions fast() {
  PlanningEvaluatorOptions o;
  o.planning.goal_rounds = 3;
  return o;
}

SearchOptions search_options() {
  SearchOptions o;
  o.population = 3;
  o.stall_iterations = 4;
  o.max_iterations = 30;
  o.seed = 2;
  return o;
}

TEST(GeneralizePlanning, RemovesTheInconsistentConstraintAndHeldOutSuccessRises) {
  const World& w = world();
  const PlanningEvaluator train(w.graph, w.train, *w.objects, fast());
  const PlanningEvaluator held(w.graph, w.held, *w.objects, fast());
  const std::vector<int> candidates = {1, 2, 3, 4, 10};
  const auto runner = make_thread_runner(train, 2);
  const SearchResult r = run_search(candidates, *runner, 3, search_options());
  EXPECT_EQ(r.time_limited_outcomes, 0);
  EXPECT_EQ(r.initial.successes, 0);  // the learned model fails every test problem
  EXPECT_TRUE(r.best.all_success);
  EXPECT_EQ(r.best.bits, (std::vector<bool>{true, true, true, false, true}))
      << "kept " << bits_to_hex(r.best.bits);
  // The removal is in the best state's lineage, with the statistics that chose it.
  bool removed = false;
  for (const MutationRecord& m : r.best.lineage)
    removed = removed || (!m.set && m.constraint_id == kSpoonConstraint && m.failure_rate > 0);
  EXPECT_TRUE(removed);
  const auto held_runner = make_thread_runner(held, 2);
  const EvaluatedState before =
      evaluate_state(r.initial.bits, candidates, *held_runner, 3, search_options());
  const EvaluatedState after =
      evaluate_state(r.best.bits, candidates, *held_runner, 3, search_options());
  EXPECT_EQ(before.successes, 0);
  EXPECT_EQ(after.successes, 3);

  // Planning outcomes depend on the seed only: one thread gives the same search.
  const auto one = make_thread_runner(train, 1);
  const SearchResult s = run_search(candidates, *one, 3, search_options());
  EXPECT_EQ(s.best.bits, r.best.bits);
  ASSERT_EQ(s.history.size(), r.history.size());
  for (std::size_t i = 0; i < s.history.size(); ++i)
    EXPECT_EQ(s.history[i].best_objective, r.history[i].best_objective) << "iteration " << i;
  EXPECT_EQ(s.evaluations, r.evaluations);
}

// Ids in PlanningEvaluatorOptions::always_active (dexpbd generalize --keep) take part in every
// run besides the state's: the known answer plans until the inconsistent constraint is kept.
TEST(GeneralizePlanning, AlwaysActiveConstraintsTakePartInEveryRun) {
  const World& w = world();
  const std::vector<int> candidates = {1, 2, 3, 10};
  const std::vector<bool> all(candidates.size(), true);
  const PlanningEvaluator free(w.graph, w.train, *w.objects, fast());
  PlanningEvaluatorOptions keep = fast();
  keep.always_active = {kSpoonConstraint};
  const PlanningEvaluator kept(w.graph, w.train, *w.objects, keep);
  const auto a = make_thread_runner(free, 2);
  const auto b = make_thread_runner(kept, 2);
  EXPECT_EQ(evaluate_state(all, candidates, *a, 3, search_options()).successes, 3);
  const EvaluatedState with = evaluate_state(all, candidates, *b, 3, search_options());
  EXPECT_EQ(with.successes, 0);
  bool planned = false;  // the kept constraint appears in the planner's statistics
  for (const ProblemOutcome& o : with.outcomes)
    planned = planned || o.statistics.count(kSpoonConstraint);
  EXPECT_TRUE(planned);
}

// ------------------------------------------------------------------------------ command line

int run(const std::string& command) { return std::system(command.c_str()); }

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class GeneralizeCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dexpbd_generalize_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const World& w = world();
    constraints::save_strategy_graph(w.graph, dir_ / "graph.json");
    save_problems(w.train, dir_ / "train.json");
    save_problems(w.held, dir_ / "held.json");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string command(const std::string& out, const std::string& extra = {}) const {
    return std::string(DEXPBD_BINARY) + " generalize " + (dir_ / "graph.json").string() +
           " --tests " + (dir_ / "train.json").string() + " --holdout " +
           (dir_ / "held.json").string() + " -o " + (dir_ / (out + ".json")).string() +
           " --report " + (dir_ / (out + "_report.json")).string() +
           " --population 3 --stall 4 --max-iterations 30 --seed 2 --rounds 3 " + extra;
  }
  fs::path dir_;
};

TEST_F(GeneralizeCli, KillNineThenResumeGivesTheUninterruptedResult) {
  ASSERT_EQ(run(command("full", "--threads 2") + " > /dev/null"), 0);
  const core::Json full = core::read_json_file(dir_ / "full_report.json");
  EXPECT_EQ(full["holdout"]["before"]["successes"], 0);
  EXPECT_EQ(full["holdout"]["after"]["successes"], 3);
  ASSERT_FALSE(full["removed"].empty());
  EXPECT_EQ(full["removed"][0]["id"], kSpoonConstraint);
  EXPECT_GT(full["removed"][0]["removed"]["failure_rate"].get<double>(), 0.0);

  // The same run, killed with SIGKILL as soon as its first checkpoint is on disk.
  const fs::path ckpt = dir_ / "search.ckpt";
  const std::string cmd = command("resumed", "--threads 2 --checkpoint " + ckpt.string());
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd + " > /dev/null 2>&1").c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(ckpt) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  // `exec`: pid is dexpbd itself.
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(fs::exists(ckpt));
  const int at_kill = core::read_json_file(ckpt)["iteration"].get<int>();
  EXPECT_LT(at_kill, full["iterations"].get<int>()) << "the run finished before the kill";
  EXPECT_FALSE(fs::exists(dir_ / "resumed.json"));
  ASSERT_EQ(run(cmd + " --resume > /dev/null"), 0);
  EXPECT_EQ(slurp(dir_ / "resumed.json"), slurp(dir_ / "full.json"));
  const core::Json resumed = core::read_json_file(dir_ / "resumed_report.json");
  EXPECT_EQ(resumed["kept"], full["kept"]);
  EXPECT_EQ(resumed["iterations"], full["iterations"]);
  EXPECT_EQ(resumed["objective_per_iteration"].size(), full["objective_per_iteration"].size());
}

TEST_F(GeneralizeCli, MpiRanksGiveTheThreadsResult) {
  if (run("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
  ASSERT_EQ(run(command("threads", "--threads 1") + " > /dev/null"), 0);
  // Open MPI refuses root without these; loopback only, two ranks on this machine.
  const std::string mpirun =
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,tcp "
      "OMPI_MCA_btl_tcp_if_include=lo OMPI_MCA_oob_tcp_if_include=lo mpirun --oversubscribe -np 2 ";
  ASSERT_EQ(run(mpirun + command("mpi", "--threads 1 --mpi") + " > /dev/null"), 0);
  EXPECT_EQ(slurp(dir_ / "mpi.json"), slurp(dir_ / "threads.json"));
  const core::Json a = core::read_json_file(dir_ / "threads_report.json");
  const core::Json b = core::read_json_file(dir_ / "mpi_report.json");
  EXPECT_EQ(b["runner"], "mpi");
  EXPECT_EQ(b["ranks"], 2);
  EXPECT_EQ(a["kept"], b["kept"]);
  EXPECT_EQ(a["objective_per_iteration"].size(), b["objective_per_iteration"].size());
  EXPECT_EQ(a["holdout"]["after"]["successes"], b["holdout"]["after"]["successes"]);
}

TEST_F(GeneralizeCli, ProblemsCommandAndInputErrors) {
  const std::string bin = DEXPBD_BINARY;
  ASSERT_EQ(run(bin + " problems --task spoon-lift --count 5 --seed 3 --obstacles -o " +
                (dir_ / "p.json").string() + " --holdout 4 --holdout-output " +
                (dir_ / "h.json").string() + " > /dev/null"),
            0);
  const ProblemSet p = load_problems(dir_ / "p.json");
  const ProblemSet h = load_problems(dir_ / "h.json");
  EXPECT_EQ(p.problems.size(), 5u);
  EXPECT_EQ(h.problems.size(), 4u);
  EXPECT_FALSE(p.problems[0].X_WO.at("spoon").isApprox(h.problems[0].X_WO.at("spoon")));
  EXPECT_FALSE(p.problems[0].obstacles.empty());
  // Bad input: exit 2 with the file named.
  std::ofstream(dir_ / "bad.json") << R"({"format": "dexpbd.problems", "version": 7})";
  const std::string out = (dir_ / "err.txt").string();
  EXPECT_EQ(WEXITSTATUS(run(bin + " generalize " + (dir_ / "graph.json").string() + " --tests " +
                            (dir_ / "bad.json").string() + " -o " + (dir_ / "x.json").string() +
                            " 2> " + out)),
            2);
  EXPECT_NE(slurp(out).find("bad.json"), std::string::npos) << slurp(out);
  EXPECT_EQ(WEXITSTATUS(run(bin + " problems --task juggling --count 2 -o " +
                            (dir_ / "j.json").string() + " 2> " + out)),
            2);
  EXPECT_NE(slurp(out).find("juggling"), std::string::npos) << slurp(out);
}

}  // namespace
}  // namespace dexpbd::generalize
