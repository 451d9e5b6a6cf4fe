// Speech recognition on real audio synthesized at test time with espeak-ng: every sentence the command
// grammar accepts, three US voices, two speeds, a noise floor at 20-30 dB SNR; out-of-grammar speech;
// the fast "stop"; streaming with timed results; WAV input.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/error.hpp"
#include "speech/corpus.hpp"

using namespace lfd;
using namespace lfd::server;
using namespace lfd::test;

namespace {

const CommandGrammar& grammar() {
  static const CommandGrammar g(load_config().objects);
  return g;
}

// The grammar's result for a recording: the non-keyword hypotheses joined.
std::string text_of(const std::vector<Hypothesis>& hs) {
  std::string t;
  for (const auto& h : hs)
    if (!h.keyword && !h.rejected()) t += (t.empty() ? "" : " ") + h.text;
  return t;
}

bool heard_stop(const std::vector<Hypothesis>& hs) {
  return std::any_of(hs.begin(), hs.end(), [](const Hypothesis& h) { return h.keyword; });
}

// Run f(i) for i in [0, n) on two threads, each with its own recogniser.
template <class F>
void in_parallel(size_t n, F f) {
  std::atomic<size_t> next{0};
  auto work = [&] {
    SphinxRecognizer rec(grammar().jsgf());
    for (size_t i; (i = next++) < n;) f(rec, i);
  };
  std::thread other(work);
  work();
  other.join();
}

}  // namespace

TEST(Speech, EveryGrammarSentenceThreeVoicesTwoSpeedsWithNoise) {
  const auto& sentences = grammar().sentences();
  ASSERT_GE(sentences.size(), 70u);
  struct Case {
    std::string sentence, voice;
    int wpm;
  };
  std::vector<Case> cases;
  for (const auto& s : sentences)
    for (const auto& v : us_voices())
      for (int wpm : {140, 175}) cases.push_back({s, v, wpm});
  std::mutex mu;
  std::vector<std::string> errors;
  in_parallel(cases.size(), [&](SphinxRecognizer& rec, size_t i) {
    const Utterance u = make_utterance(cases[i].sentence, cases[i].voice, cases[i].wpm, static_cast<unsigned>(1000 + i));
    const auto hs = rec.recognize(u.audio);
    std::string got = text_of(hs);
    // "stop" is the keyword path's: the grammar may leave it to the spotter.
    if (cases[i].sentence == "stop" && got.empty() && heard_stop(hs)) got = "stop";
    if (CommandGrammar::normalise(got) != CommandGrammar::normalise(cases[i].sentence)) {
      std::lock_guard<std::mutex> lock(mu);
      std::string heard;
      for (const auto& h : hs) heard += "[" + h.heard + (h.rejected() ? " (rejected, margin " + std::to_string(h.margin) + ")" : "") + "]";
      errors.push_back("\"" + cases[i].sentence + "\" " + cases[i].voice + " " + std::to_string(cases[i].wpm) + " wpm, " +
                       std::to_string(u.snr_db).substr(0, 4) + " dB: got \"" + got + "\" " + heard);
    }
  });
  const double accuracy = 1.0 - static_cast<double>(errors.size()) / cases.size();
  std::printf("sentence accuracy %.2f %% (%zu errors of %zu utterances, %zu sentences)\n", 100 * accuracy, errors.size(), cases.size(), sentences.size());
  for (const auto& e : errors) std::printf("  %s\n", e.c_str());
  EXPECT_GE(accuracy, 0.98);
}

TEST(Speech, OutOfGrammarSpeechIsRejected) {
  const auto& sentences = out_of_grammar();
  ASSERT_GE(sentences.size(), 20u);
  struct Case {
    std::string sentence, voice;
  };
  std::vector<Case> cases;
  for (const auto& s : sentences)
    for (const auto& v : us_voices()) cases.push_back({s, v});
  std::mutex mu;
  std::vector<std::string> accepted;
  in_parallel(cases.size(), [&](SphinxRecognizer& rec, size_t i) {
    const Utterance u = make_utterance(cases[i].sentence, cases[i].voice, 150, static_cast<unsigned>(5000 + i));
    const std::string got = text_of(rec.recognize(u.audio));
    if (!got.empty()) {
      std::lock_guard<std::mutex> lock(mu);
      accepted.push_back("\"" + cases[i].sentence + "\" " + cases[i].voice + " -> \"" + got + "\"");
    }
  });
  const double rejected = 1.0 - static_cast<double>(accepted.size()) / cases.size();
  std::printf("out of grammar: %.1f %% rejected (%zu of %zu taken for a command)\n", 100 * rejected, accepted.size(), cases.size());
  for (const auto& a : accepted) std::printf("  %s\n", a.c_str());
  EXPECT_GE(rejected, 0.90);
}

