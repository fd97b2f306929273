// Bringing objects to rest on the table in the Bullet world (docs/simulation.md, "Settling"):
// a scene whose object poses were not measured at rest (an object substituted by `dexpbd map`,
// placed with its com frame where the old object's was) gets the poses the physics holds still.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "dexpbd/simulation/world.hpp"

namespace dexpbd::simulation {

struct SettleOptions {
  WorldOptions world;
  /// Each settled object is first moved along the table's normal so that its lowest
  /// convex-piece vertex is this far above the table top [m] (then it drops onto it).
  double clearance = 1e-3;
  double max_time = 5.0;  ///< [s] simulated; not at rest by then: SettledObject::at_rest false
  /// At rest once, for `rest_time` [s] in a row, the fastest point of its convex pieces moves
  /// slower than `rest_speed` [m/s] (|v_com| + |omega| * the pieces' radius about the com).
  double rest_time = 0.2;
  double rest_speed = 2e-3;
};

struct SettledObject {
  std::string name;
  Eigen::Isometry3d X_WO_given = Eigen::Isometry3d::Identity();    ///< as described
  Eigen::Isometry3d X_WO_dropped = Eigen::Isometry3d::Identity();  ///< moved to the clearance
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();          ///< at rest (or at max_time)
  double lift = 0.0;         ///< [m] the move along the table normal (< 0: lowered)
  bool at_rest = false;      ///< reached rest within max_time
  double rest_after = 0.0;   ///< [s] simulated time at which the rest began
  bool on_table = false;     ///< its centre of mass ends above the table's top and footprint
  double translation = 0.0;  ///< [m] |com displacement| from X_WO_dropped to X_WO
  double rotation = 0.0;     ///< [rad] angle of the rotation from X_WO_dropped to X_WO
};

struct SettleResult {
  std::vector<SettledObject> objects;  ///< the settled ones, in the order asked
  double simulated_time = 0.0;         ///< [s]
  bool all_at_rest = false;            ///< every settled object at rest and on the table
};

/// Settles the objects named `names` of `description` (every other object static at its pose;
/// the robot is left out: the objects rest on the table, not on the robot). InputError when the
/// description has no table or no object of a name, or a settled object is not above the table's
/// footprint.
SettleResult settle_objects(const WorldDescription& description,
                            const std::vector<std::string>& names,
                            const SettleOptions& options = {});

}  // namespace dexpbd::simulation
