#pragma once
// Dynamic time warping, thesis Algorithm 3.1: Euclidean distance between samples, cumulative cost with
// steps (i-1,j), (i,j-1), (i-1,j-1), back-tracking of the minimal path from the goal to the start.
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace lfd {

/// What align_demonstrations (learn.hpp) compares, per task-space dimension normalised over all
/// demonstrations (dtw() itself compares whatever rows it is given):
///   values:      the task-space values (the thesis, §5.4.3);
///   derivatives: their rate of change (derivative DTW, Keogh & Pazzani 2001), over +-1 % of the
///                demonstration: the same motion towards another target differs from the reference
///                by an offset in every absolute and relative position, which the values' distance
///                weighs against the timing; the rates do not (the pencil's descent, its rest on the
///                paper and its lift are matched as events).
enum class DtwFeatures { values, derivatives };
[[nodiscard]] const char* dtw_features_name(DtwFeatures f);
/// "values" or "derivatives"; throws lfd::Error naming the accepted ones.
[[nodiscard]] DtwFeatures dtw_features_from_name(const std::string& s);

struct DtwOptions {
  /// Sakoe-Chiba band: |i/Ta - j/Tb| <= band (fraction of the length); 0 disables the band.
  double band = 0.0;
  /// When > 0 and a signal is longer, both signals are linearly resampled to this many points before the
  /// dynamic programme and the warp is interpolated back (a coarse-to-fine speed-up); 0 = full resolution.
  int max_points = 0;
  DtwFeatures features = DtwFeatures::values;  // align_demonstrations' comparison (above)
};

struct DtwResult {
  std::vector<std::pair<int, int>> path;  // (i in a, j in b), from (0,0) to (Ta-1, Tb-1), monotone
  double cost = 0;                        // sum of distances along the path
};

/// Align b onto a. a: D x Ta, b: D x Tb (columns are samples, rows already normalised by the caller).
[[nodiscard]] DtwResult dtw(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const DtwOptions& opt = {});

/// Warp function of an alignment: for each index i of a, the mean index of b matched to it (fractional).
[[nodiscard]] Eigen::VectorXd warp_function(const DtwResult& r, int Ta);

/// For each i of a (length Ta), the fractional index into b (length Tb) that it is matched to; runs DTW
/// at the resolution of opt.max_points and interpolates.
[[nodiscard]] Eigen::VectorXd dtw_warp(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const DtwOptions& opt);

/// Sample the rows of y (T x D) at fractional row indices idx by linear interpolation.
[[nodiscard]] Eigen::MatrixXd sample_rows(const Eigen::MatrixXd& y, const Eigen::VectorXd& idx);

/// Linear resampling of the columns of x (D x T) to n columns, equally spaced in index.
[[nodiscard]] Eigen::MatrixXd resample_cols(const Eigen::MatrixXd& x, int n);

}  // namespace lfd
