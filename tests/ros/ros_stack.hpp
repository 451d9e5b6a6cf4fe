#pragma once
// A real ROS stack on loopback for the ROS tests and the ROS benchmark: roscore on a free port,
// lfd-sim-ros, and lfd-server --backend ros, each a child process with its log in a temporary folder.
// The calling process becomes a ROS node too (ros::init with the same master), to listen and call.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/ip/tcp.hpp>
#include <ros/ros.h>

#include "server/client.hpp"

namespace lfd::test {

namespace fs = std::filesystem;

// A child process: argv[0] is the program; stdout and stderr go to `log`.
struct Child {
  pid_t pid = -1;
  Child() = default;
  Child(const std::vector<std::string>& argv, const std::string& log) {
    pid = fork();
    if (pid == 0) {
      setpgid(0, 0);  // its own group: roscore's rosmaster and rosout go with it
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execvp(args[0], args.data());
      _exit(127);
    }
    if (pid < 0) throw std::runtime_error("fork failed");
  }
  Child(Child&& o) noexcept : pid(o.pid) { o.pid = -1; }
  Child& operator=(Child&& o) noexcept {
    stop(SIGINT);
    pid = o.pid;
    o.pid = -1;
    return *this;
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  [[nodiscard]] bool alive() const { return pid > 0 && ::kill(pid, 0) == 0; }
  // Stop with `sig` (SIGKILL at once, or another signal then SIGKILL after 10 s).
  void stop(int sig) {
    if (pid <= 0) return;
    ::kill(-pid, sig);
    for (int i = 0; i < 1000; ++i) {
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(-pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    pid = -1;
  }
  ~Child() { stop(SIGINT); }
};

inline unsigned short free_port() {
  boost::asio::io_context ioc;
  boost::asio::ip::tcp::acceptor a(ioc, {boost::asio::ip::make_address("127.0.0.1"), 0});
  return a.local_endpoint().port();
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

template <class P>
bool wait_for(P pred, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

// Wait for lfd-server's "listening on" line in its output file; its port and access token.
inline void wait_listening(const std::string& out, unsigned short& port, std::string& token, double seconds = 30) {
  std::string line;
  if (!wait_for([&] {
        line = read_text(out);
        return line.find("listening on") != std::string::npos && line.find('\n', line.find("listening on")) != std::string::npos;
      }, seconds))
    throw std::runtime_error("lfd-server did not come up: " + line);
  const auto at = line.find("lfd-server listening on");
  unsigned p = 0;
  char tok[128] = {0};
  if (std::sscanf(line.c_str() + at, "lfd-server listening on http://127.0.0.1:%u/?token=%127s", &p, tok) != 2)
    throw std::runtime_error("unexpected line: " + line);
  port = static_cast<unsigned short>(p);
  token = tok;
}

// Start a child with ROS_MASTER_URI set to `uri` (the test process's own stays).
inline Child child_with_master(const std::string& uri, const std::vector<std::string>& argv, const std::string& log) {
  const char* old = std::getenv("ROS_MASTER_URI");
  const std::string saved = old ? old : "";
  setenv("ROS_MASTER_URI", uri.c_str(), 1);
  Child c(argv, log);
  if (old) setenv("ROS_MASTER_URI", saved.c_str(), 1);
  else unsetenv("ROS_MASTER_URI");
  return c;
}

struct RosStack {
  fs::path dir;
  unsigned short master_port = 0, port = 0;
  std::string token;
  int server_starts = 0;
  Child roscore, sim, server;

  RosStack() {
    dir = fs::temp_directory_path() / ("lfd-ros-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir / "ros");
    master_port = free_port();
    const std::string uri = "http://127.0.0.1:" + std::to_string(master_port);
    setenv("ROS_MASTER_URI", uri.c_str(), 1);
    setenv("ROS_IP", "127.0.0.1", 1);
    setenv("ROS_HOME", (dir / "ros").c_str(), 1);
    setenv("ROS_LOG_DIR", (dir / "ros" / "log").c_str(), 1);
    // Debian's ROS tools are Python programs for /usr/bin/python3 (not a python3 elsewhere on PATH).
    const char* path = std::getenv("PATH");
    setenv("PATH", ("/usr/bin:" + std::string(path ? path : "")).c_str(), 1);
    roscore = Child({"roscore", "-p", std::to_string(master_port)}, (dir / "roscore.log").string());
    ros::M_string remap{{"__master", uri}};
    ros::init(remap, "lfd_ros_test", ros::init_options::NoSigintHandler | ros::init_options::AnonymousName);
    if (!wait_for([] { return ros::master::check(); }, 30)) throw std::runtime_error("roscore did not come up: " + read_text((dir / "roscore.log").string()));
    start_sim();
    start_server();
  }
  void start_sim() {
    sim = Child({LFD_SIM_ROS_BINARY, "--truth-poses"}, (dir / "sim.log").string());
    if (!wait_for([&] { return read_text((dir / "sim.log").string()).find("is up") != std::string::npos; }, 30))
      throw std::runtime_error("lfd-sim-ros did not come up: " + read_text((dir / "sim.log").string()));
  }
  void start_server(const std::vector<std::string>& extra = {}) {
    const std::string out = (dir / ("server-" + std::to_string(++server_starts) + ".out")).string();
    std::vector<std::string> argv = {LFD_SERVER_BINARY, "--backend", "ros", "--port", "0", "--data-dir", (dir / "data").string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    server = Child(argv, out);
    wait_listening(out, port, token);
    if (!wait_for([&] { return get("/api/v1/state").j().value("healthy", false); }, 20)) throw std::runtime_error("the server never saw the robot");
  }
  Result get(const std::string& t) const { return request(port, http::verb::get, t, "", token); }
  Result post(const std::string& t, const std::string& body) const { return request(port, http::verb::post, t, body, token); }
  Result say(const std::string& text) const { return post("/api/v1/commands", json{{"text", text}}.dump()); }
  std::string mode() const { return get("/api/v1/state").j()["mode"].get<std::string>(); }
  // Output of a shell command (the ROS command-line tools).
  static std::string shell(const std::string& cmd) {
    std::string out;
    FILE* f = popen((cmd + " 2>&1").c_str(), "r");
    if (!f) return out;
    char buf[4096];
    while (size_t n = fread(buf, 1, sizeof buf, f)) out.append(buf, n);
    pclose(f);
    return out;
  }
  ~RosStack() {
    server.stop(SIGINT);
    sim.stop(SIGINT);
    roscore.stop(SIGINT);
    std::error_code ec;
    if (!std::getenv("LFD_KEEP_ROS_LOGS")) fs::remove_all(dir, ec);
  }
};

}  // namespace lfd::test
