#include "lfd/server/dictation.hpp"

#include <utility>

namespace lfd::server {

using nlohmann::json;

Dictation::Dictation(const CommandGrammar& grammar, Apply apply) : apply_(std::move(apply)), rec_(grammar) {}

std::vector<json> Dictation::handle(const std::vector<Hypothesis>& hs) {
  std::vector<json> out;
  for (const auto& h : hs) {
    out.push_back({{"type", "recognized"}, {"text", h.text}, {"heard", h.heard}, {"rejected", h.rejected()}, {"keyword", h.keyword},
                   {"start", h.start}, {"end", h.end}, {"margin", h.margin}, {"phone_errors", h.phone_errors},
                   {"risk", risk_name(h.risk)}, {"verified", h.verified}});
    const double audio_now = static_cast<double>(samples_) / kSpeechRate;
    // The spotter and the grammar both hear a "stop": whichever comes second is the same word.
    const bool is_stop = h.keyword || h.text == "stop";
    const bool duplicate = is_stop && last_stop_ && same_utterance(h, *last_stop_);
    const json r = apply_(h, audio_now - h.start, duplicate);
    if (is_stop && !duplicate && !r.is_null()) last_stop_ = h;
    if (!r.is_null()) out.push_back({{"type", "reply"}, {"status", 200}, {"result", r}});
  }
  return out;
}

std::vector<json> Dictation::feed(const int16_t* pcm, size_t n) {
  samples_ += static_cast<long>(n);
  return handle(rec_.feed(pcm, n));
}

std::vector<json> Dictation::finish() {
  auto out = handle(rec_.finish());
  rec_.reset();
  samples_ = 0;
  last_stop_.reset();
  return out;
}

}  // namespace lfd::server
