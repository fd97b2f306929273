// The simulated devices of `dexpbd synth`: records a TaskScript with a CyberGlove II per hand,
// a Polhemus tracker, an FSR tactile glove per hand and a vision system, and writes the raw
// logs, the session file and the ground truth (docs/synth.md).
#include "dexpbd/capture/synth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <optional>
#include <set>

#include "dexpbd/capture/contacts.hpp"
#include "dexpbd/capture/devices.hpp"
#include "dexpbd/capture/session.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/se3.hpp"
#include "synth_devices.hpp"

namespace dexpbd::capture::synth {
namespace fs = std::filesystem;
using internal::DeviceClock;

namespace {

constexpr int kTruthSchemaVersion = 1;
/// Devices record this long before the script starts and after it ends (the teacher rests).
constexpr double kRecordingPad = 0.25;
constexpr int kStampDecimals = 4;   // host clock stamps: 0.1 ms
constexpr int kExportDecimals = 3;  // calibrated export: "ss.sss"
/// The fixed calendar start of the synthetic sessions (UTC); demo i starts 20 min later per i.
constexpr int kSessionYear = 2026, kSessionMonth = 3, kSessionDay = 16, kSessionHour = 9;

enum : std::uint32_t { kScriptStream = 0, kSensorStream = 1 };

std::mt19937_64 demo_generator(std::uint64_t seed, int index, std::uint32_t stream) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed & 0xffffffffu),
                    static_cast<std::uint32_t>(seed >> 32), static_cast<std::uint32_t>(index),
                    stream};
  return std::mt19937_64(seq);
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

bool bernoulli(std::mt19937_64& rng, double p) {
  return std::uniform_real_distribution<double>(0.0, 1.0)(rng) < p;
}

Eigen::Isometry3d random_small_rotation(std::mt19937_64& rng, double max_angle) {
  Eigen::Vector3d r;
  for (int k = 0; k < 3; ++k) r(k) = uniform(rng, -max_angle, max_angle);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = core::rotation_from_vector(r);
  return X;
}

// Collects the files of one demonstration folder as they are written (atomically).
struct FolderWriter {
  fs::path directory;
  std::vector<fs::path> files;
  fs::path text(const std::string& name, const std::string& content) {
    const fs::path path = directory / name;
    core::write_text_file_atomic(content, path);
    files.push_back(path);
    return path;
  }
  fs::path json(const std::string& name, const core::Json& j) {
    const fs::path path = directory / name;
    core::write_json_file_atomic(j, path);
    files.push_back(path);
    return path;
  }
};

core::Json contacts_json(const std::vector<std::pair<std::string, std::string>>& contacts) {
  core::Json list = core::Json::array();
  for (const auto& [a, b] : contacts) list.push_back({a, b});
  return list;
}

// The session clock's timeline that `dexpbd import` builds: t_k = k / rate, k < samples.
struct Timeline {
  double start_s = 0.0, end_s = 0.0, rate_hz = 25.0;
  int samples = 0;
  double t(int k) const { return start_s + static_cast<double>(k) / rate_hz; }
  int nearest(double s) const {
    const long k = std::lround((s - start_s) * rate_hz);
    return static_cast<int>(std::clamp(k, 0L, static_cast<long>(samples) - 1));
  }
};

class Recorder {
 public:
  Recorder(const TaskScript& script, const std::string& name, int index,
           const SynthOptions& options, core::ObjectLibrary& objects, const fs::path& directory)
      : script_(script),
        name_(name),
        index_(index),
        options_(options),
        sensors_(options.sensors),
        objects_(objects),
        rng_(demo_generator(options.seed, index, kSensorStream)) {
    writer_.directory = directory;
  }

  SynthDemo run();

 private:
  TrueState state_at(double t) const {
    return script_.state(std::clamp(t, 0.0, script_.duration()));
  }
  DeviceClock host_clock(double latency) {
    DeviceClock clock;
    clock.device_origin_s =
        host_origin_ + uniform(rng_, -sensors_.clock_offset_max_s, sensors_.clock_offset_max_s);
    clock.latency_s = latency;
    clock.jitter_s = sensors_.clock_jitter_s;
    clock.decimals = kStampDecimals;
    return clock;
  }
  std::vector<double> recording_instants(double rate_hz) const {
    return internal::sample_instants(-kRecordingPad, script_.duration() + kRecordingPad, rate_hz);
  }
  void check_script() const;
  void record_glove(std::size_t h, HandSource& source);
  void record_tracker();
  void record_tactile(std::size_t h, HandSource& source);
  void record_vision();
  void write_truth_demo(const Session& session);
  void write_truth(const Session& session);

