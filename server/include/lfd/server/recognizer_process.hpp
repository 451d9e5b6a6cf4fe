#pragma once
// A recogniser in a process of its own (build/lfd-recognizer, a SphinxRecognizer behind a UNIX socket):
// the server's dictations and POST /speech/recognize decode there. What it buys:
//   - a fault of the decoder (PocketSphinx asserts: acmod.c's "n_feat_frame <= n_feat_alloc" once aborted
//     the whole server in a benchmark) ends that process only; the dictation says so and the next
//     audio_start starts another;
//   - its memory (~90 MB of model and search per recogniser) goes back to the system when it ends: in
//     the server's own heap the freed decoders left 8-15 MB resident after a burst of dictations;
//   - it runs at its own priority (nice), below the control loop and the typed commands.
// Protocol (one request at a time, answered in order): the server sends one JSON line {"objects",
// "nice", "mllr", "onsets"}, the process answers {"ready": true} once its model is loaded (or {"error"} and exits); then
// requests of one byte — 'R' reset, 'E' finish, 'F' feed followed by a uint32 count and that many int16
// samples (native byte order: both ends are one machine) — each answered by one JSON line, the array of
// hypothesis_json() results, or {"error"}. End of input: the process exits.
#include <map>
#include <string>
#include <vector>

#include "lfd/server/speech.hpp"

namespace lfd::server {

/// The lfd-recognizer binary: beside the running executable, else where this build put it.
[[nodiscard]] std::string recognizer_executable();

class RecognizerProcess final : public Recognizer {
 public:
  /// Starts the process and waits for its model (a few seconds). Throws lfd::Error when it cannot be
  /// started or reports an error (the model, the grammar).
  /// objects: the command grammar's objects (Config::objects); nice: the process's priority.
  /// mllr: a speaker's adaptation (SphinxOptions::mllr, "" none); onsets: report voice onsets
  /// (SphinxOptions::report_onsets: a dictation's, not a file's).
  RecognizerProcess(const std::map<std::string, std::vector<std::string>>& objects, int nice = 0, const std::string& mllr = "",
                    bool onsets = false, const std::string& executable = recognizer_executable());
  ~RecognizerProcess() override;
  RecognizerProcess(const RecognizerProcess&) = delete;
  RecognizerProcess& operator=(const RecognizerProcess&) = delete;

  // Each throws lfd::Error when the process failed (it ended, or answered nothing within reply_timeout):
  // the process is then gone, and every later call throws too.
  void reset() override;
  std::vector<Hypothesis> feed(const int16_t* pcm, size_t n) override;
  std::vector<Hypothesis> finish() override;

  [[nodiscard]] int pid() const { return pid_; }
  [[nodiscard]] bool alive() const { return fd_ >= 0; }

  static constexpr double reply_timeout = 30;  // s: a request's answer (a whole utterance decodes in < 1 s)

 private:
  std::vector<Hypothesis> request(const std::string& bytes);
  std::string read_line(double timeout_s);
  void send_all(const std::string& bytes);
  [[noreturn]] void fail(const std::string& what, bool ended = false);
  void stop();

  int fd_ = -1;
  int pid_ = -1;
  std::string buf_;  // read beyond the last line
};

/// The lfd-recognizer process's main loop on fd (its standard input and output): see the protocol above.
int recognizer_main(int in_fd, int out_fd);

}  // namespace lfd::server
