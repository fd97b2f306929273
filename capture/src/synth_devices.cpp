// Device models of the simulated sensory environment and the writers of their logs
// (docs/synth.md#sensor-models, formats: docs/devices.md).
#include "synth_devices.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <system_error>

#include "dexpbd/capture/devices.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/se3.hpp"

namespace dexpbd::capture::synth::internal {
namespace {

constexpr int kSensors = kGloveSensors;

// Hand joint indices (human_hand_joint_names() order).
enum Joint : int {
  kThumbRotation = 0,
  kThumbAbduction = 1,
  kThumbMcp = 2,
  kThumbIp = 3,
  kIndexMcp = 4,
  kIndexAbduction = 5,
  kIndexPip = 6,
  kIndexDip = 7,
  kMiddleMcp = 8,
  kMiddleAbduction = 9,
  kMiddlePip = 10,
  kMiddleDip = 11,
  kRingMcp = 12,
  kRingAbduction = 13,
  kRingPip = 14,
  kRingDip = 15,
  kLittleMcp = 16,
  kLittleAbduction = 17,
  kLittlePip = 18,
  kLittleDip = 19,
};

// Sensor indices, CyberGlove II order of docs/devices.md#glove-calibration.
enum Sensor : int {
  kSThumbRotation = 0,
  kSThumbMcp = 1,
  kSThumbIp = 2,
  kSThumbAbduction = 3,
  kSIndexMcp = 4,
  kSIndexPip = 5,
  kSIndexDip = 6,
  kSMiddleMcp = 7,
  kSMiddlePip = 8,
  kSMiddleDip = 9,
  kSIndexMiddle = 10,
  kSRingMcp = 11,
  kSRingPip = 12,
  kSRingDip = 13,
  kSMiddleRing = 14,
  kSLittleMcp = 15,
  kSLittlePip = 16,
  kSLittleDip = 17,
  kSRingLittle = 18,
  kSPalmArch = 19,
  kSWristFlexion = 20,
  kSWristAbduction = 21,
};

// Sensors that read one joint directly: (sensor, joint).
constexpr std::array<std::pair<int, int>, 15> kDirect{{
    {kSThumbRotation, kThumbRotation},
    {kSThumbMcp, kThumbMcp},
    {kSThumbIp, kThumbIp},
    {kSIndexMcp, kIndexMcp},
    {kSIndexPip, kIndexPip},
    {kSIndexDip, kIndexDip},
    {kSMiddleMcp, kMiddleMcp},
    {kSMiddlePip, kMiddlePip},
    {kSMiddleDip, kMiddleDip},
    {kSRingMcp, kRingMcp},
    {kSRingPip, kRingPip},
    {kSRingDip, kRingDip},
    {kSLittleMcp, kLittleMcp},
    {kSLittlePip, kLittlePip},
    {kSLittleDip, kLittleDip},
}};

// The calibration's joint rows: joint <- sum of coefficient * sensor angle. The thumb
// abduction coefficient on the rotation sensor is -cross_coupling (filled in at use).
struct Term {
  int sensor;
  double coefficient;
};
struct JointRow {
  int joint;
  std::vector<Term> terms;
};

std::vector<JointRow> joint_rows(double cross_coupling) {
  std::vector<JointRow> rows;
  for (const auto& [sensor, joint] : kDirect) rows.push_back({joint, {{sensor, 1.0}}});
  rows.push_back({kThumbAbduction, {{kSThumbAbduction, 1.0}, {kSThumbRotation, -cross_coupling}}});
  rows.push_back({kIndexAbduction, {{kSIndexMiddle, 1.0}}});
  rows.push_back({kRingAbduction, {{kSMiddleRing, 1.0}}});
  rows.push_back({kLittleAbduction, {{kSMiddleRing, 1.0}, {kSRingLittle, 1.0}}});
  std::sort(rows.begin(), rows.end(),
            [](const JointRow& a, const JointRow& b) { return a.joint < b.joint; });
  return rows;
}

// Joint (or "-") of each export column: one column per sensor, the calibrated value of the
// joint the sensor stands for; palm arch and wrist sensors are exported but not hand joints.
std::array<int, kSensors> export_columns() {
  std::array<int, kSensors> columns{};
  columns.fill(-1);
  for (const auto& [sensor, joint] : kDirect) columns[static_cast<std::size_t>(sensor)] = joint;
  columns[kSThumbAbduction] = kThumbAbduction;
  columns[kSIndexMiddle] = kIndexAbduction;
  columns[kSMiddleRing] = kRingAbduction;
  columns[kSRingLittle] = kLittleAbduction;
  return columns;
}

double normal(std::mt19937_64& rng, double sigma) {
  if (sigma <= 0.0) return 0.0;
  return std::normal_distribution<double>(0.0, sigma)(rng);
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

void append_int(std::string& out, long value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

}  // namespace

void append_fixed(std::string& out, double value, int decimals) {
  DEXPBD_DEMAND(std::isfinite(value), "non-finite value in a simulated device log");
  const double scale = std::pow(10.0, decimals);
  double rounded = std::round(value * scale) / scale;
  if (rounded == 0.0) rounded = 0.0;  // no "-0.000"
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof buffer, rounded, std::chars_format::fixed, decimals);
  DEXPBD_DEMAND(result.ec == std::errc{}, "number formatting failed");
  out.append(buffer, result.ptr);
}

core::Json DeviceClock::to_json() const {
  return {{"device_origin_s", device_origin_s},
          {"latency_s", latency_s},
          {"jitter_s", jitter_s},
          {"clock_offset_s", clock_offset_s()}};
}

std::vector<double> sample_instants(double begin_s, double end_s, double rate_hz) {
  std::vector<double> instants;
  for (long k = 0;; ++k) {
    const double s = begin_s + static_cast<double>(k) / rate_hz;
    if (s > end_s + 1e-12) break;
    instants.push_back(s);
  }
  return instants;
}

std::vector<double> device_stamps(const std::vector<double>& instants, const DeviceClock& clock,
                                  std::mt19937_64& rng) {
  const double step = std::pow(10.0, -clock.decimals);
  std::vector<double> stamps;
  stamps.reserve(instants.size());
  for (const double s : instants) {
    const double raw = s + clock.latency_s + clock.device_origin_s + normal(rng, clock.jitter_s);
    double stamp = std::round(raw / step) * step;
    if (!stamps.empty() && stamp < stamps.back() + 0.5 * step) stamp = stamps.back() + step;
    stamps.push_back(stamp);
  }
  return stamps;
}

// ---- Data glove -------------------------------------------------------------------------

const std::vector<std::string>& glove_sensor_names() {
  static const std::vector<std::string> kNames{"thumb_rotation",
                                               "thumb_mcp",
                                               "thumb_ip",
                                               "thumb_abduction",
                                               "index_mcp",
                                               "index_pip",
                                               "index_dip",
                                               "middle_mcp",
                                               "middle_pip",
                                               "middle_dip",
                                               "index_middle_abduction",
                                               "ring_mcp",
                                               "ring_pip",
                                               "ring_dip",
                                               "middle_ring_abduction",
                                               "little_mcp",
                                               "little_pip",
                                               "little_dip",
                                               "ring_little_abduction",
                                               "palm_arch",
                                               "wrist_flexion",
                                               "wrist_abduction"};
  return kNames;
}

Eigen::VectorXd glove_sensor_angles(const GloveModel& glove, const Eigen::VectorXd& q, double t) {
  DEXPBD_DEMAND(q.size() == kHandJoints, "expected 20 joint angles, got " << q.size());
  Eigen::VectorXd s(kSensors);
  for (const auto& [sensor, joint] : kDirect) s(sensor) = q(joint);
  s(kSThumbAbduction) = q(kThumbAbduction) + glove.cross_coupling * q(kThumbRotation);
  // Spreads between neighbouring fingers (docs/human_hand.md#cyberglove-ii-mapping).
  s(kSIndexMiddle) = q(kIndexAbduction) - q(kMiddleAbduction);
  s(kSMiddleRing) = q(kRingAbduction) + q(kMiddleAbduction);
  s(kSRingLittle) = q(kLittleAbduction) - q(kRingAbduction);
  // Not hand dofs: the palm arch follows the little finger's cupping, the wrist sensors a slow
  // drift; both are read and ignored by the calibration.
  s(kSPalmArch) = 0.2 + 0.4 * q(kLittleMcp);
  s(kSWristFlexion) = 0.15 * std::sin(0.7 * t + glove.drift_phase(1));
  s(kSWristAbduction) = 0.08 * std::sin(0.45 * t + glove.drift_phase(2));
  return s;
}

GloveModel draw_glove_model(const core::KinematicModel& hand, double cross_coupling,
                            std::mt19937_64& rng) {
  DEXPBD_DEMAND(hand.num_dofs() == kHandJoints, "expected the 20-dof human hand");
  const Eigen::VectorXd& lo = hand.lower_limits();
  const Eigen::VectorXd& hi = hand.upper_limits();
  // Sensor ranges by interval arithmetic over the joint limits.
  Eigen::VectorXd s_lo(kSensors), s_hi(kSensors);
  for (const auto& [sensor, joint] : kDirect) {
    s_lo(sensor) = lo(joint);
    s_hi(sensor) = hi(joint);
  }
  const double c = cross_coupling;
  s_lo(kSThumbAbduction) =
      lo(kThumbAbduction) + std::min(c * lo(kThumbRotation), c * hi(kThumbRotation));
  s_hi(kSThumbAbduction) =
      hi(kThumbAbduction) + std::max(c * lo(kThumbRotation), c * hi(kThumbRotation));
  s_lo(kSIndexMiddle) = lo(kIndexAbduction) - hi(kMiddleAbduction);
  s_hi(kSIndexMiddle) = hi(kIndexAbduction) - lo(kMiddleAbduction);
  s_lo(kSMiddleRing) = lo(kRingAbduction) + lo(kMiddleAbduction);
  s_hi(kSMiddleRing) = hi(kRingAbduction) + hi(kMiddleAbduction);
  s_lo(kSRingLittle) = lo(kLittleAbduction) - hi(kRingAbduction);
  s_hi(kSRingLittle) = hi(kLittleAbduction) - lo(kRingAbduction);
  s_lo(kSPalmArch) = 0.2 + 0.4 * lo(kLittleMcp);
  s_hi(kSPalmArch) = 0.2 + 0.4 * hi(kLittleMcp);
  s_lo(kSWristFlexion) = -0.15;
  s_hi(kSWristFlexion) = 0.15;
  s_lo(kSWristAbduction) = -0.08;
  s_hi(kSWristAbduction) = 0.08;

  GloveModel glove;
  glove.cross_coupling = cross_coupling;
  glove.gain.resize(kSensors);
  glove.offset.resize(kSensors);
  constexpr double kMargin = 8.0;  // counts kept free at both ends of the range
  for (int k = 0; k < kSensors; ++k) {
    const double span = s_hi(k) - s_lo(k);
    double gain = uniform(rng, 0.008, 0.012);
    gain = std::max(gain, span / (255.0 - 2.0 * kMargin));
    const double slack = 255.0 - 2.0 * kMargin - span / gain;
    glove.gain(k) = gain;
    glove.offset(k) = s_lo(k) - gain * (kMargin + uniform(rng, 0.0, std::max(slack, 0.0)));
  }
  for (int k = 0; k < 3; ++k) glove.drift_phase(k) = uniform(rng, 0.0, 2.0 * std::numbers::pi);
  return glove;
}

Eigen::VectorXi glove_counts(const GloveModel& glove, const Eigen::VectorXd& angles,
                             double noise_counts, std::mt19937_64& rng) {
  Eigen::VectorXi counts(kSensors);
  for (int k = 0; k < kSensors; ++k) {
    const double raw = (angles(k) - glove.offset(k)) / glove.gain(k) + normal(rng, noise_counts);
    counts(k) = static_cast<int>(std::clamp(std::round(raw), 0.0, 255.0));
  }
  return counts;
}

Eigen::VectorXd glove_joint_angles(const GloveModel& glove, const Eigen::VectorXi& counts) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(kHandJoints);
  for (const JointRow& row : joint_rows(glove.cross_coupling)) {
    for (const Term& term : row.terms) {
      q(row.joint) += term.coefficient *
                      (glove.gain(term.sensor) * counts(term.sensor) + glove.offset(term.sensor));
    }
  }
  return q;
}

core::Json glove_calibration_json(const GloveModel& glove, const std::string& device) {
  core::Json joints = core::Json::object();
  const auto& names = core::human_hand_joint_names();
  for (const JointRow& row : joint_rows(glove.cross_coupling)) {
    core::Json terms = core::Json::array();
    for (const Term& term : row.terms) terms.push_back({term.sensor, term.coefficient});
    joints[names[static_cast<std::size_t>(row.joint)]] = terms;
  }
  std::vector<double> gain(glove.gain.data(), glove.gain.data() + kSensors);
  std::vector<double> offset(glove.offset.data(), glove.offset.data() + kSensors);
  return {
      {"device", device},           {"sensors", kSensors},  {"sensor_names", glove_sensor_names()},
      {"gain_rad_per_count", gain}, {"offset_rad", offset}, {"joints", joints}};
}

std::string glove_raw_text(const std::string& side, const std::vector<double>& stamps,
                           const std::vector<Eigen::VectorXi>& counts, int decimals) {
  std::string out = "# CyberGlove II raw log, " + side +
                    " hand (dexpbd synth): host time [s], 22 sensor values\n";
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    append_fixed(out, stamps[i], decimals);
    for (int k = 0; k < kSensors; ++k) {
      out += ' ';
      append_int(out, counts[i](k));
    }
    out += '\n';
  }
  return out;
}

