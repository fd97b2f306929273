// A recording session: which devices were recorded, their files, calibrations, clock offsets
// and the static environment (table, obstacles). The session file (JSON, docs/session.md) is
// what `dexpbd import` reads and what `dexpbd synth` writes next to the raw device logs.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/capture/devices.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::capture {

inline constexpr int kSessionSchemaVersion = 1;

/// Every device clock maps to the session clock by t_session = t_device + clock_offset_s.
/// (A device latency L is an offset of -L: a sample stamped t_device describes the world at
/// t_device - L.)

/// A data glove log.
struct GloveSource {
  enum class Format { kRaw, kExport } format = Format::kRaw;
  std::filesystem::path file;         ///< raw log, or calibrated export (+ "<file>.header")
  std::filesystem::path calibration;  ///< glove calibration JSON (kRaw only)
  double clock_offset_s = 0.0;
};

/// A tactile glove log (kTactileChannels FSR channels).
struct TactileSource {
  std::filesystem::path file;
  std::filesystem::path calibration;  ///< tactile calibration JSON
  double clock_offset_s = 0.0;
};

/// One tracker base unit (several stations/sensors), e.g. a Fastrak with two receivers.
struct TrackerSource {
  std::string name;  ///< referenced by HandSource::tracker
  enum class Format { kFastrakAscii, kLibertyCsv } format = Format::kFastrakAscii;
  std::filesystem::path file;
  LengthUnit unit = LengthUnit::kInch;
  /// Pose of the tracker's transmitter frame in the table/world frame W (calibration).
  Eigen::Isometry3d X_WTracker = Eigen::Isometry3d::Identity();
  double clock_offset_s = 0.0;
};

/// One hand of the demonstrator and the devices on it.
struct HandSource {
  core::HumanHandParameters hand;  ///< side and dimensions (name_prefix unused)
  std::optional<GloveSource> glove;
  std::string tracker;  ///< TrackerSource::name; empty = no wrist tracking
  int station = 1;      ///< 1-based station/sensor number on that tracker
  /// Pose of the hand model's wrist frame in the tracker sensor's frame (sensor-to-wrist offset).
  Eigen::Isometry3d X_SensorWrist = Eigen::Isometry3d::Identity();
  std::optional<TactileSource> tactile;
};

/// An object the vision system localises.
struct TrackedObject {
  std::string name;       ///< instance name in the demonstration (e.g. "spoon")
  std::string object_id;  ///< object library id (e.g. "031_spoon")
  std::string label;      ///< the detector's id in the vision CSV's object_id column
};

struct VisionSource {
  std::filesystem::path file;  ///< CSV, docs/devices.md#object-poses-from-vision
  Eigen::Isometry3d X_WCamera = Eigen::Isometry3d::Identity();  ///< camera extrinsic
  double clock_offset_s = 0.0;
  std::vector<TrackedObject> objects;
};

struct Session {
  int schema_version = kSessionSchemaVersion;
  std::string name;                  ///< demonstration name (e.g. "spoon-lift_003")
  std::string task;                  ///< task name (e.g. "spoon-lift"); may be empty
  double rate_hz = 25.0;             ///< timeline rate
  double max_gap_s = 0.2;            ///< resampling gap limit (see ResampleOptions::max_gap)
  double contact_threshold = 0.005;  ///< [m]
  /// Timeline span on the session clock; when absent, from the earliest to the latest sample
  /// of all devices (a device that does not cover part of it is missing there).
  std::optional<double> start_s, end_s;
  std::vector<HandSource> hands;
  std::vector<TrackerSource> trackers;
  std::optional<VisionSource> vision;
  std::optional<core::SceneTable> table;
  std::vector<core::SceneObstacle> obstacles;  ///< static boxes/meshes (contacts with objects)
  /// Folder of the session file: relative paths resolve against it.
  std::filesystem::path base_directory;

  std::filesystem::path resolve(const std::filesystem::path& p) const;
  const TrackerSource* find_tracker(const std::string& name) const;
};

/// Reads a session file. Throws InputError naming the file and element on malformed JSON,
/// unknown keys, an unsupported schema_version, duplicate hand sides / tracker names / object
/// names or labels, a hand referring to an undeclared tracker, two hands on one station, or
/// non-positive rate/gap/threshold. Files are not opened here.
Session load_session(const std::filesystem::path& path);
/// Writes atomically; paths are written as held (relative to the session file's folder).
void save_session(const Session& session, const std::filesystem::path& path);

}  // namespace dexpbd::capture
