// Laplace-Beltrami eigenfunctions: cotangent stiffness, lumped mass, Spectra's shift-invert
// generalised Lanczos with a sparse LDL^T factorisation of (W - sigma M).
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "dexpbd/core/error.hpp"
#include "dexpbd/mapping/correspondence.hpp"

namespace dexpbd::mapping {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// y = (W - sigma M)^{-1} x, the operator Spectra's shift-invert mode needs.
class ShiftInvertLdlt {
 public:
  using Scalar = double;
  ShiftInvertLdlt(const SparseMatrix& W, const SparseMatrix& M) : W_(W), M_(M) {}
  Eigen::Index rows() const { return W_.rows(); }
  Eigen::Index cols() const { return W_.cols(); }
  void set_shift(double sigma) {
    solver_.compute(W_ - sigma * M_);
    ok_ = solver_.info() == Eigen::Success;
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    y = solver_.solve(x);
  }
  bool ok() const { return ok_; }

 private:
  const SparseMatrix& W_;
  const SparseMatrix& M_;
  Eigen::SimplicialLDLT<SparseMatrix> solver_;
  bool ok_ = false;
};

double cotangent(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double s = a.cross(b).norm();
  return a.dot(b) / std::max(s, 1e-300);
}

}  // namespace

Eigenbasis laplace_beltrami_basis(const core::TriangleMesh& mesh, int count,
                                  const std::string& where) {
  const auto n = static_cast<Eigen::Index>(mesh.vertices.size());
  if (count < 2 || count + 1 >= n)
    throw InputError(where, "cannot compute " + std::to_string(count) +
                                " eigenfunctions on a mesh of " + std::to_string(n) + " vertices");
  std::vector<Eigen::Triplet<double>> w, m;
  w.reserve(mesh.faces.size() * 12);
  Eigen::VectorXd area = Eigen::VectorXd::Zero(n);
  double total = 0.0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d p[3] = {mesh.vertices[static_cast<std::size_t>(f[0])],
                                  mesh.vertices[static_cast<std::size_t>(f[1])],
                                  mesh.vertices[static_cast<std::size_t>(f[2])]};
    const double a = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
    total += a;
    for (int k = 0; k < 3; ++k) {
      area[f[k]] += a / 3.0;
      const int i = f[(k + 1) % 3], j = f[(k + 2) % 3];
      // Edge (i, j) is opposite the corner k.
      const double c = 0.5 * cotangent(p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
      w.emplace_back(i, j, -c);
      w.emplace_back(j, i, -c);
      w.emplace_back(i, i, c);
      w.emplace_back(j, j, c);
    }
  }
  // Unit total area: eigenvalues comparable between surfaces of different size.
  area /= total;
  for (Eigen::Index i = 0; i < n; ++i) m.emplace_back(i, i, std::max(area[i], 1e-12));
  SparseMatrix W(n, n), M(n, n);
  W.setFromTriplets(w.begin(), w.end());
  M.setFromTriplets(m.begin(), m.end());

  ShiftInvertLdlt op(W, M);
  Spectra::SparseSymMatProd<double> bop(M);
  const Eigen::Index ncv = std::min<Eigen::Index>(n, std::max<Eigen::Index>(2 * count + 1, 20));
  const double sigma = -1e-2;
  Spectra::SymGEigsShiftSolver<ShiftInvertLdlt, Spectra::SparseSymMatProd<double>,
                               Spectra::GEigsMode::ShiftInvert>
      eigs(op, bop, count, ncv, sigma);
  if (!op.ok()) throw InputError(where, "Laplacian factorisation failed");
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestMagn, 1000, 1e-9);
  if (eigs.info() != Spectra::CompInfo::Successful)
    throw InputError(where, "Laplace-Beltrami eigensolver did not converge");
  const Eigen::VectorXd values = eigs.eigenvalues();
  const Eigen::MatrixXd vectors = eigs.eigenvectors();
  std::vector<int> order(static_cast<std::size_t>(values.size()));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return values[a] < values[b]; });
  Eigenbasis basis;
  basis.eigenvalues.resize(values.size());
  basis.eigenvectors.resize(n, values.size());
  for (Eigen::Index k = 0; k < values.size(); ++k) {
    basis.eigenvalues[k] = std::max(values[order[static_cast<std::size_t>(k)]], 0.0);
    basis.eigenvectors.col(k) = vectors.col(order[static_cast<std::size_t>(k)]);
  }
  basis.mass = area;
  return basis;
}

}  // namespace dexpbd::mapping