std::string glove_export_text(const std::string& side, const GloveModel& glove,
                              const std::vector<double>& stamps,
                              const std::vector<Eigen::VectorXi>& counts) {
  using namespace std::chrono;
  const std::array<int, kSensors> columns = export_columns();
  std::string out = "# CyberGlove calibrated export, " + side +
                    " hand (dexpbd synth): UTC date and time, status, 22 angles [rad]\n";
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    // Whole milliseconds since the epoch, split into a calendar date and the time of day.
    const long long ms = std::llround(stamps[i] * 1000.0);
    const long long day_count = ms >= 0 ? ms / 86400000LL : (ms - 86399999LL) / 86400000LL;
    const long long ms_of_day = ms - day_count * 86400000LL;
    const year_month_day date{sys_days{days{day_count}}};
    const long long hour = ms_of_day / 3600000LL;
    const long long minute = (ms_of_day / 60000LL) % 60;
    const long long milli = ms_of_day % 60000LL;
    char head[64];
    std::snprintf(head, sizeof head, "%04d %02u %02u %02lld %02lld %02lld.%03lld 0",
                  static_cast<int>(date.year()), static_cast<unsigned>(date.month()),
                  static_cast<unsigned>(date.day()), hour, minute, milli / 1000, milli % 1000);
    out += head;
    const Eigen::VectorXd q = glove_joint_angles(glove, counts[i]);
    for (int k = 0; k < kSensors; ++k) {
      const int joint = columns[static_cast<std::size_t>(k)];
      const double angle = joint >= 0 ? q(joint) : glove.gain(k) * counts[i](k) + glove.offset(k);
      out += ' ';
      append_fixed(out, angle, 5);
    }
    out += '\n';
  }
  return out;
}

