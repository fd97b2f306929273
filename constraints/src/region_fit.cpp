// Region fitting: Rosenbrock's method over the free parameters, exact sizes from the points.
//
// The points are stored once, centred on their centroid and as separate x, y, z arrays so that
// the objective loops (one pass over the points per evaluation) vectorise; a 500-point fit then
// stays below a millisecond (bench/constraints_bench.cpp).
#include "dexpbd/constraints/region_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/rosenbrock.hpp"
#include "dexpbd/core/se3.hpp"

namespace dexpbd::constraints {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

// Eigen's array expressions vectorise the min/max reductions, which GCC does not do for plain
// loops without -ffast-math.
struct Cloud {
  Eigen::ArrayXd x, y, z;  // centred on `origin`
  Vector3d origin = Vector3d::Zero();
  double scale = 0.0;  // bounding-box diagonal, at least min_thickness
  // Per-evaluation buffers (coordinates in a trial frame), sized once.
  mutable Eigen::ArrayXd u, v, w;
  std::size_t size() const { return static_cast<std::size_t>(x.size()); }
  Vector3d point(std::size_t i) const {
    const auto k = static_cast<Eigen::Index>(i);
    return Vector3d(x(k), y(k), z(k));
  }
  // u, v, w = coordinates of the points along the columns of R, minus `offset`.
  void transform(const Matrix3d& R, const Vector3d& offset = Vector3d::Zero()) const {
    u = R(0, 0) * x + R(1, 0) * y + R(2, 0) * z - offset.x();
    v = R(0, 1) * x + R(1, 1) * y + R(2, 1) * z - offset.y();
    w = R(0, 2) * x + R(1, 2) * y + R(2, 2) * z - offset.z();
  }
};

void validate(std::span<const Vector3d> points, const RegionFitOptions& options, const char* name) {
  const std::string where = std::string(name) + ": points";
  if (points.empty()) throw InputError(where, "expected at least one point");
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw InputError(where + "[" + std::to_string(i) + "]", "expected finite coordinates");
    }
  }
  if (!(std::isfinite(options.min_thickness) && options.min_thickness > 0.0)) {
    throw InputError("RegionFitOptions.min_thickness", "must be a finite number > 0");
  }
  if (options.max_evaluations < 1) {
    throw InputError("RegionFitOptions.max_evaluations", "must be >= 1");
  }
  if (!(std::isfinite(options.step_tolerance) && options.step_tolerance > 0.0)) {
    throw InputError("RegionFitOptions.step_tolerance", "must be a finite number > 0");
  }
}

Cloud make_cloud(std::span<const Vector3d> points, const RegionFitOptions& options) {
  Cloud c;
  Vector3d sum = Vector3d::Zero();
  Vector3d lo = Vector3d::Constant(kInf);
  Vector3d hi = -lo;
  for (const Vector3d& p : points) {
    sum += p;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  c.origin = sum / static_cast<double>(points.size());
  c.scale = std::max((hi - lo).norm(), options.min_thickness);
  const auto n = static_cast<Eigen::Index>(points.size());
  c.x.resize(n);
  c.y.resize(n);
  c.z.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vector3d q = points[static_cast<std::size_t>(i)] - c.origin;
    c.x(i) = q.x();
    c.y(i) = q.y();
    c.z(i) = q.z();
  }
  c.u.resize(n);
  c.v.resize(n);
  c.w.resize(n);
  return c;
}

// Principal axes (columns, ascending variance), made a right-handed rotation.
Matrix3d principal_axes(const Cloud& c) {
  Matrix3d C = Matrix3d::Zero();
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vector3d q = c.point(i);
    C += q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig(C);
  Matrix3d R = eig.eigenvectors();
  if (!R.allFinite()) return Matrix3d::Identity();
  if (R.determinant() < 0) R.col(0) *= -1.0;
  return R;
}

// Extents of the points along the columns of R: lo_k = min_i R.col(k) . q_i.
void extents(const Cloud& c, const Matrix3d& R, Vector3d& lo, Vector3d& hi) {
  c.transform(R);
  lo = Vector3d(c.u.minCoeff(), c.v.minCoeff(), c.w.minCoeff());
  hi = Vector3d(c.u.maxCoeff(), c.v.maxCoeff(), c.w.maxCoeff());
}