  const TaskScript& script_;
  std::string name_;
  int index_;
  const SynthOptions& options_;
  const SensorOptions& sensors_;
  core::ObjectLibrary& objects_;
  std::mt19937_64 rng_;
  FolderWriter writer_;
  Timeline timeline_;
  double host_origin_ = 0.0;   // recording PC's clock at session time 0 [s]
  double epoch_origin_ = 0.0;  // UTC seconds at session time 0
  std::vector<core::KinematicModel> hand_models_;
  std::vector<HandSource> hands_;
  std::vector<TrackerSource> trackers_;
  std::optional<VisionSource> vision_;
  core::Json devices_ = core::Json::object();  // per device: file, clock, records (truth.json)
};

void Recorder::check_script() const {
  const auto where = "task script '" + script_.task() + "'";
  if (!(script_.duration() > 0.0) || !std::isfinite(script_.duration())) {
    throw InputError(where, "duration must be positive and finite");
  }
  std::set<std::string> sides;
  for (const TrueHandInfo& info : script_.hands()) {
    if (!sides.insert(core::to_string(info.hand.side)).second) {
      throw InputError(where, "two hands on the same side");
    }
    if (!info.force_channels.empty() &&
        info.force_channels.size() != static_cast<std::size_t>(kTactileChannels)) {
      throw InputError(where, "a tactile glove has " + std::to_string(kTactileChannels) +
                                  " channels, the script names " +
                                  std::to_string(info.force_channels.size()));
    }
  }
  const TrueState s = state_at(0.0);
  if (s.q.size() != script_.hands().size() || s.X_WWrist.size() != script_.hands().size() ||
      s.forces.size() != script_.hands().size() || s.X_WO.size() != script_.objects().size()) {
    throw InputError(where, "state(t) does not have one entry per hand and object");
  }
}

void Recorder::record_glove(std::size_t h, HandSource& source) {
  const TrueHandInfo& info = script_.hands()[h];
  const std::string side = core::to_string(info.hand.side);
  const internal::GloveModel glove =
      internal::draw_glove_model(hand_models_[h], sensors_.glove_cross_coupling, rng_);
  const SensorOptions::GloveFormat format =
      info.hand.side == core::HandSide::kRight ? sensors_.right_glove : sensors_.left_glove;
  DeviceClock clock = host_clock(0.0);
  if (format == SensorOptions::GloveFormat::kExport) {
    // The glove tool stamps its export with the UTC calendar time at millisecond resolution.
    clock.device_origin_s = epoch_origin_ + (clock.device_origin_s - host_origin_);
    clock.decimals = kExportDecimals;
  }
  const std::vector<double> instants = recording_instants(sensors_.glove_rate_hz);
  const std::vector<double> stamps = internal::device_stamps(instants, clock, rng_);
  std::vector<Eigen::VectorXi> counts;
  counts.reserve(instants.size());
  for (const double s : instants) {
    const TrueState state = state_at(s);
    counts.push_back(internal::glove_counts(glove,
                                            internal::glove_sensor_angles(glove, state.q[h], s),
                                            sensors_.glove_noise_counts, rng_));
  }
  GloveSource g;
  g.clock_offset_s = clock.clock_offset_s();
  core::Json device = {{"clock", clock.to_json()}, {"records", stamps.size()}};
  if (format == SensorOptions::GloveFormat::kRaw) {
    g.format = GloveSource::Format::kRaw;
    g.file = "glove_" + side + ".txt";
    g.calibration = "glove_" + side + "_calibration.json";
    writer_.text(g.file.string(), internal::glove_raw_text(side, stamps, counts, clock.decimals));
    writer_.json(g.calibration.string(),
                 internal::glove_calibration_json(glove, "CyberGlove II, " + side + " hand"));
    device["format"] = "raw";
    device["calibration"] = g.calibration.string();
  } else {
    g.format = GloveSource::Format::kExport;
    g.file = "glove_" + side + "_export.txt";
    writer_.text(g.file.string(), internal::glove_export_text(side, glove, stamps, counts));
    writer_.text(g.file.string() + ".header", internal::glove_export_header_text());
    device["format"] = "export";
    device["header"] = g.file.string() + ".header";
  }
  device["file"] = g.file.string();
  devices_["glove_" + side] = device;
  source.glove = g;
}

