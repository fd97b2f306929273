// JSON form of the constraint regions, as stored in the strategy-graph file (docs/regions.md):
//   {"type": "box", "center": [x, y, z], "quaternion_wxyz": [w, x, y, z],
//    "half_extents": [a, b, c]}
//   {"type": "sphere", "center": [x, y, z], "radius": r}
//   {"type": "cylinder", "center": [x, y, z], "axis": [x, y, z], "radius": r,
//    "half_height": h}
//   {"type": "cone_cut", "apex": [x, y, z], "axis": [x, y, z], "half_angle": theta,
//    "near": n, "far": f}
// Values in the units of the constrained 3-vector (metres or radians); angles in radians.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "dexpbd/constraints/regions.hpp"

namespace dexpbd::constraints {

nlohmann::json region_to_json(const Region& region);

/// Reads a region. `where` names the file and element (e.g. "strategy.json: nodes[2].region");
/// throws InputError naming where + the field: unknown type or field, missing field, wrong
/// count, non-finite number, non-positive size, half-angle outside (0, pi/2), near >= far, a
/// zero axis or quaternion. Axes and quaternions are normalised.
Region region_from_json(const nlohmann::json& j, const std::string& where);

}  // namespace dexpbd::constraints
