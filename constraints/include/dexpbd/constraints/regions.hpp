// Constraint regions on 3-vectors (seed 003, sections 4.2 and 6, Fig. 7): a position constraint
// (a, b, F) holds when the translation p_BA lies in F, an orientation constraint when the
// scaled-axis rotation vector of R_BA does. The 3-vector's units are those of the constraint
// (metres or radians); we write it p and the space it lives in F.
//
// Four region types, each a small value type with exact geometry:
//   BoxRegion      oriented box: centre, rotation R_FB (box axes in F), half extents;
//   SphereRegion   ball: centre, radius;
//   CylinderRegion finite oriented cylinder: centre (axis midpoint), unit axis, radius,
//                  half height;
//   ConeCutRegion  a cone cut by two planes normal to its axis (a frustum): apex, unit axis,
//                  half-angle theta in (0, pi/2), near and far cut distances 0 <= near < far
//                  along the axis from the apex. p is inside when near <= t <= far and
//                  rho <= t tan(theta), with t = (p - apex) . axis and rho the distance of p
//                  from the axis.
// `Region` holds any of them (std::variant, no allocation). All four signed distances are
// exact Euclidean distances, inside (negative) and outside; see docs/regions.md.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <string>
#include <string_view>
#include <variant>

namespace dexpbd::constraints {

enum class RegionType { kBox, kSphere, kCylinder, kConeCut };

/// "box", "sphere", "cylinder", "cone_cut" (the JSON "type" names).
std::string_view to_string(RegionType type);

/// Oriented box {p : |R_FB^T (p - centre)|_k <= half_extents_k}.
class BoxRegion {
 public:
  /// Preconditions (DEXPBD_DEMAND): finite values, R_FB orthonormal with det +1 (to 1e-6; it
  /// is re-orthonormalised), half extents > 0.
  BoxRegion(const Eigen::Vector3d& center, const Eigen::Matrix3d& R_FB,
            const Eigen::Vector3d& half_extents);

  const Eigen::Vector3d& center() const { return center_; }
  const Eigen::Matrix3d& rotation() const { return R_FB_; }
  const Eigen::Vector3d& half_extents() const { return half_extents_; }

  bool contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = R_BF_ * (p - center_);
    return (q.cwiseAbs().array() <= half_extents_.array()).all();
  }
  double signed_distance(const Eigen::Vector3d& p) const;
  /// Unit gradient of the signed distance; on the medial set (equidistant faces, the centre)
  /// it picks the first face in x, y, z order.
  Eigen::Vector3d gradient(const Eigen::Vector3d& p) const;
  double signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const;
  Eigen::Vector3d project(const Eigen::Vector3d& p) const;
  Eigen::Vector3d sample(std::mt19937_64& rng) const;
  double volume() const;

 private:
  Eigen::Vector3d center_;
  Eigen::Matrix3d R_FB_;
  Eigen::Matrix3d R_BF_;
  Eigen::Vector3d half_extents_;
};

/// Ball {p : |p - centre| <= radius}.
class SphereRegion {
 public:
  /// Preconditions (DEXPBD_DEMAND): finite values, radius > 0.
  SphereRegion(const Eigen::Vector3d& center, double radius);

  const Eigen::Vector3d& center() const { return center_; }
  double radius() const { return radius_; }

  bool contains(const Eigen::Vector3d& p) const {
    return (p - center_).squaredNorm() <= radius_ * radius_;
  }
  double signed_distance(const Eigen::Vector3d& p) const { return (p - center_).norm() - radius_; }
  /// (p - centre) / |p - centre|; +x at the centre.
  Eigen::Vector3d gradient(const Eigen::Vector3d& p) const;
  double signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const;
  Eigen::Vector3d project(const Eigen::Vector3d& p) const;
  Eigen::Vector3d sample(std::mt19937_64& rng) const;
  double volume() const;

 private:
  Eigen::Vector3d center_;
  double radius_;
};

/// Finite cylinder {p : |t| <= half_height, rho <= radius}, t = (p - centre) . axis, rho the
/// distance of p from the axis line.
class CylinderRegion {
 public:
  /// Preconditions (DEXPBD_DEMAND): finite values, |axis| > 0 (normalised here), radius > 0,
  /// half_height > 0.
  CylinderRegion(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double radius,
                 double half_height);

  const Eigen::Vector3d& center() const { return center_; }
  const Eigen::Vector3d& axis() const { return axis_; }
  double radius() const { return radius_; }
  double half_height() const { return half_height_; }