void Recorder::record_tracker() {
  const std::size_t n = script_.hands().size();
  if (n == 0) return;
  const bool liberty = sensors_.tracker_format == SensorOptions::TrackerFormat::kLiberty ||
                       (sensors_.tracker_format == SensorOptions::TrackerFormat::kAuto &&
                        script_.task() == "bottle-fridge");
  TrackerSource tracker;
  tracker.name = liberty ? "liberty" : "fastrak";
  tracker.format =
      liberty ? TrackerSource::Format::kLibertyCsv : TrackerSource::Format::kFastrakAscii;
  tracker.unit = liberty ? LengthUnit::kCentimetre : LengthUnit::kInch;
  tracker.file = liberty ? "liberty.csv" : "fastrak.txt";
  // The transmitter hangs under the table top, z axis down, at a random yaw.
  const core::SceneTable& table = script_.table();
  const Eigen::Vector3d p_TTracker(uniform(rng_, -0.25, 0.25) * table.size.x(),
                                   uniform(rng_, -0.25, 0.25) * table.size.y(),
                                   -table.size.z() - uniform(rng_, 0.05, 0.15));
  Eigen::Isometry3d X_TTracker = Eigen::Isometry3d::Identity();
  X_TTracker.translation() = p_TTracker;
  X_TTracker.linear() = (Eigen::AngleAxisd(uniform(rng_, -std::numbers::pi, std::numbers::pi),
                                           Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()))
                            .toRotationMatrix();
  tracker.X_WTracker = table.X_WT * X_TTracker;
  const Eigen::Isometry3d X_TrackerW = tracker.X_WTracker.inverse();

  // Sensor on the back of each wrist, a few cm proximal of the crease, roughly aligned.
  std::vector<Eigen::Isometry3d> X_SensorWrist(n);
  for (std::size_t h = 0; h < n; ++h) {
    Eigen::Isometry3d X_WristSensor = random_small_rotation(rng_, 0.15);
    X_WristSensor.translation() = Eigen::Vector3d(
        uniform(rng_, -0.04, -0.02), uniform(rng_, -0.01, 0.01), uniform(rng_, 0.025, 0.035));
    X_SensorWrist[h] = X_WristSensor.inverse();
    hands_[h].tracker = tracker.name;
    hands_[h].station = static_cast<int>(h) + 1;
    hands_[h].X_SensorWrist = X_SensorWrist[h];
  }
  const auto sensor_pose = [&](const TrueState& state, std::size_t h) {
    return internal::perturb_pose(X_TrackerW * state.X_WWrist[h] * X_SensorWrist[h].inverse(),
                                  sensors_.tracker_position_noise_m,
                                  sensors_.tracker_angle_noise_rad, rng_);
  };
  const DeviceClock clock = host_clock(sensors_.tracker_latency_s);
  tracker.clock_offset_s = clock.clock_offset_s();
  std::size_t records = 0;
  if (liberty) {
    const std::vector<double> instants = recording_instants(sensors_.liberty_rate_hz);
    const std::vector<double> stamps = internal::device_stamps(instants, clock, rng_);
    std::vector<std::vector<Eigen::Isometry3d>> poses(n);
    for (const double s : instants) {
      const TrueState state = state_at(s);
      for (std::size_t h = 0; h < n; ++h) poses[h].push_back(sensor_pose(state, h));
    }
    writer_.text(tracker.file.string(), internal::liberty_text(stamps, poses, clock.decimals));
    records = stamps.size();
  } else {
    // The Fastrak measures its stations in turn: the update rate is shared.
    const std::vector<double> instants = recording_instants(sensors_.tracker_rate_hz);
    const std::vector<double> stamps = internal::device_stamps(instants, clock, rng_);
    std::vector<internal::TrackerRecord> list;
    list.reserve(instants.size());
    for (std::size_t k = 0; k < instants.size(); ++k) {
      const std::size_t h = k % n;
      list.push_back({stamps[k], static_cast<int>(h) + 1, sensor_pose(state_at(instants[k]), h)});
    }
    writer_.text(tracker.file.string(), internal::fastrak_text(list, clock.decimals));
    records = list.size();
  }
  devices_["tracker"] = {{"file", tracker.file.string()},
                         {"format", liberty ? "liberty_csv" : "fastrak_ascii"},
                         {"unit", liberty ? "cm" : "inch"},
                         {"clock", clock.to_json()},
                         {"records", records}};
  trackers_.push_back(tracker);
}

