// The intrinsic method (docs/mapping.md#intrinsic): functional maps (Ovsjanikov et al. 2012) on
// the cotangent Laplace-Beltrami eigenfunctions of both surfaces (unit area). The initial map C
// (functions on B -> functions on A, in the first `initial_size` eigenfunctions) minimises
//   w_d |C b - a|^2 + w_l |C L_B - L_A C|^2 + w_o sum_f |C O_B(f) - O_A(f) C|^2
// over wave-kernel signatures a, b (Aubry et al. 2011) and the orientation-preserving operators
// O(f): g -> <n x grad f, grad g> (Ren et al. 2018), which separate a shape from its mirror
// image. ZoomOut (Melzi et al. 2019) then alternates pointwise maps and functional maps while
// growing the basis, on farthest-point samples; the final pointwise map A -> B is the nearest
// neighbour in the spectral embedding, found among B's samples and refined by a greedy walk on
// B's vertex graph.
#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "methods.hpp"

namespace dexpbd::mapping::internal {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Wave-kernel signatures: vertices x count (column-normalised).
MatrixXd wave_kernel(const Eigenbasis& basis, int count, double variance, double e_min,
                     double e_max) {
  const Eigen::Index n = basis.eigenvectors.rows(), k = basis.eigenvectors.cols();
  MatrixXd D = MatrixXd::Zero(n, count);
  const double step = (e_max - e_min) / std::max(count - 1, 1);
  const double sigma = variance * step;
  const MatrixXd sq = basis.eigenvectors.array().square().matrix();
  for (int t = 0; t < count; ++t) {
    const double e = e_min + t * step;
    VectorXd w = VectorXd::Zero(k);
    for (Eigen::Index j = 1; j < k; ++j) {
      const double d = e - std::log(std::max(basis.eigenvalues[j], 1e-12));
      w[j] = std::exp(-d * d / (2 * sigma * sigma));
    }
    const double s = w.sum();
    if (s > 0) w /= s;
    D.col(t) = sq * w;
  }
  for (int t = 0; t < count; ++t) {
    const double norm = std::sqrt(D.col(t).dot(basis.mass.asDiagonal() * D.col(t)));
    if (norm > 0) D.col(t) /= norm;
  }
  return D;
}

// Per face: gradient of each of the first k basis functions (3 x k per face), normal, area.
struct FaceGradients {
  std::vector<MatrixXd> grad;  // per face 3 x k
  std::vector<Eigen::Vector3d> normal;
  std::vector<double> area;
};

FaceGradients face_gradients(const core::TriangleMesh& mesh, const MatrixXd& phi) {
  FaceGradients g;
  const std::size_t nf = mesh.faces.size();
  g.grad.resize(nf);
  g.normal.resize(nf);
  g.area.resize(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const Eigen::Vector3i& t = mesh.faces[f];
    const Eigen::Vector3d p0 = mesh.vertices[static_cast<std::size_t>(t[0])],
                          p1 = mesh.vertices[static_cast<std::size_t>(t[1])],
                          p2 = mesh.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3d cr = (p1 - p0).cross(p2 - p0);
    const double a2 = std::max(cr.norm(), 1e-300);
    const Eigen::Vector3d n = cr / a2;
    g.normal[f] = n;
    g.area[f] = 0.5 * a2;
    Eigen::Matrix3d E;  // columns: n x (opposite edge) / (2A)
    E.col(0) = n.cross(p2 - p1) / a2;
    E.col(1) = n.cross(p0 - p2) / a2;
    E.col(2) = n.cross(p1 - p0) / a2;
    MatrixXd vals(3, phi.cols());
    for (int k = 0; k < 3; ++k) vals.row(k) = phi.row(t[k]);
    g.grad[f] = E * vals;
  }
  return g;
}

// The orientation operator of a function f (per vertex) in the reduced basis phi (first k):
// O_ij = int phi_i <n x grad f, grad phi_j> dA.
MatrixXd orientation_operator(const core::TriangleMesh& mesh, const FaceGradients& g,
                              const MatrixXd& phi, const VectorXd& f) {
  const Eigen::Index k = phi.cols();
  MatrixXd O = MatrixXd::Zero(k, k);
  for (std::size_t face = 0; face < mesh.faces.size(); ++face) {
    const Eigen::Vector3i& t = mesh.faces[face];
    Eigen::Vector3d gf = Eigen::Vector3d::Zero();
    // grad f = sum_i f_i * (n x e_i) / 2A: reuse the basis layout with the face's edges.
    const Eigen::Vector3d p0 = mesh.vertices[static_cast<std::size_t>(t[0])],
                          p1 = mesh.vertices[static_cast<std::size_t>(t[1])],
                          p2 = mesh.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3d& n = g.normal[face];
    const double a2 = 2.0 * g.area[face];
    gf =
        (f[t[0]] * n.cross(p2 - p1) + f[t[1]] * n.cross(p0 - p2) + f[t[2]] * n.cross(p1 - p0)) / a2;
    const Eigen::Vector3d rot = n.cross(gf);
    const Eigen::RowVectorXd d = rot.transpose() * g.grad[face];  // 1 x k
    const Eigen::VectorXd avg = (phi.row(t[0]) + phi.row(t[1]) + phi.row(t[2])).transpose() / 3.0;
    O.noalias() += g.area[face] * avg * d;
  }
  return O;
}

// Row-wise nearest neighbours: for each row of Q, the index of the nearest row of P.
std::vector<int> nearest_rows(const MatrixXd& Q, const MatrixXd& P) {
  const VectorXd pn = P.rowwise().squaredNorm();
  std::vector<int> out(static_cast<std::size_t>(Q.rows()));
  const Eigen::Index block = 1024;
  for (Eigen::Index r0 = 0; r0 < Q.rows(); r0 += block) {
    const Eigen::Index rows = std::min(block, Q.rows() - r0);
    const MatrixXd G = Q.middleRows(r0, rows) * P.transpose();  // rows x |P|
    for (Eigen::Index r = 0; r < rows; ++r) {
      Eigen::Index best = 0;
      (pn.transpose() - 2.0 * G.row(r)).minCoeff(&best);
      out[static_cast<std::size_t>(r0 + r)] = static_cast<int>(best);
    }
  }
  return out;
}

MatrixXd rows_of(const MatrixXd& M, const std::vector<int>& idx, Eigen::Index cols) {
  MatrixXd out(static_cast<Eigen::Index>(idx.size()), cols);
  for (std::size_t i = 0; i < idx.size(); ++i)
    out.row(static_cast<Eigen::Index>(i)) = M.row(idx[i]).head(cols);
  return out;
}

}  // namespace

