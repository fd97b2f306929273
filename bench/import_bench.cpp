// Import throughput: a 60 s two-hand demonstration with three objects, recorded by the simulated
// devices (gloves at 90 Hz, a Fastrak with two stations, tactile gloves at 100 Hz, vision at
// 30 Hz), imported from its files: parsing, clock mapping, resampling onto 25 Hz, hand frames
// and contacts (hand capsules vs object meshes, objects vs each other and the table).
// Target (issue 3): faster than 20x real time on one core.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "dexpbd/capture/contacts.hpp"
#include "dexpbd/capture/hand_frames.hpp"
#include "dexpbd/capture/import.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/se3.hpp"

namespace fs = std::filesystem;
using namespace dexpbd;

namespace {

constexpr double kDuration = 60.0;
constexpr double kPi = 3.14159265358979323846;

// Both hands wander over three objects on a table for 60 s, the fingers opening and closing,
// the wrist 12 cm above a point 0-6 cm above an object's top: fingers graze the objects now
// and then (deep penetrations, which cost an extra FCL penetration query, are rare, as in a
// real demonstration).
class WanderScript final : public capture::synth::TaskScript {
 public:
  explicit WanderScript(core::ObjectLibrary& library) {
    for (core::HandSide side : {core::HandSide::kLeft, core::HandSide::kRight}) {
      capture::synth::TrueHandInfo info;
      info.hand.side = side;
      info.force_channels = {
          "thumb_distal",   "index_distal", "middle_distal",  "ring_distal",     "little_distal",
          "thumb_proximal", "index_middle", "index_proximal", "middle_proximal", "palm"};
      hands_.push_back(info);
      const core::KinematicModel model = core::build_human_hand(info.hand);
      lower_.push_back(model.lower_limits());
      upper_.push_back(model.upper_limits());
    }
    const std::vector<std::pair<std::string, std::string>> objects = {
        {"spoon", "031_spoon"}, {"mug", "025_mug"}, {"mustard", "006_mustard_bottle"}};
    for (std::size_t i = 0; i < objects.size(); ++i) {
      objects_.push_back({objects[i].first, objects[i].second});
      const auto model = library.get(objects[i].second);
      Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
      // Resting on the table (top at z = 0) at its lowest vertex.
      X_WO.translation() =
          Eigen::Vector3d(0.45 + 0.12 * static_cast<double>(i), -0.2 + 0.2 * static_cast<double>(i),
                          -model->mesh->bounds().first.z());
      X_WO_.push_back(X_WO);
      // Above the centre of mass at the height of the object's top.
      Eigen::Vector3d top = X_WO * model->frame("com").X_OF.translation();
      top.z() = (X_WO * model->mesh->bounds().second).z();
      tops_.push_back(top);
    }
    segments_.push_back({"wander", 0.0, kDuration, {}});
  }
  std::string task() const override { return "bench-wander"; }
  double duration() const override { return kDuration; }
  capture::synth::TrueState state(double t) const override {
    capture::synth::TrueState s;
    for (std::size_t h = 0; h < 2; ++h) {
      const double phase = static_cast<double>(h) * kPi / 3.0;
      const double c = 0.5 - 0.5 * std::cos(0.9 * t + phase);
      s.q.push_back(lower_[h] + 0.6 * c * (upper_[h] - lower_[h]));
      // Hover from object to object, 3 cm above each top on average.
      const double u = 0.05 * t + 0.4 * static_cast<double>(h);
      const double x = u - std::floor(u);
      const std::size_t i = static_cast<std::size_t>(3.0 * x) % 3;
      Eigen::Vector3d p =
          tops_[i] + Eigen::Vector3d(0.02 * std::sin(2.0 * t), 0.02 * std::cos(1.7 * t),
                                     0.03 + 0.03 * std::sin(1.3 * t + phase));
      const Eigen::Quaterniond q(
          Eigen::AngleAxisd(0.3 * std::sin(0.5 * t), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(kPi / 2.0, Eigen::Vector3d::UnitY()));
      s.X_WWrist.push_back(core::make_pose(p + Eigen::Vector3d(0.0, 0.0, 0.12), q));
      s.forces.push_back(Eigen::VectorXd::Constant(10, 2.0 * c));
    }
    s.X_WO = X_WO_;
    return s;
  }
  const std::vector<capture::synth::TrueHandInfo>& hands() const override { return hands_; }
  const std::vector<capture::synth::TrueObjectInfo>& objects() const override { return objects_; }
  const core::SceneTable& table() const override { return table_; }
  const std::vector<core::SceneObstacle>& obstacles() const override { return obstacles_; }
  const std::vector<capture::synth::TrueSegment>& segments() const override { return segments_; }
  core::Json parameters() const override { return core::Json::object(); }

 private:
  std::vector<capture::synth::TrueHandInfo> hands_;
  std::vector<capture::synth::TrueObjectInfo> objects_;
  std::vector<Eigen::VectorXd> lower_, upper_;
  std::vector<Eigen::Isometry3d> X_WO_;
  std::vector<Eigen::Vector3d> tops_;
  core::SceneTable table_;
  std::vector<core::SceneObstacle> obstacles_;
  std::vector<capture::synth::TrueSegment> segments_;
};

const fs::path kObjects = fs::path(DEXPBD_DATASETS_DIR) / "objects";

// The recorded session, written once per process.
const fs::path& session_file() {
  static const fs::path path = [] {
    const fs::path dir = fs::temp_directory_path() / "dexpbd_import_bench";
    fs::remove_all(dir);
    core::ObjectLibrary library(kObjects);
    const WanderScript script(library);
    capture::synth::SynthOptions options;
    options.objects_root = kObjects;
    options.seed = 7;
    return capture::synth::record_demo(script, "bench-wander_000", 0, options, library, dir)
        .session;
  }();
  return path;
}

void report(benchmark::State& state, const capture::Demonstration& demo, double seconds) {
  state.counters["recording_s"] = demo.t.back();
  state.counters["samples"] = static_cast<double>(demo.num_samples());
  state.counters["contacts"] = static_cast<double>(demo.contacts.size());
  state.counters["x_real_time"] = demo.t.back() / seconds;
  state.counters["samples_per_s"] = static_cast<double>(demo.num_samples()) / seconds;
}

// Imports the recording every iteration (with or without contacts) and reports the rates.
void time_import(benchmark::State& state, bool contacts) {
  capture::ImportOptions options;
  options.objects_root = kObjects;
  options.contacts = contacts;
  const fs::path& session = session_file();
  capture::Demonstration demo;
  double total = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    demo = capture::import_session_file(session, options);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(demo.t.data());
  }
  report(state, demo, total / static_cast<double>(state.iterations()));
}

// The whole import, as `dexpbd import` runs it.
void BM_ImportWithContacts(benchmark::State& state) { time_import(state, true); }
BENCHMARK(BM_ImportWithContacts)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Parsing + synchronisation only (no contacts): the share of the device logs.
void BM_ImportWithoutContacts(benchmark::State& state) { time_import(state, false); }
BENCHMARK(BM_ImportWithoutContacts)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Hand frames through the hand model for both hands (what later stages call on a demo).
void BM_HandFrames(benchmark::State& state) {
  capture::ImportOptions options;
  options.objects_root = kObjects;
  options.contacts = false;
  const capture::Demonstration demo = capture::import_session_file(session_file(), options);
  for (auto _ : state) {
    for (const capture::HandTrack& h : demo.hands) {
      auto frames = capture::hand_frames(h);
      benchmark::DoNotOptimize(frames.size());
    }
  }
  state.counters["samples"] = static_cast<double>(demo.num_samples());
}
BENCHMARK(BM_HandFrames)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
