#include "dexpbd/constraints/regions.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "dexpbd/constraints/region_fit.hpp"
#include "dexpbd/constraints/region_json.hpp"
#include "dexpbd/core/error.hpp"

using namespace dexpbd;
using namespace dexpbd::constraints;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::uint64_t kSeed = 20261213;

Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

Vector3d gaussian(std::mt19937_64& rng, double sigma) {
  std::normal_distribution<double> n(0.0, sigma);
  return Vector3d(n(rng), n(rng), n(rng));
}

double u01(std::mt19937_64& rng) { return std::uniform_real_distribution<double>(0, 1)(rng); }

// One region of each type, in general position (rotated, off the origin).
std::vector<Region> example_regions() {
  std::mt19937_64 rng(kSeed);
  return {BoxRegion(Vector3d(0.1, -0.2, 0.3), random_rotation(rng), Vector3d(0.3, 0.2, 0.1)),
          SphereRegion(Vector3d(-0.1, 0.2, 0.05), 0.25),
          CylinderRegion(Vector3d(0.2, 0.1, -0.1), Vector3d(1, 2, -0.5), 0.15, 0.3),
          ConeCutRegion(Vector3d(0.0, -0.1, 0.2), Vector3d(-1, 0.5, 2), 0.5, 0.2, 0.6),
          ConeCutRegion(Vector3d(0.3, 0.0, 0.0), Vector3d(0, 1, 0), 0.3, 0.0, 0.4)};
}

// Axis-aligned bounds that enclose the region (from many samples, padded).
void sample_bounds(const Region& r, Vector3d& lo, Vector3d& hi) {
  std::mt19937_64 rng(kSeed + 1);
  lo = Vector3d::Constant(1e9);
  hi = -lo;
  for (int i = 0; i < 20000; ++i) {
    const Vector3d p = r.sample(rng);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vector3d pad = 0.3 * (hi - lo) + Vector3d::Constant(0.05);
  lo -= pad;
  hi += pad;
}

// Points around the region: inside, near the boundary and far away.
std::vector<Vector3d> probe_points(const Region& r, int n, std::uint64_t seed) {
  Vector3d lo, hi;
  sample_bounds(r, lo, hi);
  std::mt19937_64 rng(seed);
  std::vector<Vector3d> out;
  for (int i = 0; i < n; ++i) {
    Vector3d p;
    for (int k = 0; k < 3; ++k) p(k) = lo(k) + (hi(k) - lo(k)) * u01(rng);
    out.push_back(p);
  }
  return out;
}

bool contains_all(const Region& r, const std::vector<Vector3d>& points) {
  for (const Vector3d& p : points) {
    if (!r.contains(p)) return false;
  }
  return true;
}

}  // namespace

TEST(Regions, TypesAndVolumes) {
  const std::vector<Region> regions = example_regions();
  EXPECT_EQ(regions[0].type(), RegionType::kBox);
  EXPECT_EQ(regions[1].type(), RegionType::kSphere);
  EXPECT_EQ(regions[2].type(), RegionType::kCylinder);
  EXPECT_EQ(regions[3].type(), RegionType::kConeCut);
  EXPECT_EQ(to_string(RegionType::kConeCut), "cone_cut");
  EXPECT_NEAR(regions[0].volume(), 8 * 0.3 * 0.2 * 0.1, 1e-12);
  EXPECT_NEAR(regions[1].volume(), 4.0 / 3.0 * kPi * std::pow(0.25, 3), 1e-12);
  EXPECT_NEAR(regions[2].volume(), kPi * 0.15 * 0.15 * 0.6, 1e-12);
  EXPECT_NEAR(regions[3].volume(),
              kPi * std::pow(std::tan(0.5), 2) * (std::pow(0.6, 3) - std::pow(0.2, 3)) / 3, 1e-12);
  ASSERT_NE(regions[2].get_if<CylinderRegion>(), nullptr);
  EXPECT_NEAR(regions[2].get_if<CylinderRegion>()->axis().norm(), 1.0, 1e-15);
}

