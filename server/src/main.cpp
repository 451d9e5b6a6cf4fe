// lfd-server: the operator server (DESIGN §5). Serves the REST API (and the dashboard from --web-root)
// over the simulated PR2 until SIGINT or SIGTERM.
#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <cstdio>
#include <string>

#include "lfd/error.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/http.hpp"

#include <boost/asio/ip/address.hpp>

using namespace lfd;
using namespace lfd::server;

namespace {
void usage() {
  std::fprintf(stderr, "usage: lfd-server [--backend sim|ros] [--port N] [--bind ADDR] [--data-dir DIR] [--web-root DIR]\n"
                       "                  [--allow-host NAME]...                    (Host names served besides addresses and localhost)\n"
                       "                  [--max-connections N]                     (open connections; beyond: 503)\n"
                       "                  [--tls-cert CERT.pem --tls-key KEY.pem]   (HTTPS and WSS instead of HTTP and WS)\n"
                       "                  [--sim-speed X] [--truth-poses]           (sim)\n"
                       "                  [--ros-config FILE] [--project-urdf]      (ros: names of server/ros/pr2.json; the\n"
                       "                   project's URDF instead of /robot_description; ROS_MASTER_URI from the environment)\n");
}
}  // namespace

int main(int argc, char** argv) {
  keep_heap_resident();
  AppOptions opt;
  ServerLimits limits;
  std::string bind = "127.0.0.1";
  int port = 8080;
  TlsFiles tls;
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
      else if (a == "--allow-host") opt.allow_hosts.push_back(value());
      else if (a == "--tls-cert") tls.cert = value();
      else if (a == "--tls-key") tls.key = value();
      else if (a == "--max-connections") {
        const int n = std::stoi(value());
        if (n < 1) throw Error("--max-connections must be at least 1");
        limits.max_connections = static_cast<size_t>(n);
      }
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
    std::printf("lfd-server listening on %s://%s:%u/?token=%s\n", http.tls() ? "https" : "http", host.c_str(), http.port(), app.token().c_str());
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
