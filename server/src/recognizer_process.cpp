#include "lfd/server/recognizer_process.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "lfd/error.hpp"

extern char** environ;

namespace lfd::server {

using nlohmann::json;

namespace {

constexpr uint32_t kMaxFeed = kSpeechRate * 60;  // samples in one 'F' request: a minute of audio

// Write everything (a socket: no SIGPIPE when the other end is gone). False when it cannot.
bool write_all(int fd, const char* p, size_t n) {
  while (n > 0) {
    const ssize_t k = ::send(fd, p, n, MSG_NOSIGNAL);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    p += k;
    n -= static_cast<size_t>(k);
  }
  return true;
}

// Read exactly n bytes (blocking). False at the end of input or an error.
bool read_exact(int fd, char* p, size_t n) {
  while (n > 0) {
    const ssize_t k = ::read(fd, p, n);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    p += k;
    n -= static_cast<size_t>(k);
  }
  return true;
}

std::string exit_status(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  return "ended";
}

}  // namespace

std::string recognizer_executable() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto beside = self.parent_path() / "lfd-recognizer";
    if (std::filesystem::exists(beside, ec)) return beside.string();
  }
#ifdef LFD_RECOGNIZER_EXE
  return LFD_RECOGNIZER_EXE;
#else
  return "lfd-recognizer";
#endif
}

RecognizerProcess::RecognizerProcess(const std::map<std::string, std::vector<std::string>>& objects, int nice, const std::string& mllr,
                                     bool onsets, const std::string& executable) {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) throw Error(std::string("cannot make the recogniser's socket: ") + std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, sv[1], 0);
  posix_spawn_file_actions_adddup2(&fa, sv[1], 1);
  // Nothing else of the server's (its listening socket, its clients' connections) goes to the child: a
  // connection the server closes must close.
  posix_spawn_file_actions_addclosefrom_np(&fa, 3);
  std::string exe = executable;
  char* argv[] = {exe.data(), nullptr};
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(sv[1]);
  if (rc != 0) {
    ::close(sv[0]);
    throw Error("cannot start the speech recogniser '" + exe + "': " + std::strerror(rc), "build/lfd-recognizer (built with the server)");
  }
  fd_ = sv[0];
  pid_ = pid;
  const std::string hello = json{{"objects", objects}, {"nice", nice}, {"mllr", mllr}, {"onsets", onsets}}.dump() + "\n";
  if (!write_all(fd_, hello.data(), hello.size())) fail("did not take its configuration");
  const json ready = json::parse(read_line(120), nullptr, false);
  if (!ready.is_object() || !ready.value("ready", false))
    fail("did not start: " + (ready.is_object() && ready.contains("error") ? ready["error"].get<std::string>() : std::string("no answer")));
}

RecognizerProcess::~RecognizerProcess() { stop(); }

void RecognizerProcess::stop() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (pid_ > 0) {
    // Nothing of it is worth waiting for: its state is a decoder's, and every answer was read.
    ::kill(pid_, SIGKILL);
    while (::waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
    }
  }
  pid_ = -1;
}

void RecognizerProcess::fail(const std::string& what, bool ended) {
  const int pid = pid_;
  std::string status;
  if (pid_ > 0) {
    int st = 0;
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    // It closed its end: it is exiting, and says how (a hung one is killed by stop()).
    if (::waitpid(pid_, &st, ended ? 0 : WNOHANG) == pid_) {
      status = ", and " + exit_status(st);
      pid_ = -1;
    }
  }
  stop();
  throw Error("the speech recogniser (process " + std::to_string(pid) + ") " + what + status,
              "audio_start again (a new recogniser is started)");
}

void RecognizerProcess::send_all(const std::string& bytes) {
  if (fd_ < 0) throw Error("the speech recogniser has stopped", "audio_start again (a new recogniser is started)");
  if (!write_all(fd_, bytes.data(), bytes.size())) fail("stopped taking audio", true);
}

