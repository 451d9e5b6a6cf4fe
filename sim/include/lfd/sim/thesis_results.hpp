#pragma once
// The drawing experiment's results as the thesis reports them (values in cm), typed in once here and
// nowhere else. Source: the thesis of ../shared/seeds (the project's specification), §6.2 Tables 6.1,
// 6.2 (means over cells) and 6.3 (corrections), and Appendix A, Tables A.1 (automatic) and A.2
// (spoken): per test cell the mean over 3 trials for N = 1..10 demonstrations, then the mean and the
// standard deviation over the six cells. The per-N means of Tables 6.1 / 6.2 are the Appendix's rows
// "average". Table 6.3 gives per cell one value for 1 and 2 corrections at N = 10; its means (d_min
// 2.39 and 2.24 cm, l 2.73 and 1.61 cm) are in the text of §6.2.
#include <array>

namespace lfd::sim::thesis {

/// The thesis's test cells in the order of every table: (1,1), (1,4), (2,2), (2,5), (3,1), (3,4).
inline constexpr std::array<std::array<int, 2>, 6> kCells{{{1, 1}, {1, 4}, {2, 2}, {2, 5}, {3, 1}, {3, 4}}};

/// One metric of one condition: per cell (rows in kCells order) and N = 1..10 (columns), the average
/// and sigma over cells per N.
struct Table {
  std::array<std::array<double, 10>, 6> cells;
  std::array<double, 10> mean, sigma;
};

// Table A.1, automatic task-space selection.
inline constexpr Table kAutoDmin{
    {{{15.05, 13.90, 12.40, 8.85, 8.70, 9.00, 10.50, 8.30, 9.00, 9.10},
      {4.60, 5.30, 3.85, 2.75, 2.50, 2.30, 3.60, 2.15, 3.00, 3.20},
      {12.20, 10.20, 8.40, 5.70, 5.05, 5.70, 6.60, 4.90, 5.65, 5.00},
      {5.10, 1.40, 0.15, 2.15, 2.10, 2.25, 1.10, 2.65, 1.90, 2.65},
      {16.70, 13.90, 11.95, 8.50, 8.05, 8.90, 9.50, 7.70, 8.35, 8.15},
      {9.00, 4.90, 3.65, 1.40, 2.25, 2.70, 1.85, 1.85, 1.85, 1.55}}},
    {10.44, 8.27, 6.73, 4.89, 4.78, 5.14, 5.53, 4.59, 4.96, 4.94},
    {5.06, 5.19, 4.97, 3.28, 3.00, 3.22, 3.96, 2.86, 3.20, 3.08}};
inline constexpr Table kAutoDmax{
    {{{16.10, 14.50, 12.90, 9.55, 9.35, 10.10, 10.95, 8.85, 9.45, 10.05},
      {6.00, 6.00, 4.10, 4.50, 3.50, 3.20, 4.50, 3.10, 3.40, 3.70},
      {13.30, 11.25, 9.70, 6.25, 5.80, 6.30, 7.00, 5.40, 6.20, 5.40},
      {5.95, 2.50, 0.80, 2.65, 3.05, 2.85, 2.15, 3.10, 2.65, 3.25},
      {18.00, 14.40, 13.30, 9.15, 9.05, 9.60, 10.15, 8.35, 8.80, 8.65},
      {10.20, 5.70, 4.20, 1.90, 3.25, 3.40, 2.40, 2.70, 3.05, 2.20}}},
    {11.59, 9.06, 7.50, 5.67, 5.67, 5.91, 6.19, 5.25, 5.59, 5.54},
    {5.09, 5.03, 5.20, 3.23, 2.91, 3.30, 3.81, 2.77, 3.02, 3.16}};
inline constexpr Table kAutoLength{
    {{{1.10, 0.80, 0.65, 0.90, 0.70, 1.30, 0.70, 0.60, 0.40, 1.15},
      {1.70, 0.70, 0.85, 1.90, 1.10, 1.05, 1.25, 0.95, 0.50, 1.10},
      {1.20, 1.10, 1.30, 0.55, 0.80, 0.70, 0.55, 0.75, 0.55, 0.45},
      {1.45, 1.50, 0.75, 0.65, 1.50, 0.75, 1.05, 0.50, 0.80, 1.00},
      {1.30, 0.70, 1.35, 0.70, 1.15, 0.70, 0.75, 1.05, 0.50, 1.15},
      {1.40, 0.90, 1.20, 0.50, 1.20, 0.70, 0.75, 0.85, 1.35, 1.00}}},
    {1.36, 0.95, 1.02, 0.87, 1.08, 0.87, 0.84, 0.78, 0.68, 0.98},
    {0.21, 0.31, 0.30, 0.53, 0.29, 0.25, 0.26, 0.21, 0.35, 0.27}};

// Table A.2, spoken task-space selection.
inline constexpr Table kSpokenDmin{
    {{{0.20, 0.00, 0.30, 0.15, 0.40, 0.80, 1.20, 0.95, 0.85, 0.30},
      {0.75, 0.95, 1.10, 1.15, 0.50, 0.70, 0.40, 0.70, 0.60, 0.50},
      {0.55, 0.70, 0.25, 0.00, 0.40, 0.50, 0.60, 0.80, 0.70, 0.10},
      {1.25, 2.00, 2.15, 1.60, 1.60, 1.90, 0.80, 1.30, 1.55, 1.60},
      {0.05, 0.10, 0.15, 0.35, 0.80, 0.80, 1.50, 0.70, 0.95, 0.30},
      {1.45, 1.65, 1.95, 1.10, 1.15, 1.30, 0.30, 0.60, 0.55, 0.55}}},
    {0.71, 0.90, 0.98, 0.73, 0.81, 1.00, 0.80, 0.84, 0.87, 0.56},
    {0.56, 0.81, 0.90, 0.65, 0.48, 0.51, 0.47, 0.25, 0.37, 0.54}};
inline constexpr Table kSpokenDmax{
    {{{0.75, 0.80, 0.80, 0.70, 1.10, 1.30, 1.75, 1.70, 1.60, 1.15},
      {1.75, 1.80, 1.70, 2.10, 1.85, 1.15, 1.10, 1.40, 1.20, 1.10},
      {1.25, 1.25, 1.15, 0.45, 1.30, 0.90, 1.30, 1.50, 1.50, 0.45},
      {1.95, 2.85, 2.95, 3.10, 2.55, 2.80, 1.90, 2.45, 2.20, 2.50},
      {0.65, 0.85, 1.10, 1.50, 2.00, 1.30, 2.40, 1.65, 1.60, 1.00},
      {1.90, 2.10, 2.50, 1.55, 1.60, 2.70, 1.30, 1.15, 1.35, 1.20}}},
    {1.38, 1.61, 1.70, 1.57, 1.73, 1.69, 1.63, 1.64, 1.58, 1.23},
    {0.58, 0.80, 0.86, 0.96, 0.52, 0.83, 0.49, 0.44, 0.34, 0.68}};
inline constexpr Table kSpokenLength{
    {{{1.10, 1.15, 0.60, 1.10, 1.60, 0.50, 0.65, 0.80, 0.80, 0.85},
      {1.10, 0.95, 0.80, 1.00, 2.60, 1.00, 0.70, 0.70, 0.85, 0.70},
      {0.95, 0.90, 1.05, 0.75, 0.90, 0.90, 0.80, 0.75, 1.15, 0.80},
      {0.70, 0.85, 1.00, 1.75, 1.00, 0.90, 1.30, 1.20, 0.65, 1.10},
      {0.80, 1.60, 1.10, 1.15, 1.25, 0.55, 1.00, 1.00, 1.10, 0.70},
      {0.80, 1.10, 0.70, 0.80, 0.70, 1.55, 1.30, 0.60, 0.85, 0.65}}},
    {0.91, 1.09, 0.88, 1.09, 1.34, 0.90, 0.96, 0.84, 0.90, 0.80},
    {0.17, 0.27, 0.20, 0.36, 0.69, 0.38, 0.29, 0.22, 0.19, 0.16}};

/// Table 6.3 (N = 10, automatic selection corrected): per correction count (1, 2) and cell (kCells order).
struct CorrectionTable {
  std::array<std::array<double, 6>, 2> cells;
  std::array<double, 2> mean;  // the means the text of §6.2 gives (d_min, l) or of the six values (d_max)
};
inline constexpr CorrectionTable kCorrectionDmin{{{{4.30, 0.15, 3.80, 0.90, 4.30, 0.90}, {3.70, 0.40, 3.20, 1.20, 3.55, 1.40}}},
                                                 {2.39, 2.24}};
inline constexpr CorrectionTable kCorrectionDmax{{{{9.60, 1.20, 6.30, 1.25, 7.80, 1.10}, {6.70, 1.00, 3.90, 1.90, 5.55, 2.10}}},
                                                 {4.54, 3.53}};
inline constexpr CorrectionTable kCorrectionLength{{{{6.75, 1.95, 3.45, 0.35, 3.50, 0.35}, {3.70, 0.90, 0.70, 1.40, 2.00, 0.95}}},
                                                   {2.73, 1.61}};

/// Fig. 6.6 (a): the automatic selection's largest precision at N = 10 (p_max = 100) of the relevant
/// and of the irrelevant block's relative position.
inline constexpr double kAutoPrecisionRelevant = 96.8715, kAutoPrecisionIrrelevant = 88.2248;

}  // namespace lfd::sim::thesis
