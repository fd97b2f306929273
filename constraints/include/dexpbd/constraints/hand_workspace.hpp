// Human-vs-robot hand workspace comparison (seed 003, section 6.1, the correspondence problem):
// "the minimal and maximal value for each finger joint was determined. We transformed the
// resulting hypercube into the Cartesian space using forward kinematics. We applied Rosenbrock
// optimization to determine a 3d-translation (x, y, z) and 1d-rotation (y), which aligns the
// transformed hypercube with the [robot hand] workspace. The objective function is the sum of
// four weighted distance values. For each finger, the distance value is the average distance of
// the set of points in the hypercube, which are not included in the [robot] workspace, to the
// closest point in the [robot] workspace."
//
// Per finger, the human fingertip points (joint box sampled, FK, human wrist frame) are mapped
// into the robot wrist frame by p_R = R_y(theta) p_H + t; the robot fingertip workspace (the
// finger's dofs sampled within their limits, FK, robot wrist frame) is a voxel occupancy grid
// with an exact Euclidean distance transform (Felzenszwalb & Huttenlocher, "Distance Transforms
// of Sampled Functions", Theory of Computing 8, 2012) read with trilinear interpolation. See
// docs/hand_workspace.md for the objective, the options and measured figures.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/core/hand_map.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/model.hpp"
#include "dexpbd/core/rosenbrock.hpp"

namespace dexpbd::constraints {

/// A box of the 20 human hand joints (core::human_hand_joint_names() order) [rad].
struct HumanJointRange {
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
};

/// The full joint limits of a human hand model (20 dofs).
HumanJointRange model_joint_range(const core::KinematicModel& human_hand);

/// Joint hypercube of demonstrated configurations: min/max of HandTrack::q over the valid
/// samples of every track. Throws InputError(where, ...) when no track has a valid glove sample
/// or a sample does not have 20 finite values.
HumanJointRange demonstrated_joint_range(const std::vector<const capture::HandTrack*>& tracks,
                                         const std::string& where);

/// What Rosenbrock minimises (the reported figures always follow the seed's definition).
enum class WorkspaceObjective {
  /// The seed's: sum_f w_f * (mean distance over the finger's points outside the workspace).
  kSeed,
  /// sum_f w_f * (mean distance over all the finger's points) = fraction_outside * seed value:
  /// continuous in (t, theta), unlike kSeed, whose mean jumps as points enter or leave.
  kMeanOverAll,
  /// kMeanOverAll first, then kSeed from the better (by kSeed) of that result and the start.
  kMeanOverAllThenSeed,
};

/// Rosenbrock defaults for the alignment: initial steps 1 cm (x, y, z) and 0.1 rad (theta),
/// step tolerance 1e-3 (10 um, 1e-4 rad), function tolerance 1e-7 m per stage (ends the search
/// on the plateau f = 0, where the human box fits entirely), 4000 evaluations.
core::RosenbrockOptions default_workspace_optimiser();

struct WorkspaceOptions {
  /// Quasi-random (scrambled Halton) samples of each human finger's joint box, >= 1.
  int samples_per_finger = 20000;
  /// The same for each robot finger's joint box (plus the boundary lattice), >= 1. Dense, since
  /// a human point counts as inside only where the 8 voxels around it are occupied.
  int robot_samples_per_finger = 200000;
  /// Lattice points per joint on the robot box's corners, edges and 2-faces (0: none, else >= 2).
  int boundary_lattice = 16;
  /// Edge of a voxel of the robot workspace occupancy/distance grid [m], > 0.
  double voxel_size = 0.002;
  /// Grid bounds = robot workspace bounding box grown by this on every side [m], >= 0.
  double grid_margin = 0.05;
  /// Occupied voxels are dilated this many voxels (26-neighbourhood) so sampling holes inside
  /// the workspace do not count as outside, >= 0.
  int dilation_voxels = 1;
  /// Weight per human finger; every mapped finger needs one (seed: thumb 0.5, others 0.16).
  std::map<std::string, double> weights = {
      {"thumb", 0.5}, {"index", 0.16}, {"middle", 0.16}, {"ring", 0.16}};
  /// Seeds the Halton scrambling (Cranley-Patterson shifts); same seed, same result.
  std::uint64_t seed = 1;
  WorkspaceObjective objective = WorkspaceObjective::kMeanOverAllThenSeed;
  /// Options of each Rosenbrock run over x = (t_x, t_y, t_z, theta), starting at 0.
  core::RosenbrockOptions optimiser = default_workspace_optimiser();
  /// Each minimisation is restarted from its optimum (fresh directions and steps) up to this
  /// many times while a restart lowers f by more than optimiser.function_tolerance, >= 0.
  int restarts = 3;
};

/// A finger's comparison at one alignment.
struct FingerWorkspaceDistance {
  std::string finger;           ///< human finger name
  double weight = 0.0;          ///< its weight in the objective
  double mean_distance_m = 0;   ///< seed's value: mean over outside points (0 when none) [m]
  double mean_all_m = 0;        ///< mean over all points (= fraction_outside * mean_distance_m)
  double max_distance_m = 0;    ///< largest distance of a human point [m]
  double fraction_outside = 0;  ///< share of the human points outside the robot workspace
  int human_points = 0;
  int robot_points = 0;  ///< robot workspace samples
};

struct WorkspaceComparison {
  std::string human_hand;  ///< "left" / "right" (empty for raw point sets)
  std::string robot_hand;  ///< e.g. "right Allegro"
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< t [m]
  double rotation_y_rad = 0.0;                            ///< theta
  /// Human wrist frame in the robot wrist frame: translation(t) * R_y(theta).
  Eigen::Isometry3d X_RobotWrist_HumanWrist = Eigen::Isometry3d::Identity();
  /// Mapped fingers (thumb, index, middle, ring, little order) at the optimum / at identity.
  std::vector<FingerWorkspaceDistance> fingers;
  std::vector<FingerWorkspaceDistance> fingers_before;
  /// Human fingers without a robot counterpart (not compared).
  std::vector<std::string> unmapped_fingers;
  double objective = 0.0;         ///< seed's objective at the optimum [m]
  double before_objective = 0.0;  ///< seed's objective at identity alignment [m]
  WorkspaceObjective minimised = WorkspaceObjective::kSeed;
  int evaluations = 0;  ///< objective evaluations over all Rosenbrock runs
  core::RosenbrockStatus status = core::RosenbrockStatus::kConverged;  ///< of the last run
};

/// A voxel grid over a point set: occupancy (dilated) and the Euclidean distance of every voxel
/// centre to the nearest occupied voxel centre.
class WorkspaceGrid {
 public:
  /// Throws InputError("WorkspaceGrid: points") for an empty or non-finite point set and
  /// InputError("WorkspaceGrid") for voxel_size <= 0, margin < 0 or dilation_voxels < 0.
  WorkspaceGrid(const std::vector<Eigen::Vector3d>& points, double voxel_size, double margin,
                int dilation_voxels);