TEST(Regions, VolumeAgreesWithMonteCarloContainment) {
  for (const Region& r : example_regions()) {
    Vector3d lo, hi;
    sample_bounds(r, lo, hi);
    std::mt19937_64 rng(kSeed + 2);
    const int n = 200000;
    int inside = 0;
    for (int i = 0; i < n; ++i) {
      Vector3d p;
      for (int k = 0; k < 3; ++k) p(k) = lo(k) + (hi(k) - lo(k)) * u01(rng);
      inside += r.contains(p);
    }
    const double estimate = (hi - lo).prod() * inside / n;
    EXPECT_NEAR(estimate / r.volume(), 1.0, 0.04) << to_string(r.type()) << " seed " << kSeed + 2;
  }
}

TEST(Regions, SignedDistanceIsExactAndMatchesContains) {
  for (const Region& r : example_regions()) {
    std::mt19937_64 rng(kSeed + 3);
    std::vector<Vector3d> interior;
    for (int i = 0; i < 4000; ++i) interior.push_back(r.sample(rng));
    for (const Vector3d& p : probe_points(r, 3000, kSeed + 4)) {
      const double d = r.signed_distance(p);
      ASSERT_TRUE(std::isfinite(d));
      EXPECT_EQ(d <= 0.0, r.contains(p)) << to_string(r.type()) << " d = " << d;
      if (d > 0) {
        // Outside: the distance is attained by the projection and no point of the region is
        // closer.
        const Vector3d q = r.project(p);
        EXPECT_NEAR((p - q).norm(), d, 1e-12) << to_string(r.type());
        EXPECT_LE(r.signed_distance(q), 1e-12);
        EXPECT_GE(r.signed_distance(q), -1e-12);  // on the boundary
        for (int k = 0; k < 200; ++k) {
          EXPECT_GE((p - interior[static_cast<std::size_t>(k)]).norm(), d - 1e-12);
        }
      } else {
        // Inside: the ball of radius |d| around p is in the region, and stepping |d| along the
        // gradient reaches the boundary.
        for (int k = 0; k < 20; ++k) {
          const Vector3d dir = gaussian(rng, 1.0).normalized();
          EXPECT_TRUE(r.contains(p + 0.999 * (-d) * dir)) << to_string(r.type());
        }
        const Vector3d boundary = p - d * r.gradient(p);
        EXPECT_NEAR(r.signed_distance(boundary), 0.0, 1e-9) << to_string(r.type());
        EXPECT_EQ(r.project(p), p);
      }
    }
  }
}

TEST(Regions, GradientMatchesFiniteDifferences) {
  const double h = 1e-6;
  for (const Region& r : example_regions()) {
    int checked = 0;
    for (const Vector3d& p : probe_points(r, 3000, kSeed + 5)) {
      Vector3d g;
      const double d = r.signed_distance(p, &g);
      EXPECT_EQ(d, r.signed_distance(p));
      EXPECT_NEAR(g.norm(), 1.0, 1e-12);
      EXPECT_TRUE(g.isApprox(r.gradient(p), 1e-15));
      Vector3d fd;
      for (int k = 0; k < 3; ++k) {
        const Vector3d e = h * Vector3d::Unit(k);
        fd(k) = (r.signed_distance(p + e) - r.signed_distance(p - e)) / (2 * h);
      }
      EXPECT_LT((fd - g).norm(), 1e-5) << to_string(r.type()) << " at " << p.transpose()
                                       << " d = " << d << " seed " << kSeed + 5;
      ++checked;
    }
    EXPECT_EQ(checked, 3000);
  }
}

TEST(Regions, ProjectionIsIdempotentAndLandsInside) {
  for (const Region& r : example_regions()) {
    for (const Vector3d& p : probe_points(r, 2000, kSeed + 6)) {
      const Vector3d q = r.project(p);
      EXPECT_LE(r.signed_distance(q), 1e-12) << to_string(r.type());
      EXPECT_LT((r.project(q) - q).norm(), 1e-12) << to_string(r.type());
    }
  }
}