void Recorder::record_tactile(std::size_t h, HandSource& source) {
  const TrueHandInfo& info = script_.hands()[h];
  if (info.force_channels.empty()) return;
  const std::string side = core::to_string(info.hand.side);
  std::vector<internal::FsrChannel> channels;
  std::vector<internal::FsrHysteresis> hysteresis;
  for (int c = 0; c < kTactileChannels; ++c) {
    channels.push_back(internal::draw_fsr_channel(rng_));
    hysteresis.emplace_back(sensors_.tactile_hysteresis);
  }
  const DeviceClock clock = host_clock(0.0);
  const std::vector<double> instants = recording_instants(sensors_.tactile_rate_hz);
  const std::vector<double> stamps = internal::device_stamps(instants, clock, rng_);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Eigen::VectorXi> counts;
  counts.reserve(instants.size());
  for (const double s : instants) {
    const TrueState state = state_at(s);
    Eigen::VectorXi row(kTactileChannels);
    for (int c = 0; c < kTactileChannels; ++c) {
      const double force = std::max(0.0, state.forces[h](c));
      const double f_loading = hysteresis[static_cast<std::size_t>(c)].step(force);
      const double raw = channels[static_cast<std::size_t>(c)].counts(f_loading) +
                         sensors_.tactile_noise_counts * noise(rng_);
      row(c) = static_cast<int>(std::clamp(std::round(raw), 0.0, internal::kAdcMax));
    }
    counts.push_back(row);
  }
  TactileSource t;
  t.file = "tactile_" + side + ".txt";
  t.calibration = "tactile_" + side + "_calibration.json";
  t.clock_offset_s = clock.clock_offset_s();
  writer_.text(t.file.string(), internal::tactile_text(side, stamps, counts, clock.decimals));
  writer_.json(t.calibration.string(),
               internal::tactile_calibration_json(channels, info.force_channels,
                                                  "FSR glove, " + side + " hand"));
  devices_["tactile_" + side] = {{"file", t.file.string()},
                                 {"calibration", t.calibration.string()},
                                 {"clock", clock.to_json()},
                                 {"records", stamps.size()}};
  source.tactile = t;
}

