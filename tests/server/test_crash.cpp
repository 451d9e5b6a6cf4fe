// kill -9 at any moment loses at most the demonstration being recorded: the real lfd-server binary is
// killed while the simulated teacher demonstrates, again and again, and restarted on the same data dir.
#include <signal.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "lfd/demonstration.hpp"
#include "lfd/skill.hpp"
#include "scratch.hpp"
#include "server/client.hpp"

using namespace lfd;
using namespace lfd::test;
namespace fs = std::filesystem;

namespace {

// lfd-server as a child process; its URL line gives the port and the token.
struct ServerProcess {
  pid_t pid = -1;
  unsigned short port = 0;
  std::string token;
  ServerProcess(const std::string& data_dir, const std::string& log) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe");
    pid = fork();
    if (pid == 0) {
      dup2(out[1], 1);
      const int err = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      dup2(err, 2);
      close(out[0]);
      execl(LFD_SERVER_BINARY, LFD_SERVER_BINARY, "--port", "0", "--data-dir", data_dir.c_str(), "--sim-speed", "0",
            "--truth-poses", static_cast<char*>(nullptr));
      _exit(127);
    }
    close(out[1]);
    FILE* f = fdopen(out[0], "r");
    char line[512] = {0};
    if (!fgets(line, sizeof line, f)) throw std::runtime_error("lfd-server printed nothing");
    fclose(f);
    unsigned p = 0;
    char tok[128] = {0};
    if (std::sscanf(line, "lfd-server listening on http://127.0.0.1:%u/?token=%127s", &p, tok) != 2)
      throw std::runtime_error(std::string("unexpected first line: ") + line);
    port = static_cast<unsigned short>(p);
    token = tok;
  }
  void kill9() {
    if (pid <= 0) return;
    ::kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    pid = -1;
  }
  ~ServerProcess() { kill9(); }
  Result get(const std::string& t) { return request(port, http::verb::get, t, "", token); }
  Result post(const std::string& t, const std::string& body) { return request(port, http::verb::post, t, body, token); }
};

// Requests to a server that is being killed fail with a connection error: that is expected here.
std::optional<Result> try_post(ServerProcess& s, const std::string& t, const std::string& body) {
  try {
    return s.post(t, body);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

TEST(Persistence, KillNineLosesAtMostTheDemonstrationBeingRecorded) {
  const std::string dir = lfd::test::scratch_path("crash").string();
  const std::string log = dir + ".log";
  std::mt19937 rng(7);
  size_t acknowledged = 0;  // demonstrations the server answered 200 for: they must survive
  const int cells[][2] = {{4, 1}, {2, 3}, {5, 3}, {3, 2}, {1, 2}};
  for (int round = 0; round < 4; ++round) {
    ServerProcess s(dir, log);
    // The address it printed is in <data-dir>/url too, readable by its owner only.
    std::ifstream url_file(fs::path(dir) / "url");
    std::string url;
    std::getline(url_file, url);
    EXPECT_EQ(url, "http://127.0.0.1:" + std::to_string(s.port) + "/?token=" + s.token);
    EXPECT_EQ(fs::status(fs::path(dir) / "url").permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
    // After a restart, every acknowledged demonstration is back, and at most one more (stored, but the
    // kill came before the answer).
    const json demos = s.get("/api/v1/demonstrations").j();
    EXPECT_GE(demos.size(), acknowledged) << "round " << round;
    EXPECT_LE(demos.size(), acknowledged + 1) << "round " << round;
    acknowledged = demos.size();
    if (acknowledged > 0) {
      EXPECT_EQ(s.get("/api/v1/state").j()["skill_learned"], true);
    }
    ASSERT_EQ(s.post("/api/v1/commands", R"({"text": "pay attention"})").status, 200);
    // Kill at a random moment: during a demonstration, while it is stored, while the skill is learned...
    const auto kill_after = std::chrono::milliseconds(std::uniform_int_distribution<int>(300, 2500)(rng));
    std::thread killer([&] {
      std::this_thread::sleep_for(kill_after);
      s.kill9();
    });
    for (int k = 0;; ++k) {
      const int* c = cells[(acknowledged + k) % 5];
      if (!try_post(s, "/api/v1/sim/scene", json{{"blue_block", {c[0], c[1]}}}.dump()).has_value()) break;
      const auto d = try_post(s, "/api/v1/sim/teacher/demonstrate", "{}");
      if (!d || d->status != 200) break;
      ++acknowledged;
    }
    killer.join();
  }
  // A kill while a demonstration is being recorded loses only that one.
  {
    ServerProcess s(dir, log);
    acknowledged = s.get("/api/v1/demonstrations").j().size();
    ASSERT_GT(acknowledged, 0u);
    ASSERT_EQ(s.post("/api/v1/commands", R"({"text": "pay attention"})").status, 200);
    ASSERT_EQ(s.post("/api/v1/commands", R"({"text": "start demonstration"})").j()["mode"], "recording");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    s.kill9();
  }
  ServerProcess s(dir, log);
  EXPECT_EQ(s.get("/api/v1/demonstrations").j().size(), acknowledged);
  EXPECT_EQ(s.get("/api/v1/state").j()["mode"], "idle");
  // Every stored file is whole: no demonstration was skipped at start-up, and the skill loads.
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str().find("skipping"), std::string::npos) << ss.str();
  EXPECT_EQ(ss.str().find("unreadable"), std::string::npos) << ss.str();
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "demonstrations"))
    if (e.path().extension() == ".json") {
      std::ifstream f(e.path());
      EXPECT_NO_THROW((void)demonstration_from_json(json::parse(f))) << e.path();
    }
  EXPECT_NO_THROW((void)load_skill_file((fs::path(dir) / "skill.json").string()));
  std::printf("%zu demonstrations survived 5 kills\n", acknowledged);
}