TEST(Regions, SamplesAreInsideAndUniform) {
  // Chi-square over equal-volume cells: octants for the box and the sphere; half-height x
  // quadrant x (inner / outer equal-area ring) for the cylinder; equal-volume slabs along the
  // axis x quadrant x ring for the cone cut. Critical values at p = 0.001.
  const int n = 32000;
  for (const Region& r : example_regions()) {
    std::mt19937_64 rng(kSeed + 7);
    std::vector<int> counts;
    for (int i = 0; i < n; ++i) {
      const Vector3d p = r.sample(rng);
      ASSERT_TRUE(r.contains(p)) << to_string(r.type());
      std::size_t cell = 0;
      if (const auto* b = r.get_if<BoxRegion>()) {
        const Vector3d q = b->rotation().transpose() * (p - b->center());
        cell = (q.x() > 0) + 2 * (q.y() > 0) + 4 * (q.z() > 0);
        counts.resize(8);
      } else if (const auto* s = r.get_if<SphereRegion>()) {
        const Vector3d q = p - s->center();
        cell = (q.x() > 0) + 2 * (q.y() > 0) + 4 * (q.z() > 0);
        counts.resize(8);
      } else {
        Vector3d origin, axis;
        double radius_at_t = 0.0;
        std::size_t slab = 0;
        std::size_t slabs = 2;
        if (const auto* c = r.get_if<CylinderRegion>()) {
          origin = c->center();
          axis = c->axis();
          slab = (p - origin).dot(axis) > 0;
          radius_at_t = c->radius();
        } else {
          const auto* k = r.get_if<ConeCutRegion>();
          origin = k->apex();
          axis = k->axis();
          const double t = (p - origin).dot(axis);
          slabs = 4;
          const double n3 = std::pow(k->near(), 3), f3 = std::pow(k->far(), 3);
          const double fraction = (t * t * t - n3) / (f3 - n3);
          slab = std::min<std::size_t>(3, static_cast<std::size_t>(fraction * 4));
          radius_at_t = t * std::tan(k->half_angle());
        }
        const Vector3d d = p - origin;
        const Vector3d w = d - d.dot(axis) * axis;
        const Vector3d e1 = axis.unitOrthogonal();
        const Vector3d e2 = axis.cross(e1);
        const std::size_t quadrant = (w.dot(e1) > 0) + 2 * (w.dot(e2) > 0);
        const std::size_t ring = w.norm() > radius_at_t / std::sqrt(2.0);
        cell = slab * 8 + quadrant * 2 + ring;
        counts.resize(slabs * 8);
      }
      ++counts[cell];
    }
    const double expected = static_cast<double>(n) / static_cast<double>(counts.size());
    double chi2 = 0.0;
    for (const int c : counts) chi2 += (c - expected) * (c - expected) / expected;
    const double critical = counts.size() == 8 ? 24.32 : (counts.size() == 16 ? 37.70 : 61.10);
    EXPECT_LT(chi2, critical) << to_string(r.type()) << " cells " << counts.size() << " seed "
                              << kSeed + 7;
  }
}

TEST(Regions, SamplingIsDeterministic) {
  for (const Region& r : example_regions()) {
    std::mt19937_64 a(3), b(3);
    for (int i = 0; i < 10; ++i) EXPECT_EQ(r.sample(a), r.sample(b));
  }
}

