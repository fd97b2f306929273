// The simulated sensory environment (`dexpbd synth`): a scripted human teacher performs a task
// with the human hand model and the YCB meshes, and simulated devices record it. Writes, per
// demonstration, the raw device logs in the formats of devices.hpp, a session file
// (session.hpp) and the ground truth (true frames, contacts, segment boundaries). See
// docs/synth.md.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::capture::synth {

/// The tasks the teacher can perform: "spoon-lift", "bottle-open", "bottle-fridge".
const std::vector<std::string>& task_names();

/// A subgoal of the script: [begin_s, end_s) on the session clock. Boundaries are instants where
/// the teacher's hands rest (finger, force and wrist velocities zero).
struct TrueSegment {
  std::string name;  ///< e.g. "reach", "press_bowl", "grasp_handle"
  double begin_s = 0.0;
  double end_s = 0.0;
  /// Contacts the script establishes during the segment, as (a, b) model names
  /// ("right.index_distal", "spoon", "table", ...), for tests and documentation.
  std::vector<std::pair<std::string, std::string>> intended_contacts;
};

struct TrueHandInfo {
  core::HumanHandParameters hand;  ///< side, dimensions (name_prefix empty)
  /// Tactile channel -> hand link (kTactileChannels entries, e.g. "index_distal").
  std::vector<std::string> force_channels;
};

struct TrueObjectInfo {
  std::string name;       ///< instance name, e.g. "spoon"
  std::string object_id;  ///< e.g. "031_spoon"
};

/// The true world at one instant.
struct TrueState {
  std::vector<Eigen::VectorXd> q;           ///< per hand: 20 joint angles [rad]
  std::vector<Eigen::Isometry3d> X_WWrist;  ///< per hand
  std::vector<Eigen::VectorXd> forces;      ///< per hand: kTactileChannels forces [N] (>= 0)
  std::vector<Eigen::Isometry3d> X_WO;      ///< per object
};

/// A scripted demonstration: a continuous-time motion of hands and objects, kinematic (object
/// motion follows from the contacts the script keeps, e.g. the spoon pivots about its bowl's
/// edge while the fingertip presses). state(t) is defined on [0, duration()] and is smooth
/// (continuous velocities); it is deterministic (all variation drawn at construction).
class TaskScript {
 public:
  virtual ~TaskScript() = default;
  virtual std::string task() const = 0;
  virtual double duration() const = 0;  ///< [s]
  virtual TrueState state(double t) const = 0;
  virtual const std::vector<TrueHandInfo>& hands() const = 0;
  virtual const std::vector<TrueObjectInfo>& objects() const = 0;
  virtual const core::SceneTable& table() const = 0;
  virtual const std::vector<core::SceneObstacle>& obstacles() const = 0;
  virtual const std::vector<TrueSegment>& segments() const = 0;
  /// Task parameters drawn for this demonstration (placements, speed factor, door angle, ...),
  /// written to the ground truth.
  virtual core::Json parameters() const = 0;
};

/// Builds the script of demonstration `index` of `task` with natural variation (object placement,
/// speed, hand path, grasp) drawn from `rng`. Object meshes/frames come from `objects`.
/// Throws InputError for an unknown task (listing the known ones).
std::unique_ptr<TaskScript> make_task_script(const std::string& task, int index,
                                             std::mt19937_64& rng, core::ObjectLibrary& objects);

/// Sensor models (defaults and their sources: docs/synth.md#sensor-models).
struct SensorOptions {
  enum class GloveFormat { kRaw, kExport };
  enum class TrackerFormat { kAuto, kFastrak, kLiberty };

