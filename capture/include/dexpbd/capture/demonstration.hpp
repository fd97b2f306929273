// A synchronised demonstration: every stream of a recording session resampled onto one
// timeline (default 25 Hz), in SI units and in the world (table) frame W. This is what
// `dexpbd import` writes and what segmentation and constraint learning read.
// On disk: one JSON file (docs/demonstration.md), versioned, lossless.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::capture {

inline constexpr int kDemonstrationSchemaVersion = 1;

/// One hand of the demonstrator. Each stream (q, X_WWrist, forces, each measured frame) and its
/// `*_valid` flags either have Demonstration::t.size() entries or are both empty (the device
/// was not recorded). A value whose `*_valid` flag is 0 was not measured within the gap limit
/// (never invented); it holds a fill value — zeros (vectors) or the identity (poses), as
/// capture::resample writes it — that is not stored on disk and is read back as such.
struct HandTrack {
  std::string name;                ///< "left" or "right"
  core::HumanHandParameters hand;  ///< hand model parameters used for the frames
  /// Joint angles [rad] of the 20-dof hand model (core::human_hand_joint_names() order).
  std::vector<Eigen::VectorXd> q;
  std::vector<char> q_valid;
  /// Wrist frame in world (tracker pose composed with calibration and sensor-to-wrist offset).
  std::vector<Eigen::Isometry3d> X_WWrist;
  std::vector<char> wrist_valid;
  /// Tactile forces [N], one per channel; the channel names say where each sits
  /// (e.g. "index_distal").
  std::vector<std::string> force_channels;
  std::vector<Eigen::VectorXd> forces;
  std::vector<char> forces_valid;
  /// Frames measured directly rather than computed through the hand model (keypoint
  /// recordings such as DexMV: "wrist", "thumb_tip", ...), in world; same validity as wrist
  /// (wrist_valid), so a hand with measured frames has a wrist stream.
  std::map<std::string, std::vector<Eigen::Isometry3d>> measured_frames;
};

/// One object localised by vision. X_WO, valid and confidence have Demonstration::t.size()
/// entries; a missing pose holds the identity and confidence 0.
struct ObjectTrack {
  std::string name;       ///< instance name (e.g. "spoon")
  std::string object_id;  ///< object library id (e.g. "031_spoon")
  std::vector<Eigen::Isometry3d> X_WO;
  std::vector<char> valid;
  std::vector<double> confidence;  ///< detector confidence in [0, 1] (0 when missing)
};

/// A contact (distance below the threshold) between two models at one sample. Model names:
/// "<hand>.<link>" for hand segments (e.g. "right.index_distal"), object instance names,
/// "table".
struct ContactSample {
  int sample = 0;
  std::string a, b;
  double distance = 0.0;                                 ///< [m], negative when penetrating
  Eigen::Vector3d p_WA = Eigen::Vector3d::Zero();        ///< closest point on a, world
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();        ///< closest point on b, world
  Eigen::Vector3d nhat_BA_W = Eigen::Vector3d::UnitZ();  ///< unit normal from b towards a
};

/// A source file the demonstration was made from.
struct SourceFile {
  std::string device;  ///< e.g. "glove_right", "tracker", "vision"
  std::string path;    ///< as given to the importer
  std::string sha256;  ///< hex digest of the file's bytes
  std::uint64_t bytes = 0;
};

struct Demonstration {
  int schema_version = kDemonstrationSchemaVersion;
  std::string name;  ///< e.g. "spoon-lift_003"
  std::string task;  ///< e.g. "spoon-lift"
  double rate_hz = 25.0;
  std::vector<double> t;  ///< sample times [s] from the session start, uniform at rate_hz
  std::vector<HandTrack> hands;
  std::vector<ObjectTrack> objects;
  std::optional<core::SceneTable> table;
  /// Static obstacles of the environment (boxes, meshes; e.g. a fridge door's shelves).
  std::vector<core::SceneObstacle> obstacles;
  std::vector<ContactSample> contacts;  ///< sorted by sample
  std::vector<SourceFile> provenance;
  core::Json import_report;  ///< per-device counts (read, rejected, repaired, gaps)

  std::size_t num_samples() const { return t.size(); }
  const HandTrack* find_hand(const std::string& name) const;
  const ObjectTrack* find_object(const std::string& name) const;
};

/// Checks every rule of docs/demonstration.md on the value: schema_version, rate_hz > 0, t finite
/// and uniform at rate_hz (to 1 us), stream sizes against t, validity flags 0/1, 20 joint
/// angles and one force per channel on valid samples, finite numbers, rotations orthonormal
/// (1e-9), unique hand/object names, contacts sorted with sample indices in range and unit
/// normals (1e-6), provenance digests of 64 hex digits. Throws InputError naming `where` and
/// the element (e.g. "demo.json: hands[1].q[57]: expected 20 numbers").
void validate(const Demonstration& demo, const std::string& where);

/// Validates (InputError naming the path), then writes atomically (temporary file, then
/// rename), doubles with round-trip precision: load(save(d)) == d except that rotations pass
/// through a unit quaternion (each matrix entry equal within 1e-15).
void save_demonstration(const Demonstration& demo, const std::filesystem::path& path);
/// Throws InputError naming the file and element on malformed input, unknown keys, an
/// unsupported schema_version or a broken rule of validate().
Demonstration load_demonstration(const std::filesystem::path& path);

/// Lower-case hex SHA-256 of a file's bytes (provenance). InputError when it cannot be read.
std::string sha256_file(const std::filesystem::path& path);
/// Provenance record of a file: its path as given, digest and size.
SourceFile describe_source_file(const std::string& device, const std::filesystem::path& path);

}  // namespace dexpbd::capture
