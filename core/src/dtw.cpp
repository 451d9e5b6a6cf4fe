#include "lfd/dtw.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lfd/error.hpp"
#include "lfd/names.hpp"

namespace lfd {

const char* dtw_features_name(DtwFeatures f) { return f == DtwFeatures::derivatives ? "derivatives" : "values"; }
DtwFeatures dtw_features_from_name(const std::string& s) {
  return by_name(s, {DtwFeatures::values, DtwFeatures::derivatives}, dtw_features_name, "dtw features", "values or derivatives");
}

DtwResult dtw(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const DtwOptions& opt) {
  if (a.rows() != b.rows()) throw Error("dtw: signals have different dimensions", "two D x T matrices with equal D");
  const int Ta = static_cast<int>(a.cols()), Tb = static_cast<int>(b.cols());
  if (Ta == 0 || Tb == 0) throw Error("dtw: empty signal", "signals with at least one sample");
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Cumulative cost; column i holds all j (cache friendly). Cells outside the band stay infinite. The
  // buffer is kept per thread: learning runs DTW once per demonstration on every "imitate".
  thread_local Eigen::MatrixXd cost;
  cost.resize(Tb, Ta);
  cost.setConstant(inf);
  const double ra = Ta > 1 ? 1.0 / (Ta - 1) : 0.0, rb = Tb > 1 ? 1.0 / (Tb - 1) : 0.0;
  const bool banded = opt.band > 0;
  // The band must at least contain the diagonal steps between the corners.
  const double band = std::max(opt.band, 1.0 / std::min(Ta, Tb) + 1e-12);
  for (int i = 0; i < Ta; ++i) {
    int j0 = 0, j1 = Tb - 1;
    if (banded) {
      const double c = i * ra;
      j0 = std::max(0, static_cast<int>(std::floor((c - band) / (rb > 0 ? rb : 1))));
      j1 = std::min(Tb - 1, static_cast<int>(std::ceil((c + band) / (rb > 0 ? rb : 1))));
    }
    const auto ai = a.col(i);
    for (int j = j0; j <= j1; ++j) {
      const double d = (ai - b.col(j)).norm();
      double prev;
      if (i == 0 && j == 0) prev = 0;
      else if (i == 0) prev = cost(j - 1, 0);
      else if (j == 0) prev = cost(0, i - 1);
      else prev = std::min({cost(j - 1, i), cost(j, i - 1), cost(j - 1, i - 1)});
      cost(j, i) = d + prev;
    }
  }
  DtwResult r;
  r.cost = cost(Tb - 1, Ta - 1);
  if (!std::isfinite(r.cost)) throw Error("dtw: no path inside the band", "a wider band");
  int i = Ta - 1, j = Tb - 1;
  r.path.emplace_back(i, j);
  while (i > 0 || j > 0) {
    if (i == 0) --j;
    else if (j == 0) --i;
    else {
      const double diag = cost(j - 1, i - 1), left = cost(j, i - 1), down = cost(j - 1, i);
      if (diag <= left && diag <= down) { --i; --j; }
      else if (left < down) --i;
      else --j;
    }
    r.path.emplace_back(i, j);
  }
  std::reverse(r.path.begin(), r.path.end());
  return r;
}

Eigen::VectorXd warp_function(const DtwResult& r, int Ta) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(Ta), cnt = Eigen::VectorXd::Zero(Ta);
  for (auto [i, j] : r.path) {
    sum[i] += j;
    cnt[i] += 1;
  }
  return sum.cwiseQuotient(cnt);
}

Eigen::MatrixXd resample_cols(const Eigen::MatrixXd& x, int n) {
  const int T = static_cast<int>(x.cols());
  Eigen::MatrixXd out(x.rows(), n);
  for (int k = 0; k < n; ++k) {
    const double s = n > 1 ? static_cast<double>(k) * (T - 1) / (n - 1) : 0.0;
    const int i0 = std::min(static_cast<int>(s), T - 1), i1 = std::min(i0 + 1, T - 1);
    const double f = s - i0;
    out.col(k) = (1 - f) * x.col(i0) + f * x.col(i1);
  }
  return out;
}

Eigen::VectorXd dtw_warp(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const DtwOptions& opt) {
  const int Ta = static_cast<int>(a.cols()), Tb = static_cast<int>(b.cols());
  const bool coarse = opt.max_points > 1 && (Ta > opt.max_points || Tb > opt.max_points);
  if (!coarse) return warp_function(dtw(a, b, opt), Ta);
  const int na = std::min(Ta, opt.max_points), nb = std::min(Tb, opt.max_points);
  const Eigen::VectorXd wc = warp_function(dtw(resample_cols(a, na), resample_cols(b, nb), opt), na);
  Eigen::VectorXd w(Ta);
  for (int i = 0; i < Ta; ++i) {
    const double s = Ta > 1 ? static_cast<double>(i) * (na - 1) / (Ta - 1) : 0.0;
    const int i0 = std::min(static_cast<int>(s), na - 1), i1 = std::min(i0 + 1, na - 1);
    const double f = s - i0;
    const double jc = (1 - f) * wc[i0] + f * wc[i1];
    w[i] = nb > 1 ? jc * (Tb - 1) / (nb - 1) : 0.0;
  }
  return w;
}

Eigen::MatrixXd sample_rows(const Eigen::MatrixXd& y, const Eigen::VectorXd& idx) {
  const int T = static_cast<int>(y.rows());
  Eigen::MatrixXd out(idx.size(), y.cols());
  for (int k = 0; k < idx.size(); ++k) {
    const double s = std::clamp(idx[k], 0.0, static_cast<double>(T - 1));
    const int i0 = std::min(static_cast<int>(s), T - 1), i1 = std::min(i0 + 1, T - 1);
    const double f = s - i0;
    out.row(k) = (1 - f) * y.row(i0) + f * y.row(i1);
  }
  return out;
}

}  // namespace lfd
