// lfd-experiment: the drawing experiment of thesis §6 in simulation (DESIGN §5).
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>

#include "lfd/error.hpp"
#include "lfd/realtime.hpp"
#include "lfd/sim/experiment.hpp"
#include "lfd/sim/plots.hpp"

using namespace lfd;
using namespace lfd::sim;

namespace {
void usage() {
  std::fprintf(stderr,
               "usage: lfd-experiment --condition auto|spoken|correction|auto+[,...] [--demos 1-10] [--test-cells \"1,1;1,4;...\"]\n"
               "                      [--trials 3] [--seed S] [--threads T] [--json FILE] [--plots DIR] [--truth-poses] [--urdf FILE]\n"
               "                      [--teacher human|precise] [--teacher-variability X] [--sigma-max calibrated|config]\n"
               "                      [--calibration-motions 6] [--selection inverse_variance|thesis (the auto+ condition's rule)]\n");
}
}  // namespace

int main(int argc, char** argv) {
  keep_heap_resident();
  ExperimentOptions opt;
  std::string json_path, plots, urdf = LFD_DEFAULT_URDF;
  bool have_condition = false;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw Error("option " + a + " needs a value");
        return argv[++i];
      };
      if (a == "--condition") {
        opt.conditions = parse_conditions(value());
        have_condition = true;
      } else if (a == "--demos") opt.max_demos = std::stoi(value());
      else if (a == "--test-cells") opt.test_cells = parse_cells(value());
      else if (a == "--trials") opt.trials = std::stoi(value());
      else if (a == "--seed") opt.seed = static_cast<unsigned>(std::stoul(value()));
      else if (a == "--threads") opt.threads = std::stoi(value());
      else if (a == "--json") json_path = value();
      else if (a == "--plots") plots = value();
      else if (a == "--urdf") urdf = value();
      else if (a == "--truth-poses") opt.truth_poses = true;
      else if (a == "--teacher") opt.teacher = value();
      else if (a == "--teacher-variability") opt.teacher_variability = std::stod(value());
      else if (a == "--calibration-motions") opt.calibration_motions = std::stoi(value());
      else if (a == "--selection") opt.selection_plus = selection_from_name(value());
      else if (a == "--sigma-max") {
        const std::string v = value();
        if (v != "calibrated" && v != "config") throw Error("unknown --sigma-max '" + v + "'", "calibrated (§6.1, the default) or config");
        opt.calibrate = v == "calibrated";
      }
      else if (a == "--help" || a == "-h") {
        usage();
        return 0;
      } else throw Error("unknown option '" + a + "'");
    }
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
    usage();
    return 2;
  }
}