BoxRegion box_for_rotation(const Cloud& c, const Matrix3d& R, double eps) {
  Vector3d lo, hi;
  extents(c, R, lo, hi);
  const Vector3d half = (0.5 * (hi - lo)).cwiseMax(eps);
  return BoxRegion(c.origin + R * (0.5 * (lo + hi)), R, half);
}

double box_volume(const Cloud& c, const Matrix3d& R, double eps) {
  Vector3d lo, hi;
  extents(c, R, lo, hi);
  return ((hi - lo).cwiseMax(2.0 * eps)).prod();
}

core::RosenbrockOptions rosenbrock_options(const RegionFitOptions& options,
                                           Eigen::VectorXd initial_step) {
  core::RosenbrockOptions o;
  o.initial_step = std::move(initial_step);
  o.max_evaluations = options.max_evaluations;
  o.step_tolerance = options.step_tolerance;
  return o;
}

// Rosenbrock stalls where several points are active at once (the objectives are maxima over
// the points, so they have kinks): restarting from the best point with fresh directions, a
// smaller step and the basis turned by `turn` gets past most of them.
core::RosenbrockResult minimize_with_restarts(const core::Objective& f, Eigen::VectorXd x0,
                                              core::RosenbrockOptions o, int restarts) {
  const Eigen::Index n = x0.size();
  Eigen::VectorXd step =
      o.initial_step.size() == 1 ? Eigen::VectorXd::Constant(n, o.initial_step(0)) : o.initial_step;
  core::RosenbrockResult best;
  best.x = x0;
  best.f = kInf;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd turn = [&] {
    // A fixed rotation of the search basis: Householder reflection pair, deterministic.
    Eigen::VectorXd a = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0);
    Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, 2.0, -1.0);
    a.normalize();
    b.normalize();
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    return Eigen::MatrixXd((I - 2 * a * a.transpose()) * (I - 2 * b * b.transpose()));
  }();
  for (int k = 0; k <= restarts; ++k) {
    const Eigen::VectorXd origin = best.f < kInf ? best.x : x0;
    // Search y in the turned, scaled basis: x = origin + Q diag(step) y.
    const auto g = [&](const Eigen::VectorXd& y) { return f(origin + Q * step.cwiseProduct(y)); };
    core::RosenbrockOptions ok = o;
    ok.initial_step = Eigen::VectorXd::Ones(n);
    ok.lower.resize(0);
    ok.upper.resize(0);
    const core::RosenbrockResult r = core::minimize_rosenbrock(g, Eigen::VectorXd::Zero(n), ok);
    const Eigen::VectorXd x = origin + Q * step.cwiseProduct(r.x);
    const bool improved = r.f < best.f - 1e-12 * std::abs(best.f);
    if (r.f < best.f) {
      best.f = r.f;
      best.x = x;
    }
    best.evaluations += r.evaluations;
    best.stages += r.stages;
    best.status = r.status;
    if (!improved && k > 0) break;
    step *= 0.3;
    Q = turn * Q;
  }
  return best;
}

// Grows a region by `grow(delta)` with doubling delta until it contains every point: the exact
// sizes computed from the points can miss a point by a rounding error.
template <typename Region, typename Grow>
Region inflate_to_contain(std::span<const Vector3d> points, Region region, double scale,
                          Grow grow) {
  const auto all_inside = [&](const Region& r) {
    for (const Vector3d& p : points) {
      if (!r.contains(p)) return false;
    }
    return true;
  };
  double delta = 1e-12 * scale;
  while (!all_inside(region)) {
    region = grow(delta);
    delta *= 2.0;
  }
  return region;
}

BoxRegion contain(std::span<const Vector3d> points, const BoxRegion& box, double scale) {
  return inflate_to_contain(points, box, scale, [&](double d) {
    return BoxRegion(box.center(), box.rotation(), box.half_extents().array() + d);
  });
}

// ------------------------------------------------------------------------------ Welzl

