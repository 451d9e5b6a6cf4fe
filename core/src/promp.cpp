#include "lfd/promp.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>

#include "lfd/error.hpp"

namespace lfd {

Eigen::VectorXd basis_centres(const BasisOptions& opt) {
  if (opt.num_basis < 1) throw Error("basis: num_basis must be >= 1", "num_basis 1 .. 200");
  if (opt.num_basis == 1) return Eigen::VectorXd::Constant(1, 0.5);
  return Eigen::VectorXd::LinSpaced(opt.num_basis, 0.0, 1.0);
}

double basis_width(const BasisOptions& opt) {
  if (opt.width > 0) return opt.width;
  const double s = opt.num_basis > 1 ? 1.0 / (opt.num_basis - 1) : 0.5;
  return s * s;
}

Eigen::MatrixXd basis_matrix(const BasisOptions& opt, const Eigen::VectorXd& z) {
  const Eigen::VectorXd c = basis_centres(opt);
  const double h = basis_width(opt);
  Eigen::MatrixXd Phi(z.size(), c.size());
  for (int t = 0; t < z.size(); ++t) {
    for (int i = 0; i < c.size(); ++i) Phi(t, i) = std::exp(-(z[t] - c[i]) * (z[t] - c[i]) / (2 * h));
    Phi.row(t) /= Phi.row(t).sum();
  }
  return Phi;
}

void basis_derivatives(const BasisOptions& opt, const Eigen::VectorXd& z, Eigen::MatrixXd& d1, Eigen::MatrixXd& d2) {
  const Eigen::VectorXd c = basis_centres(opt);
  const double h = basis_width(opt);
  const int K = static_cast<int>(c.size());
  d1.resize(z.size(), K);
  d2.resize(z.size(), K);
  Eigen::VectorXd b(K), b1(K), b2(K);
  for (int t = 0; t < z.size(); ++t) {
    for (int i = 0; i < K; ++i) {
      const double u = (z[t] - c[i]) / h;
      b[i] = std::exp(-(z[t] - c[i]) * (z[t] - c[i]) / (2 * h));
      b1[i] = -u * b[i];
      b2[i] = (u * u - 1.0 / h) * b[i];
    }
    // phi = b / S with S = sum b: quotient rule, twice.
    const double S = b.sum(), S1 = b1.sum(), S2 = b2.sum();
    const Eigen::VectorXd phi = b / S;
    const Eigen::VectorXd phi1 = (b1 - phi * S1) / S;
    d1.row(t) = phi1;
    d2.row(t) = (b2 - 2 * phi1 * S1 - phi * S2) / S;
  }
}

Eigen::MatrixXd regression_projection(const Eigen::MatrixXd& Phi, double ridge) {
  const int K = static_cast<int>(Phi.cols());
  Eigen::MatrixXd A = Phi.transpose() * Phi;
  A.diagonal().array() += ridge * A.trace() / K;
  return A.ldlt().solve(Phi.transpose());
}

ProMP promp_from_weights(const Eigen::MatrixXd& W, int dim, int num_basis, double prior_var) {
  if (W.rows() != dim * num_basis || W.cols() < 1)
    throw Error("promp: weight matrix has the wrong shape", "d K rows and at least one column");
  ProMP p;
  p.dim = dim;
  p.num_basis = num_basis;
  const int N = static_cast<int>(W.cols());
  p.mu = W.rowwise().mean();
  if (N > 1) {
    const Eigen::MatrixXd C = W.colwise() - p.mu;
    p.sigma = C * C.transpose() / (N - 1);
  } else {
    p.sigma = Eigen::MatrixXd::Zero(W.rows(), W.rows());
  }
  p.sigma.diagonal().array() += prior_var;
  return p;
}

double shrinkage_intensity(const Eigen::MatrixXd& W) {
  const Eigen::Index p = W.rows(), N = W.cols();
  if (N < 3 || p < 2) return 0;
  // Standardised deviations: x_ki = (w_ki - mean_i) / sd_i; rows that do not vary take no part.
  Eigen::MatrixXd X = W.colwise() - W.rowwise().mean();
  const Eigen::VectorXd var = X.rowwise().squaredNorm() / static_cast<double>(N - 1);
  const double tiny = 1e-24 * std::max(var.maxCoeff(), 1e-300);
  std::vector<Eigen::Index> rows;
  for (Eigen::Index i = 0; i < p; ++i)
    if (var[i] > tiny) {
      X.row(i) /= std::sqrt(var[i]);
      rows.push_back(i);
    }
  // r_ij = N / (N - 1) * mean_k(x_ki x_kj); Var(r_ij) = N / (N - 1)^3 * sum_k (x_ki x_kj - mean_k(x_ki x_kj))^2.
  const double n = static_cast<double>(N);
  double num = 0, den = 0;
  Eigen::ArrayXd prod(N);
  for (size_t a = 0; a < rows.size(); ++a)
    for (size_t b = a + 1; b < rows.size(); ++b) {
      prod = X.row(rows[a]).array() * X.row(rows[b]).array();
      const double m = prod.mean();
      const double r = n / (n - 1) * m;
      num += n / ((n - 1) * (n - 1) * (n - 1)) * (prod - m).square().sum();
      den += r * r;
    }
  if (!(den > 0)) return 0;
  return std::clamp(num / den, 0.0, 1.0);
}

Eigen::MatrixXd conditioning_covariance(const ProMP& p) {
  if (p.shrinkage == 0) return p.sigma;
  Eigen::MatrixXd s = (1 - p.shrinkage) * p.sigma;
  s.diagonal() = p.sigma.diagonal();
  return s;
}

Eigen::MatrixXd promp_mean(const ProMP& p, const Eigen::MatrixXd& Phi) {
  // y_t,d = phi_t^T w_d: with the weights as a K x d matrix, the mean is Phi * Wm.
  const Eigen::Map<const Eigen::MatrixXd> Wm(p.mu.data(), p.num_basis, p.dim);
  return Phi * Wm;
}

Eigen::MatrixXd promp_variance(const ProMP& p, const Eigen::MatrixXd& Phi) {
  const int K = p.num_basis, T = static_cast<int>(Phi.rows());
  Eigen::MatrixXd var(T, p.dim), PS(T, K);  // one buffer for Phi S: no allocation per dimension
  for (int d = 0; d < p.dim; ++d) {
    PS.noalias() = Phi * p.sigma.block(d * K, d * K, K, K);
    var.col(d) = PS.cwiseProduct(Phi).rowwise().sum();
  }
  return var;
}

Eigen::VectorXd promp_mean_variance(const ProMP& p, const Eigen::MatrixXd& Phi) {
  return promp_variance(p, Phi).rowwise().mean();
}

ProMP promp_condition(const ProMP& p, const Eigen::VectorXd& phi, const Eigen::VectorXd& y, const Eigen::MatrixXd& sigma_y) {
  const int K = p.num_basis, d = p.dim;
  if (phi.size() != K || y.size() != d || sigma_y.rows() != d || sigma_y.cols() != d)
    throw Error("promp_condition: wrong sizes", "phi (K), y (d), sigma_y (d x d)");
  // Psi (dK x d): block diagonal with phi in each block, so Psi^T w = (phi^T w_1, ..., phi^T w_d).
  Eigen::MatrixXd Psi = Eigen::MatrixXd::Zero(d * K, d);
  for (int k = 0; k < d; ++k) Psi.block(k * K, k, K, 1) = phi;
  const Eigen::MatrixXd sigma = conditioning_covariance(p);
  const Eigen::MatrixXd SPsi = sigma * Psi;                          // dK x d
  const Eigen::MatrixXd S = sigma_y + Psi.transpose() * SPsi;        // d x d
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  ProMP out = p;
  out.mu = p.mu + SPsi * ldlt.solve(y - Psi.transpose() * p.mu);
  out.sigma = sigma - SPsi * ldlt.solve(SPsi.transpose());
  out.shrinkage = 0;
  return out;
}

}  // namespace lfd
