// The extrinsic method (docs/mapping.md#extrinsic): both surfaces are brought to their
// principal-axes frames with each axis scaled to unit spread; the proper sign flips (and, for
// nearly round cross-sections, turns about the distinct axis) are tried with a short rigid ICP;
// the best few are refined by a symmetric affine ICP and then by a non-rigid ICP whose per-vertex
// displacement field is smoothed by Laplacian passes annealed from stiff to soft (pairs with
// opposing normals ignored); the refinement with the lowest residual wins.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "methods.hpp"

namespace dexpbd::mapping::internal {
namespace {

struct PrincipalFrame {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns, decreasing spread
  Eigen::Vector3d sigma = Eigen::Vector3d::Ones();
};

PrincipalFrame principal_frame(const Surface& s) {
  PrincipalFrame f;
  double w = 0.0;
  for (std::size_t i = 0; i < s.mesh.vertices.size(); ++i) {
    f.centre += s.vertex_area[i] * s.mesh.vertices[i];
    w += s.vertex_area[i];
  }
  f.centre /= w;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < s.mesh.vertices.size(); ++i) {
    const Eigen::Vector3d d = s.mesh.vertices[i] - f.centre;
    C += s.vertex_area[i] * d * d.transpose();
  }
  C /= w;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  for (int k = 0; k < 3; ++k) {
    f.axes.col(k) = eig.eigenvectors().col(2 - k);
    f.sigma[k] = std::sqrt(std::max(eig.eigenvalues()[2 - k], 1e-18));
  }
  // Deterministic signs: the third moment along each axis positive (skewness), then right-handed.
  for (int k = 0; k < 2; ++k) {
    double m3 = 0.0;
    for (std::size_t i = 0; i < s.mesh.vertices.size(); ++i) {
      const double t = (s.mesh.vertices[i] - f.centre).dot(f.axes.col(k));
      m3 += s.vertex_area[i] * t * t * t;
    }
    if (m3 < 0.0) f.axes.col(k) = -f.axes.col(k);
  }
  f.axes.col(2) = f.axes.col(0).cross(f.axes.col(1));
  return f;
}

std::vector<Eigen::Vector3d> normalised(const Surface& s, const PrincipalFrame& f, bool per_axis) {
  Eigen::Vector3d inv = f.sigma.cwiseInverse();
  if (!per_axis) inv.setConstant(1.0 / std::sqrt(f.sigma.squaredNorm() / 3.0));
  std::vector<Eigen::Vector3d> out;
  out.reserve(s.mesh.vertices.size());
  for (const Eigen::Vector3d& v : s.mesh.vertices)
    out.push_back(inv.cwiseProduct(f.axes.transpose() * (v - f.centre)));
  return out;
}

// Rigid (Kabsch) or affine least-squares fit of pairs (p -> q).
Eigen::Affine3d fit(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q,
                    bool affine) {
  const std::size_t n = p.size();
  Eigen::Vector3d cp = Eigen::Vector3d::Zero(), cq = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    cp += p[i];
    cq += q[i];
  }
  cp /= static_cast<double>(n);
  cq /= static_cast<double>(n);
  Eigen::Matrix3d Spp = Eigen::Matrix3d::Zero(), Sqp = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    Spp += (p[i] - cp) * (p[i] - cp).transpose();
    Sqp += (q[i] - cq) * (p[i] - cp).transpose();
  }
  Eigen::Matrix3d M;
  if (affine) {
    M = Sqp * (Spp + 1e-9 * Eigen::Matrix3d::Identity()).inverse();
  } else {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(Sqp, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
    M = svd.matrixU() * D * svd.matrixV().transpose();
  }
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.linear() = M;
  T.translation() = cq - M * cp;
  return T;
}

// Symmetric ICP of `source` onto `target` (target tree given). Returns the fitted transform and
// the symmetric mean squared distance of the last iteration.
Eigen::Affine3d icp(const std::vector<Eigen::Vector3d>& source, const PointKdTree& target_tree,
                    const std::vector<Eigen::Vector3d>& target, Eigen::Affine3d T, int iterations,
                    bool affine, double* score) {
  std::vector<Eigen::Vector3d> moved(source.size()), p, q;
  double last = 0.0;
  for (int it = 0; it < iterations; ++it) {
    for (std::size_t i = 0; i < source.size(); ++i) moved[i] = T * source[i];
    const PointKdTree moved_tree(moved);
    p.clear();
    q.clear();
    double sum = 0.0;
    for (std::size_t i = 0; i < source.size(); ++i) {
      double d2 = 0.0;
      const int j = target_tree.nearest(moved[i], &d2);
      p.push_back(source[i]);
      q.push_back(target[static_cast<std::size_t>(j)]);
      sum += d2;
    }
    for (std::size_t j = 0; j < target.size(); ++j) {
      double d2 = 0.0;
      const int i = moved_tree.nearest(target[j], &d2);
      p.push_back(source[static_cast<std::size_t>(i)]);
      q.push_back(target[j]);
      sum += d2;
    }
    last = sum / static_cast<double>(source.size() + target.size());
    T = fit(p, q, affine);
  }
  if (score != nullptr) *score = last;
  return T;
}