std::string glove_export_header_text() {
  const std::array<int, kSensors> columns = export_columns();
  std::string out = "# column -> joint map of the calibrated export ('-': column not used)\n";
  out += "columns " + std::to_string(kSensors) + "\n";
  for (const int joint : columns) {
    out += joint >= 0 ? core::human_hand_joint_names()[static_cast<std::size_t>(joint)]
                      : std::string("-");
    out += '\n';
  }
  return out;
}

// ---- Wrist trackers ---------------------------------------------------------------------

Eigen::Vector3d polhemus_angles(const Eigen::Matrix3d& R) {
  const double azimuth = std::atan2(R(1, 0), R(0, 0));
  const double elevation = std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2)));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  return {azimuth, elevation, roll};
}

Eigen::Isometry3d perturb_pose(const Eigen::Isometry3d& X, double position_noise,
                               double angle_noise, std::mt19937_64& rng) {
  Eigen::Vector3d dp, dr;
  for (int k = 0; k < 3; ++k) dp(k) = normal(rng, position_noise);
  for (int k = 0; k < 3; ++k) dr(k) = normal(rng, angle_noise);
  Eigen::Isometry3d Y = X;
  Y.translation() += dp;
  Y.linear() = X.linear() * core::rotation_from_vector(dr);
  return Y;
}

