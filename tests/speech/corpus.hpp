#pragma once
// The speech test corpus, made at test time with espeak-ng (nothing recorded is committed): each
// sentence spoken by US voices at two speeds, resampled to 16 kHz, padded with silence and given a
// noise floor at 20-30 dB SNR (pure digital silence hurts the recogniser).
#include <random>
#include <string>
#include <vector>

#include "lfd/server/speech.hpp"

namespace lfd::test {

struct Utterance {
  std::string sentence, voice;
  int wpm = 0;
  double snr_db = 0;
  server::Audio audio;
  double speech_start = 0, speech_end = 0;  // s: where the voice is in the padded audio
};

inline const std::vector<std::string>& us_voices() {
  static const std::vector<std::string> v = {"en-us", "en-us+m3", "en-us+f3"};
  return v;
}

inline Utterance make_utterance(const std::string& sentence, const std::string& voice, int wpm, unsigned seed,
                                double lead = 0.5, double tail = 0.8) {
  std::mt19937 rng(seed);
  Utterance u{sentence, voice, wpm, std::uniform_real_distribution<double>(20.0, 30.0)(rng), {}, 0, 0};
  server::Audio a = server::resample(server::synthesize(sentence, voice, wpm), server::kSpeechRate);
  // espeak's own leading and trailing silence is digital zero: trim it, then pad with our own.
  size_t first = 0, last = a.samples.size();
  while (first < last && std::abs(a.samples[first]) < 200) ++first;
  while (last > first && std::abs(a.samples[last - 1]) < 200) --last;
  std::vector<int16_t> s(static_cast<size_t>(lead * server::kSpeechRate), 0);
  s.insert(s.end(), a.samples.begin() + static_cast<long>(first), a.samples.begin() + static_cast<long>(last));
  s.insert(s.end(), static_cast<size_t>(tail * server::kSpeechRate), 0);
  u.speech_start = lead;
  u.speech_end = lead + static_cast<double>(last - first) / server::kSpeechRate;
  u.audio = server::add_noise({server::kSpeechRate, std::move(s)}, u.snr_db, seed + 1);
  return u;
}

/// Sentences outside the grammar (everyday speech near a robot, and near misses of real commands).
inline const std::vector<std::string>& out_of_grammar() {
  static const std::vector<std::string> v = {
      "what time is it",         "open the door please",     "bring me a cup of coffee", "the weather is nice today",
      "where are my keys",       "turn on the light",        "call my mother",           "play some music",
      "how are you doing",       "good morning everyone",    "I am going home now",      "put the red block on the table",
      "can you hear me",         "let's have lunch",         "the meeting starts at ten", "this is a very long sentence about nothing",
      "close the window",        "pick up the cup",          "do you like pizza",        "what is your name",
      "show me the kitchen",     "write a letter to anna",   "the cat is sleeping",      "thank you very much",
  };
  return v;
}

}  // namespace lfd::test
