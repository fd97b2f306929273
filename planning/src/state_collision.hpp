// Collision of a robot configuration in a planning world state (internal to planning/): free
// objects posed at WorldState::X_WO (bodies of the collision world with the same name), held
// objects (WorldState::attached) posed at their link and allowed to touch it and the given touch
// links, and extra allowed link-body pairs (links pushing a free object). One per thread.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/core/collision.hpp"

namespace dexpbd::planning::internal {

class StateCollision {
 public:
  /// `allowed`: (robot link, world body name) pairs excluded from the checks. Bodies named in
  /// state.attached or `allowed` must exist (InputError from the caller's validation).
  StateCollision(const core::CollisionModel& model, const core::CollisionWorld& world,
                 const constraints::WorldState& state, const std::vector<int>& touch_links,
                 const std::vector<std::pair<int, std::string>>& allowed,
                 core::CollisionOptions options)
      : model_(model), world_(world), options_(options), data_(model, world) {
    data_.kinematics.X_WRoot = state.X_WRoot;
    for (const auto& [name, X_WO] : state.X_WO) {
      if (const auto body = world.find_body(name)) core::set_body_pose(world, data_, *body, X_WO);
    }
    for (const auto& [name, attachment] : state.attached) {
      const int body = *world.find_body(name);
      held_.emplace_back(body, attachment);
      core::set_link_body_allowed(model, data_, attachment.link, body, true);
      for (const int link : touch_links)
        core::set_link_body_allowed(model, data_, link, body, true);
    }
    for (const auto& [link, name] : allowed) {
      core::set_link_body_allowed(model, data_, link, *world.find_body(name), true);
    }
  }

  /// Poses the robot (and the held objects) at q; true when nothing collides.
  bool free(const Eigen::Ref<const Eigen::VectorXd>& q) {
    core::update_poses(model_, data_, q);
    pose_held();
    return !core::in_collision(model_, world_, data_, options_);
  }
  /// Moves the held objects to their links' current poses (after update_poses or check_motion).
  void pose_held() {
    for (const auto& [body, attachment] : held_) {
      core::set_body_pose(world_, data_, body,
                          data_.kinematics.X_WL[attachment.link] * attachment.X_LO);
    }
  }
  bool has_held() const { return !held_.empty(); }
  core::CollisionData& data() { return data_; }
  const core::CollisionOptions& options() const { return options_; }

 private:
  const core::CollisionModel& model_;
  const core::CollisionWorld& world_;
  core::CollisionOptions options_;
  core::CollisionData data_;
  std::vector<std::pair<int, constraints::Attachment>> held_;
};

/// InputError (naming `where`) for attached or allowed bodies the world lacks or bad links.
void validate_state_collision(const char* where, const core::CollisionModel& model,
                              const core::CollisionWorld& world,
                              const constraints::WorldState& state,
                              const std::vector<int>& touch_links,
                              const std::vector<std::pair<int, std::string>>& allowed);

}  // namespace dexpbd::planning::internal