void Recorder::record_vision() {
  const std::vector<TrueObjectInfo>& objects = script_.objects();
  if (objects.empty()) return;
  VisionSource vision;
  vision.file = "vision.csv";
  const core::SceneTable& table = script_.table();
  const Eigen::Vector3d p_TCamera(-0.5 * table.size.x() - uniform(rng_, 0.2, 0.4),
                                  uniform(rng_, -0.2, 0.2), uniform(rng_, 0.7, 0.9));
  const Eigen::Vector3d p_TTarget(uniform(rng_, -0.05, 0.05), uniform(rng_, -0.05, 0.05), 0.0);
  vision.X_WCamera = internal::camera_looking_at(table.X_WT * p_TCamera, table.X_WT * p_TTarget);
  const Eigen::Isometry3d X_CameraW = vision.X_WCamera.inverse();
  std::set<std::string> labels;
  for (const TrueObjectInfo& o : objects) {
    std::string label = o.object_id;
    for (int k = 2; labels.contains(label); ++k) label = o.object_id + "_" + std::to_string(k);
    labels.insert(label);
    vision.objects.push_back({o.name, o.object_id, label});
  }
  // Palm centres (fixed to the wrist) for the occlusion test.
  std::vector<Eigen::Vector3d> p_WristPalm;
  for (const core::KinematicModel& model : hand_models_) {
    core::KinematicData data(model);
    core::forward_kinematics(model, data, Eigen::VectorXd::Zero(model.num_dofs()));
    p_WristPalm.push_back(core::frame_pose(model, data, model.frame_index("palm")).translation());
  }
  const DeviceClock clock = host_clock(sensors_.vision_latency_s);
  vision.clock_offset_s = clock.clock_offset_s();
  const std::vector<double> instants = recording_instants(sensors_.vision_rate_hz);
  const std::vector<double> stamps = internal::device_stamps(instants, clock, rng_);
  std::vector<internal::VisionFrame> frames;
  frames.reserve(instants.size());
  long detections = 0, missing = 0, occluded_frames = 0;
  for (std::size_t k = 0; k < instants.size(); ++k) {
    const TrueState state = state_at(instants[k]);
    internal::VisionFrame frame;
    frame.stamp = stamps[k];
    for (std::size_t o = 0; o < objects.size(); ++o) {
      const Eigen::Vector3d p_WO = state.X_WO[o].translation();
      bool occluded = false;
      for (std::size_t h = 0; h < p_WristPalm.size(); ++h) {
        occluded = occluded || (state.X_WWrist[h] * p_WristPalm[h] - p_WO).norm() <
                                   sensors_.vision_occlusion_radius_m;
      }
      occluded_frames += occluded ? 1 : 0;
      const double p_drop = occluded ? sensors_.vision_occluded_dropout : sensors_.vision_dropout;
      internal::VisionRow row;
      row.label = vision.objects[o].label;
      row.X_CameraObject =
          internal::perturb_pose(X_CameraW * state.X_WO[o], sensors_.vision_position_noise_m,
                                 sensors_.vision_angle_noise_rad, rng_);
      if (bernoulli(rng_, p_drop)) {
        ++missing;
        // A missing detection: no row, or a row with confidence 0 (both occur in practice).
        if (bernoulli(rng_, 0.5)) continue;
        row.confidence = 0.0;
      } else {
        ++detections;
        row.confidence = occluded ? uniform(rng_, 0.35, 0.7) : uniform(rng_, 0.85, 0.99);
      }
      frame.rows.push_back(row);
    }
    frames.push_back(std::move(frame));
  }
  writer_.text(vision.file.string(), internal::vision_text(frames, clock.decimals));
  devices_["vision"] = {{"file", vision.file.string()}, {"clock", clock.to_json()},
                        {"frames", frames.size()},      {"detections", detections},
                        {"missing", missing},           {"occluded", occluded_frames}};
  vision_ = vision;
}

void Recorder::write_truth_demo(const Session& session) {
  Demonstration demo;
  demo.name = name_;
  demo.task = script_.task();
  demo.rate_hz = timeline_.rate_hz;
  for (int k = 0; k < timeline_.samples; ++k) demo.t.push_back(timeline_.t(k));
  const std::size_t n = static_cast<std::size_t>(timeline_.samples);
  for (const TrueHandInfo& info : script_.hands()) {
    HandTrack track;
    track.name = core::to_string(info.hand.side);
    track.hand = info.hand;
    track.force_channels = info.force_channels;
    demo.hands.push_back(track);
  }
  for (const TrueObjectInfo& o : script_.objects()) {
    ObjectTrack track;
    track.name = o.name;
    track.object_id = o.object_id;
    demo.objects.push_back(track);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const TrueState state = state_at(demo.t[k]);
    for (std::size_t h = 0; h < demo.hands.size(); ++h) {
      HandTrack& track = demo.hands[h];
      track.q.push_back(state.q[h]);
      track.q_valid.push_back(1);
      track.X_WWrist.push_back(state.X_WWrist[h]);
      track.wrist_valid.push_back(1);
      if (!track.force_channels.empty()) {
        track.forces.push_back(state.forces[h].cwiseMax(0.0));
        track.forces_valid.push_back(1);
      }
    }
    for (std::size_t o = 0; o < demo.objects.size(); ++o) {
      demo.objects[o].X_WO.push_back(state.X_WO[o]);
      demo.objects[o].valid.push_back(1);
      demo.objects[o].confidence.push_back(1.0);
    }
  }
  demo.table = script_.table();
  ContactOptions contact_options;
  contact_options.threshold = session.contact_threshold;
  demo.contacts = compute_contacts(demo, session.obstacles, objects_, contact_options);
  demo.import_report = {{"source", "dexpbd synth ground truth (noise-free)"},
                        {"timeline",
                         {{"start_s", timeline_.start_s},
                          {"end_s", timeline_.end_s},
                          {"rate_hz", timeline_.rate_hz},
                          {"samples", timeline_.samples}}}};
  const fs::path path = writer_.directory / "truth_demo.json";
  save_demonstration(demo, path);
  writer_.files.push_back(path);
}

