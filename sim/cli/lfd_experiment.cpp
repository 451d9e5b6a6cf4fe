// lfd-experiment: the drawing experiment of thesis §6 in simulation (DESIGN §5).
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>

#include "lfd/cli.hpp"
#include "lfd/error.hpp"
#include "lfd/realtime.hpp"
#include "lfd/sim/experiment.hpp"
#include "lfd/sim/plots.hpp"

using namespace lfd;
using namespace lfd::sim;

int main(int argc, char** argv) {
  keep_heap_resident();
  ExperimentOptions opt;
  std::string json_path, plots, urdf = LFD_DEFAULT_URDF;
  bool have_condition = false;
  Options cli("lfd-experiment", "--condition C [options]: the drawing experiment of thesis §6 in simulation");
  cli.custom("--condition", "auto|spoken|correction|auto+|correction+|spoken+[,...]", [&](const std::string& v) {
       opt.conditions = parse_conditions(v);
       have_condition = true;
     }, "the conditions to run (comma-separated)")
      .integer("--demos", &opt.max_demos, 1, 10, "N = 1..this many demonstrations (correction: only this N)")
      .custom("--test-cells", "\"1,1;1,4;...\"", [&](const std::string& v) { opt.test_cells = parse_cells(v); },
              "the blue block's test cells (default: the thesis's six)")
      .integer("--trials", &opt.trials, 1, 1000, "reproductions per cell and N (default 3)")
      .integer("--seed", &opt.seed, 0u, 4294967295u, "seed of the teacher, the camera and the start postures (default 1)")
      .integer("--threads", &opt.threads, 0, 1024, "worker threads (0: all cores)")
      .text("--json", &json_path, "FILE", "the tables and every figure as JSON")
      .text("--plots", &plots, "DIR", "PNG figures (d_min against N, drawings per cell)")
      .flag("--truth-poses", &opt.truth_poses, "blocks from the world, not from the camera")
      .text("--urdf", &urdf, "FILE", "the robot (default: the project's PR2)")
      .text("--teacher", &opt.teacher, "human|precise", "the simulated teacher (default human: a person's spread)")
      .number("--teacher-variability", &opt.teacher_variability, 0, 100, "the human teacher's spreads scaled (default 1)")
      .custom("--sigma-max", "calibrated|config", [&](const std::string& v) {
         if (v != "calibrated" && v != "config") throw Error("unknown --sigma-max '" + v + "'", "calibrated (§6.1, the default) or config");
         opt.calibrate = v == "calibrated";
       }, "sigma_max from the teacher's random motions (§6.1) or from the config")
      .integer("--calibration-motions", &opt.calibration_motions, 2, 100, "random motions of the calibration (default 6)")
      .custom("--selection", "inverse_variance|leave_one_out|thesis", [&](const std::string& v) { opt.selection_plus = selection_from_name(v); },
              "the auto+ condition's rule");
  try {
    if (const auto code = cli.run(argc, argv)) return *code;
    if (!have_condition) throw Error("--condition is required", "auto, spoken or correction");
    (void)teacher_options(opt);  // a bad teacher is an error before anything runs
    std::mutex mu;
    opt.progress = [&](int done, int total) {
      std::lock_guard<std::mutex> lock(mu);
      const int width = 40, filled = total ? width * done / total : width;
      std::fprintf(stderr, "\r[%s%s] %d/%d reproductions", std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), done, total);
      if (done == total) std::fprintf(stderr, "\n");
    };
    const RobotModel model = RobotModel::from_urdf_file(urdf);
    const ExperimentResult r = run_experiment(model, opt);
    std::fputs(format_tables(r, opt).c_str(), stdout);
    if (!json_path.empty()) {
      std::ofstream out(json_path);
      if (!out) throw Error("cannot write '" + json_path + "'");
      out << experiment_json(r, opt).dump(2) << "\n";
    }
    if (!plots.empty())
      for (const auto& f : write_plots(r, opt, plots)) std::fprintf(stderr, "lfd-experiment: wrote %s\n", f.c_str());
    return 0;
  } catch (const std::exception& e) {
    const auto* le = dynamic_cast<const Error*>(&e);
    std::fprintf(stderr, "lfd-experiment: %s%s%s\n", e.what(), le && !le->accepted().empty() ? "; expected: " : "",
                 le ? le->accepted().c_str() : "");
    std::fputs(cli.usage().c_str(), stderr);
    return 2;
  }
}
