// Resampling of timestamped device streams onto one uniform timeline: linear interpolation
// for positions, angles and forces, SLERP for rotations, and a maximum gap beyond which a
// sample is marked missing instead of interpolated. Nothing is ever extrapolated.
#pragma once

#include <Eigen/Geometry>
#include <vector>

namespace dexpbd::capture {

/// Two times closer than this [s] are the same instant: a target time this close to a source
/// time takes that source sample as it is (exact hit), including at the ends of the source.
inline constexpr double kTimeTolerance = 1e-9;

struct ResampleOptions {
  /// Rate of the timeline the importer builds with uniform_timeline [Hz] (resample() itself
  /// takes the target times as given).
  double rate_hz = 25.0;
  /// Largest time between the two source samples around a target time [s]; when they are
  /// further apart the target sample is missing. Target times outside the source's time range
  /// are always missing (no extrapolation).
  double max_gap = 0.2;
};

/// Uniform timeline t_k = t_begin + k / rate_hz for every k with t_k <= t_end (+ kTimeTolerance).
/// Empty when t_end < t_begin. Precondition (DEXPBD_DEMAND): finite times, rate_hz > 0.
std::vector<double> uniform_timeline(double t_begin, double t_end, double rate_hz);

/// A timestamped vector stream: times [s] strictly increasing, one value per time, all values
/// of one dimension.
struct VectorStream {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> values;
  /// 1-based line of each sample in its source file (device parsers fill it; may be empty).
  std::vector<int> lines;
};
/// A timestamped pose stream (times [s] strictly increasing, one pose per time).
struct PoseStream {
  std::vector<double> t;
  std::vector<Eigen::Isometry3d> values;
  /// 1-based line of each sample in its source file (device parsers fill it; may be empty).
  std::vector<int> lines;
};

template <typename T>
struct Resampled {
  /// One value per target time. A missing sample holds zeros of the stream's dimension (a
  /// vector) or the identity (a pose): a fill value, never an estimate.
  std::vector<T> values;
  std::vector<char> valid;  ///< 1 measured or interpolated, 0 missing
  int gaps = 0;             ///< number of runs of missing samples inside the source time range
  int missing = 0;          ///< number of missing samples (inside and outside the source range)
};

/// Resamples a stream onto the target times `t` (non-decreasing). A target time gets
/// - the source value itself when a source time is within kTimeTolerance of it;
/// - otherwise, between source samples i and i+1 no more than options.max_gap apart, the
///   linear interpolation (vectors) or translation-linear, rotation-SLERP interpolation (poses,
///   core::interpolate);
/// - otherwise (a longer gap, before the first or after the last source sample, or an empty
///   stream) it is missing.
/// Preconditions (DEXPBD_DEMAND, a programming error: device parsers reject out-of-order
/// timestamps with a file-and-line InputError before resampling): stream times finite and
/// strictly increasing, as many values as times, one dimension for all vectors, target times
/// finite and non-decreasing, max_gap >= 0.
Resampled<Eigen::VectorXd> resample(const VectorStream& stream, const std::vector<double>& t,
                                    const ResampleOptions& options);
Resampled<Eigen::Isometry3d> resample(const PoseStream& stream, const std::vector<double>& t,
                                      const ResampleOptions& options);

}  // namespace dexpbd::capture
