// Correspondence relaxation (issue 4, seed 003 section 6.1): a strategy graph learned on the
// human hand is rewritten for a robot hand. Regions of constraints on hand frames are enlarged
// by how much the hands differ — each finger by the distance between the human and robot
// fingertip workspaces (constraints/hand_workspace.hpp), the wrist by a fixed margin — and the
// constraints that have no robot counterpart are dropped and reported: those on a finger the
// robot lacks (the Allegro has no little finger) and the human joint-space (configuration)
// constraints. docs/relaxation.md.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/hand_map.hpp"

namespace dexpbd::constraints {

struct RelaxationOptions {
  /// Position constraints on a wrist (or palm) frame grow by this [m] (seed: 40 mm).
  double wrist_position_margin = 0.040;
  /// Orientation constraints on a wrist (or palm) frame grow by this [rad] (seed: 15 deg).
  double wrist_orientation_margin = 15.0 * 3.14159265358979323846 / 180.0;
  /// Orientation constraints on a finger frame grow by this [rad] (the seed relaxes only the
  /// wrist's orientation; 0 by default).
  double finger_orientation_margin = 0.0;
  /// Position constraints on a finger frame grow by the finger's margin [m]: human finger name
  /// -> margin (from the workspace comparison), for every hand ...
  std::map<std::string, double> finger_position_margins;
  /// ... unless given for the hand: hand name -> finger -> margin [m]. Every mapped finger of
  /// every hand needs a margin from one of the two.
  std::map<std::string, std::map<std::string, double>> hand_finger_position_margins;
  /// Position and orientation constraints on a frame fixed on an object (its labelled frames,
  /// contact frames on it, their start copies) grow by these [m], [rad]: the uncertainty of the
  /// object localisation. A region fitted to a few noisy pose samples is about as wide as the
  /// noise, so the noise-free motion the demonstrations measured (and a faithful reproduction of
  /// it) falls outside it; seed 003 (section 9): constraints "can be relaxed to consider the
  /// noise in the sensor setup". 0 by default (as the seed's relaxation); `dexpbd run` sets twice
  /// the synthesised camera's RMS noise for synthesised demonstrations (docs/relaxation.md).
  double object_position_margin = 0.0;
  double object_orientation_margin = 0.0;

  /// The finger's position margin of `hand`, or nullopt when none is given.
  std::optional<double> finger_margin(const std::string& hand, const std::string& finger) const;
};

/// Why a constraint was removed.
struct DroppedConstraint {
  int id = 0;
  std::string where;  ///< "node 2" / "arc 1"
  std::string name;
  std::string reason;
};

struct RelaxationResult {
  StrategyGraph graph;
  std::vector<DroppedConstraint> dropped;
  int enlarged = 0;
  std::map<std::string, int> enlarged_by_type;
};

/// The margin a frame contributes to a position or orientation constraint: its hand's wrist
/// margin for wrist/palm frames and palm contact frames, its finger's margin for fingertip
/// frames and finger-link contact frames, the object margin for object frames and contact frames
/// on an object, 0 for table and world frames. Start frames count like the frames they copy.
double frame_margin(const FrameRef& frame, PoseQuantity quantity, const RelaxationOptions& options);

/// The human finger a frame or contact model refers to ("right/little_tip",
/// "left.ring_distal<>cup"), if any.
std::optional<std::string> finger_of(const FrameRef& frame);

/// Relaxes a human strategy graph for the robot of `hand_map`: each position/orientation
/// constraint's region grows by the sum of its two frames' margins (enlarged()); constraints on
/// an unmapped finger and configuration constraints are dropped. The result's embodiment is the
/// robot (`robot_file` as given, `relaxation_report` stored in it). InputError when the graph is
/// not a human graph, a hand of the graph has no correspondence, or a mapped finger has no
/// margin.
RelaxationResult relax_strategy(const StrategyGraph& human, const core::HandMap& hand_map,
                                const std::string& robot_file, const RelaxationOptions& options,
                                const core::Json& relaxation_report = core::Json::object());

/// The report: margins, counts enlarged by type, dropped constraints with reasons.
core::Json to_json(const RelaxationResult& result, const RelaxationOptions& options);

/// The demonstrated joint hypercube of a hand: the union of its configuration constraints over
/// the graph's arcs (lower = min, upper = max per joint). False when it has none (a keypoint
/// recording without joint angles).
bool graph_joint_range(const StrategyGraph& graph, const std::string& hand, Eigen::VectorXd& lower,
                       Eigen::VectorXd& upper);

}  // namespace dexpbd::constraints