TEST(Regions, EnlargedContainsTheMarginNeighbourhoodAndIsTight) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  for (const Region& r : example_regions()) {
    for (double margin : {0.0, 0.01, 0.1}) {
      const Region big = enlarged(r, margin);
      ASSERT_EQ(big.type(), r.type());
      // Every point within `margin` of the region is inside (points of the region pushed out by
      // up to the margin in a random direction).
      for (int i = 0; i < 2000; ++i) {
        Vector3d dir(n01(rng), n01(rng), n01(rng));
        dir.normalize();
        const Vector3d p = r.sample(rng) + (margin * (i % 2 == 0 ? 1.0 : 0.999)) * dir;
        EXPECT_LE(big.signed_distance(p), 1e-12) << to_string(r.type()) << " margin " << margin;
      }
      // Points on the boundary pushed out along the outward normal by the margin lie on the
      // enlarged boundary for the box faces, the ball, the cylinder's mantle and caps and the
      // cone's mantle: the enlargement is no larger than needed there.
      if (margin > 0.0 && r.type() != RegionType::kConeCut) {
        int on_boundary = 0;
        for (int i = 0; i < 500; ++i) {
          Vector3d q = r.project(Vector3d(n01(rng), n01(rng), n01(rng)) * 10.0);
          const Vector3d g = r.gradient(q);
          const double d = big.signed_distance(q + margin * g);
          EXPECT_LE(d, 1e-9);
          if (d > -1e-9) ++on_boundary;
        }
        EXPECT_GT(on_boundary, 400) << to_string(r.type())
                                    << ": most outward points are on the "
                                       "enlarged boundary";
      }
    }
  }
  const BoxRegion box(Vector3d(1, 2, 3), Matrix3d::Identity(), Vector3d(0.1, 0.2, 0.3));
  // Cone cut: tight on the mantle and on the cap centres (its rims round off in the true
  // neighbourhood, the enlarged frustum keeps sharp rims).
  const ConeCutRegion cone(Vector3d(0.1, 0, 0), Vector3d::UnitZ(), 0.4, 0.2, 0.6);
  const Region big_cone = enlarged(cone, 0.03);
  const double t_mid = 0.4;
  const Vector3d mantle = cone.apex() + Vector3d(t_mid * std::tan(0.4), 0, t_mid);
  const Vector3d normal(std::cos(0.4), 0, -std::sin(0.4));
  EXPECT_NEAR(big_cone.signed_distance(mantle + 0.03 * normal), 0.0, 1e-12);
  EXPECT_NEAR(big_cone.signed_distance(cone.apex() + Vector3d(0, 0, 0.2 - 0.03)), 0.0, 1e-12);
  EXPECT_NEAR(big_cone.signed_distance(cone.apex() + Vector3d(0, 0, 0.6 + 0.03)), 0.0, 1e-12);
  const Region big_box = enlarged(box, 0.05);
  EXPECT_TRUE(big_box.get_if<BoxRegion>()->half_extents().isApprox(Vector3d(0.15, 0.25, 0.35)));
  const Region big_ball = enlarged(SphereRegion(Vector3d::Zero(), 0.2), 0.05);
  EXPECT_DOUBLE_EQ(big_ball.get_if<SphereRegion>()->radius(), 0.25);
}

TEST(RegionsJson, RoundTrip) {
  for (const Region& r : example_regions()) {
    const nlohmann::json j = region_to_json(r);
    const Region back = region_from_json(j, "test.json: region");
    EXPECT_EQ(back.type(), r.type());
    EXPECT_EQ(region_to_json(back), j) << j.dump();
    for (const Vector3d& p : probe_points(r, 100, kSeed + 8)) {
      EXPECT_NEAR(back.signed_distance(p), r.signed_distance(p), 1e-12);
    }
  }
  // Through text, as in the strategy-graph file.
  const Region r = example_regions()[0];
  const Region back = region_from_json(nlohmann::json::parse(region_to_json(r).dump()), "x");
  EXPECT_NEAR(back.volume(), r.volume(), 1e-15);
}

TEST(RegionsJson, BadInputNamesTheElement) {
  const std::string where = "strategy.json: nodes[1].constraints[3].region";
  const auto expect_error = [&](const std::string& text, const std::string& element) {
    try {
      region_from_json(nlohmann::json::parse(text), where);
      ADD_FAILURE() << "no InputError for " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(where + element), std::string::npos)
          << e.what() << " (expected element " << element << ")";
    }
  };
  expect_error(R"([1, 2])", "");
  expect_error(R"({"center": [0, 0, 0], "radius": 1})", "");  // no type
  expect_error(R"({"type": "torus"})", ".type");
  expect_error(R"({"type": "sphere", "center": [0, 0, 0]})", ".radius");
  expect_error(R"({"type": "sphere", "center": [0, 0, 0], "radius": -1})", ".radius");
  expect_error(R"({"type": "sphere", "center": [0, 0], "radius": 1})", ".center");
  expect_error(R"({"type": "sphere", "center": [0, "a", 0], "radius": 1})", ".center[1]");
  expect_error(R"({"type": "sphere", "center": [0, 0, 0], "radius": 1, "colour": 2})", ".colour");
  expect_error(
      R"({"type": "box", "center": [0, 0, 0], "quaternion_wxyz": [0, 0, 0, 0],
          "half_extents": [1, 1, 1]})",
      ".quaternion_wxyz");
  expect_error(
      R"({"type": "box", "center": [0, 0, 0], "quaternion_wxyz": [1, 0, 0, 0],
          "half_extents": [1, 0, 1]})",
      ".half_extents");
  expect_error(
      R"({"type": "cylinder", "center": [0, 0, 0], "axis": [0, 0, 0], "radius": 1,
          "half_height": 1})",
      ".axis");
  expect_error(
      R"({"type": "cylinder", "center": [0, 0, 0], "axis": [0, 0, 1], "radius": 1,
          "half_height": "tall"})",
      ".half_height");
  expect_error(
      R"({"type": "cone_cut", "apex": [0, 0, 0], "axis": [0, 0, 1], "half_angle": 1.6,
          "near": 0, "far": 1})",
      ".half_angle");
  expect_error(
      R"({"type": "cone_cut", "apex": [0, 0, 0], "axis": [0, 0, 1], "half_angle": 0.5,
          "near": 1, "far": 1})",
      ".far");
  expect_error(
      R"({"type": "cone_cut", "apex": [0, 0, 0], "axis": [0, 0, 1], "half_angle": 0.5,
          "near": -1, "far": 1})",
      ".near");
}