SurfaceMap intrinsic_correspondence(const Surface& a, const Surface& b,
                                    const IntrinsicOptions& options, std::uint64_t seed) {
  const int K = options.basis_size;
  const Eigenbasis ea = laplace_beltrami_basis(a.mesh, K, "intrinsic correspondence: source");
  const Eigenbasis eb = laplace_beltrami_basis(b.mesh, K, "intrinsic correspondence: target");
  const int k0 = std::clamp(options.initial_size, 2, K);

  // Descriptors on a shared log-energy range.
  const double e_min = std::log(std::max(std::min(ea.eigenvalues[1], eb.eigenvalues[1]), 1e-12));
  const double e_max =
      std::log(std::max(std::max(ea.eigenvalues[K - 1], eb.eigenvalues[K - 1]), 1e-12));
  const int nd = std::max(options.descriptors, 1);
  const MatrixXd da = wave_kernel(ea, nd, options.wks_variance, e_min, e_max);
  const MatrixXd db = wave_kernel(eb, nd, options.wks_variance, e_min, e_max);
  const MatrixXd phi_a = ea.eigenvectors.leftCols(k0), phi_b = eb.eigenvectors.leftCols(k0);
  const MatrixXd A = phi_a.transpose() * ea.mass.asDiagonal() * da;  // k0 x nd
  const MatrixXd B = phi_b.transpose() * eb.mass.asDiagonal() * db;

  // Orientation operators on a few descriptors.
  const FaceGradients ga = face_gradients(a.mesh, phi_a), gb = face_gradients(b.mesh, phi_b);
  std::vector<MatrixXd> oa, ob;
  const int no = std::min(nd, 6);
  for (int i = 0; i < no; ++i) {
    const int col = (i * (nd - 1)) / std::max(no - 1, 1);
    MatrixXd Oa = orientation_operator(a.mesh, ga, phi_a, da.col(col));
    MatrixXd Ob = orientation_operator(b.mesh, gb, phi_b, db.col(col));
    const double s = std::max(0.5 * (Oa.norm() + Ob.norm()), 1e-300);
    oa.push_back(Oa / s);
    ob.push_back(Ob / s);
  }

  // Normal equations of the quadratic energy in vec(C) (column-major, C is k0 x k0).
  const int m = k0 * k0;
  MatrixXd H = MatrixXd::Zero(m, m);
  VectorXd rhs = VectorXd::Zero(m);
  const MatrixXd I = MatrixXd::Identity(k0, k0);
  const auto kron = [](const MatrixXd& X, const MatrixXd& Y) {
    MatrixXd R(X.rows() * Y.rows(), X.cols() * Y.cols());
    for (Eigen::Index i = 0; i < X.rows(); ++i)
      for (Eigen::Index j = 0; j < X.cols(); ++j)
        R.block(i * Y.rows(), j * Y.cols(), Y.rows(), Y.cols()) = X(i, j) * Y;
    return R;
  };
  {
    // C B = A  ->  (B^T kron I) vec(C) = vec(A)
    const double s = 1.0 / std::max(B.squaredNorm(), 1e-300);
    const MatrixXd KB = kron(B.transpose(), I);
    H += options.descriptor_weight * s * KB.transpose() * KB;
    const Eigen::Map<const VectorXd> va(A.data(), A.size());
    rhs += options.descriptor_weight * s * KB.transpose() * va;
  }
  {
    // C L_B - L_A C: diagonal in vec(C): (lb_j - la_i) c_ij
    const double scale = std::max(ea.eigenvalues[k0 - 1], eb.eigenvalues[k0 - 1]);
    for (int j = 0; j < k0; ++j)
      for (int i = 0; i < k0; ++i) {
        const double d = (eb.eigenvalues[j] - ea.eigenvalues[i]) / scale;
        H(j * k0 + i, j * k0 + i) += options.laplacian_weight * d * d;
      }
  }
  for (std::size_t f = 0; f < oa.size(); ++f) {
    // C O_B - O_A C  ->  (O_B^T kron I - I kron O_A) vec(C)
    const MatrixXd KO = kron(ob[f].transpose(), I) - kron(I, oa[f]);
    H += options.orientation_weight * KO.transpose() * KO;
  }
  H.diagonal().array() += 1e-9;
  const VectorXd c = H.ldlt().solve(rhs);
  MatrixXd C = Eigen::Map<const MatrixXd>(c.data(), k0, k0);

  // ZoomOut on samples: T: S_A -> S_B by the embedding phi_A C vs phi_B, then C from T.
  const std::vector<int> sa = farthest_point_samples(a.mesh, options.samples, seed);
  const std::vector<int> sb = farthest_point_samples(b.mesh, options.samples, seed + 1);
  const MatrixXd pa = rows_of(ea.eigenvectors, sa, K), pb = rows_of(eb.eigenvectors, sb, K);
  int k = k0;
  int iterations = 0;
  while (k < K) {
    const std::vector<int> t = nearest_rows(pa.leftCols(k) * C, pb.leftCols(k));
    const int next = std::min(K, k + std::max(options.zoomout_step, 1));
    // C_next = argmin |pa[:, :next] C - pb[t, :next]|^2 (least squares on the samples).
    MatrixXd target(static_cast<Eigen::Index>(t.size()), next);
    for (std::size_t i = 0; i < t.size(); ++i)
      target.row(static_cast<Eigen::Index>(i)) = pb.row(t[i]).head(next);
    const MatrixXd P = pa.leftCols(next);
    C = (P.transpose() * P).ldlt().solve(P.transpose() * target);
    k = next;
    ++iterations;
  }

  // Final pointwise map A -> B: nearest among B's samples, then a greedy walk on B's graph.
  const MatrixXd ya = ea.eigenvectors.leftCols(K) * C;  // |A| x K
  const MatrixXd& yb = eb.eigenvectors;
  const std::vector<int> coarse = nearest_rows(ya, pb);
  const auto neighbours = vertex_neighbours(b.mesh);
  SurfaceMap map;
  map.method = CorrespondenceMethod::kIntrinsic;
  map.target_vertices = static_cast<int>(b.mesh.vertices.size());
  map.target_vertex.resize(a.mesh.vertices.size());
  for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i) {
    int v = sb[static_cast<std::size_t>(coarse[i])];
    double d = (yb.row(v) - ya.row(static_cast<Eigen::Index>(i))).squaredNorm();
    for (bool moved = true; moved;) {
      moved = false;
      for (int w : neighbours[static_cast<std::size_t>(v)]) {
        const double dw = (yb.row(w) - ya.row(static_cast<Eigen::Index>(i))).squaredNorm();
        if (dw < d) {
          d = dw;
          v = w;
          moved = true;
        }
      }
    }
    map.target_vertex[i] = v;
  }
  map.details["basis_size"] = K;
  map.details["initial_size"] = k0;
  map.details["zoomout_iterations"] = iterations;
  map.details["samples"] = sa.size();
  map.details["eigenvalues_a"] = {ea.eigenvalues[1], ea.eigenvalues[K - 1]};
  map.details["eigenvalues_b"] = {eb.eigenvalues[1], eb.eigenvalues[K - 1]};
  return map;
}

}  // namespace dexpbd::mapping::internal