std::vector<Eigen::Vector3d> subsample(const std::vector<Eigen::Vector3d>& points, int count,
                                       std::mt19937_64& rng) {
  std::vector<int> idx(points.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(std::min<std::size_t>(idx.size(), static_cast<std::size_t>(std::max(count, 1))));
  std::sort(idx.begin(), idx.end());
  std::vector<Eigen::Vector3d> out;
  for (int i : idx) out.push_back(points[static_cast<std::size_t>(i)]);
  return out;
}

std::vector<Eigen::Matrix3d> candidate_rotations(const PrincipalFrame& fa,
                                                 const PrincipalFrame& fb) {
  // The 24 proper signed permutations: a deformation can reorder the spreads (bending a flat
  // utensil makes its thickness the second axis), the sign of a principal axis is arbitrary.
  std::vector<Eigen::Matrix3d> flips;
  const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  for (const auto& p : perms)
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) R(r, p[r]) = (signs >> r) & 1 ? -1.0 : 1.0;
      if (R.determinant() > 0) flips.push_back(R);
    }
  std::vector<Eigen::Matrix3d> out = flips;
  // Nearly equal spreads make the axes in that plane arbitrary: add turns about the third axis.
  const auto round = [](const Eigen::Vector3d& s, int i, int j) { return s[i] / s[j] < 1.2; };
  for (int axis = 0; axis < 3; ++axis) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    const int hi = std::min(i, j), lo = std::max(i, j);
    if (!round(fa.sigma, hi, lo) && !round(fb.sigma, hi, lo)) continue;
    for (int k = 1; k < 8; ++k) {
      if (k == 4) continue;  // the half turn is a sign flip already
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(k * M_PI / 4.0, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
      for (int f = 0; f < 4; ++f) out.push_back(R * flips[static_cast<std::size_t>(f)]);
    }
  }
  return out;
}

struct Refined {
  std::vector<Eigen::Vector3d> P;  // A's vertices moved onto B (normalised coordinates)
  double rigid_score = 0.0, affine_score = 0.0, nonrigid_score = 0.0;
  int candidate = -1;
};

// Affine ICP on every vertex from `start`, then the non-rigid ICP: a displacement field,
// Laplacian-smoothed with annealed stiffness.
Refined refine(const std::vector<Eigen::Vector3d>& ya, const std::vector<Eigen::Vector3d>& yb,
               const PointKdTree& tree_b, const std::vector<Eigen::Vector3d>& nb,
               const std::vector<std::vector<int>>& neighbours,
               const std::vector<Eigen::Vector3i>& faces_a, const Eigen::Affine3d& start,
               const ExtrinsicOptions& options) {
  Refined out;
  const Eigen::Affine3d T =
      icp(ya, tree_b, yb, start, options.affine_iterations, true, &out.affine_score);
  std::vector<Eigen::Vector3d> base(ya.size());
  for (std::size_t i = 0; i < ya.size(); ++i) base[i] = T * ya[i];
  const std::size_t n = base.size();
  std::vector<Eigen::Vector3d> D(n, Eigen::Vector3d::Zero()), P = base, target(n), tmp(n);
  std::vector<int> count(n);
  const int K = std::max(options.nonrigid_iterations, 0);
  double nonrigid_score = out.affine_score;
  for (int it = 0; it < K; ++it) {
    const double f = K > 1 ? static_cast<double>(it) / (K - 1) : 1.0;
    const int passes = static_cast<int>(std::lround(
        options.smoothing_start * std::pow(static_cast<double>(std::max(options.smoothing_end, 1)) /
                                               std::max(options.smoothing_start, 1),
                                           f)));
    const PointKdTree tree_p(P);
    core::TriangleMesh current;
    current.vertices = P;
    current.faces = faces_a;
    const std::vector<Eigen::Vector3d> np = vertex_normals(current);
    double sum = 0.0;
    // Pairs whose normals disagree (a thin part's other side) do not pull.
    for (std::size_t i = 0; i < n; ++i) {
      double d2 = 0.0;
      const auto j = static_cast<std::size_t>(tree_b.nearest(P[i], &d2));
      const bool ok = np[i].dot(nb[j]) > options.normal_agreement;
      target[i] = ok ? yb[j] : Eigen::Vector3d::Zero();
      count[i] = ok ? 1 : 0;
      sum += d2;
    }
    for (std::size_t j = 0; j < yb.size(); ++j) {
      double d2 = 0.0;
      const auto i = static_cast<std::size_t>(tree_p.nearest(yb[j], &d2));
      sum += d2;
      if (np[i].dot(nb[j]) <= options.normal_agreement) continue;
      target[i] += yb[j];
      ++count[i];
    }
    nonrigid_score = sum / static_cast<double>(n + yb.size());
    for (std::size_t i = 0; i < n; ++i)
      D[i] = count[i] > 0 ? Eigen::Vector3d(target[i] / count[i] - base[i]) : D[i];
    for (int s = 0; s < passes; ++s) {
      for (std::size_t i = 0; i < n; ++i) {
        Eigen::Vector3d m = Eigen::Vector3d::Zero();
        for (int k : neighbours[i]) m += D[static_cast<std::size_t>(k)];
        tmp[i] = neighbours[i].empty()
                     ? D[i]
                     : Eigen::Vector3d(0.5 * D[i] + 0.5 * m / neighbours[i].size());
      }
      std::swap(D, tmp);
    }
    for (std::size_t i = 0; i < n; ++i) P[i] = base[i] + D[i];
  }
  out.P = std::move(P);
  out.nonrigid_score = nonrigid_score;
  return out;
}

}  // namespace