TEST(RegionsDeathTest, InvalidParametersAreProgrammingErrors) {
  EXPECT_DEATH(SphereRegion(Vector3d::Zero(), 0.0), "radius");
  EXPECT_DEATH(ConeCutRegion(Vector3d::Zero(), Vector3d::UnitZ(), 0.5, 1.0, 0.5), "near");
  EXPECT_DEATH(BoxRegion(Vector3d::Zero(), 2.0 * Matrix3d::Identity(), Vector3d::Ones()),
               "rotation");
}

// ------------------------------------------------------------------------------- fitting

namespace {

// Points on the surface of an oriented box (corners included).
std::vector<Vector3d> box_surface(const BoxRegion& b, int n, std::mt19937_64& rng) {
  std::vector<Vector3d> pts;
  for (int c = 0; c < 8; ++c) {
    const Vector3d s((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
    pts.push_back(b.center() + b.rotation() * s.cwiseProduct(b.half_extents()));
  }
  for (int i = 0; i < n; ++i) {
    Vector3d q(2 * u01(rng) - 1, 2 * u01(rng) - 1, 2 * u01(rng) - 1);
    q(i % 3) = q(i % 3) > 0 ? 1 : -1;
    pts.push_back(b.center() + b.rotation() * q.cwiseProduct(b.half_extents()));
  }
  return pts;
}

std::vector<Vector3d> sphere_surface(const Vector3d& c, double r, int n, std::mt19937_64& rng) {
  std::vector<Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.push_back(c + r * gaussian(rng, 1.0).normalized());
  return pts;
}

// Points on both rims and the lateral surface of a cylinder.
std::vector<Vector3d> cylinder_surface(const CylinderRegion& c, int n, std::mt19937_64& rng) {
  const Vector3d e1 = c.axis().unitOrthogonal();
  const Vector3d e2 = c.axis().cross(e1);
  std::vector<Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double phi = 2 * kPi * u01(rng);
    const double t = (i % 3 == 0)
                         ? -c.half_height()
                         : (i % 3 == 1 ? c.half_height() : c.half_height() * (2 * u01(rng) - 1));
    pts.push_back(c.center() + t * c.axis() +
                  c.radius() * (std::cos(phi) * e1 + std::sin(phi) * e2));
  }
  return pts;
}

// Uniform samples in a cone cut plus points on its two rims.
std::vector<Vector3d> cone_cut_points(const ConeCutRegion& k, int n, std::mt19937_64& rng) {
  const Vector3d e1 = k.axis().unitOrthogonal();
  const Vector3d e2 = k.axis().cross(e1);
  std::vector<Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    if (i % 2 == 0) {
      pts.push_back(k.sample(rng));
    } else {
      const double t = (i % 4 == 1) ? k.near() : k.far();
      const double phi = 2 * kPi * u01(rng);
      pts.push_back(k.apex() + t * k.axis() +
                    t * std::tan(k.half_angle()) * (std::cos(phi) * e1 + std::sin(phi) * e2));
    }
  }
  return pts;
}

}  // namespace

