#include "dexpbd/generalize/mpi_runner.hpp"

#include "dexpbd/core/error.hpp"

#ifdef DEXPBD_HAVE_MPI
#include <mpi.h>

#include <deque>
#include <string>
#include <vector>
#endif

namespace dexpbd::generalize {

#ifdef DEXPBD_HAVE_MPI

namespace {

constexpr int kTagJobs = 1;
constexpr int kTagResults = 2;
constexpr int kTagStop = 3;

void send_string(const std::string& s, int to, int tag) {
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
}

std::string receive_string(int from, int tag, MPI_Status& status) {
  MPI_Probe(from, tag, MPI_COMM_WORLD, &status);
  int n = 0;
  MPI_Get_count(&status, MPI_CHAR, &n);
  std::string s(static_cast<std::size_t>(n), '\0');
  MPI_Recv(s.data(), n, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  return s;
}

class MpiRunner final : public BatchRunner {
 public:
  MpiRunner(const MpiSession& session, int chunk) : session_(session), chunk_(chunk) {
    if (session.size() < 2)
      throw InputError("--mpi",
                       "needs at least 2 ranks (mpirun -np K, K >= 2): rank 0 holds the "
                       "population, the others plan");
  }
  ~MpiRunner() override {
    for (int r = 1; r < session_.size(); ++r) send_string("", r, kTagStop);
  }

  std::vector<ProblemOutcome> run(const std::vector<Job>& jobs) override {
    std::vector<ProblemOutcome> out(jobs.size());
    std::deque<std::pair<std::size_t, std::size_t>> chunks;  // [begin, end)
    for (std::size_t b = 0; b < jobs.size(); b += static_cast<std::size_t>(chunk_))
      chunks.emplace_back(b, std::min(jobs.size(), b + static_cast<std::size_t>(chunk_)));
    int busy = 0;
    const auto send_next = [&](int rank) {
      const auto [b, e] = chunks.front();
      chunks.pop_front();
      core::Json batch = core::Json::array();
      for (std::size_t i = b; i < e; ++i)
        batch.push_back({{"index", i},
                         {"active", jobs[i].active_ids},
                         {"problem", jobs[i].problem},
                         {"seed", jobs[i].seed}});
      send_string(batch.dump(), rank, kTagJobs);
      ++busy;
    };
    for (int r = 1; r < session_.size() && !chunks.empty(); ++r) send_next(r);
    while (busy > 0) {
      MPI_Status status;
      const core::Json results =
          core::Json::parse(receive_string(MPI_ANY_SOURCE, kTagResults, status));
      --busy;
      if (results.is_object() && results.contains("error"))
        throw std::runtime_error("rank " + std::to_string(status.MPI_SOURCE) + ": " +
                                 results["error"].get<std::string>());
      for (const core::Json& r : results)
        out[r.at("index").get<std::size_t>()] = problem_outcome_from_json(
            r.at("outcome"), "rank " + std::to_string(status.MPI_SOURCE) + " result");
      if (!chunks.empty()) send_next(status.MPI_SOURCE);
    }
    return out;
  }
  std::string description() const override {
    return "MPI, " + std::to_string(session_.size() - 1) + " worker ranks";
  }

 private:
  const MpiSession& session_;
  int chunk_;
};

}  // namespace

bool mpi_available() { return true; }

MpiSession::MpiSession() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}

std::unique_ptr<BatchRunner> make_mpi_runner(const MpiSession& session, int chunk) {
  return std::make_unique<MpiRunner>(session, std::max(1, chunk));
}

void serve_mpi_jobs(const MpiSession& session, const StateEvaluator& evaluator, int threads) {
  (void)session;
  const std::unique_ptr<BatchRunner> local = make_thread_runner(evaluator, threads);
  while (true) {
    MPI_Status status;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    if (status.MPI_TAG == kTagStop) {
      receive_string(0, kTagStop, status);
      return;
    }
    const core::Json batch = core::Json::parse(receive_string(0, kTagJobs, status));
    core::Json results = core::Json::array();
    try {
      std::vector<Job> jobs;
      for (const core::Json& j : batch)
        jobs.push_back(Job{j.at("active").get<std::vector<int>>(), j.at("problem").get<int>(),
                           j.at("seed").get<std::uint64_t>()});
      const std::vector<ProblemOutcome> outs = local->run(jobs);
      for (std::size_t i = 0; i < outs.size(); ++i)
        results.push_back({{"index", batch[i].at("index")}, {"outcome", to_json(outs[i])}});
    } catch (const std::exception& e) {
      results = {{"error", e.what()}};
    }
    send_string(results.dump(), 0, kTagResults);
  }
}

#else  // no MPI in this build

bool mpi_available() { return false; }

MpiSession::MpiSession() {
  throw InputError("--mpi",
                   "this build has no MPI support (configure with Open MPI installed and "
                   "-DDEXPBD_WITH_MPI=ON)");
}
MpiSession::~MpiSession() = default;

std::unique_ptr<BatchRunner> make_mpi_runner(const MpiSession&, int) {
  throw InputError("--mpi", "this build has no MPI support");
}

void serve_mpi_jobs(const MpiSession&, const StateEvaluator&, int) {
  throw InputError("--mpi", "this build has no MPI support");
}

#endif

}  // namespace dexpbd::generalize
