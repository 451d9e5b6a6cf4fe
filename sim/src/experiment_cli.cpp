#include "lfd/sim/experiment_cli.hpp"

#include "lfd/error.hpp"

namespace lfd::sim {

Options experiment_options(ExperimentCli& c) {
  ExperimentOptions& opt = c.opt;
  Options cli("lfd-experiment", "--condition C [options]: the drawing experiment of thesis §6 in simulation");
  cli.custom("--condition", "auto|spoken|correction|auto+|correction+|spoken+[,...]", [&c](const std::string& v) {
       c.opt.conditions = parse_conditions(v);
       c.have_condition = true;
     }, "the conditions to run (comma-separated)")
      .integer("--demos", &opt.max_demos, 1, 10, "N = 1..this many demonstrations (correction: only this N)")
      .custom("--test-cells", "\"1,1;1,4;...\"", [&opt](const std::string& v) { opt.test_cells = parse_cells(v); },
              "the blue block's test cells (default: the thesis's six)")
      .integer("--trials", &opt.trials, 1, 1000, "reproductions per cell and N (default 3)")
      .integer("--seed", &opt.seed, 0u, 4294967295u, "seed of the teacher, the camera and the start postures (default 1)")
      .integer("--threads", &opt.threads, 0, 1024, "worker threads (0: all cores)")
      .text("--json", &c.json_path, "FILE", "the tables and every figure as JSON")
      .text("--plots", &c.plots, "DIR", "PNG figures (d_min against N, drawings per cell)")
      .flag("--truth-poses", &opt.truth_poses, "blocks from the world, not from the camera")
      .text("--urdf", &c.urdf, "FILE", "the robot (default: the project's PR2)")
      .text("--config", &opt.config_path, "FILE", "the learning and control config (default: the project's lfd.json)")
      .text("--teacher", &opt.teacher, "human|precise", "the simulated teacher (default human: a person's spread)")
      .number("--teacher-variability", &opt.teacher_variability, 0, 100, "the human teacher's spreads scaled (default 1)")
      .custom("--sigma-max", "calibrated|config", [&opt](const std::string& v) {
         if (v != "calibrated" && v != "config") throw Error("unknown --sigma-max '" + v + "'", "calibrated (§6.1, the default) or config");
         opt.calibrate = v == "calibrated";
       }, "sigma_max from the teacher's random motions (§6.1) or from the config")
      .integer("--calibration-motions", &opt.calibration_motions, 2, 100, "random motions of the calibration (default 6)")
      .custom("--selection", "inverse_variance|leave_one_out|thesis", [&opt](const std::string& v) { opt.selection_plus = selection_from_name(v); },
              "the auto+ condition's rule")
      .custom("--covariance-plus", "shrinkage|sample", [&opt](const std::string& v) { opt.covariance_plus = covariance_from_name(v); },
              "what the + conditions' reproductions condition on (default shrinkage)")
      .custom("--dtw-features-plus", "derivatives|values", [&opt](const std::string& v) { opt.dtw_features_plus = dtw_features_from_name(v); },
              "what auto+'s and spoken+'s alignment compares (default derivatives)");
  return cli;
}

void check_experiment_options(const ExperimentCli& c) {
  if (!c.have_condition) throw Error("--condition is required", "auto, spoken or correction");
  (void)teacher_options(c.opt);  // a bad teacher is an error before anything runs
}

}  // namespace lfd::sim