struct Ball {
  Vector3d center = Vector3d::Zero();
  double radius2 = -1.0;  // < 0: empty
};

// The smallest ball with all k <= 4 support points on its boundary: its centre lies in their
// affine hull. Nearly dependent supports (rounding in degenerate sets) fall back to a
// least-squares centre, with the radius covering every support point.
Ball ball_on(const std::array<Vector3d, 4>& support, int k) {
  Ball b;
  if (k == 0) return b;
  b.center = support[0];
  b.radius2 = 0.0;
  if (k == 1) return b;
  Eigen::Matrix<double, 3, Eigen::Dynamic> A(3, k - 1);
  for (int i = 1; i < k; ++i) A.col(i - 1) = support[static_cast<std::size_t>(i)] - support[0];
  const Eigen::MatrixXd G = A.transpose() * A;
  const Eigen::VectorXd rhs = 0.5 * G.diagonal();
  const Eigen::VectorXd lambda = G.completeOrthogonalDecomposition().solve(rhs);
  b.center = support[0] + A * lambda;
  for (int i = 0; i < k; ++i) {
    b.radius2 =
        std::max(b.radius2, (support[static_cast<std::size_t>(i)] - b.center).squaredNorm());
  }
  return b;
}

bool in_ball(const Ball& b, const Vector3d& p) {
  return (p - b.center).squaredNorm() <= b.radius2 * (1.0 + 1e-12);
}

Ball welzl(const std::vector<Vector3d>& points, std::size_t n, std::array<Vector3d, 4>& support,
           int k) {
  Ball b = ball_on(support, k);
  if (k == 4) return b;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_ball(b, points[i])) {
      support[static_cast<std::size_t>(k)] = points[i];
      b = welzl(points, i, support, k + 1);
    }
  }
  return b;
}

Ball enclosing_ball(std::vector<Vector3d> points) {
  // A fixed shuffle gives Welzl's expected linear time on ordered inputs, deterministically.
  std::mt19937_64 rng(0x5eed);
  std::shuffle(points.begin(), points.end(), rng);
  std::array<Vector3d, 4> support;
  return welzl(points, points.size(), support, 0);
}

// --------------------------------------------------------------------------- cylinder

struct CylinderFit {
  Matrix3d R;  // columns: perp1, perp2, axis
  double x = 0, y = 0;
  double volume = kInf;
};

Matrix3d tilt(const Matrix3d& R0, double a, double b) {
  return R0 * core::rotation_from_vector(Vector3d(a, b, 0.0));
}

double cylinder_volume(const Cloud& c, const Matrix3d& R, double ox, double oy, double eps) {
  c.transform(R, Vector3d(ox, oy, 0.0));
  const double r2 = (c.u.square() + c.v.square()).maxCoeff();
  const double height = c.w.maxCoeff() - c.w.minCoeff();
  return kPi * std::max(r2, eps * eps) * std::max(height, 2.0 * eps);
}

// ---------------------------------------------------------------------------- cone cut

// The cone cut for an axis R.col(2) through origin + R (ox, oy, 0) and tan(half-angle) = k.
// With t, rho the points' axial and radial coordinates, the apex at axial position s contains
// every point when s <= t_i - rho_i / k, and the volume falls as s grows, so the apex is
// s = min_i (t_i - rho_i / k): exact for the given axis and angle.
struct ConeFit {
  Vector3d apex;  // in the frame R, relative to the cloud's origin
  double tan = 0.0, near = 0.0, far = 0.0;
  double volume = kInf;
};

// `transformed`: c.u, c.v, c.w already hold the points in (R, ox, oy), and c.v the radii.
ConeFit cone_for(const Cloud& c, const Matrix3d& R, double ox, double oy, double k, double eps,
                 bool transformed = false) {
  ConeFit fit;
  if (!(k > 0.0 && std::isfinite(k))) return fit;
  if (!transformed) {
    c.transform(R, Vector3d(ox, oy, 0.0));
    c.v = (c.u.square() + c.v.square()).sqrt();
  }
  const double s = (c.w - c.v / k).minCoeff();
  double near = c.w.minCoeff() - s;
  double far = c.w.maxCoeff() - s;
  if (far - near < 2.0 * eps) {
    const double mid = 0.5 * (near + far);
    near = std::max(0.0, mid - eps);
    far = near + 2.0 * eps;
  }
  fit.tan = std::max(k, eps / far);
  fit.near = near;
  fit.far = far;
  fit.apex = Vector3d(ox, oy, s);
  fit.volume =
      kPi * fit.tan * fit.tan * (far - near) * (far * far + far * near + near * near) / 3.0;
  return fit;
}

}  // namespace

