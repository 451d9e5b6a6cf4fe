#pragma once
// Dictation on one stream: 16 kHz mono audio in, messages for the client out ({"type": "recognized"}
// for each utterance or spotted "stop", before it is applied, then {"type": "reply"}). What is heard
// is applied by the function it is given (the App applies it like a typed command; a spotted "stop"
// at once, reproducing or teleoperating, with the time it was begun; a voice onset (Hypothesis::onset)
// halts a moving robot, {"type": "recognized", "onset": true, "text": "stop"} then; speech outside the
// grammar gets "Sorry, I did not understand that."). One per stream, used from one thread at a time. When its
// recogniser fails (its process ended), it says so once ({"type": "error"}) and hears nothing more:
// failed() tells the stream to make a new one at the next audio_start.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/server/speech.hpp"

namespace lfd::server {

class Dictation {
 public:
  /// Apply what was heard: the hypothesis, how long ago (s of audio) it began, and whether it is a
  /// "stop" for a word already stopped on (the spotter's and the grammar's: it must not stop again). The
  /// result is the reply's "result", or null when nothing was done (nothing is sent then).
  using Apply = std::function<nlohmann::json(const Hypothesis& h, double seconds_ago, bool duplicate_stop)>;
  Dictation(std::unique_ptr<Recognizer> recognizer, Apply apply);
  std::vector<nlohmann::json> feed(const int16_t* pcm, size_t n);
  /// The audio ended: what is left is decoded, and the next audio starts a new stream.
  std::vector<nlohmann::json> finish();
  /// Its recogniser failed (any thread may ask).
  [[nodiscard]] bool failed() const { return failed_; }
  /// What its recogniser's grammar was made from (the owner's count of named objects): a dictation of
  /// an older grammar is made again at the next audio_start.
  long grammar_version = 0;

 private:
  std::vector<nlohmann::json> handle(const std::vector<Hypothesis>& hs);
  std::vector<nlohmann::json> fail(const std::exception& e);
  Apply apply_;
  std::unique_ptr<Recognizer> rec_;
  std::atomic<bool> failed_{false};
  long samples_ = 0;
  std::optional<Hypothesis> last_stop_;  // the last "stop" applied (spotted or the grammar's)
  std::optional<double> voice_stopped_;  // a voice onset (begun then) halted the robot; its stretch's result not yet heard
};

}  // namespace lfd::server
