// Geometry of the four region types. The cylinder and the cone cut are solids of revolution:
// their distance problems reduce exactly to the meridian half-plane (t along the axis, rho from
// the axis), where the cross-section is a rectangle or a trapezoid.
#include "dexpbd/constraints/regions.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "dexpbd/core/error.hpp"

namespace dexpbd::constraints {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

bool finite(double x) { return std::isfinite(x); }

// A unit vector perpendicular to the unit vector u, chosen deterministically.
Vector3d perpendicular(const Vector3d& u) {
  const Vector3d other = std::abs(u.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  return u.cross(other).normalized();
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// Closest point to q on the segment [a, b] (a == b allowed).
Vector2d closest_on_segment(const Vector2d& q, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return a;
  const double s = std::clamp((q - a).dot(ab) / len2, 0.0, 1.0);
  return a + s * ab;
}

}  // namespace

std::string_view to_string(RegionType type) {
  switch (type) {
    case RegionType::kBox:
      return "box";
    case RegionType::kSphere:
      return "sphere";
    case RegionType::kCylinder:
      return "cylinder";
    case RegionType::kConeCut:
      return "cone_cut";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------- box

BoxRegion::BoxRegion(const Vector3d& center, const Eigen::Matrix3d& R_FB,
                     const Vector3d& half_extents)
    : center_(center), half_extents_(half_extents) {
  DEXPBD_DEMAND(center.allFinite() && R_FB.allFinite() && half_extents.allFinite(),
                "BoxRegion: non-finite parameter");
  DEXPBD_DEMAND((half_extents.array() > 0.0).all(),
                "BoxRegion: half extents must be > 0, got " << half_extents.transpose());
  DEXPBD_DEMAND((R_FB.transpose() * R_FB - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
                    R_FB.determinant() > 0.0,
                "BoxRegion: R_FB is not a rotation matrix");
  R_FB_ = Eigen::Quaterniond(R_FB).normalized().toRotationMatrix();
  R_BF_ = R_FB_.transpose();
}

double BoxRegion::signed_distance(const Vector3d& p) const { return signed_distance(p, nullptr); }

Vector3d BoxRegion::gradient(const Vector3d& p) const {
  Vector3d g;
  signed_distance(p, &g);
  return g;
}

double BoxRegion::signed_distance(const Vector3d& p, Vector3d* gradient) const {
  const Vector3d q = R_BF_ * (p - center_);
  const Vector3d d = q.cwiseAbs() - half_extents_;
  const Vector3d outside = d.cwiseMax(0.0);
  const double dist = outside.norm();
  if (dist > 0.0) {
    if (gradient) {
      const Vector3d sign(q.x() < 0 ? -1.0 : 1.0, q.y() < 0 ? -1.0 : 1.0, q.z() < 0 ? -1.0 : 1.0);
      *gradient = R_FB_ * (outside.cwiseProduct(sign) / dist);
    }
    return dist;
  }
  Eigen::Index k = 0;
  const double inside = d.maxCoeff(&k);
  if (gradient) *gradient = R_FB_.col(k) * (q(k) < 0 ? -1.0 : 1.0);
  return inside;
}

Vector3d BoxRegion::project(const Vector3d& p) const {
  if (contains(p)) return p;
  const Vector3d q = R_BF_ * (p - center_);
  return center_ + R_FB_ * q.cwiseMax(-half_extents_).cwiseMin(half_extents_);
}

Vector3d BoxRegion::sample(std::mt19937_64& rng) const {
  Vector3d q;
  for (int k = 0; k < 3; ++k) q(k) = uniform(rng, -half_extents_(k), half_extents_(k));
  return center_ + R_FB_ * q;
}

double BoxRegion::volume() const { return 8.0 * half_extents_.prod(); }

// ------------------------------------------------------------------------------- sphere

SphereRegion::SphereRegion(const Vector3d& center, double radius)
    : center_(center), radius_(radius) {
  DEXPBD_DEMAND(center.allFinite() && finite(radius), "SphereRegion: non-finite parameter");
  DEXPBD_DEMAND(radius > 0.0, "SphereRegion: radius must be > 0, got " << radius);
}

Vector3d SphereRegion::gradient(const Vector3d& p) const {
  Vector3d g;
  signed_distance(p, &g);
  return g;
}

double SphereRegion::signed_distance(const Vector3d& p, Vector3d* gradient) const {
  const Vector3d d = p - center_;
  const double n = d.norm();
  if (gradient) *gradient = n > 0.0 ? Vector3d(d / n) : Vector3d::UnitX();
  return n - radius_;
}

Vector3d SphereRegion::project(const Vector3d& p) const {
  const Vector3d d = p - center_;
  const double n = d.norm();
  return n <= radius_ ? p : Vector3d(center_ + d * (radius_ / n));
}

Vector3d SphereRegion::sample(std::mt19937_64& rng) const {
  // Rejection from the cube: exactly uniform, 52% acceptance.
  while (true) {
    const Vector3d q(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
    if (q.squaredNorm() <= 1.0) return center_ + radius_ * q;
  }
}

double SphereRegion::volume() const {
  return 4.0 / 3.0 * std::numbers::pi * radius_ * radius_ * radius_;
}

// ----------------------------------------------------------------------------- cylinder

CylinderRegion::CylinderRegion(const Vector3d& center, const Vector3d& axis, double radius,
                               double half_height)
    : center_(center), radius_(radius), half_height_(half_height) {
  DEXPBD_DEMAND(center.allFinite() && axis.allFinite() && finite(radius) && finite(half_height),
                "CylinderRegion: non-finite parameter");
  DEXPBD_DEMAND(axis.norm() > 0.0, "CylinderRegion: zero axis");
  DEXPBD_DEMAND(
      radius > 0.0 && half_height > 0.0,
      "CylinderRegion: radius and half height must be > 0, got " << radius << ", " << half_height);
  axis_ = axis.normalized();
  perp1_ = perpendicular(axis_);
  perp2_ = axis_.cross(perp1_);
}

double CylinderRegion::signed_distance(const Vector3d& p) const {
  return signed_distance(p, nullptr);
}

Vector3d CylinderRegion::gradient(const Vector3d& p) const {
  Vector3d g;
  signed_distance(p, &g);
  return g;
}

double CylinderRegion::signed_distance(const Vector3d& p, Vector3d* gradient) const {
  const Vector3d d = p - center_;
  const double t = d.dot(axis_);
  const Vector3d w = d - t * axis_;
  const double rho = w.norm();
  const double dt = std::abs(t) - half_height_;
  const double dr = rho - radius_;
  const double sign_t = t < 0 ? -1.0 : 1.0;
  if (dt > 0.0 || dr > 0.0) {
    const double a = std::max(dt, 0.0);
    const double b = std::max(dr, 0.0);
    const double dist = std::hypot(a, b);
    if (gradient) {
      const Vector3d radial = rho > 0.0 ? Vector3d(w / rho) : perp1_;
      *gradient = (a * sign_t * axis_ + b * radial) / dist;
    }
    return dist;
  }
  if (gradient) {
    if (dt >= dr) {
      *gradient = sign_t * axis_;
    } else {
      *gradient = rho > 0.0 ? Vector3d(w / rho) : perp1_;
    }
  }
  return std::max(dt, dr);
}

Vector3d CylinderRegion::project(const Vector3d& p) const {
  if (contains(p)) return p;
  const Vector3d d = p - center_;
  const double t = d.dot(axis_);
  const Vector3d w = d - t * axis_;
  const double rho = w.norm();
  const double tc = std::clamp(t, -half_height_, half_height_);
  const Vector3d wc = rho > radius_ ? Vector3d(w * (radius_ / rho)) : w;
  return center_ + tc * axis_ + wc;
}

Vector3d CylinderRegion::sample(std::mt19937_64& rng) const {
  const double t = uniform(rng, -half_height_, half_height_);
  const double r = radius_ * std::sqrt(uniform(rng, 0.0, 1.0));
  const double phi = uniform(rng, 0.0, 2.0 * std::numbers::pi);
  return center_ + t * axis_ + r * (std::cos(phi) * perp1_ + std::sin(phi) * perp2_);
}

double CylinderRegion::volume() const {
  return std::numbers::pi * radius_ * radius_ * 2.0 * half_height_;
}

// ----------------------------------------------------------------------------- cone cut

ConeCutRegion::ConeCutRegion(const Vector3d& apex, const Vector3d& axis, double half_angle,
                             double near, double far)
    : apex_(apex), half_angle_(half_angle), near_(near), far_(far) {
  DEXPBD_DEMAND(
      apex.allFinite() && axis.allFinite() && finite(half_angle) && finite(near) && finite(far),
      "ConeCutRegion: non-finite parameter");
  DEXPBD_DEMAND(axis.norm() > 0.0, "ConeCutRegion: zero axis");
  DEXPBD_DEMAND(half_angle > 0.0 && half_angle < std::numbers::pi / 2,
                "ConeCutRegion: half angle must lie in (0, pi/2), got " << half_angle);
  DEXPBD_DEMAND(near >= 0.0 && far > near,
                "ConeCutRegion: need 0 <= near < far, got " << near << ", " << far);
  axis_ = axis.normalized();
  perp1_ = perpendicular(axis_);
  perp2_ = axis_.cross(perp1_);
  tan_ = std::tan(half_angle);
  sin_ = std::sin(half_angle);
  cos_ = std::cos(half_angle);
}

double ConeCutRegion::signed_distance(const Vector3d& p) const {
  return signed_distance(p, nullptr);
}

Vector3d ConeCutRegion::gradient(const Vector3d& p) const {
  Vector3d g;
  signed_distance(p, &g);
  return g;
}

double ConeCutRegion::signed_distance(const Vector3d& p, Vector3d* gradient) const {
  const Vector3d d = p - apex_;
  const double t = d.dot(axis_);
  const Vector3d w = d - t * axis_;
  const double rho = w.norm();
  const Vector3d radial = rho > 0.0 ? Vector3d(w / rho) : perp1_;
  // Signed distances to the three faces' lines in the meridian half-plane; for a point inside
  // the convex trapezoid their maximum is minus the distance to the boundary.
  const double to_near = near_ - t;
  const double to_far = t - far_;
  const double to_side = rho * cos_ - t * sin_;
  if (to_near <= 0.0 && to_far <= 0.0 && to_side <= 0.0) {
    if (gradient) {
      if (to_near >= to_far && to_near >= to_side) {
        *gradient = -axis_;
      } else if (to_far >= to_side) {
        *gradient = axis_;
      } else {
        *gradient = cos_ * radial - sin_ * axis_;
      }
    }
    return std::max({to_near, to_far, to_side});
  }
  const Vector2d q(t, rho);
  const Vector2d a(near_, 0.0);
  const Vector2d b(near_, near_ * tan_);
  const Vector2d c(far_, far_ * tan_);
  const Vector2d e(far_, 0.0);
  Vector2d best = closest_on_segment(q, a, b);
  double best2 = (q - best).squaredNorm();
  for (const Vector2d& candidate : {closest_on_segment(q, b, c), closest_on_segment(q, c, e)}) {
    const double d2 = (q - candidate).squaredNorm();
    if (d2 < best2) {
      best2 = d2;
      best = candidate;
    }
  }
  const double dist = std::sqrt(best2);
  if (gradient) {
    const Vector2d g = (q - best) / dist;
    *gradient = g.x() * axis_ + g.y() * radial;
  }
  return dist;
}

Vector3d ConeCutRegion::project(const Vector3d& p) const {
  if (contains(p)) return p;
  Vector3d g;
  const double dist = signed_distance(p, &g);
  if (dist <= 0.0) return p;
  return p - dist * g;
}

Vector3d ConeCutRegion::sample(std::mt19937_64& rng) const {
  // Cross-section area grows as t^2: invert the CDF (t^3 - near^3) / (far^3 - near^3).
  const double n3 = near_ * near_ * near_;
  const double f3 = far_ * far_ * far_;
  const double t = std::cbrt(n3 + uniform(rng, 0.0, 1.0) * (f3 - n3));
  const double r = t * tan_ * std::sqrt(uniform(rng, 0.0, 1.0));
  const double phi = uniform(rng, 0.0, 2.0 * std::numbers::pi);
  return apex_ + t * axis_ + r * (std::cos(phi) * perp1_ + std::sin(phi) * perp2_);
}

double ConeCutRegion::volume() const {
  return std::numbers::pi * tan_ * tan_ * (far_ * far_ * far_ - near_ * near_ * near_) / 3.0;
}

Region enlarged(const Region& region, double margin) {
  DEXPBD_DEMAND(std::isfinite(margin) && margin >= 0.0, "margin must be finite and >= 0");
  if (const auto* b = region.get_if<BoxRegion>()) {
    return BoxRegion(b->center(), b->rotation(),
                     b->half_extents() + Eigen::Vector3d::Constant(margin));
  }
  if (const auto* s = region.get_if<SphereRegion>()) {
    return SphereRegion(s->center(), s->radius() + margin);
  }
  if (const auto* c = region.get_if<CylinderRegion>()) {
    return CylinderRegion(c->center(), c->axis(), c->radius() + margin, c->half_height() + margin);
  }
  const ConeCutRegion& k = *region.get_if<ConeCutRegion>();
  const double back = margin / std::sin(k.half_angle());
  return ConeCutRegion(k.apex() - back * k.axis(), k.axis(), k.half_angle(),
                       k.near() + back - margin, k.far() + back + margin);
}

}  // namespace dexpbd::constraints