// ----------------------------------------------------------------------------- public

BoxRegion axis_aligned_bounding_box(std::span<const Vector3d> points,
                                    const RegionFitOptions& options) {
  validate(points, options, "axis_aligned_bounding_box");
  const Cloud c = make_cloud(points, options);
  return contain(points, box_for_rotation(c, Matrix3d::Identity(), options.min_thickness), c.scale);
}

BoxRegion pca_bounding_box(std::span<const Vector3d> points, const RegionFitOptions& options) {
  validate(points, options, "pca_bounding_box");
  const Cloud c = make_cloud(points, options);
  return contain(points, box_for_rotation(c, principal_axes(c), options.min_thickness), c.scale);
}

SphereRegion minimum_enclosing_ball(std::span<const Vector3d> points,
                                    const RegionFitOptions& options) {
  validate(points, options, "minimum_enclosing_ball");
  const Ball b = enclosing_ball(std::vector<Vector3d>(points.begin(), points.end()));
  const double r = std::max(std::sqrt(b.radius2), options.min_thickness);
  return inflate_to_contain(points, SphereRegion(b.center, r), r,
                            [&](double d) { return SphereRegion(b.center, r + d); });
}

BoxRegion fit_box(std::span<const Vector3d> points, const RegionFitOptions& options) {
  validate(points, options, "fit_box");
  const Cloud c = make_cloud(points, options);
  const double eps = options.min_thickness;
  Matrix3d best_R = Matrix3d::Identity();
  double best = box_volume(c, best_R, eps);
  const Matrix3d R_pca = principal_axes(c);
  if (const double v = box_volume(c, R_pca, eps); v < best) {
    best = v;
    best_R = R_pca;
  }
  // Rosenbrock over a rotation vector applied to each seed; the PCA seed is usually within a
  // few degrees of the optimum, the axis-aligned one catches sets whose covariance is isotropic
  // (a cube's corners).
  for (const Matrix3d& R0 : {R_pca, Matrix3d(Matrix3d::Identity())}) {
    const auto f = [&](const Eigen::VectorXd& r) {
      return box_volume(c, R0 * core::rotation_from_vector(r.head<3>()), eps);
    };
    const core::RosenbrockResult r =
        core::minimize_rosenbrock(f, Eigen::VectorXd::Zero(3),
                                  rosenbrock_options(options, Eigen::VectorXd::Constant(1, 0.2)));
    if (r.f < best) {
      best = r.f;
      best_R = R0 * core::rotation_from_vector(r.x.head<3>());
    }
  }
  return contain(points, box_for_rotation(c, best_R, eps), c.scale);
}

SphereRegion fit_sphere(std::span<const Vector3d> points, const RegionFitOptions& options) {
  validate(points, options, "fit_sphere");
  const Cloud c = make_cloud(points, options);
  const auto radius2 = [&](const Vector3d& o) {
    return ((c.x - o.x()).square() + (c.y - o.y()).square() + (c.z - o.z()).square()).maxCoeff();
  };
  // Seed: the centre of the bounding box. The objective (largest distance) is convex but not
  // smooth: restarts with a turned basis free a search stalled on a kink.
  Vector3d lo = Vector3d::Constant(kInf), hi = -lo;
  for (std::size_t i = 0; i < c.size(); ++i) {
    lo = lo.cwiseMin(c.point(i));
    hi = hi.cwiseMax(c.point(i));
  }
  const core::RosenbrockResult r = minimize_with_restarts(
      [&](const Eigen::VectorXd& v) { return radius2(v.head<3>()); },
      Eigen::VectorXd(0.5 * (lo + hi)),
      rosenbrock_options(options, Eigen::VectorXd::Constant(3, 0.05 * c.scale)), 8);
  Eigen::VectorXd o = r.x;
  double best = r.f;
  if (options.sphere_welzl_seed) {
    const Ball ball = enclosing_ball(std::vector<Vector3d>(points.begin(), points.end()));
    const core::RosenbrockResult w = core::minimize_rosenbrock(
        [&](const Eigen::VectorXd& v) { return radius2(v.head<3>()); },
        Eigen::VectorXd(ball.center - c.origin),
        rosenbrock_options(options, Eigen::VectorXd::Constant(3, 1e-3 * c.scale)));
    if (w.f <= best) {
      best = w.f;
      o = w.x;
    }
  }
  const Vector3d center = c.origin + o.head<3>();
  const double radius = std::max(std::sqrt(best), options.min_thickness);
  return inflate_to_contain(points, SphereRegion(center, radius), c.scale,
                            [&](double d) { return SphereRegion(center, radius + d); });
}

