#include "state_collision.hpp"

#include "dexpbd/core/error.hpp"

namespace dexpbd::planning::internal {

void validate_state_collision(const char* where, const core::CollisionModel& model,
                              const core::CollisionWorld& world,
                              const constraints::WorldState& state,
                              const std::vector<int>& touch_links,
                              const std::vector<std::pair<int, std::string>>& allowed) {
  const int links = model.kinematics().num_links();
  for (const auto& [name, attachment] : state.attached) {
    if (!world.find_body(name))
      throw InputError(where, "attached object '" + name +
                                  "' is not a body of collision_world (add it to the world)");
    if (attachment.link < 0 || attachment.link >= links)
      throw InputError(where, "attached object '" + name + "': link " +
                                  std::to_string(attachment.link) + " out of range");
  }
  for (const int link : touch_links) {
    if (link < 0 || link >= links)
      throw InputError(where,
                       "attached_touch_links: link " + std::to_string(link) + " out of range");
  }
  for (const auto& [link, name] : allowed) {
    if (link < 0 || link >= links)
      throw InputError(where, "allowed_contacts: link " + std::to_string(link) + " out of range");
    if (!world.find_body(name))
      throw InputError(where, "allowed_contacts: '" + name + "' is not a body of collision_world");
  }
}

}  // namespace dexpbd::planning::internal