TEST(RegionFit, BoxMatchesAnalyticBox) {
  std::mt19937_64 rng(kSeed + 10);
  for (int trial = 0; trial < 10; ++trial) {
    const BoxRegion truth(
        gaussian(rng, 0.3), random_rotation(rng),
        Vector3d(0.05 + 0.3 * u01(rng), 0.05 + 0.3 * u01(rng), 0.05 + 0.3 * u01(rng)));
    const std::vector<Vector3d> pts = box_surface(truth, 500, rng);
    const BoxRegion fit = fit_box(pts);
    EXPECT_TRUE(contains_all(fit, pts));
    EXPECT_LT(fit.volume() / truth.volume(), 1.01)
        << "trial " << trial << " seed " << kSeed + 10 << " extents "
        << truth.half_extents().transpose();
    EXPECT_GE(fit.volume() / truth.volume(), 1.0 - 1e-9);
  }
}

TEST(RegionFit, BoxOfRotatedCubeCorners) {
  // A cube's covariance is isotropic: PCA gives no information, Rosenbrock must find the axes.
  std::mt19937_64 rng(kSeed + 11);
  int good = 0;
  const int trials = 20;
  for (int trial = 0; trial < trials; ++trial) {
    const BoxRegion truth(Vector3d::Zero(), random_rotation(rng), Vector3d::Constant(0.2));
    std::vector<Vector3d> pts = box_surface(truth, 0, rng);
    const BoxRegion fit = fit_box(pts);
    EXPECT_TRUE(contains_all(fit, pts));
    EXPECT_LE(fit.volume(), axis_aligned_bounding_box(pts).volume() * (1 + 1e-12));
    good += fit.volume() / truth.volume() < 1.05;
  }
  EXPECT_GE(good, trials * 8 / 10) << "seed " << kSeed + 11;
}

TEST(RegionFit, BoxNeverWorseThanBoundingBoxes) {
  std::mt19937_64 rng(kSeed + 12);
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix3d R = random_rotation(rng);
    const Vector3d sigma(0.3 * u01(rng) + 0.01, 0.2 * u01(rng) + 0.01, 0.1 * u01(rng) + 0.01);
    std::vector<Vector3d> pts;
    for (int i = 0; i < 300; ++i) {
      pts.push_back(R * gaussian(rng, 1.0).cwiseProduct(sigma) + Vector3d(0.5, 0, 0));
    }
    const BoxRegion fit = fit_box(pts);
    const BoxRegion aabb = axis_aligned_bounding_box(pts);
    const BoxRegion pca = pca_bounding_box(pts);
    EXPECT_TRUE(contains_all(fit, pts));
    EXPECT_TRUE(contains_all(aabb, pts));
    EXPECT_TRUE(contains_all(pca, pts));
    EXPECT_LE(fit.volume(), std::min(aabb.volume(), pca.volume()) * (1 + 1e-9)) << trial;
  }
}