CylinderRegion fit_cylinder(std::span<const Vector3d> points, const RegionFitOptions& options) {
  validate(points, options, "fit_cylinder");
  const Cloud c = make_cloud(points, options);
  const double eps = options.min_thickness;
  const Matrix3d P = principal_axes(c);
  CylinderFit best;
  best.R = P;
  // Each principal axis is a candidate cylinder axis: the largest for rods, the smallest for
  // discs. Parameters: two tilt angles of the axis [rad] and the axis offset in the
  // perpendicular plane [units of the points].
  Eigen::VectorXd step(4);
  step << 0.1, 0.1, 0.05 * c.scale, 0.05 * c.scale;
  for (int k = 0; k < 3; ++k) {
    Matrix3d R0;
    R0 << P.col((k + 1) % 3), P.col((k + 2) % 3), P.col(k);
    const auto f = [&](const Eigen::VectorXd& v) {
      return cylinder_volume(c, tilt(R0, v(0), v(1)), v(2), v(3), eps);
    };
    const core::RosenbrockResult r =
        minimize_with_restarts(f, Eigen::VectorXd::Zero(4), rosenbrock_options(options, step), 2);
    if (r.f < best.volume) {
      best.volume = r.f;
      best.R = tilt(R0, r.x(0), r.x(1));
      best.x = r.x(2);
      best.y = r.x(3);
    }
  }
  // Final exact cross-section for the chosen axis: the minimum enclosing circle of the points
  // projected on the perpendicular plane (Welzl on points with a zero third coordinate).
  std::vector<Vector3d> flat(c.size());
  double lo = kInf, hi = -kInf;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vector3d q = best.R.transpose() * c.point(i);
    flat[i] = Vector3d(q.x(), q.y(), 0.0);
    lo = std::min(lo, q.z());
    hi = std::max(hi, q.z());
  }
  const Ball circle = enclosing_ball(flat);
  const Vector3d axis = best.R.col(2);
  const Vector3d center =
      c.origin + best.R * Vector3d(circle.center.x(), circle.center.y(), 0.5 * (lo + hi));
  const double radius = std::max(std::sqrt(std::max(circle.radius2, 0.0)), eps);
  const double half_height = std::max(0.5 * (hi - lo), eps);
  return inflate_to_contain(
      points, CylinderRegion(center, axis, radius, half_height), c.scale,
      [&](double d) { return CylinderRegion(center, axis, radius + d, half_height + d); });
}