std::string fastrak_text(const std::vector<TrackerRecord>& records, int decimals) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  const double inch = metres_per(LengthUnit::kInch);
  std::string out =
      "# Polhemus Fastrak ASCII (dexpbd synth), positions in inches: host_time station x y z "
      "azimuth elevation roll\n";
  for (const TrackerRecord& r : records) {
    append_fixed(out, r.stamp, decimals);
    out += ' ';
    append_int(out, r.station);
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_fixed(out, r.X_TrackerSensor.translation()(k) / inch, 4);
    }
    const Eigen::Vector3d angles = polhemus_angles(r.X_TrackerSensor.linear());
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_fixed(out, angles(k) * kDeg, 4);
    }
    out += '\n';
  }
  return out;
}

std::string liberty_text(const std::vector<double>& stamps,
                         const std::vector<std::vector<Eigen::Isometry3d>>& X_TrackerSensor,
                         int decimals) {
  const double cm = metres_per(LengthUnit::kCentimetre);
  const std::size_t sensors = X_TrackerSensor.size();
  std::string out = "Time";
  for (std::size_t s = 1; s <= sensors; ++s) {
    const std::string i = std::to_string(s);
    out += ",w" + i + ",x" + i + ",y" + i + ",z" + i;
  }
  for (std::size_t s = 1; s <= sensors; ++s) {
    const std::string i = std::to_string(s);
    out += ",loc" + i + "_x,loc" + i + "_y,loc" + i + "_z";
  }
  out += '\n';
  for (std::size_t r = 0; r < stamps.size(); ++r) {
    append_fixed(out, stamps[r], decimals);
    for (std::size_t s = 0; s < sensors; ++s) {
      Eigen::Quaterniond q(X_TrackerSensor[s][r].linear());
      q.normalize();
      if (q.w() < 0.0) q.coeffs() = -q.coeffs();
      for (const double v : {q.w(), q.x(), q.y(), q.z()}) {
        out += ',';
        append_fixed(out, v, 7);
      }
    }
    for (std::size_t s = 0; s < sensors; ++s) {
      for (int k = 0; k < 3; ++k) {
        out += ',';
        append_fixed(out, X_TrackerSensor[s][r].translation()(k) / cm, 4);
      }
    }
    out += '\n';
  }
  return out;
}