void Recorder::write_truth(const Session& session) {
  core::Json segments = core::Json::array();
  for (const TrueSegment& s : script_.segments()) {
    segments.push_back({{"name", s.name},
                        {"begin_s", s.begin_s},
                        {"end_s", s.end_s},
                        {"begin_sample", timeline_.nearest(s.begin_s)},
                        {"end_sample", timeline_.nearest(s.end_s)},
                        {"intended_contacts", contacts_json(s.intended_contacts)}});
  }
  core::Json hands = core::Json::array();
  for (const HandSource& h : session.hands) {
    hands.push_back({{"side", core::to_string(h.hand.side)},
                     {"hand_length", h.hand.hand_length},
                     {"hand_breadth", h.hand.hand_breadth},
                     {"tracker", h.tracker},
                     {"station", h.station},
                     {"X_SensorWrist", core::pose_to_json(h.X_SensorWrist)}});
  }
  core::Json calibration = {{"hands", hands}};
  if (!trackers_.empty()) calibration["X_WTracker"] = core::pose_to_json(trackers_[0].X_WTracker);
  if (vision_) calibration["X_WCamera"] = core::pose_to_json(vision_->X_WCamera);
  core::Json files = core::Json::array();
  for (const fs::path& p : writer_.files) files.push_back(p.filename().string());
  files.push_back("truth.json");
  const core::Json truth = {
      {"schema_version", kTruthSchemaVersion},
      {"name", name_},
      {"task", script_.task()},
      {"index", index_},
      {"seed", options_.seed},
      {"duration_s", script_.duration()},
      {"timeline",
       {{"start_s", timeline_.start_s},
        {"end_s", timeline_.end_s},
        {"rate_hz", timeline_.rate_hz},
        {"samples", timeline_.samples}}},
      {"contact_threshold", session.contact_threshold},
      {"session_start_utc_s", epoch_origin_},
      {"host_clock_origin_s", host_origin_},
      {"segments", segments},
      {"parameters", script_.parameters()},
      {"sensors", sensors_.to_json()},
      {"devices", devices_},
      {"calibration", calibration},
      {"demonstration", "truth_demo.json"},
      {"session", "session.json"},
      {"files", files},
  };
  writer_.json("truth.json", truth);
}

SynthDemo Recorder::run() {
  check_script();
  fs::create_directories(writer_.directory);
  const double duration = script_.duration();
  timeline_.rate_hz = options_.rate_hz;
  timeline_.samples = static_cast<int>(std::floor(duration * options_.rate_hz + 1e-9)) + 1;
  timeline_.end_s = timeline_.t(timeline_.samples - 1);

  // Clocks: the recording PC has been up for a while; the export carries UTC calendar time.
  host_origin_ = std::round(uniform(rng_, 200.0, 5000.0) * 1000.0) / 1000.0;
  epoch_origin_ = utc_seconds(kSessionYear, kSessionMonth, kSessionDay, kSessionHour, 0, 0.0,
                              "synth session start") +
                  1200.0 * index_ + std::round(uniform(rng_, 0.0, 600.0) * 1000.0) / 1000.0;

  for (const TrueHandInfo& info : script_.hands()) {
    core::HumanHandParameters parameters = info.hand;
    parameters.name_prefix.clear();
    hand_models_.push_back(core::build_human_hand(parameters));
    HandSource source;
    source.hand = info.hand;
    hands_.push_back(source);
  }
  for (std::size_t h = 0; h < hands_.size(); ++h) record_glove(h, hands_[h]);
  record_tracker();
  for (std::size_t h = 0; h < hands_.size(); ++h) record_tactile(h, hands_[h]);
  record_vision();

  Session session;
  session.name = name_;
  session.task = script_.task();
  session.rate_hz = options_.rate_hz;
  session.contact_threshold = options_.contact_threshold;
  session.start_s = timeline_.start_s;
  session.end_s = timeline_.end_s;
  session.hands = hands_;
  session.trackers = trackers_;
  session.vision = vision_;
  session.table = script_.table();
  session.obstacles = script_.obstacles();
  session.base_directory = writer_.directory;
  const fs::path session_path = writer_.directory / "session.json";
  save_session(session, session_path);
  writer_.files.push_back(session_path);

  write_truth_demo(session);
  write_truth(session);

  SynthDemo demo;
  demo.name = name_;
  demo.directory = writer_.directory;
  demo.session = session_path;
  demo.ground_truth = writer_.directory / "truth.json";
  demo.truth_demo = writer_.directory / "truth_demo.json";
  demo.files = writer_.files;
  demo.duration_s = duration;
  return demo;
}