std::string RecognizerProcess::read_line(double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    if (const auto nl = buf_.find('\n'); nl != std::string::npos) {
      std::string line = buf_.substr(0, nl);
      buf_.erase(0, nl + 1);
      return line;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) fail("answered nothing within " + std::to_string(static_cast<int>(timeout_s)) + " s");
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) fail(std::string("could not be read: ") + std::strerror(errno));
    if (r == 0) continue;
    char tmp[65536];
    const ssize_t k = ::read(fd_, tmp, sizeof tmp);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) fail("ended", true);
    buf_.append(tmp, static_cast<size_t>(k));
  }
}

std::vector<Hypothesis> RecognizerProcess::request(const std::string& bytes) {
  send_all(bytes);
  const json r = json::parse(read_line(reply_timeout), nullptr, false);
  if (r.is_object() && r.contains("error") && r["error"].is_string()) throw Error("speech recognition failed: " + r["error"].get<std::string>());
  if (!r.is_array()) fail("answered something that is not a list of hypotheses");
  std::vector<Hypothesis> out;
  for (const auto& h : r) out.push_back(hypothesis_from_json(h));
  return out;
}

void RecognizerProcess::reset() {
  buf_.clear();
  (void)request("R");
}

std::vector<Hypothesis> RecognizerProcess::feed(const int16_t* pcm, size_t n) {
  std::vector<Hypothesis> out;
  while (n > 0) {
    const auto k = static_cast<uint32_t>(std::min<size_t>(n, kMaxFeed));
    std::string bytes(1 + sizeof k + k * sizeof(int16_t), '\0');
    bytes[0] = 'F';
    std::memcpy(bytes.data() + 1, &k, sizeof k);
    std::memcpy(bytes.data() + 1 + sizeof k, pcm, k * sizeof(int16_t));
    for (auto& h : request(bytes)) out.push_back(std::move(h));
    pcm += k;
    n -= k;
  }
  return out;
}

std::vector<Hypothesis> RecognizerProcess::finish() { return request("E"); }

int recognizer_main(int in_fd, int out_fd) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives the server
  const auto answer = [&](const json& j) {
    const std::string line = j.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
    return write_all(out_fd, line.data(), line.size());
  };
  std::string hello;
  for (char c; hello.size() < (1u << 20);) {
    if (!read_exact(in_fd, &c, 1)) return 0;
    if (c == '\n') break;
    hello += c;
  }
  std::unique_ptr<SphinxRecognizer> rec;
  std::unique_ptr<CommandGrammar> grammar;
  try {
    const json h = json::parse(hello);
    grammar = std::make_unique<CommandGrammar>(h.at("objects").get<std::map<std::string, std::vector<std::string>>>());
    // The model loads at the normal priority (the client waits for it), then decoding runs at nice.
    SphinxOptions o;
    o.mllr = h.value("mllr", std::string());
    o.report_onsets = h.value("onsets", false);
    rec = std::make_unique<SphinxRecognizer>(*grammar, o);
    const int nice = h.value("nice", 0);
    if (nice != 0) (void)::setpriority(PRIO_PROCESS, 0, nice);
  } catch (const std::exception& e) {
    answer({{"error", e.what()}});
    return 1;
  }
  if (!answer({{"ready", true}})) return 0;
  std::vector<int16_t> pcm;
  for (char op; read_exact(in_fd, &op, 1);) {
    json out = json::array();
    try {
      std::vector<Hypothesis> hs;
      if (op == 'R') {
        rec->reset();
      } else if (op == 'E') {
        hs = rec->finish();
      } else if (op == 'F') {
        uint32_t n = 0;
        if (!read_exact(in_fd, reinterpret_cast<char*>(&n), sizeof n)) return 0;
        if (n > kMaxFeed) {
          answer({{"error", "a feed of " + std::to_string(n) + " samples (at most " + std::to_string(kMaxFeed) + ")"}});
          return 2;
        }
        pcm.resize(n);
        if (!read_exact(in_fd, reinterpret_cast<char*>(pcm.data()), n * sizeof(int16_t))) return 0;
        hs = rec->feed(pcm.data(), n);
      } else {
        answer({{"error", "unknown request '" + std::string(1, op) + "' (R, F or E)"}});
        return 2;
      }
      for (const auto& h : hs) out.push_back(hypothesis_json(h));
    } catch (const std::exception& e) {
      out = {{"error", e.what()}};
    }
    if (!answer(out)) return 0;
  }
  return 0;
}

}  // namespace lfd::server
