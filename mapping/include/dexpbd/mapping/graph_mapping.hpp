// Mapping a strategy graph to new objects (docs/mapping.md#dexpbd-map): each instance of an old
// object id gets the new id; constraints on labelled object frames keep their label (the new
// object must have it); contact frames on the object are transferred through a surface map;
// regions relative to a contact frame move with it (they are expressed in it).
#pragma once

#include <string>
#include <vector>

#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"
#include "dexpbd/mapping/transfer.hpp"

namespace dexpbd::mapping {

struct ObjectSubstitution {
  std::string old_id, new_id;  ///< object library ids, e.g. 031_spoon -> 033_spatula
};
/// Parses "OLD=NEW"; InputError naming `where` otherwise.
ObjectSubstitution parse_substitution(const std::string& text, const std::string& where);

struct GraphMappingOptions {
  CorrespondenceOptions correspondence;
  SurfaceOptions surface;
  /// A constraint on a label the new object lacks is an InputError naming the label; when set,
  /// such constraints are dropped instead (and listed in the report).
  bool drop_missing_labels = false;
};

struct GraphMappingResult {
  constraints::StrategyGraph graph;
  core::Json report;  ///< per substitution: correspondence, transferred frames, dropped constraints
};

/// InputError naming `where` for an old id the graph does not use, an unknown new id, a missing
/// label (unless dropped) or a mesh that cannot be mapped.
GraphMappingResult map_strategy_graph(const constraints::StrategyGraph& graph,
                                      const std::vector<ObjectSubstitution>& substitutions,
                                      core::ObjectLibrary& objects,
                                      const GraphMappingOptions& options, const std::string& where);

/// The pose of a substituted object: the new object's com frame where the old one's was,
/// X_WN = X_WO X_O,com X_N,com^-1 (the rule for the graph's start poses and for scenes).
Eigen::Isometry3d substituted_pose(const Eigen::Isometry3d& X_WO,
                                   const core::ObjectModel& old_object,
                                   const core::ObjectModel& new_object);

struct SceneMappingResult {
  core::Scene scene;
  std::vector<std::string> substituted;  ///< instance names whose object changed
};

/// The scene with every instance of an old object id given the new id and substituted_pose.
/// InputError naming `where` when an old id has no instance in the scene or a new id is
/// unknown. The poses are not at rest in general (simulation::settle_objects).
SceneMappingResult map_scene(const core::Scene& scene,
                             const std::vector<ObjectSubstitution>& substitutions,
                             core::ObjectLibrary& objects, const std::string& where);

}  // namespace dexpbd::mapping
