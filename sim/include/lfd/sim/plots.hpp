#pragma once
// PNG figures of the drawing experiment, drawn with OpenCV: the drawn lines on the paper per test cell
// (thesis Fig. 6.4, 6.5), the precision of the position-related task spaces over time (Fig. 6.6) and
// the mean d_min against N with its standard deviation (Fig. 6.3).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/sim/experiment.hpp"

namespace lfd::sim {

/// Writes the figures into dir (created if missing); returns the files written.
std::vector<std::string> write_plots(const ExperimentResult& r, const ExperimentOptions& opt, const std::string& dir);

/// The figure of a merged study (study.hpp): the metric's mean +- sigma over the replicates against the
/// study's x axis at the largest N (else against N), one line per condition and combination of the other
/// axes, the thesis's value dashed where known. Written to dir/<metric>.png; returns the names relative
/// to dir's parent ("plots/d_min.png"), so the merged result names them the same wherever it is.
std::vector<std::string> write_study_plot(const nlohmann::json& merged, const std::string& dir);

}  // namespace lfd::sim