TEST(RegionFit, SphereMatchesWelzlAndAnalyticBall) {
  std::mt19937_64 rng(kSeed + 13);
  RegionFitOptions alone;
  alone.sphere_welzl_seed = false;
  double alone_ratio_max = 1.0;
  for (int trial = 0; trial < 10; ++trial) {
    const Vector3d c = gaussian(rng, 0.5);
    const double r = 0.05 + u01(rng);
    const std::vector<Vector3d> pts = sphere_surface(c, r, 500, rng);
    const SphereRegion welzl = minimum_enclosing_ball(pts);
    const SphereRegion fit = fit_sphere(pts);
    EXPECT_TRUE(contains_all(welzl, pts));
    EXPECT_TRUE(contains_all(fit, pts));
    EXPECT_LE(welzl.radius(), r * (1 + 1e-9));
    EXPECT_GT(welzl.radius(), r * 0.99);  // 500 points cover the sphere well
    EXPECT_LT(fit.radius() / welzl.radius(), 1.0 + 1e-9) << "trial " << trial;
    alone_ratio_max = std::max(alone_ratio_max, fit_sphere(pts, alone).radius() / welzl.radius());
  }
  EXPECT_LT(alone_ratio_max, 1.015);
  // Arbitrary clouds: Welzl is optimal, so the Rosenbrock fit can only match it.
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Vector3d> pts;
    const Vector3d sigma(0.3, 0.1 + 0.2 * u01(rng), 0.05);
    for (int i = 0; i < 200; ++i) pts.push_back(gaussian(rng, 1.0).cwiseProduct(sigma));
    const SphereRegion welzl = minimum_enclosing_ball(pts);
    const SphereRegion fit = fit_sphere(pts);
    const SphereRegion rosenbrock = fit_sphere(pts, alone);
    EXPECT_TRUE(contains_all(welzl, pts));
    EXPECT_TRUE(contains_all(fit, pts));
    EXPECT_TRUE(contains_all(rosenbrock, pts));
    EXPECT_NEAR(fit.radius() / welzl.radius(), 1.0, 1e-9) << "trial " << trial;
    // Rosenbrock from the bounding-box centre alone stalls on the kinks of the max-distance
    // objective, within about 1% of the optimum.
    EXPECT_GE(rosenbrock.radius(), welzl.radius() * (1 - 1e-9));
    EXPECT_LT(rosenbrock.radius() / welzl.radius(), 1.015)
        << "trial " << trial << " seed " << kSeed + 13;
  }
}

TEST(RegionFit, CylinderMatchesAnalyticCylinder) {
  std::mt19937_64 rng(kSeed + 14);
  for (int trial = 0; trial < 10; ++trial) {
    const double radius = 0.05 + 0.2 * u01(rng);
    const double half = 0.05 + 0.3 * u01(rng);
    const CylinderRegion truth(gaussian(rng, 0.3), gaussian(rng, 1.0), radius, half);
    const std::vector<Vector3d> pts = cylinder_surface(truth, 600, rng);
    const CylinderRegion fit = fit_cylinder(pts);
    EXPECT_TRUE(contains_all(fit, pts));
    EXPECT_LT(fit.volume() / truth.volume(), 1.02)
        << "trial " << trial << " r " << radius << " h " << half << " seed " << kSeed + 14;
  }
}

// The cone cut's volume has local minima in the axis and the half-angle (a narrow cone with a
// distant apex approaches a cylinder): most fits land within 5% of the analytic frustum.
TEST(RegionFit, ConeCutMatchesAnalyticFrustum) {
  std::mt19937_64 rng(kSeed + 15);
  int within_5_percent = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const double angle = 0.2 + 0.6 * u01(rng);
    const double near = 0.1 + 0.3 * u01(rng);
    const double far = near + 0.2 + 0.5 * u01(rng);
    const ConeCutRegion truth(gaussian(rng, 0.3), gaussian(rng, 1.0), angle, near, far);
    const std::vector<Vector3d> pts = cone_cut_points(truth, 600, rng);
    const ConeCutRegion fit = fit_cone_cut(pts);
    EXPECT_TRUE(contains_all(fit, pts));
    within_5_percent += fit.volume() / truth.volume() < 1.05;
    EXPECT_LT(fit.volume() / truth.volume(), 1.12)
        << "trial " << trial << " angle " << angle << " near " << near << " far " << far << " seed "
        << kSeed + 15;
  }
  EXPECT_GE(within_5_percent, 8);
}

