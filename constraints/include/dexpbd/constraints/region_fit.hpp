// Fitting the smallest region of each type around a point set (seed 003, section 6: "We
// calculate the parameters of each region using Rosenbrock optimization to determine the
// smallest region, in which the values of a relative to b are included").
//
// Each fit minimises the region's volume with Rosenbrock's method (core/rosenbrock.hpp) over
// the parameters that the points do not determine in closed form (the box's rotation, the
// sphere's centre, the cylinder's axis and centre offset, the cone's apex and axis), seeded
// from PCA / bounding-box guesses; the remaining sizes follow exactly from the points. A final
// exact inflation makes every point satisfy `contains`. Degenerate sets (one point, all points
// equal, collinear or coplanar points) give regions whose sizes are at least
// `min_thickness` (never NaN). See docs/regions.md for the measured quality.
#pragma once

#include <Eigen/Core>
#include <span>

#include "dexpbd/constraints/regions.hpp"

namespace dexpbd::constraints {

struct RegionFitOptions {
  /// Smallest half extent, radius or half height of a fitted region (units of the points, > 0);
  /// also the cone cut's smallest far - near. Keeps degenerate point sets valid regions.
  double min_thickness = 1e-6;
  /// Evaluation budget of each Rosenbrock run (a fit runs one per seed), >= 1.
  int max_evaluations = 400;
  /// Rosenbrock's step tolerance, relative to the initial steps (> 0).
  double step_tolerance = 1e-5;
  /// fit_sphere also seeds Rosenbrock with Welzl's exact ball (and so returns it). Off, the
  /// search starts from the bounding-box centre only and ends within ~1% of the optimal radius.
  bool sphere_welzl_seed = true;
};

/// The points' axis-aligned bounding box (sizes at least min_thickness).
BoxRegion axis_aligned_bounding_box(std::span<const Eigen::Vector3d> points,
                                    const RegionFitOptions& options = {});
/// The bounding box aligned with the principal axes of the points' covariance.
BoxRegion pca_bounding_box(std::span<const Eigen::Vector3d> points,
                           const RegionFitOptions& options = {});
/// Minimum enclosing ball by Welzl's algorithm (E. Welzl, "Smallest enclosing disks (balls and
/// ellipsoids)", 1991), iterative form with a fixed shuffle: exact, expected linear time.
SphereRegion minimum_enclosing_ball(std::span<const Eigen::Vector3d> points,
                                    const RegionFitOptions& options = {});

/// Smallest-volume oriented box containing the points; never larger than the better of the
/// axis-aligned and PCA bounding boxes.
BoxRegion fit_box(std::span<const Eigen::Vector3d> points, const RegionFitOptions& options = {});
/// Smallest ball containing the points (Rosenbrock over the centre; see sphere_welzl_seed).
SphereRegion fit_sphere(std::span<const Eigen::Vector3d> points,
                        const RegionFitOptions& options = {});
/// Smallest-volume finite cylinder containing the points.
CylinderRegion fit_cylinder(std::span<const Eigen::Vector3d> points,
                            const RegionFitOptions& options = {});
/// Smallest-volume cone cut containing the points.
ConeCutRegion fit_cone_cut(std::span<const Eigen::Vector3d> points,
                           const RegionFitOptions& options = {});
/// Dispatch on the type.
Region fit_region(RegionType type, std::span<const Eigen::Vector3d> points,
                  const RegionFitOptions& options = {});

// Every function above throws InputError ("fit_<type>: points") for an empty or non-finite
// point set and ("RegionFitOptions.<field>") for bad options.

}  // namespace dexpbd::constraints
