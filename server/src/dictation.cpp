#include "lfd/server/dictation.hpp"

#include <utility>

namespace lfd::server {

using nlohmann::json;

Dictation::Dictation(std::unique_ptr<Recognizer> recognizer, Apply apply) : apply_(std::move(apply)), rec_(std::move(recognizer)) {}

std::vector<json> Dictation::fail(const std::exception& e) {
  failed_ = true;
  return {{{"type", "error"},
           {"error", std::string("dictation stopped: ") + e.what() + "; what is said now is not heard (the Stop button and typed commands still work)"},
           {"detail", "{\"type\": \"audio_start\"} starts a new recogniser"}}};
}

std::vector<json> Dictation::handle(const std::vector<Hypothesis>& hs) {
  std::vector<json> out;
  for (const auto& h : hs) {
    const double audio_now = static_cast<double>(samples_) / kSpeechRate;
    if (h.onset) {  // a voice began: told only when it halted the robot
      const json r = apply_(h, audio_now - h.start, false);
      if (r.is_null()) continue;
      voice_stopped_ = h.start;
      json recognized = hypothesis_json(h);
      recognized["type"] = "recognized";
      recognized["text"] = "stop";
      recognized["rejected"] = false;
      out.push_back(std::move(recognized));
      out.push_back({{"type", "reply"}, {"status", 200}, {"result", r}});
      continue;
    }
    json recognized = hypothesis_json(h);
    recognized["type"] = "recognized";
    recognized["rejected"] = h.rejected();
    out.push_back(std::move(recognized));
    // The spotter and the grammar both hear a "stop": whichever comes second is the same word. A voice
    // that halted the robot was the first: its "stop" is the same word until the grammar's result for
    // that stretch of speech.
    const bool is_stop = h.keyword || h.text == "stop";
    const bool duplicate = is_stop && (voice_stopped_ || (last_stop_ && same_utterance(h, *last_stop_)));
    const json r = apply_(h, audio_now - h.start, duplicate);
    if (is_stop && !duplicate && !r.is_null()) last_stop_ = h;
    if (!h.keyword && voice_stopped_ && h.end >= *voice_stopped_) voice_stopped_.reset();  // not an earlier utterance's late result
    if (!r.is_null()) out.push_back({{"type", "reply"}, {"status", 200}, {"result", r}});
  }
  return out;
}

std::vector<json> Dictation::feed(const int16_t* pcm, size_t n) {
  if (failed_) return {};
  samples_ += static_cast<long>(n);
  std::vector<Hypothesis> hs;
  try {
    hs = rec_->feed(pcm, n);
  } catch (const std::exception& e) {
    return fail(e);
  }
  return handle(hs);
}

std::vector<json> Dictation::finish() {
  if (failed_) return {};
  std::vector<Hypothesis> hs;
  std::vector<json> failure;
  try {
    hs = rec_->finish();
    rec_->reset();
  } catch (const std::exception& e) {
    failure = fail(e);
  }
  std::vector<json> out = handle(hs);
  for (auto& m : failure) out.push_back(std::move(m));
  samples_ = 0;
  last_stop_.reset();
  voice_stopped_.reset();
  return out;
}

}  // namespace lfd::server
