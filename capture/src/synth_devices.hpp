// Private to the simulated sensory environment (synth.cpp): the device models of `dexpbd synth`
// (CyberGlove II, Polhemus trackers, FSR tactile glove, vision) and the writers of their logs in
// the formats of docs/devices.md. Units are SI inside; inches, degrees and counts only in the
// text these functions produce.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "dexpbd/capture/synth.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/model.hpp"

namespace dexpbd::capture::synth::internal {

/// Appends `value` with a fixed number of decimals, independent of the process locale.
void append_fixed(std::string& out, double value, int decimals);

/// One device clock. A sample of the world at session time s is stamped
/// s + latency + device_origin + jitter (host clock); the session declares clock_offset_s =
/// -(device_origin + latency) so that t_session = stamp + clock_offset_s recovers s up to the
/// jitter.
struct DeviceClock {
  double device_origin_s = 0.0;  ///< device clock reading at session time 0 (before latency)
  double latency_s = 0.0;
  double jitter_s = 0.0;  ///< RMS
  int decimals = 4;       ///< resolution of the written stamps
  double clock_offset_s() const { return -(device_origin_s + latency_s); }
  core::Json to_json() const;
};

/// Session-clock instants begin + k / rate_hz for k = 0, 1, ... while <= end.
std::vector<double> sample_instants(double begin_s, double end_s, double rate_hz);

/// Device stamps of `instants`: jittered, rounded to the clock's resolution and made strictly
/// increasing (at least one resolution step apart).
std::vector<double> device_stamps(const std::vector<double>& instants, const DeviceClock& clock,
                                  std::mt19937_64& rng);

/// A sampled world: TrueState at a session time (held constant outside the script's span).
using StateAt = std::function<TrueState(double)>;

// ---- Data glove -------------------------------------------------------------------------

/// Per-sensor gain/offset of one CyberGlove II and the thumb cross-coupling.
struct GloveModel {
  Eigen::VectorXd gain;    ///< [rad/count], 22
  Eigen::VectorXd offset;  ///< [rad], 22 (sensor angle at count 0)
  double cross_coupling = 0.0;
  Eigen::Vector3d drift_phase = Eigen::Vector3d::Zero();  ///< unused sensors (arch, wrist)
};

/// The 22 CyberGlove II sensor names, in the order the simulated glove writes them.
const std::vector<std::string>& glove_sensor_names();

/// Draws a glove whose 0-255 range covers every sensor's range for the hand's joint limits.
GloveModel draw_glove_model(const core::KinematicModel& hand, double cross_coupling,
                            std::mt19937_64& rng);

/// True sensor angles [rad] at joint angles q (human_hand_joint_names() order) and time t.
Eigen::VectorXd glove_sensor_angles(const GloveModel& glove, const Eigen::VectorXd& q, double t);

/// Integer counts 0-255 of the sensor angles with Gaussian noise (RMS, counts).
Eigen::VectorXi glove_counts(const GloveModel& glove, const Eigen::VectorXd& angles,
                             double noise_counts, std::mt19937_64& rng);

/// Joint angles the calibration gives for counts (the inverse of the sensor model).
Eigen::VectorXd glove_joint_angles(const GloveModel& glove, const Eigen::VectorXi& counts);

/// The calibration JSON of docs/devices.md#glove-calibration.
core::Json glove_calibration_json(const GloveModel& glove, const std::string& device);

/// Raw log text (host time, 22 counts per line) and calibrated export text + header text.
std::string glove_raw_text(const std::string& side, const std::vector<double>& stamps,
                           const std::vector<Eigen::VectorXi>& counts, int decimals);
std::string glove_export_text(const std::string& side, const GloveModel& glove,
                              const std::vector<double>& stamps,
                              const std::vector<Eigen::VectorXi>& counts);
std::string glove_export_header_text();

// ---- Wrist trackers ---------------------------------------------------------------------

/// Polhemus azimuth, elevation, roll [rad] of a rotation (inverse of polhemus_rotation).
Eigen::Vector3d polhemus_angles(const Eigen::Matrix3d& R_TrackerSensor);

/// The pose with Gaussian noise: position per axis [m], rotation vector per axis [rad] (applied
/// in the body frame).
Eigen::Isometry3d perturb_pose(const Eigen::Isometry3d& X, double position_noise,
                               double angle_noise, std::mt19937_64& rng);

struct TrackerRecord {
  double stamp = 0.0;
  int station = 1;
  Eigen::Isometry3d X_TrackerSensor = Eigen::Isometry3d::Identity();
};
/// Fastrak ASCII text (inches, degrees).
std::string fastrak_text(const std::vector<TrackerRecord>& records, int decimals);
/// Liberty CSV text (centimetres, quaternions), one row per stamp with every station.
std::string liberty_text(const std::vector<double>& stamps,
                         const std::vector<std::vector<Eigen::Isometry3d>>& X_TrackerSensor,
                         int decimals);

// ---- Tactile glove ----------------------------------------------------------------------

/// One force-sensing resistor behind a 10-bit ADC: counts(F) = c_max x / (1 + x),
/// x = (F / f_half)^beta (power-law conductance in a voltage divider), loading branch.
struct FsrChannel {
  double c_max = 1100.0;
  double f_half = 5.0;  ///< [N]
  double beta = 0.8;
  double counts(double force) const;
  double force_at(double counts) const;  ///< inverse on the loading branch
};

inline constexpr double kAdcMax = 1023.0;
inline constexpr double kFsrDeadBandCounts = 4.0;

FsrChannel draw_fsr_channel(std::mt19937_64& rng);

/// History-dependent FSR reading: unloading reads up to `hysteresis` (relative) above loading.
/// Rate-independent: the state follows the logarithm of the force.
class FsrHysteresis {
 public:
  explicit FsrHysteresis(double hysteresis) : h_(hysteresis) {}
  /// Effective force on the loading curve for the next true force [N].
  double step(double force);

 private:
  double h_ = 0.0;
  double z_ = 0.0;
  double previous_ = 0.0;
};

/// Calibration JSON (loading branch as a monotone piecewise-linear table per channel).
core::Json tactile_calibration_json(const std::vector<FsrChannel>& channels,
                                    const std::vector<std::string>& segments,
                                    const std::string& device);
std::string tactile_text(const std::string& side, const std::vector<double>& stamps,
                         const std::vector<Eigen::VectorXi>& counts, int decimals);

// ---- Vision -----------------------------------------------------------------------------

/// A camera above the far edge of the table looking at its centre (z forward, y down).
Eigen::Isometry3d camera_looking_at(const Eigen::Vector3d& p_WCamera,
                                    const Eigen::Vector3d& p_WTarget);

struct VisionRow {
  std::string label;
  Eigen::Isometry3d X_CameraObject = Eigen::Isometry3d::Identity();
  double confidence = 0.0;  ///< 0: a missing detection written as a row
};
struct VisionFrame {
  double stamp = 0.0;
  std::vector<VisionRow> rows;
};
std::string vision_text(const std::vector<VisionFrame>& frames, int decimals);

}  // namespace dexpbd::capture::synth::internal