std::string demo_name(const std::string& task, int index) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "_%03d", index);
  return task + buffer;
}

void check_options(const SynthOptions& options) {
  const auto& names = task_names();
  if (std::find(names.begin(), names.end(), options.task) == names.end()) {
    std::string known;
    for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
    throw InputError("synth task '" + options.task + "'", "unknown task (known: " + known + ")");
  }
  if (options.demos < 1) {
    throw InputError("synth demos",
                     "expected at least 1 demonstration, got " + std::to_string(options.demos));
  }
  if (!(options.rate_hz > 0.0)) throw InputError("synth rate_hz", "expected a positive rate");
  const SensorOptions& s = options.sensors;
  for (const auto& [name, rate] : {std::pair{"glove_rate_hz", s.glove_rate_hz},
                                   std::pair{"tracker_rate_hz", s.tracker_rate_hz},
                                   std::pair{"liberty_rate_hz", s.liberty_rate_hz},
                                   std::pair{"tactile_rate_hz", s.tactile_rate_hz},
                                   std::pair{"vision_rate_hz", s.vision_rate_hz}}) {
    if (!(rate > 0.0 && rate <= 10000.0)) {
      throw InputError(std::string("synth sensors.") + name, "expected a rate in (0, 10000] Hz");
    }
  }
  for (const auto& [name, p] : {std::pair{"vision_dropout", s.vision_dropout},
                                std::pair{"vision_occluded_dropout", s.vision_occluded_dropout}}) {
    if (!(p >= 0.0 && p <= 1.0)) {
      throw InputError(std::string("synth sensors.") + name, "expected a probability in [0, 1]");
    }
  }
}

std::vector<std::pair<std::string, std::string>> contacts_from_json(const core::Json& j,
                                                                    const std::string& where) {
  if (!j.is_array()) throw InputError(where, "expected a list of [a, b] model name pairs");
  std::vector<std::pair<std::string, std::string>> contacts;
  for (std::size_t k = 0; k < j.size(); ++k) {
    const core::Json& pair = j[k];
    if (!pair.is_array() || pair.size() != 2 || !pair[0].is_string() || !pair[1].is_string()) {
      throw InputError(where + "[" + std::to_string(k) + "]", "expected [a, b] (two names)");
    }
    contacts.emplace_back(pair[0].get<std::string>(), pair[1].get<std::string>());
  }
  return contacts;
}

int require_integer(const core::Json& j, const std::string& key, const std::string& where) {
  const core::Json& v = core::require_field(j, key, where);
  if (!v.is_number_integer()) throw InputError(where + "." + key, "expected an integer");
  return v.get<int>();
}

}  // namespace

core::Json SensorOptions::to_json() const {
  const auto glove = [](GloveFormat f) { return f == GloveFormat::kRaw ? "raw" : "export"; };
  const char* tracker = tracker_format == TrackerFormat::kAuto      ? "auto"
                        : tracker_format == TrackerFormat::kFastrak ? "fastrak"
                                                                    : "liberty";
  return {{"glove_rate_hz", glove_rate_hz},
          {"glove_noise_counts", glove_noise_counts},
          {"glove_cross_coupling", glove_cross_coupling},
          {"right_glove", glove(right_glove)},
          {"left_glove", glove(left_glove)},
          {"tracker_format", tracker},
          {"tracker_rate_hz", tracker_rate_hz},
          {"liberty_rate_hz", liberty_rate_hz},
          {"tracker_position_noise_m", tracker_position_noise_m},
          {"tracker_angle_noise_rad", tracker_angle_noise_rad},
          {"tracker_latency_s", tracker_latency_s},
          {"tactile_rate_hz", tactile_rate_hz},
          {"tactile_hysteresis", tactile_hysteresis},
          {"tactile_noise_counts", tactile_noise_counts},
          {"vision_rate_hz", vision_rate_hz},
          {"vision_position_noise_m", vision_position_noise_m},
          {"vision_angle_noise_rad", vision_angle_noise_rad},
          {"vision_dropout", vision_dropout},
          {"vision_latency_s", vision_latency_s},
          {"vision_occlusion_radius_m", vision_occlusion_radius_m},
          {"vision_occluded_dropout", vision_occluded_dropout},
          {"clock_jitter_s", clock_jitter_s},
          {"clock_offset_max_s", clock_offset_max_s}};
}

