// Segmentation of a demonstration into subgoals: a new subgoal starts where the finger joint
// velocities, the rate of change of the fingertip forces and the wrist velocities (linear and
// angular) of every hand all fall below thresholds, with a hysteresis model (separate "enter
// rest" and "leave rest" thresholds, a minimum rest duration, a minimum segment length).
// Implements seed 003 (Learning of Planning Models for Dexterous Manipulation Based on Human
// Demonstrations), section 6 "Learning and Correspondence Problem", first paragraph; the
// hysteresis follows the segmentation of its reference [10]. See docs/segmentation.md.
#pragma once

#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/core/json_io.hpp"

namespace dexpbd::segmentation {

/// Hysteresis thresholds of one activity measure, in its SI unit. A sample can enter a rest
/// only when the measure is <= enter; a rest ends when it exceeds leave (leave >= enter).
struct Hysteresis {
  double enter = 0.0;
  double leave = 0.0;
};

/// Where the boundary between two segments lies inside the rest phase that separates them.
enum class BoundaryPlacement {
  /// floor((begin + calm_end) / 2) of the rest phase (default): the middle of its calm core,
  /// which is symmetric in the thresholds (both ends at the enter threshold).
  kRestMiddle,
  kRestStart,  ///< its first sample
  kRestEnd,    ///< one past its last sample (the first sample of the next motion)
};

/// Options of segment(). Defaults measured on synthesised spoon-lift and bottle-open
/// demonstrations (docs/segmentation.md#defaults).
struct SegmentationOptions {
  /// Half width h of the Savitzky-Golay differentiator (window 2h + 1 samples, quadratic fit).
  int half_window = 3;
  /// Euclidean norm of the 20 joint velocities of a hand [rad/s].
  Hysteresis finger_joint_speed{0.35, 0.6};
  /// Keypoint hands (measured frames, no joint angles): Euclidean norm of the stacked
  /// velocities of the fingertips relative to the wrist, in the wrist frame [m/s].
  Hysteresis fingertip_speed{0.03, 0.05};
  /// Euclidean norm of the rates of change of a hand's tactile channels [N/s].
  Hysteresis force_rate{1.0, 2.0};
  /// Wrist linear speed [m/s].
  Hysteresis wrist_linear_speed{0.015, 0.025};
  /// Wrist angular speed (body-frame angular velocity norm) [rad/s].
  Hysteresis wrist_angular_speed{0.06, 0.1};
  /// A rest phase shorter than this is ignored [s].
  double min_rest_s = 0.3;
  /// Segments shorter than this are merged with a neighbour [s].
  double min_segment_s = 0.8;
  BoundaryPlacement boundary = BoundaryPlacement::kRestMiddle;

  /// Throws InputError naming the field when a value is out of range (h < 1, a threshold <= 0
  /// or not finite, leave < enter, a negative duration).
  void validate() const;
  core::Json to_json() const;
};

/// A segment [begin, end) in sample indices, and in seconds: begin_s = t[begin], end_s = t[end]
/// (for the last segment t[N-1] + 1 / rate_hz, the end of the last sample's interval).
struct Segment {
  int begin = 0;
  int end = 0;
  double begin_s = 0.0;
  double end_s = 0.0;
};

/// A rest phase [begin, end): consecutive samples in the rest state of the hysteresis. It starts
/// at a calm sample (every measure <= enter) and ends at a sample above a leave threshold, so
/// its tail lies between the thresholds; [begin, calm_end) ends at its last calm sample.
struct RestPhase {
  int begin = 0;
  int end = 0;
  int calm_end = 0;
  bool interior = false;  ///< motion (a measure above its leave threshold) before and after it
  bool boundary = false;  ///< it produced a segment boundary (interior and not merged away)
};

/// One activity measure over the demonstration.
struct ActivitySignal {
  std::string name;  ///< "<hand>.finger_joints", ".fingertips", ".force_rate", ".wrist_linear",
                     ///< ".wrist_angular"
  std::string unit;  ///< "rad/s", "m/s", "N/s"
  Hysteresis thresholds;
  std::vector<double> speed;       ///< per sample, SI; 0 where unknown
  std::vector<char> known;         ///< 1 where every sample of the differentiator window is valid
  std::vector<double> normalised;  ///< speed / thresholds.enter (1 = rest threshold); 0 unknown
};

enum class SegmentationStatus {
  kOk,          ///< at least one interior boundary
  kNoBoundary,  ///< no interior rest: the whole demonstration is one segment
};

struct SegmentationStats {
  int rest_phases = 0;          ///< rest phases of at least min_rest_s
  int short_rests_ignored = 0;  ///< rest phases shorter than min_rest_s
  int merged_segments = 0;      ///< boundaries removed to respect min_segment_s
  int unknown_samples = 0;      ///< samples where some measure is unknown (missing data, edges)
};

/// Result of segment() for one demonstration.
struct Segmentation {
  std::string demonstration;  ///< Demonstration::name
  std::string task;
  double rate_hz = 0.0;
  int num_samples = 0;
  SegmentationStatus status = SegmentationStatus::kOk;
  std::vector<Segment> segments;  ///< cover [0, num_samples) without gaps, in order
  std::vector<int> boundaries;    ///< interior boundaries: segments[i + 1].begin
  std::vector<RestPhase> rests;   ///< accepted rest phases (>= min_rest_s)
  std::vector<ActivitySignal> signals;
  /// Per sample: max over the known measures of speed / enter threshold; 0 where none is known.
  std::vector<double> activity;
  /// Per sample: the hysteresis state (1 rest) before the min_rest_s filter.
  std::vector<char> rest_raw;
  /// Per sample: 1 inside an accepted rest phase.
  std::vector<char> rest;
  SegmentationStats stats;
  SegmentationOptions options;

  int segment_count() const { return static_cast<int>(segments.size()); }
};

/// Segments one demonstration. Every hand contributes the measures its streams allow: finger
/// joints (q) or fingertips (measured frames), force rate (tactile stream), wrist linear and
/// angular speed (wrist stream). A measure is known at sample k only when every sample of the
/// differentiator window around k is valid: missing samples are never interpolated or assumed
/// at rest. Hysteresis per sample: "calm" when every measure is known and <= its enter
/// threshold, "active" when some known measure exceeds its leave threshold; the rest state
/// starts at a calm sample and lasts until an active sample or a sample with an unknown measure.
/// Deterministic.
/// @throws InputError naming the demonstration when it has no samples, rate_hz <= 0, or no hand
///   with finger data (joint angles or measured fingertip frames) and a wrist stream; or naming
///   the option when options.validate() fails.
Segmentation segment(const capture::Demonstration& demo, const SegmentationOptions& options = {});

core::Json to_json(const Segmentation& segmentation);
const char* to_string(SegmentationStatus status);
const char* to_string(BoundaryPlacement placement);

}  // namespace dexpbd::segmentation
