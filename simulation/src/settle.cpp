// Settling objects onto the table (settle.hpp, docs/simulation.md "Settling").
#include "dexpbd/simulation/settle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dexpbd/core/error.hpp"

namespace dexpbd::simulation {

namespace {

// Lowest height of the object's convex-piece vertices above the table top (along its normal),
// at pose X_WO.
double lowest_height(const core::ObjectModel& model, const Eigen::Isometry3d& X_WO,
                     const core::SceneTable& table) {
  const Eigen::Vector3d n_W = table.X_WT.linear().col(2);
  const Eigen::Vector3d p_WT = table.X_WT.translation();
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& piece : model.convex_pieces)
    for (const Eigen::Vector3d& p_O : piece->vertices)
      lowest = std::min(lowest, n_W.dot(X_WO * p_O - p_WT));
  return lowest;
}

// Largest distance of a convex-piece vertex from the centre of mass [m].
double radius_about_com(const core::ObjectModel& model) {
  double r = 0.0;
  for (const auto& piece : model.convex_pieces)
    for (const Eigen::Vector3d& p_O : piece->vertices) r = std::max(r, (p_O - model.p_OCom).norm());
  return r;
}

// Whether point p_W lies over the table's footprint and, with `above`, above its top.
bool over_table(const core::SceneTable& table, const Eigen::Vector3d& p_W, bool above) {
  const Eigen::Vector3d p_T = table.X_WT.inverse() * p_W;
  return std::abs(p_T.x()) <= 0.5 * table.size.x() && std::abs(p_T.y()) <= 0.5 * table.size.y() &&
         (!above || p_T.z() >= 0.0);
}

}  // namespace

SettleResult settle_objects(const WorldDescription& description,
                            const std::vector<std::string>& names, const SettleOptions& options) {
  const std::string where = "settle";
  if (!description.table) throw InputError(where, "the scene has no table to settle objects on");
  if (!(options.max_time > 0) || !(options.rest_time > 0) || !(options.rest_speed > 0) ||
      !(options.clearance >= 0))
    throw InputError(where, "max_time, rest_time and rest_speed must be > 0 and clearance >= 0");
  const core::SceneTable& table = *description.table;
  WorldDescription d = description;
  d.robot = nullptr;
  d.q.resize(0);
  SettleResult result;
  std::vector<int> index;
  for (const std::string& name : names) {
    auto it = std::find_if(d.objects.begin(), d.objects.end(),
                           [&](const WorldObject& o) { return o.name == name; });
    if (it == d.objects.end())
      throw InputError(where, "the scene has no object named '" + name + "'");
    if (!over_table(table, it->X_WO * it->model->p_OCom, false))
      throw InputError(where + " '" + name + "'",
                       "its centre of mass is not above the table's footprint: nothing to rest on");
    SettledObject s;
    s.name = name;
    s.X_WO_given = it->X_WO;
    s.lift = options.clearance - lowest_height(*it->model, it->X_WO, table);
    it->X_WO.pretranslate(table.X_WT.linear().col(2) * s.lift);
    s.X_WO_dropped = it->X_WO;
    result.objects.push_back(s);
    index.push_back(static_cast<int>(it - d.objects.begin()));
  }
  for (std::size_t i = 0; i < d.objects.size(); ++i)
    d.objects[i].dynamic =
        std::find(index.begin(), index.end(), static_cast<int>(i)) != index.end();

  World world(d, options.world);
  std::vector<double> radius, still_since(index.size(), 0.0);
  for (int i : index)
    radius.push_back(radius_about_com(*d.objects[static_cast<std::size_t>(i)].model));
  const double dt = options.world.time_step;
  const long steps = static_cast<long>(std::ceil(options.max_time / dt));
  std::vector<bool> resting(index.size(), false);
  for (long k = 0; k < steps; ++k) {
    world.step();
    const double t = world.time();
    bool all = true;
    for (std::size_t j = 0; j < index.size(); ++j) {
      const double speed = world.object_velocity(index[j]).norm() +
                           world.object_angular_velocity(index[j]).norm() * radius[j];
      if (speed >= options.rest_speed) {
        still_since[j] = t;
        resting[j] = false;
      } else if (t - still_since[j] >= options.rest_time - 0.5 * dt) {
        resting[j] = true;
      }
      all = all && resting[j];
    }
    if (all) break;
  }
  result.simulated_time = world.time();
  result.all_at_rest = true;
  for (std::size_t j = 0; j < index.size(); ++j) {
    SettledObject& s = result.objects[j];
    const core::ObjectModel& m = *d.objects[static_cast<std::size_t>(index[j])].model;
    s.X_WO = world.object_pose(index[j]);
    s.at_rest = resting[j];
    s.rest_after = s.at_rest ? still_since[j] : result.simulated_time;
    s.on_table = over_table(table, s.X_WO * m.p_OCom, true);
    s.translation = (s.X_WO * m.p_OCom - s.X_WO_dropped * m.p_OCom).norm();
    s.rotation = Eigen::AngleAxisd(s.X_WO.linear() * s.X_WO_dropped.linear().transpose()).angle();
    result.all_at_rest = result.all_at_rest && s.at_rest && s.on_table;
  }
  return result;
}

}  // namespace dexpbd::simulation
