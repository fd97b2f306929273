#include "dexpbd/constraints/region_json.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <set>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/json_io.hpp"

namespace dexpbd::constraints {
namespace {

using core::Json;
using Eigen::Vector3d;

Json vec3(const Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

void check_fields(const Json& j, const std::set<std::string>& allowed, const std::string& where,
                  std::string_view type) {
  for (const auto& [key, value] : j.items()) {
    if (!allowed.contains(key)) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(where + "." + key, "unknown field for a " + std::string(type) +
                                              " region (expected " + list + ")");
    }
  }
  for (const std::string& key : allowed) {
    if (!j.contains(key)) throw InputError(where + "." + key, "field missing");
  }
}

double number(const Json& j, const std::string& key, const std::string& where) {
  const Json& v = j.at(key);
  if (!v.is_number()) {
    throw InputError(where + "." + key, std::string("expected a number, got ") + v.type_name());
  }
  return v.get<double>();
}

double positive(const Json& j, const std::string& key, const std::string& where) {
  const double x = number(j, key, where);
  if (!std::isfinite(x) || x <= 0.0) {
    throw InputError(where + "." + key, "expected a finite number > 0, got " + j[key].dump());
  }
  return x;
}

double finite_number(const Json& j, const std::string& key, const std::string& where) {
  const double x = number(j, key, where);
  if (!std::isfinite(x)) throw InputError(where + "." + key, "expected a finite number");
  return x;
}

Vector3d unit_axis(const Json& j, const std::string& where) {
  const Vector3d axis = core::vector3_from_json(j.at("axis"), where + ".axis");
  if (!(axis.norm() > 1e-12)) throw InputError(where + ".axis", "expected a non-zero vector");
  return axis.normalized();
}

}  // namespace

Json region_to_json(const Region& region) {
  struct Writer {
    Json operator()(const BoxRegion& r) const {
      Eigen::Quaterniond q(r.rotation());
      if (q.w() < 0) q.coeffs() *= -1.0;  // canonical sign: equal boxes serialise identically
      return Json{{"type", "box"},
                  {"center", vec3(r.center())},
                  {"quaternion_wxyz", Json::array({q.w(), q.x(), q.y(), q.z()})},
                  {"half_extents", vec3(r.half_extents())}};
    }
    Json operator()(const SphereRegion& r) const {
      return Json{{"type", "sphere"}, {"center", vec3(r.center())}, {"radius", r.radius()}};
    }
    Json operator()(const CylinderRegion& r) const {
      return Json{{"type", "cylinder"},
                  {"center", vec3(r.center())},
                  {"axis", vec3(r.axis())},
                  {"radius", r.radius()},
                  {"half_height", r.half_height()}};
    }
    Json operator()(const ConeCutRegion& r) const {
      return Json{{"type", "cone_cut"},     {"apex", vec3(r.apex())},
                  {"axis", vec3(r.axis())}, {"half_angle", r.half_angle()},
                  {"near", r.near()},       {"far", r.far()}};
    }
  };
  return std::visit(Writer{}, region.variant());
}

Region region_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) {
    throw InputError(where,
                     std::string("expected a region object with a \"type\", got ") + j.type_name());
  }
  const std::string type = core::require_string(j, "type", where);
  if (type == "box") {
    check_fields(j, {"type", "center", "quaternion_wxyz", "half_extents"}, where, type);
    const Vector3d center = core::vector3_from_json(j["center"], where + ".center");
    const Eigen::VectorXd w =
        core::vector_from_json(j["quaternion_wxyz"], where + ".quaternion_wxyz");
    if (w.size() != 4) {
      throw InputError(where + ".quaternion_wxyz", "expected 4 numbers [w, x, y, z]");
    }
    Eigen::Quaterniond q(w(0), w(1), w(2), w(3));
    if (!(q.norm() > 1e-12)) {
      throw InputError(where + ".quaternion_wxyz", "expected a non-zero quaternion");
    }
    q.normalize();
    const Vector3d half = core::vector3_from_json(j["half_extents"], where + ".half_extents");
    if (!((half.array() > 0.0).all())) {
      throw InputError(where + ".half_extents", "expected three numbers > 0");
    }
    return BoxRegion(center, q.toRotationMatrix(), half);
  }
  if (type == "sphere") {
    check_fields(j, {"type", "center", "radius"}, where, type);
    return SphereRegion(core::vector3_from_json(j["center"], where + ".center"),
                        positive(j, "radius", where));
  }
  if (type == "cylinder") {
    check_fields(j, {"type", "center", "axis", "radius", "half_height"}, where, type);
    return CylinderRegion(core::vector3_from_json(j["center"], where + ".center"),
                          unit_axis(j, where), positive(j, "radius", where),
                          positive(j, "half_height", where));
  }
  if (type == "cone_cut") {
    check_fields(j, {"type", "apex", "axis", "half_angle", "near", "far"}, where, type);
    const double angle = finite_number(j, "half_angle", where);
    if (!(angle > 0.0 && angle < std::numbers::pi / 2)) {
      throw InputError(where + ".half_angle",
                       "expected an angle in (0, pi/2) rad, got " + j["half_angle"].dump());
    }
    const double near = finite_number(j, "near", where);
    const double far = finite_number(j, "far", where);
    if (near < 0.0) throw InputError(where + ".near", "expected a number >= 0");
    if (!(far > near)) throw InputError(where + ".far", "expected far > near");
    return ConeCutRegion(core::vector3_from_json(j["apex"], where + ".apex"), unit_axis(j, where),
                         angle, near, far);
  }
  throw InputError(where + ".type", "unknown region type '" + type +
                                        "' (expected box, sphere, cylinder or cone_cut)");
}

}  // namespace dexpbd::constraints
