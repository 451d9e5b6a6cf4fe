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
#include "lfd/sim/experiment_cli.hpp"
#include "lfd/sim/plots.hpp"

using namespace lfd;
using namespace lfd::sim;

int main(int argc, char** argv) {
  keep_heap_resident();
  ExperimentCli c;
  ExperimentOptions& opt = c.opt;
  const Options cli = experiment_options(c);
  try {
    if (const auto code = cli.run(argc, argv)) return *code;
    check_experiment_options(c);
    std::mutex mu;
    opt.progress = [&](int done, int total) {
      std::lock_guard<std::mutex> lock(mu);
      print_progress(done, total, "reproductions");
    };
    const RobotModel model = RobotModel::from_urdf_file(c.urdf);
    const ExperimentResult r = run_experiment(model, opt);
    std::fputs(format_tables(r, opt).c_str(), stdout);
    if (!c.json_path.empty()) {
      std::ofstream out(c.json_path);
      if (!out) throw Error("cannot write '" + c.json_path + "'");
      out << experiment_json(r, opt).dump(2) << "\n";
    }
    if (!c.plots.empty())
      for (const auto& f : write_plots(r, opt, c.plots)) std::fprintf(stderr, "lfd-experiment: wrote %s\n", f.c_str());
    return 0;
  } catch (const std::exception& e) {
    const auto* le = dynamic_cast<const Error*>(&e);
    std::fprintf(stderr, "lfd-experiment: %s%s%s\n", e.what(), le && !le->accepted().empty() ? "; expected: " : "",
                 le ? le->accepted().c_str() : "");
    std::fputs(cli.usage().c_str(), stderr);
    return 2;
  }
}
