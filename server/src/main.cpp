// lfd-server: the operator server (DESIGN §5). Serves the REST API (and the dashboard from --web-root)
// over the simulated PR2 until SIGINT or SIGTERM.
#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <cstdio>
#include <string>

#include "lfd/cli.hpp"
#include "lfd/error.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/http.hpp"
#include "lfd/skill.hpp"

#include <boost/asio/ip/address.hpp>

using namespace lfd;
using namespace lfd::server;

int main(int argc, char** argv) {
  keep_heap_resident();
  AppOptions opt;
  ServerLimits limits;
  std::string bind = "127.0.0.1";
  int port = 8080;
  TlsFiles tls;
  long max_connections = static_cast<long>(limits.max_connections);
  bool no_voice_halt = false;
  Options cli("lfd-server", "[options]: the operator server on the simulated PR2 (or a PR2 over ROS1)");
  cli.text("--backend", &opt.backend, "sim|ros", "the robot: the embedded ODE world (default) or a PR2 over ROS1")
      .integer("--port", &port, 0, 65535, "TCP port (default 8080; 0: a free one)")
      .text("--bind", &bind, "ADDR", "address to listen on (default 127.0.0.1; others print what is exposed)")
      .text("--data-dir", &opt.data_dir, "DIR", "token, demonstrations, skill, calibration (default lfd-data)")
      .text("--web-root", &opt.web_root, "DIR", "the dashboard's files (default: web/dist when built)")
      .text("--config", &opt.config_path, "FILE", "learning and control config (default core/config/lfd.json, the thesis's rules; core/config/lfd-plus.json: the improvements beyond it)")
      .texts("--allow-host", &opt.allow_hosts, "NAME", "a Host name served besides addresses and localhost (repeatable)")
      .integer("--max-connections", &max_connections, 1, 1000000, "open connections; beyond: 503 (default 4096)")
      .text("--tls-cert", &tls.cert, "CERT.pem", "HTTPS and WSS with this certificate (chain), PEM")
      .text("--tls-key", &tls.key, "KEY.pem", "the certificate's private key, PEM")
      .number("--sim-speed", &opt.sim_speed, 0, 1000, "sim: simulated seconds per wall second (0: as fast as possible)")
      .flag("--truth-poses", &opt.truth_poses, "sim: blocks from the world, not from the camera")
      .text("--urdf", &opt.urdf_path, "FILE", "the robot's URDF (default: the project's core/urdf/pr2.urdf; ros: used without a /robot_description)")
      .text("--ros-config", &opt.ros_config, "FILE", "ros: topic and controller names (default server/ros/pr2.json; ROS_MASTER_URI from the environment)")
      .flag("--project-urdf", &opt.project_urdf, "ros: the project's URDF instead of the robot's /robot_description")
      .flag("--no-voice-halt", &no_voice_halt, "a dictating voice does not halt a moving robot before its words are recognised (only \"stop\" does)");
  try {
    if (const auto code = cli.run(argc, argv)) return *code;
    limits.max_connections = static_cast<size_t>(max_connections);
    opt.halt_on_voice = !no_voice_halt;
    // The dashboard built from web/ is served by default when it exists.
    if (opt.web_root.empty() && std::filesystem::exists(std::string(LFD_WEB_DIST) + "/index.html")) opt.web_root = LFD_WEB_DIST;
    if (opt.backend != "sim" && opt.backend != "ros") throw Error("unknown backend '" + opt.backend + "'", "sim or ros");
    // Signals are taken by sigwait below, not by whichever thread happens to run.
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    // Every connection is a file descriptor: the soft limit (often 1024) would refuse connections long
    // before the server's own cap; raise it toward the hard limit.
    rlimit fds{};
    if (getrlimit(RLIMIT_NOFILE, &fds) == 0) {
      const rlim_t want = static_cast<rlim_t>(limits.max_connections) + 1024;
      if (fds.rlim_cur < want) {
        fds.rlim_cur = fds.rlim_max == RLIM_INFINITY ? want : std::min(want, fds.rlim_max);
        (void)setrlimit(RLIMIT_NOFILE, &fds);
      }
    }
    App app(opt);
    HttpServer http(app, bind, static_cast<unsigned short>(port), limits, tls);
    app.start();
    http.start();
    const std::string host = bind.find(':') != std::string::npos ? "[" + bind + "]" : bind;
    const std::string url = std::string(http.tls() ? "https" : "http") + "://" + host + ":" + std::to_string(http.port()) + "/?token=" + app.token();
    // The same address for scripts and for whoever lost the terminal: <data-dir>/url (0600, like the
    // token), written before the line is printed (who reads the line finds the file).
    try {
      write_file_atomic((std::filesystem::path(opt.data_dir) / "url").string(), url + "\n");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "lfd-server: cannot write %s/url: %s\n", opt.data_dir.c_str(), e.what());
    }
    std::printf("lfd-server listening on %s\n", url.c_str());
    std::fflush(stdout);
    {
      boost::system::error_code ec;
      const auto addr = boost::asio::ip::make_address(bind, ec);
      if (!ec && !addr.is_loopback())
        std::fprintf(stderr,
                     "lfd-server: WARNING: listening on %s, not on loopback: anyone who can reach this machine and has the token can\n"
                     "  drive the robot, read the skill and the demonstrations, and run experiments. The token is in the URL above\n"
                     "  and in %s/token; %s\n",
                     bind.c_str(), opt.data_dir.c_str(),
                     http.tls() ? "traffic is encrypted (TLS with the certificate given)."
                                : "traffic is not encrypted (plain HTTP): give --tls-cert/--tls-key, or prefer --bind 127.0.0.1 with an SSH tunnel.");
    }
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