std::vector<std::vector<int>> vertex_neighbours(const core::TriangleMesh& mesh) {
  std::vector<std::vector<int>> n(mesh.vertices.size());
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      n[static_cast<std::size_t>(f[k])].push_back(f[(k + 1) % 3]);
      n[static_cast<std::size_t>(f[k])].push_back(f[(k + 2) % 3]);
    }
  for (auto& v : n) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return n;
}

SurfaceMap extrinsic_correspondence(const Surface& a, const Surface& b,
                                    const ExtrinsicOptions& options, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const PrincipalFrame fa = principal_frame(a), fb = principal_frame(b);
  const std::vector<Eigen::Vector3d> ya = normalised(a, fa, options.per_axis_scale);
  const std::vector<Eigen::Vector3d> yb = normalised(b, fb, options.per_axis_scale);
  const PointKdTree tree_b(yb);

  // 1. Candidate orientations, scored by a short rigid ICP on subsets.
  const std::vector<Eigen::Vector3d> sa = subsample(ya, options.candidate_samples, rng);
  const std::vector<Eigen::Vector3d> sb = subsample(yb, options.candidate_samples, rng);
  const PointKdTree tree_sb(sb);
  std::vector<std::pair<double, std::size_t>> scored;
  std::vector<Eigen::Affine3d> fitted;
  const std::vector<Eigen::Matrix3d> candidates = candidate_rotations(fa, fb);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    Eigen::Affine3d T = Eigen::Affine3d::Identity();
    T.linear() = candidates[c];
    double score = 0.0;
    T = icp(sa, tree_sb, sb, T, options.candidate_icp_iterations, false, &score);
    // A bent or scaled copy fits better after an affine refinement; score after it.
    T = icp(sa, tree_sb, sb, T, options.candidate_icp_iterations, true, &score);
    scored.emplace_back(score, c);
    fitted.push_back(T);
  }
  std::sort(scored.begin(), scored.end());
  // The best few candidates are refined fully; the lowest non-rigid residual wins.
  const auto neighbours = vertex_neighbours(a.mesh);
  core::TriangleMesh normalised_b;
  normalised_b.vertices = yb;
  normalised_b.faces = b.mesh.faces;
  const std::vector<Eigen::Vector3d> nb = vertex_normals(normalised_b);
  Refined best;
  best.nonrigid_score = std::numeric_limits<double>::infinity();
  core::Json tried = core::Json::array();
  for (int r = 0; r < std::min<int>(options.refined_candidates, static_cast<int>(scored.size()));
       ++r) {
    Refined c = refine(ya, yb, tree_b, nb, neighbours, a.mesh.faces,
                       fitted[scored[static_cast<std::size_t>(r)].second], options);
    c.candidate = static_cast<int>(scored[static_cast<std::size_t>(r)].second);
    c.rigid_score = scored[static_cast<std::size_t>(r)].first;
    tried.push_back({{"candidate", c.candidate},
                     {"subset_score", c.rigid_score},
                     {"nonrigid_score", c.nonrigid_score}});
    if (c.nonrigid_score < best.nonrigid_score) best = std::move(c);
  }
  const std::vector<Eigen::Vector3d>& P = best.P;
  const std::size_t n = P.size();
  const double best_score = best.rigid_score, affine_score = best.affine_score,
               nonrigid_score = best.nonrigid_score;
  const int best_index = best.candidate;

  SurfaceMap map;
  map.method = CorrespondenceMethod::kExtrinsic;
  map.target_vertices = static_cast<int>(b.mesh.vertices.size());
  map.target_vertex.resize(n);
  for (std::size_t i = 0; i < n; ++i) map.target_vertex[i] = tree_b.nearest(P[i]);
  map.details["candidates"] = candidates.size();
  map.details["chosen_candidate"] = best_index;
  map.details["subset_score"] = best_score;
  map.details["refined"] = tried;
  map.details["affine_score"] = affine_score;
  map.details["nonrigid_score"] = nonrigid_score;
  map.details["spread_a"] = {fa.sigma[0], fa.sigma[1], fa.sigma[2]};
  map.details["spread_b"] = {fb.sigma[0], fb.sigma[1], fb.sigma[2]};
  return map;
}

}  // namespace dexpbd::mapping::internal