SynthDemo record_demo(const TaskScript& script, const std::string& name, int index,
                      const SynthOptions& options, core::ObjectLibrary& objects,
                      const fs::path& directory) {
  Recorder recorder(script, name, index, options, objects, directory);
  return recorder.run();
}

std::vector<SynthDemo> synthesize(const SynthOptions& options, const fs::path& out_dir,
                                  const std::function<void(const SynthDemo&, int)>& on_demo) {
  check_options(options);
  core::ObjectLibrary objects(options.objects_root);
  fs::create_directories(out_dir);
  std::vector<SynthDemo> demos;
  for (int i = 0; i < options.demos; ++i) {
    std::mt19937_64 rng = demo_generator(options.seed, i, kScriptStream);
    const std::unique_ptr<TaskScript> script = make_task_script(options.task, i, rng, objects);
    const std::string name = demo_name(options.task, i);
    demos.push_back(record_demo(*script, name, i, options, objects, out_dir / name));
    if (on_demo) on_demo(demos.back(), i + 1);
  }
  return demos;
}

GroundTruth load_ground_truth(const fs::path& path) {
  const std::string file = path.string();
  const core::Json j = core::read_json_file(path);
  if (!j.is_object()) throw InputError(file, "expected a JSON object (truth.json)");
  const int version = require_integer(j, "schema_version", file);
  if (version != kTruthSchemaVersion) {
    throw InputError(file + ": schema_version", "unsupported version " + std::to_string(version) +
                                                    " (expected " +
                                                    std::to_string(kTruthSchemaVersion) + ")");
  }
  GroundTruth truth;
  truth.name = core::require_string(j, "name", file);
  truth.task = core::require_string(j, "task", file);
  const core::Json& timeline = core::require_field(j, "timeline", file);
  const std::string tw = file + ": timeline";
  truth.start_s = core::require_number(timeline, "start_s", tw);
  truth.end_s = core::require_number(timeline, "end_s", tw);
  truth.rate_hz = core::require_number(timeline, "rate_hz", tw);
  truth.samples = require_integer(timeline, "samples", tw);
  if (!(truth.rate_hz > 0.0) || truth.samples < 1 || !(truth.end_s >= truth.start_s)) {
    throw InputError(tw, "expected rate_hz > 0, samples >= 1 and end_s >= start_s");
  }
  const core::Json& segments = core::require_field(j, "segments", file);
  if (!segments.is_array()) throw InputError(file + ": segments", "expected a list");
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const std::string where = file + ": segments[" + std::to_string(k) + "]";
    const core::Json& s = segments[k];
    if (!s.is_object()) throw InputError(where, "expected an object");
    TrueSegment segment;
    segment.name = core::require_string(s, "name", where);
    segment.begin_s = core::require_number(s, "begin_s", where);
    segment.end_s = core::require_number(s, "end_s", where);
    if (!(segment.end_s >= segment.begin_s)) {
      throw InputError(where, "expected end_s >= begin_s");
    }
    const int begin = require_integer(s, "begin_sample", where);
    const int end = require_integer(s, "end_sample", where);
    if (begin < 0 || end < begin || end >= truth.samples) {
      throw InputError(where, "expected 0 <= begin_sample <= end_sample < timeline.samples (" +
                                  std::to_string(truth.samples) + ")");
    }
    segment.intended_contacts = contacts_from_json(
        core::require_field(s, "intended_contacts", where), where + ".intended_contacts");
    truth.segments.push_back(segment);
    truth.begin_sample.push_back(begin);
    truth.end_sample.push_back(end);
  }
  truth.parameters = core::require_field(j, "parameters", file);
  const fs::path demo = core::require_string(j, "demonstration", file);
  truth.demonstration = demo.is_absolute() ? demo : path.parent_path() / demo;
  return truth;
}

}  // namespace dexpbd::capture::synth