TEST(RegionFit, DegenerateSetsGiveValidSmallRegions) {
  RegionFitOptions options;
  options.min_thickness = 1e-6;
  const Vector3d a(0.1, 0.2, 0.3);
  const Vector3d dir = Vector3d(1, -2, 0.5).normalized();
  const Vector3d dir2 = dir.unitOrthogonal();
  std::vector<std::vector<Vector3d>> sets;
  sets.push_back({a});
  sets.push_back(std::vector<Vector3d>(50, a));
  std::vector<Vector3d> line, plane;
  for (int i = 0; i < 50; ++i) line.push_back(a + 0.01 * i * dir);
  for (int i = 0; i < 100; ++i) plane.push_back(a + 0.01 * (i % 10) * dir + 0.02 * (i / 10) * dir2);
  sets.push_back(line);
  sets.push_back(plane);
  sets.push_back({a, a + 0.1 * dir});
  for (std::size_t s = 0; s < sets.size(); ++s) {
    for (const RegionType type :
         {RegionType::kBox, RegionType::kSphere, RegionType::kCylinder, RegionType::kConeCut}) {
      const Region r = fit_region(type, sets[s], options);
      EXPECT_TRUE(contains_all(r, sets[s])) << "set " << s << " " << to_string(type);
      EXPECT_TRUE(std::isfinite(r.volume()));
      EXPECT_GT(r.volume(), 0.0);
      EXPECT_TRUE(std::isfinite(r.signed_distance(a)));
      // "Small": no larger than the ball around the set's bounding box, padded.
      const SphereRegion ball = minimum_enclosing_ball(sets[s], options);
      EXPECT_LT(r.volume(), std::max(8.0 * ball.volume(), 1e-15))
          << "set " << s << " " << to_string(type);
    }
  }
  // Coplanar points: the box is flat, at least min_thickness thick.
  const BoxRegion flat = fit_box(plane, options);
  EXPECT_NEAR(flat.half_extents().minCoeff(), options.min_thickness, 1e-9);
}

// Fits through two or three points a fraction of a millimetre apart (what a learned constraint
// sees with two demonstrations): every fit ends and contains its points. A cone cut fitted
// through such points has one of them at its apex; before the apex moved back while growing,
// rounding could put that point behind it and the growing never ended (a non-finite cone).
TEST(RegionFit, TinyFewPointSetsAlwaysFitAndContain) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RegionFitOptions options;  // the defaults learn uses
  int fitted = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Vector3d a(0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng));
    const double size = std::pow(10.0, -5.0 + 3.0 * (0.5 + 0.5 * u(rng)));  // 10 um .. 10 mm
    std::vector<Vector3d> pts = {a, a + size * Vector3d(u(rng), u(rng), u(rng))};
    if (trial % 2 == 1) pts.push_back(a + size * Vector3d(u(rng), u(rng), u(rng)));
    for (const RegionType type :
         {RegionType::kBox, RegionType::kSphere, RegionType::kCylinder, RegionType::kConeCut}) {
      const Region r = fit_region(type, pts, options);
      ASSERT_TRUE(contains_all(r, pts)) << "trial " << trial << " " << to_string(type);
      ASSERT_TRUE(std::isfinite(r.volume())) << "trial " << trial << " " << to_string(type);
      ++fitted;
    }
  }
  EXPECT_EQ(fitted, 1200);
  // The two points of the learned constraint (two spoon-lift demonstrations, seed 1) whose cone
  // cut never ended growing: 0.5 mm apart, y = +-2.8e-17.
  const std::vector<Vector3d> learned = {
      Vector3d(0.088946512935646205, 2.7755575615628914e-17, 0.0087974172466800393),
      Vector3d(0.089119570271488757, -2.7755575615628914e-17, 0.0083109371248362152)};
  const ConeCutRegion cone = fit_cone_cut(learned, options);
  EXPECT_TRUE(contains_all(Region(cone), learned));
  EXPECT_TRUE(std::isfinite(cone.volume()));
}

TEST(RegionFit, BadInputThrows) {
  const std::vector<Vector3d> none;
  EXPECT_THROW(fit_box(none), InputError);
  EXPECT_THROW(fit_cone_cut(none), InputError);
  const std::vector<Vector3d> nan{Vector3d(0, 0, 0), Vector3d(0, std::nan(""), 0)};
  try {
    fit_sphere(nan);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("points[1]"), std::string::npos) << e.what();
  }
  RegionFitOptions bad;
  bad.min_thickness = 0.0;
  EXPECT_THROW(fit_cylinder(std::vector<Vector3d>{Vector3d::Zero()}, bad), InputError);
}

TEST(RegionFit, IsDeterministic) {
  std::mt19937_64 rng(kSeed + 16);
  std::vector<Vector3d> pts;
  for (int i = 0; i < 200; ++i) pts.push_back(gaussian(rng, 0.2));
  for (const RegionType type :
       {RegionType::kBox, RegionType::kSphere, RegionType::kCylinder, RegionType::kConeCut}) {
    EXPECT_EQ(region_to_json(fit_region(type, pts)), region_to_json(fit_region(type, pts)));
  }
}