ConeCutRegion fit_cone_cut(std::span<const Vector3d> points, const RegionFitOptions& options) {
  validate(points, options, "fit_cone_cut");
  const Cloud c = make_cloud(points, options);
  const double eps = options.min_thickness;
  const Matrix3d P = principal_axes(c);
  // Seeds: candidate axes in both senses, each with the best of a few half-angles (one
  // evaluation each); Rosenbrock runs from the two best over (two axis tilts [rad], the axis offset
  // [units of the points], log tan(half-angle)).
  struct Seed {
    Matrix3d R;
    double log_k;
    double volume;
  };
  std::vector<Seed> seeds;
  // Axes: the principal axes and the diagonals of their planes, since a frustum's covariance can
  // be nearly isotropic, and then the principal axes miss its symmetry axis.
  std::vector<Matrix3d> frames;
  for (int k = 0; k < 3; ++k) {
    const Vector3d a = P.col(k), b = P.col((k + 1) % 3), e = P.col((k + 2) % 3);
    for (const Vector3d& axis :
         {a, Vector3d((a + b) / std::sqrt(2.0)), Vector3d((a - b) / std::sqrt(2.0))}) {
      for (const double sense : {1.0, -1.0}) {
        Matrix3d R0;
        R0.col(2) = sense * axis;
        R0.col(0) = e.cross(R0.col(2)).normalized();
        R0.col(1) = R0.col(2).cross(R0.col(0));
        frames.push_back(R0);
      }
    }
  }
  for (const Matrix3d& R0 : frames) {
    {
      Seed seed{R0, 0.0, kInf};
      c.transform(R0);
      c.v = (c.u.square() + c.v.square()).sqrt();
      for (const double tan : {0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2}) {
        const double v = cone_for(c, R0, 0.0, 0.0, tan, eps, true).volume;
        if (v < seed.volume) seed = {R0, std::log(tan), v};
      }
      seeds.push_back(seed);
    }
  }
  std::stable_sort(seeds.begin(), seeds.end(),
                   [](const Seed& a, const Seed& b) { return a.volume < b.volume; });
  Matrix3d best_R = seeds.front().R;
  Eigen::Vector3d best_x(0.0, 0.0, seeds.front().log_k);
  double best = seeds.front().volume;
  Eigen::VectorXd step(5);
  step << 0.1, 0.1, 0.05 * c.scale, 0.05 * c.scale, 0.2;
  const core::RosenbrockOptions o = rosenbrock_options(options, step);
  for (std::size_t s = 0; s < std::min<std::size_t>(2, seeds.size()); ++s) {
    const Seed seed = seeds[s];
    // tan(half-angle) in [1e-4, 1e4] keeps the half-angle inside (0, pi/2).
    const auto f = [&](const Eigen::VectorXd& v) {
      if (!(std::abs(v(4)) <= std::log(1e4))) return kInf;
      return cone_for(c, tilt(seed.R, v(0), v(1)), v(2), v(3), std::exp(v(4)), eps).volume;
    };
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(5);
    x0(4) = seed.log_k;
    const core::RosenbrockResult r = minimize_with_restarts(f, x0, o, 2);
    if (r.f < best) {
      best = r.f;
      best_R = tilt(seed.R, r.x(0), r.x(1));
      best_x = Eigen::Vector3d(r.x(2), r.x(3), r.x(4));
    }
  }
  const ConeFit fit = cone_for(c, best_R, best_x(0), best_x(1), std::exp(best_x(2)), eps);
  DEXPBD_DEMAND(std::isfinite(fit.volume), "fit_cone_cut: no finite cone from the seeds");
  const Vector3d apex = c.origin + best_R * fit.apex;
  const Vector3d axis = best_R.col(2);
  const double angle = std::atan(fit.tan);
  // Growing moves the apex back along the axis too: a point that rounding put behind the apex
  // (a fit through few points, one of them at the apex) is never inside a cone grown only in
  // angle and length, and the inflation would never end.
  return inflate_to_contain(
      points, ConeCutRegion(apex, axis, angle, fit.near, fit.far), c.scale, [&](double d) {
        return ConeCutRegion(apex - d * axis, axis, std::min(angle + d / fit.far, 0.5 * kPi - 1e-9),
                             std::max(0.0, fit.near - d), fit.far + 2.0 * d);
      });
}

Region fit_region(RegionType type, std::span<const Vector3d> points,
                  const RegionFitOptions& options) {
  switch (type) {
    case RegionType::kBox:
      return fit_box(points, options);
    case RegionType::kSphere:
      return fit_sphere(points, options);
    case RegionType::kCylinder:
      return fit_cylinder(points, options);
    case RegionType::kConeCut:
      return fit_cone_cut(points, options);
  }
  DEXPBD_DEMAND(false, "fit_region: unknown region type " << static_cast<int>(type));
}

}  // namespace dexpbd::constraints
