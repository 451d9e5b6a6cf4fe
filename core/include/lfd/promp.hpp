#pragma once
// Probabilistic movement primitives (thesis §3.3, §5.4): normalised Gaussian basis over the phase
// z in [0, 1] (eq. 3.4 / 5.1), ridge regression per demonstration (eq. 5.2), weight mean and
// covariance, conditioning on an observation (eq. 3.9, 3.10, 5.3) and the mean, velocity and variance
// trajectories (eq. 5.4). Weights are stacked per output dimension: w = (w_1^T, ..., w_d^T)^T, K each.
#include <vector>

#include <Eigen/Core>

namespace lfd {

struct BasisOptions {
  int num_basis = 20;
  /// h of eq. 3.4 (a variance in phase units); <= 0 picks (1 / (num_basis - 1))^2, one spacing std.
  double width = 0;
  /// Ridge term added to X^T X in eq. 5.2 (relative to the trace / K).
  double ridge = 1e-6;
};

/// Centres c_i, equally spaced on [0, 1].
[[nodiscard]] Eigen::VectorXd basis_centres(const BasisOptions& opt);
[[nodiscard]] double basis_width(const BasisOptions& opt);
/// Normalised basis Phi (T x K) at phases z (T), each row summing to one.
[[nodiscard]] Eigen::MatrixXd basis_matrix(const BasisOptions& opt, const Eigen::VectorXd& z);
/// d Phi / dz (T x K) and d^2 Phi / dz^2 (T x K) of the normalised basis.
void basis_derivatives(const BasisOptions& opt, const Eigen::VectorXd& z, Eigen::MatrixXd& d1, Eigen::MatrixXd& d2);

/// Ridge-regression projection P (K x T) with w = P y for samples y (T) on the basis Phi (eq. 5.2).
[[nodiscard]] Eigen::MatrixXd regression_projection(const Eigen::MatrixXd& Phi, double ridge);

struct ProMP {
  int dim = 0;              // output dimension d
  int num_basis = 0;        // K
  Eigen::VectorXd mu;       // (d K)
  Eigen::MatrixXd sigma;    // (d K x d K)
  /// Covariance::shrinkage (learn.hpp): lambda of shrinkage_intensity() on the weights this ProMP was
  /// learned from; the reproduction conditions on conditioning_covariance(), sigma with its off-diagonal
  /// entries scaled by (1 - lambda). 0: sigma itself (the thesis). sigma stays the sample covariance
  /// (the precision's variances come from it).
  double shrinkage = 0;
};

/// Mean and covariance of per-demonstration weights W (columns = demonstrations, d K rows).
/// Sigma is the sample covariance (1 / (N - 1); zero for N = 1) plus prior_var * I.
[[nodiscard]] ProMP promp_from_weights(const Eigen::MatrixXd& W, int dim, int num_basis, double prior_var);

/// Schafer & Strimmer's (2005) shrinkage intensity towards the diagonal ("target D": the variances kept,
/// the correlations shrunk to 0) of the sample covariance of W's rows (columns = demonstrations):
/// lambda = sum over i != j of Var(r_ij) / sum over i != j of r_ij^2, the estimated variance of each
/// sample correlation against its size, clamped to [0, 1]. With few demonstrations against many weights
/// the correlations are mostly noise and lambda is large; it needs no parameter. 0 for fewer than 3
/// columns (a correlation of two samples is +-1 and its variance cannot be estimated) and for rows that
/// do not vary.
[[nodiscard]] double shrinkage_intensity(const Eigen::MatrixXd& W);
/// The covariance a reproduction conditions on: p.sigma with the off-diagonal entries scaled by
/// (1 - p.shrinkage).
[[nodiscard]] Eigen::MatrixXd conditioning_covariance(const ProMP& p);

/// Mean trajectory (T x d) on basis rows Phi (T x K).
[[nodiscard]] Eigen::MatrixXd promp_mean(const ProMP& p, const Eigen::MatrixXd& Phi);
/// Per-time covariance trace / d (T): the mean variance over the output dimensions.
[[nodiscard]] Eigen::VectorXd promp_mean_variance(const ProMP& p, const Eigen::MatrixXd& Phi);
/// Per-time per-dimension variance (T x d).
[[nodiscard]] Eigen::MatrixXd promp_variance(const ProMP& p, const Eigen::MatrixXd& Phi);

/// Condition on observing y (d) at the basis row phi (K) with observation covariance sigma_y (d x d):
/// eq. 3.9 and 3.10, with conditioning_covariance(p) as the prior's covariance (p.sigma for
/// shrinkage 0). The result's shrinkage is 0.
[[nodiscard]] ProMP promp_condition(const ProMP& p, const Eigen::VectorXd& phi, const Eigen::VectorXd& y,
                                    const Eigen::MatrixXd& sigma_y);

}  // namespace lfd
