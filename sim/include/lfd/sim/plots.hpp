#pragma once
// PNG figures of the drawing experiment, drawn with OpenCV: the drawn lines on the paper per test cell
// (thesis Fig. 6.4, 6.5), the precision of the position-related task spaces over time (Fig. 6.6) and
// the mean d_min against N with its standard deviation (Fig. 6.3).
#include <string>
#include <vector>

#include "lfd/sim/experiment.hpp"

namespace lfd::sim {

/// Writes the figures into dir (created if missing); returns the files written.
std::vector<std::string> write_plots(const ExperimentResult& r, const ExperimentOptions& opt, const std::string& dir);

}  // namespace lfd::sim