// ---- Tactile glove ----------------------------------------------------------------------

double FsrChannel::counts(double force) const {
  if (force <= 0.0) return 0.0;
  const double x = std::pow(force / f_half, beta);
  return c_max * x / (1.0 + x);
}

double FsrChannel::force_at(double c) const {
  if (c <= 0.0) return 0.0;
  const double x = c / (c_max - c);
  return f_half * std::pow(x, 1.0 / beta);
}

FsrChannel draw_fsr_channel(std::mt19937_64& rng) {
  FsrChannel channel;
  channel.c_max = uniform(rng, 1080.0, 1150.0);
  channel.f_half = uniform(rng, 3.0, 8.0);
  channel.beta = uniform(rng, 0.7, 0.95);
  return channel;
}

double FsrHysteresis::step(double force) {
  // z in [0, h]: relative excess of the reading over the loading curve. Loading pulls it to 0,
  // unloading to h, both as the log-force changes by about kappa.
  constexpr double kForce0 = 0.05;  // [N], keeps the logarithm finite at zero force
  constexpr double kKappa = 0.15;
  const double delta = std::log((force + kForce0) / (previous_ + kForce0));
  if (delta > 0.0) {
    z_ *= std::exp(-delta / kKappa);
  } else if (delta < 0.0) {
    z_ = h_ - (h_ - z_) * std::exp(delta / kKappa);
  }
  previous_ = force;
  return force * (1.0 + z_);
}