  bool contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - center_;
    const double t = d.dot(axis_);
    return std::abs(t) <= half_height_ && d.squaredNorm() - t * t <= radius_ * radius_;
  }
  double signed_distance(const Eigen::Vector3d& p) const;
  /// Unit gradient; on the axis the radial direction is a fixed perpendicular of the axis.
  Eigen::Vector3d gradient(const Eigen::Vector3d& p) const;
  double signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const;
  Eigen::Vector3d project(const Eigen::Vector3d& p) const;
  Eigen::Vector3d sample(std::mt19937_64& rng) const;
  double volume() const;

 private:
  Eigen::Vector3d center_;
  Eigen::Vector3d axis_;
  Eigen::Vector3d perp1_;  // axis_, perp1_, perp2_ right-handed orthonormal
  Eigen::Vector3d perp2_;
  double radius_;
  double half_height_;
};

/// Cone cut (frustum) {p : near <= t <= far, rho <= t tan(half_angle)}, t = (p - apex) . axis.
class ConeCutRegion {
 public:
  /// Preconditions (DEXPBD_DEMAND): finite values, |axis| > 0 (normalised here),
  /// 0 < half_angle < pi/2 [rad], 0 <= near < far.
  ConeCutRegion(const Eigen::Vector3d& apex, const Eigen::Vector3d& axis, double half_angle,
                double near, double far);

  const Eigen::Vector3d& apex() const { return apex_; }
  const Eigen::Vector3d& axis() const { return axis_; }
  double half_angle() const { return half_angle_; }
  double near() const { return near_; }
  double far() const { return far_; }

  bool contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - apex_;
    const double t = d.dot(axis_);
    const double r = t * tan_;
    return t >= near_ && t <= far_ && d.squaredNorm() - t * t <= r * r;
  }
  double signed_distance(const Eigen::Vector3d& p) const;
  /// Unit gradient; on the axis the radial direction is a fixed perpendicular of the axis.
  Eigen::Vector3d gradient(const Eigen::Vector3d& p) const;
  double signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const;
  Eigen::Vector3d project(const Eigen::Vector3d& p) const;
  /// Uniform in the volume: t by the inverse CDF of its density ~ t^2, then uniform in the disc.
  Eigen::Vector3d sample(std::mt19937_64& rng) const;
  double volume() const;

 private:
  Eigen::Vector3d apex_;
  Eigen::Vector3d axis_;
  Eigen::Vector3d perp1_;
  Eigen::Vector3d perp2_;
  double half_angle_;
  double near_;
  double far_;
  double tan_;
  double sin_;
  double cos_;
};

/// Any region, by value. Every method dispatches with std::visit (a jump table, no allocation).
class Region {
 public:
  using Variant = std::variant<BoxRegion, SphereRegion, CylinderRegion, ConeCutRegion>;

  Region(const BoxRegion& r) : v_(r) {}       // NOLINT(google-explicit-constructor)
  Region(const SphereRegion& r) : v_(r) {}    // NOLINT(google-explicit-constructor)
  Region(const CylinderRegion& r) : v_(r) {}  // NOLINT(google-explicit-constructor)
  Region(const ConeCutRegion& r) : v_(r) {}   // NOLINT(google-explicit-constructor)

  RegionType type() const { return static_cast<RegionType>(v_.index()); }
  const Variant& variant() const { return v_; }
  template <typename T>
  const T* get_if() const {
    return std::get_if<T>(&v_);
  }

  bool contains(const Eigen::Vector3d& p) const {
    return std::visit([&](const auto& r) { return r.contains(p); }, v_);
  }
  /// Negative inside, exact Euclidean distance to the boundary (inside and outside).
  double signed_distance(const Eigen::Vector3d& p) const {
    return std::visit([&](const auto& r) { return r.signed_distance(p); }, v_);
  }
  Eigen::Vector3d gradient(const Eigen::Vector3d& p) const {
    return std::visit([&](const auto& r) { return r.gradient(p); }, v_);
  }
  double signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const {
    return std::visit([&](const auto& r) { return r.signed_distance(p, gradient); }, v_);
  }
  /// Closest point of the region (p itself when inside).
  Eigen::Vector3d project(const Eigen::Vector3d& p) const {
    return std::visit([&](const auto& r) { return r.project(p); }, v_);
  }
  /// Uniform in the volume.
  Eigen::Vector3d sample(std::mt19937_64& rng) const {
    return std::visit([&](const auto& r) { return r.sample(rng); }, v_);
  }
  double volume() const {
    return std::visit([](const auto& r) { return r.volume(); }, v_);
  }

 private:
  Variant v_;
};

/// A region of the same type that contains every point within `margin` (>= 0, units of the
/// region) of `region`: box half extents, sphere radius, cylinder radius and half height grow
/// by the margin (the smallest such box, ball, cylinder); a cone cut keeps its axis and
/// half-angle, its apex moves back by margin / sin(half-angle) (lateral surface offset by the
/// margin) and its cuts move out by the margin. The correspondence relaxation uses it.
Region enlarged(const Region& region, double margin);

}  // namespace dexpbd::constraints