  /// Trilinear interpolation of the distance field; outside the grid, the distance to the grid
  /// box (of voxel centres) plus the field at the nearest box point. Continuous in p; 0 exactly
  /// when all 8 surrounding voxel centres are occupied [m].
  double distance(const Eigen::Vector3d& p) const;
  /// distance(p) == 0.
  bool contains(const Eigen::Vector3d& p) const { return distance(p) <= 0.0; }

  const std::array<int, 3>& size() const { return size_; }
  const Eigen::Vector3d& origin() const { return origin_; }  ///< centre of voxel (0, 0, 0)
  double voxel_size() const { return voxel_; }
  int occupied_voxels() const { return occupied_; }

 private:
  std::array<int, 3> size_{};
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double voxel_ = 0.0;
  int occupied_ = 0;
  std::vector<float> distance_;  // [m], index x + nx (y + ny z)
};

/// Exact squared Euclidean distance transform (Felzenszwalb-Huttenlocher, separable): for each
/// voxel, the squared distance in voxel units to the nearest voxel with occupied != 0; +inf
/// everywhere when none is occupied. Index x + nx (y + ny z). Precondition (DEXPBD_DEMAND):
/// occupied.size() == nx ny nz, sizes >= 1.
std::vector<double> squared_distance_transform(const std::vector<char>& occupied,
                                               const std::array<int, 3>& size);

/// One finger's points: the human fingertip points (human wrist frame) and the robot fingertip
/// workspace samples (robot wrist frame) [m].
struct FingerPointSets {
  std::string finger;
  std::vector<Eigen::Vector3d> human;
  std::vector<Eigen::Vector3d> robot;
};

/// The alignment on raw point sets (compare_hand_workspaces samples and calls this). Weights
/// come from options.weights by finger name. Throws InputError for an empty finger list, empty
/// or non-finite point sets, a finger without weight, or bad options.
WorkspaceComparison align_point_workspaces(const std::vector<FingerPointSets>& fingers,
                                           const WorkspaceOptions& options = {});

/// The seed's comparison of a human hand (parameters, joint box) with a robot hand. The human
/// side must match hand.human_hand; every mapped finger needs hand.frames["<finger>_tip"] and
/// hand.frames["wrist"] (else hand.robot_wrist). The robot arm and the other fingers stay at the
/// neutral configuration. Throws InputError on inconsistent input.
WorkspaceComparison compare_hand_workspaces(const core::HumanHandParameters& human,
                                            const HumanJointRange& range,
                                            const core::KinematicModel& robot,
                                            const core::HandCorrespondence& hand,
                                            const WorkspaceOptions& options = {});

std::string to_string(WorkspaceObjective objective);
core::Json to_json(const WorkspaceComparison& comparison);

}  // namespace dexpbd::constraints