  // Data glove (CyberGlove II: 22 sensors, resolution < 1 deg, 90 Hz).
  double glove_rate_hz = 90.0;
  double glove_noise_counts = 0.6;    ///< RMS, before quantisation to integer counts
  double glove_cross_coupling = 0.3;  ///< thumb rotation bleeding into the abduction sensor
  GloveFormat right_glove = GloveFormat::kRaw;    ///< raw log + calibration JSON
  GloveFormat left_glove = GloveFormat::kExport;  ///< calibrated export + ".header"
  // Wrist trackers.
  /// kAuto: Liberty CSV for bottle-fridge, Fastrak ASCII for the other tasks.
  TrackerFormat tracker_format = TrackerFormat::kAuto;
  double tracker_rate_hz = 120.0;  ///< Fastrak update rate, shared by its stations (2: 60 Hz each)
  double liberty_rate_hz = 240.0;  ///< Liberty, per sensor
  double tracker_position_noise_m = 0.0008;  ///< RMS per axis (Fastrak spec: 0.08 cm)
  double tracker_angle_noise_rad = 0.15 * 3.14159265358979323846 / 180.0;  ///< RMS per axis
  double tracker_latency_s = 0.004;                                        ///< Fastrak: 4 ms
  // Tactile glove (FSR, 10-bit ADC).
  double tactile_rate_hz = 100.0;
  double tactile_hysteresis = 0.08;   ///< max relative excess of unloading over loading readings
  double tactile_noise_counts = 1.5;  ///< RMS ADC noise
  // Vision.
  double vision_rate_hz = 30.0;
  double vision_position_noise_m = 0.002;  ///< RMS per axis
  double vision_angle_noise_rad = 0.01;    ///< RMS per axis
  double vision_dropout = 0.05;            ///< probability a detection is missing
  double vision_latency_s = 0.033;
  /// A hand's palm closer than this to an object occludes it (0 disables occlusion).
  double vision_occlusion_radius_m = 0.15;
  double vision_occluded_dropout = 0.25;  ///< dropout probability while occluded
  // Clocks.
  double clock_jitter_s = 0.0005;    ///< host timestamp jitter (RMS)
  double clock_offset_max_s = 0.05;  ///< per-device clock offsets drawn in [-max, max]

  core::Json to_json() const;
};

struct SynthOptions {
  std::string task;
  int demos = 6;
  std::uint64_t seed = 1;
  std::filesystem::path objects_root;  ///< datasets/objects
  SensorOptions sensors;
  double rate_hz = 25.0;             ///< ground-truth timeline (and the sessions' import rate)
  double contact_threshold = 0.005;  ///< [m], the session's and the ground truth's
};

struct SynthDemo {
  std::string name;                          ///< e.g. "spoon-lift_000"
  std::filesystem::path directory;           ///< DIR/<name>
  std::filesystem::path session;             ///< DIR/<name>/session.json
  std::filesystem::path ground_truth;        ///< DIR/<name>/truth.json
  std::filesystem::path truth_demo;          ///< DIR/<name>/truth_demo.json
  std::vector<std::filesystem::path> files;  ///< every file written, in DIR/<name>
  double duration_s = 0.0;
};

/// Writes demonstration i (0-based) of the task into out_dir/<task>_<iii>/: session.json, the
/// device logs and calibrations it names, truth.json (segments, parameters) and truth_demo.json
/// (the noise-free Demonstration on the rate_hz timeline, with contacts). Each demonstration
/// draws from its own generator seeded from (seed, i), so demo i does not depend on how many
/// are generated. Files are written atomically. Throws InputError for an unknown task or
/// demos < 1. `on_demo` (optional) is called after each demonstration with it and the number done.
std::vector<SynthDemo> synthesize(
    const SynthOptions& options, const std::filesystem::path& out_dir,
    const std::function<void(const SynthDemo&, int done)>& on_demo = {});

/// Records one scripted demonstration with the simulated devices into `directory` (created):
/// the building block of synthesize(), usable with any TaskScript. `index` and the
/// options' seed select the sensor generator (seeded from (seed, index, "sensors")).
SynthDemo record_demo(const TaskScript& script, const std::string& name, int index,
                      const SynthOptions& options, core::ObjectLibrary& objects,
                      const std::filesystem::path& directory);

/// Ground truth as written to truth.json (docs/synth.md#truthjson).
struct GroundTruth {
  std::string name, task;
  std::vector<TrueSegment> segments;
  core::Json parameters;
  std::filesystem::path demonstration;  ///< truth_demo.json, resolved against truth.json's folder
  /// The timeline the session declares (t_k = start_s + k / rate_hz, k < samples).
  double start_s = 0.0, end_s = 0.0, rate_hz = 25.0;
  int samples = 0;
  /// Per segment: nearest timeline sample of begin_s / end_s.
  std::vector<int> begin_sample, end_sample;
};
/// Throws InputError naming the file and element on malformed input.
GroundTruth load_ground_truth(const std::filesystem::path& path);

}  // namespace dexpbd::capture::synth
