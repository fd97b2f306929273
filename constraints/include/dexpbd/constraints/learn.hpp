// Learning a strategy graph from demonstrations of one task (issue 4, seed 003 section 6):
// segment every demonstration, keep the largest subset with one segment count, then for every
// segment generate the frames (fingertips, wrists, labelled object frames, contact frames held
// through the segment, their start copies, the world) and the task constraints: position and
// orientation constraints for every (a, b) pair and region type, contact, configuration and
// force constraints; node constraints from each segment's end samples, arc constraints from the
// whole segment; temporal constraints from the demonstrated durations. docs/learning.md.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/constraints/pose_constraints.hpp"
#include "dexpbd/constraints/segment_constraints.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/segmentation/consistency.hpp"

namespace dexpbd::constraints {

struct LearnOptions {
  segmentation::SegmentationOptions segmentation;
  /// Region types of the position and orientation constraints (default: all four).
  std::vector<RegionType> regions = {RegionType::kBox, RegionType::kSphere, RegionType::kCylinder,
                                     RegionType::kConeCut};
  RegionFitOptions fit;
  /// Contacts, forces (selection is set per node/arc by learn_strategy).
  SegmentConstraintOptions segment;
  /// Add the start copy of every frame to the extended set (the seed's extended set).
  bool start_frames = true;
  /// Add the world frame to the extended set (absolute positions/orientations).
  bool world_frame = true;
  /// Skip (a, b) pairs fixed on the same rigid body (two labelled frames of one object, a
  /// fingertip and a contact frame on its distal link, any two static frames): their relative
  /// transform is constant by construction and carries no information about the task.
  bool skip_rigid_pairs = true;
  /// Fit regions to the convex hull's vertices of a segment's samples (more than 64 points) instead
  /// of all samples: every region type is convex, so it contains the samples exactly when it
  /// contains the hull's vertices; the fits are 3-6x faster. Only the fits' starting guesses
  /// (principal axes) see the difference.
  bool hull_reduction = true;
  /// Hands whose frames take part (empty: every hand of the demonstrations).
  std::vector<std::string> hands;
  /// Node names after "start" (empty: "subgoal_1", ...); when given, one per segment.
  std::vector<std::string> node_names;
  /// Node contacts, forces and joint ranges come from each segment's last samples, this long [s]
  /// (one sample at least); node pose constraints from the last sample.
  double node_window_s = 0.2;
  /// A contact takes part in a node when measured in at least this fraction of the node
  /// window's samples (all demonstrations). Lower than the segments' 95 %: the window is short
  /// (5 samples x 6 demonstrations at 25 Hz), one sample lost to sensor noise near the contact
  /// threshold costs 3 %.
  double node_contact_fraction = 0.8;
  /// Worker threads for the region fits (0: all cores). The result does not depend on it.
  int threads = 0;
};

/// What happened in one segment.
struct SegmentLearnReport {
  int index = 0;  ///< 1-based, as the arc's target node
  std::vector<std::string> frames;
  std::vector<std::string> extended;
  std::vector<std::string> contacts;  ///< held contacts "a<>b" with their fractions in report
  std::vector<double> contact_fractions;
  /// Contacts of hand links without a frame (keypoint recordings): no contact frames.
  std::vector<std::string> contacts_without_frames;
  int node_constraints = 0;
  int arc_constraints = 0;
  int pairs_without_samples = 0;
  int rigid_pairs_skipped = 0;
};

struct LearnResult {
  StrategyGraph graph;
  segmentation::TaskSegmentation segmentation;
  std::vector<SegmentLearnReport> segments;
  double seconds_segmentation = 0.0;
  double seconds_constraints = 0.0;
};

/// Progress callback: (done, total) fits.
using LearnProgress = std::function<void(std::size_t, std::size_t)>;

/// Learns the strategy graph. `sources` names each demonstration for error messages (file
/// paths; may be empty). Throws InputError for an empty set, demonstrations of different tasks
/// or with different hands/objects, a demonstration without the streams segmentation needs,
/// and when no consistent subset has at least one segment.
LearnResult learn_strategy(const std::vector<capture::Demonstration>& demos,
                           core::ObjectLibrary& objects, const LearnOptions& options = {},
                           const LearnProgress& progress = {});

/// The report of a learn run: segmentation consistency, per-segment frames and contacts,
/// constraint counts by type and node/arc, timings.
core::Json to_json(const LearnResult& result);

/// The rigid body a frame is fixed on during a segment ("static" for the world, the table and
/// every start frame; "object:<name>"; "<hand>.<link>" for hand frames and hand-link contact
/// frames). Two frames on the same body have a constant relative transform.
std::string rigid_body_of(const FrameRef& frame);

}  // namespace dexpbd::constraints
