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
};

/// Mean and covariance of per-demonstration weights W (columns = demonstrations, d K rows).
/// Sigma is the sample covariance (1 / (N - 1); zero for N = 1) plus prior_var * I.
[[nodiscard]] ProMP promp_from_weights(const Eigen::MatrixXd& W, int dim, int num_basis, double prior_var);

/// Mean trajectory (T x d) on basis rows Phi (T x K).
[[nodiscard]] Eigen::MatrixXd promp_mean(const ProMP& p, const Eigen::MatrixXd& Phi);
/// Per-time covariance trace / d (T): the mean variance over the output dimensions.
[[nodiscard]] Eigen::VectorXd promp_mean_variance(const ProMP& p, const Eigen::MatrixXd& Phi);
/// Per-time per-dimension variance (T x d).
[[nodiscard]] Eigen::MatrixXd promp_variance(const ProMP& p, const Eigen::MatrixXd& Phi);

/// Condition on observing y (d) at the basis row phi (K) with observation covariance sigma_y (d x d):
/// eq. 3.9 and 3.10.
[[nodiscard]] ProMP promp_condition(const ProMP& p, const Eigen::VectorXd& phi, const Eigen::VectorXd& y,
                                    const Eigen::MatrixXd& sigma_y);

}  // namespace lfd
