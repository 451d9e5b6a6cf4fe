#pragma once
// The options of one run of the drawing experiment as a command line, declared once: lfd-experiment
// parses its argv with them, and lfd-study turns each run of a study ("seed": 2, "teacher-variability":
// 0.5, ...) into the same options, so a study key is exactly an lfd-experiment option.
#include <string>

#include "lfd/cli.hpp"
#include "lfd/sim/experiment.hpp"

namespace lfd::sim {

struct ExperimentCli {
  ExperimentOptions opt;
  std::string json_path, plots;       // --json FILE, --plots DIR
  std::string urdf = LFD_DEFAULT_URDF;  // --urdf FILE
  bool have_condition = false;        // --condition was given
};

/// The options of lfd-experiment, writing into `into` (which must outlive the result).
[[nodiscard]] Options experiment_options(ExperimentCli& into);
/// After parsing: what must hold before anything runs (a condition given, a known teacher); lfd::Error.
void check_experiment_options(const ExperimentCli& c);

}  // namespace lfd::sim