core::Json tactile_calibration_json(const std::vector<FsrChannel>& channels,
                                    const std::vector<std::string>& segments,
                                    const std::string& device) {
  DEXPBD_DEMAND(channels.size() == segments.size(), "one segment per channel");
  core::Json list = core::Json::array();
  constexpr int kPoints = 40;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const FsrChannel& ch = channels[c];
    // Dead band below kFsrDeadBandCounts, then log-spaced points of the loading curve up to
    // the full ADC scale.
    const double f_min = ch.force_at(kFsrDeadBandCounts + 3.0);
    const double f_max = ch.force_at(kAdcMax);
    core::Json curve = core::Json::array();
    curve.push_back({kFsrDeadBandCounts, 0.0});
    double last_counts = kFsrDeadBandCounts;
    for (int k = 0; k < kPoints; ++k) {
      const double f = f_min * std::pow(f_max / f_min, static_cast<double>(k) / (kPoints - 1));
      const double counts = k == kPoints - 1 ? kAdcMax : std::round(ch.counts(f) * 1000.0) / 1000.0;
      if (counts <= last_counts) continue;
      const double force = k == kPoints - 1 ? f_max : ch.force_at(counts);
      curve.push_back({counts, std::round(force * 1e6) / 1e6});
      last_counts = counts;
    }
    list.push_back({{"segment", segments[c]}, {"curve_adc_newtons", curve}});
  }
  return {{"device", device}, {"channels", list}};
}

std::string tactile_text(const std::string& side, const std::vector<double>& stamps,
                         const std::vector<Eigen::VectorXi>& counts, int decimals) {
  std::string out =
      "# FSR glove, " + side + " hand (dexpbd synth): host time [s], ADC counts of channels 0-9\n";
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    append_fixed(out, stamps[i], decimals);
    for (int c = 0; c < counts[i].size(); ++c) {
      out += ' ';
      append_int(out, counts[i](c));
    }
    out += '\n';
  }
  return out;
}

// ---- Vision -----------------------------------------------------------------------------

Eigen::Isometry3d camera_looking_at(const Eigen::Vector3d& p_WCamera,
                                    const Eigen::Vector3d& p_WTarget) {
  const Eigen::Vector3d z = (p_WTarget - p_WCamera).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = p_WCamera;
  return X;
}

std::string vision_text(const std::vector<VisionFrame>& frames, int decimals) {
  std::string out = "time,object_id,x,y,z,qw,qx,qy,qz,confidence\n";
  for (const VisionFrame& frame : frames) {
    for (const VisionRow& row : frame.rows) {
      append_fixed(out, frame.stamp, decimals);
      out += ',';
      out += row.label;
      for (int k = 0; k < 3; ++k) {
        out += ',';
        append_fixed(out, row.X_CameraObject.translation()(k), 5);
      }
      Eigen::Quaterniond q(row.X_CameraObject.linear());
      q.normalize();
      if (q.w() < 0.0) q.coeffs() = -q.coeffs();
      for (const double v : {q.w(), q.x(), q.y(), q.z()}) {
        out += ',';
        append_fixed(out, v, 7);
      }
      out += ',';
      append_fixed(out, row.confidence, 3);
      out += '\n';
    }
  }
  return out;
}

}  // namespace dexpbd::capture::synth::internal