TEST(Speech, StreamingGivesTimedUtterancesAndStopAtOnce) {
  SphinxRecognizer rec(grammar().jsgf());
  // "start demonstration", a pause, "stop", a pause, "imitate": in one stream, fed in 20 ms chunks as a
  // browser sends them.
  const Utterance a = make_utterance("start demonstration", "en-us", 160, 1, 0.5, 1.0);
  const Utterance b = make_utterance("stop", "en-us+m3", 160, 2, 0.0, 1.0);
  const Utterance c = make_utterance("imitate", "en-us+f3", 160, 3, 0.0, 1.0);
  std::vector<int16_t> s = a.audio.samples;
  const double b0 = static_cast<double>(s.size()) / kSpeechRate;
  s.insert(s.end(), b.audio.samples.begin(), b.audio.samples.end());
  const double c0 = static_cast<double>(s.size()) / kSpeechRate;
  s.insert(s.end(), c.audio.samples.begin(), c.audio.samples.end());
  rec.reset();
  struct Got {
    Hypothesis h;
    double known_at;  // s of audio fed when it was reported
  };
  std::vector<Got> got;
  for (size_t off = 0; off < s.size(); off += 320) {
    const size_t n = std::min<size_t>(320, s.size() - off);
    for (auto& h : rec.feed(s.data() + off, n)) got.push_back({h, static_cast<double>(off + n) / kSpeechRate});
  }
  for (auto& h : rec.finish()) got.push_back({h, static_cast<double>(s.size()) / kSpeechRate});
  std::vector<Got> utterances, keywords;
  for (const auto& g : got) (g.h.keyword ? keywords : utterances).push_back(g);
  ASSERT_EQ(utterances.size(), 3u);
  EXPECT_EQ(utterances[0].h.text, "start demonstration");
  EXPECT_EQ(utterances[1].h.text, "stop") << utterances[1].h.heard << " margin " << utterances[1].h.margin;
  EXPECT_EQ(utterances[2].h.text, "imitate");
  // Each utterance's start and end are where its voice is (within 0.15 s), and it is reported within
  // 0.35 s of its end (the end-of-speech silence plus the decode).
  const double starts[3] = {a.speech_start, b0 + b.speech_start, c0 + c.speech_start};
  const double ends[3] = {a.speech_end, b0 + b.speech_end, c0 + c.speech_end};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(utterances[i].h.start, starts[i], 0.15) << i;
    EXPECT_NEAR(utterances[i].h.end, ends[i], 0.15) << i;
    EXPECT_LE(utterances[i].known_at - ends[i], 0.35) << i;
  }
  // "stop" is spotted once, with its onset, before the grammar's result for it.
  for (const auto& k : keywords) std::printf("keyword at %.2f s (known at %.2f s)\n", k.h.start, k.known_at);
  ASSERT_EQ(keywords.size(), 1u);
  EXPECT_NEAR(keywords[0].h.start, starts[1], 0.15);
  EXPECT_LT(keywords[0].known_at, utterances[1].known_at);
  std::printf("\"stop\": onset %.2f s, spotted after %.2f s of audio (grammar result at %.2f s); utterance ends at %.2f s\n",
              starts[1], keywords[0].known_at, utterances[1].known_at, ends[1]);
}

TEST(Speech, WavFilesInAnyCommonFormat) {
  const Utterance u = make_utterance("pay attention", "en-us", 160, 9);
  // 16 kHz mono round trip, and 44.1 kHz as a browser or a recorder writes it.
  const Audio back = parse_wav(wav_bytes(u.audio));
  EXPECT_EQ(back.rate, kSpeechRate);
  EXPECT_EQ(back.samples, u.audio.samples);
  SphinxRecognizer rec(grammar().jsgf());
  EXPECT_EQ(text_of(rec.recognize(parse_wav(wav_bytes(resample(u.audio, 44100))))), "pay attention");
  EXPECT_THROW((void)parse_wav("RIFF....WAVEjunk"), Error);
  EXPECT_THROW((void)parse_wav("not a wav"), Error);
  EXPECT_THROW((void)parse_wav(std::string()), Error);
  // Silence and noise alone are no command.
  EXPECT_EQ(text_of(rec.recognize(add_noise({kSpeechRate, std::vector<int16_t>(3 * kSpeechRate, 0)}, 25, 3))), "");
}
