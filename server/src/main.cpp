// lfd-server: the operator server (DESIGN §5). Serves the REST API (and the dashboard from --web-root)
// over the simulated PR2 until SIGINT or SIGTERM.
#include <csignal>
#include <filesystem>
#include <cstdio>
#include <string>

#include "lfd/error.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/http.hpp"

using namespace lfd;
using namespace lfd::server;

namespace {
void usage() {
  std::fprintf(stderr, "usage: lfd-server [--backend sim|ros] [--port N] [--bind ADDR] [--data-dir DIR] [--web-root DIR]\n"
                       "                  [--sim-speed X] [--truth-poses]           (sim)\n"
                       "                  [--ros-config FILE] [--project-urdf]      (ros: names of server/ros/pr2.json; the\n"
                       "                   project's URDF instead of /robot_description; ROS_MASTER_URI from the environment)\n");
}
}  // namespace

int main(int argc, char** argv) {
  keep_heap_resident();
  AppOptions opt;
  std::string bind = "127.0.0.1";
  int port = 8080;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw Error("option " + a + " needs a value");
        return argv[++i];
      };
      if (a == "--backend") opt.backend = value();
      else if (a == "--ros-config") opt.ros_config = value();
      else if (a == "--project-urdf") opt.project_urdf = true;
      else if (a == "--port") port = std::stoi(value());
      else if (a == "--bind") bind = value();
      else if (a == "--data-dir") opt.data_dir = value();
      else if (a == "--web-root") opt.web_root = value();
      else if (a == "--sim-speed") opt.sim_speed = std::stod(value());
      else if (a == "--truth-poses") opt.truth_poses = true;
      else if (a == "--help" || a == "-h") {
        usage();
        return 0;
      } else throw Error("unknown option '" + a + "'");
    }
    // The dashboard built from web/ is served by default when it exists.
    if (opt.web_root.empty() && std::filesystem::exists(std::string(LFD_WEB_DIST) + "/index.html")) opt.web_root = LFD_WEB_DIST;
    if (opt.backend != "sim" && opt.backend != "ros") throw Error("unknown backend '" + opt.backend + "'", "sim or ros");
    if (port < 0 || port > 65535) throw Error("--port must be 0..65535");
    // Signals are taken by sigwait below, not by whichever thread happens to run.
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    App app(opt);
    HttpServer http(app, bind, static_cast<unsigned short>(port));
    app.start();
    http.start();
    const std::string host = bind.find(':') != std::string::npos ? "[" + bind + "]" : bind;
    std::printf("lfd-server listening on http://%s:%u/?token=%s\n", host.c_str(), http.port(), app.token().c_str());
    std::fflush(stdout);
    int sig = 0;
    sigwait(&set, &sig);
    std::fprintf(stderr, "lfd-server: stopping (signal %d)\n", sig);
    http.stop();
    app.stop();
    return 0;
  } catch (const std::exception& e) {
    const auto* le = dynamic_cast<const Error*>(&e);
    std::fprintf(stderr, "lfd-server: %s%s%s\n", e.what(), le && !le->accepted().empty() ? "; expected: " : "", le ? le->accepted().c_str() : "");
    return 2;
  }
}
