#include <filesystem>
// Speech recognition on real audio synthesized at test time with espeak-ng: every sentence the command
// grammar accepts, three US voices, two speeds, a noise floor at 20-30 dB SNR; out-of-grammar speech;
// the fast "stop"; streaming with timed results; WAV input.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/error.hpp"
#include "lfd/server/dictation.hpp"
#include "lfd/server/http.hpp"
#include "lfd/server/recognizer_process.hpp"
#include "server/client.hpp"
#include "server/running.hpp"
#include "scratch.hpp"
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

// The results of a recording other than the spotter's and the voice detector's (the grammar's, judged).
std::vector<Hypothesis> results(SphinxRecognizer& r, const Audio& a) {
  std::vector<Hypothesis> out;
  for (const auto& h : r.recognize(a))
    if (!h.keyword && !h.onset) out.push_back(h);
  return out;
}

// The real clip whose path holds `name`, and its audio (throw when the recordings are missing).
std::vector<Clip>::const_iterator find_clip(const std::vector<Clip>& clips, const std::string& name) {
  const auto at = std::find_if(clips.begin(), clips.end(), [&](const Clip& c) { return c.file.find(name) != std::string::npos; });
  if (at == clips.end()) throw std::runtime_error("the real recordings are missing from " + real_speech_dir());
  return at;
}
Audio clip_audio(const std::vector<Clip>& clips, const std::string& name) { return find_clip(clips, name)->audio; }

bool heard_stop(const std::vector<Hypothesis>& hs) {
  return std::any_of(hs.begin(), hs.end(), [](const Hypothesis& h) { return h.keyword; });
}

// Run f(i) for i in [0, n) in order on one recogniser: the model's cepstral normalisation carries from
// one utterance to the next, so a fixed order makes the figures repeatable (two threads sharing the
// cases varied them by two utterances from run to run).
// Audio on a dictation stream as the dashboard sends it: 20 ms binary frames.
void send_audio(WsClient& c, const Audio& a) {
  c.ws.binary(true);
  for (size_t off = 0; off < a.samples.size(); off += 320)
    c.ws.write(net::buffer(a.samples.data() + off, std::min<size_t>(320, a.samples.size() - off) * 2));
}

template <class F>
void in_order(size_t n, F f) {
  SphinxRecognizer rec(grammar());
  for (size_t i = 0; i < n; ++i) f(rec, i);
}

}  // namespace

TEST(Speech, EveryGrammarSentenceThreeVoicesTwoSpeedsWithNoise) {
  const auto& sentences = grammar().sentences();
  ASSERT_GE(sentences.size(), 70u);
  struct Case {
    std::string sentence, voice;
    int wpm;
  };
  // Every sentence by every voice, at one of the two speeds (alternating over sentences and voices: each
  // voice says half the sentences at each speed). Both speeds for every pair is the benchmark's corpus:
  // build/lfd-tune-speech --set in.
  std::vector<Case> cases;
  for (size_t i = 0; i < sentences.size(); ++i)
    for (size_t v = 0; v < us_voices().size(); ++v) cases.push_back({sentences[i], us_voices()[v], (i + v) % 2 ? 175 : 140});
  std::mutex mu;
  std::vector<std::string> errors;
  size_t right_asked = 0, wrong_asked = 0, wrong_done = 0;  // results asked about ("Did you say ...?") and not
  in_order(cases.size(), [&](SphinxRecognizer& rec, size_t i) {
    const Utterance u = make_utterance(cases[i].sentence, cases[i].voice, cases[i].wpm, static_cast<unsigned>(1000 + i));
    const auto hs = rec.recognize(u.audio);
    std::string got = text_of(hs);
    // "stop" is the keyword path's: the grammar may leave it to the spotter.
    if (cases[i].sentence == "stop" && got.empty() && heard_stop(hs)) got = "stop";
    const bool asked = std::any_of(hs.begin(), hs.end(), [](const Hypothesis& h) { return h.ask; });
    const bool right = CommandGrammar::normalise(got) == CommandGrammar::normalise(cases[i].sentence);
    if (right && asked) ++right_asked;
    if (!right && !got.empty()) ++(asked ? wrong_asked : wrong_done);
    if (!right) {
      std::lock_guard<std::mutex> lock(mu);
      std::string heard;
      for (const auto& h : hs) heard += "[" + h.heard + (h.rejected() ? " (rejected, margin " + std::to_string(h.margin) + ", phone errors " + std::to_string(h.phone_errors) + ")" : "") + "]";
      errors.push_back("\"" + cases[i].sentence + "\" " + cases[i].voice + " " + std::to_string(cases[i].wpm) + " wpm, " +
                       std::to_string(u.snr_db).substr(0, 4) + " dB: got \"" + got + "\" " + heard);
    }
  });
  const double accuracy = 1.0 - static_cast<double>(errors.size()) / cases.size();
  std::printf("sentence accuracy %.2f %% (%zu errors of %zu utterances, %zu sentences)\n", 100 * accuracy, errors.size(), cases.size(), sentences.size());
  for (const auto& e : errors) std::printf("  %s\n", e.c_str());
  // The issue's target. Measured 98.35 % (9 errors of 546, all rejections, with 600 out-of-grammar words
  // in the verifier, 2026-12-24); 98.2 % (10 errors of 546 with the naming sentences, 2026-12-21; 16 of
  // 876 on the earlier corpus of both speeds per voice, the README's figures; the thresholds were
  // calibrated on other voices and sentences with build/lfd-tune-speech --calibration, where it is
  // 98.8 %): en-us+f3's "move/turn ... left/right" and one-word commands ("no", "yes") are still
  // rejected now and then. The margin is thin: the same test with the utterances synthesized in another
  // order (espeak-ng's output depends on what it spoke before) and decoded on two recognisers gave 97.7 %.
  EXPECT_GE(accuracy, 0.98);
  // A wrong command is asked about when the verifier heard another (SphinxOptions::RiskRule::
  // ask_when_heard_otherwise); a right one seldom is. Measured: 4 right results asked of 546 (3 of 876 before), the one
  // wrong command done (the verifier heard it the same way); on the held-out en-us+f1 (build/lfd-tune-speech
  // --set in --voices en-us+f1): 26 of its 49 wrong commands asked about, 2 of its 237 right ones.
  std::printf("asked about: %zu right results, %zu wrong; wrong commands done: %zu\n", right_asked, wrong_asked, wrong_done);
  EXPECT_LE(right_asked, cases.size() / 100) << "needless questions";
  EXPECT_LE(wrong_done, 2u) << "wrong commands done without asking";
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
  in_order(cases.size(), [&](SphinxRecognizer& rec, size_t i) {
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
  EXPECT_GE(rejected, 0.90);  // measured 91.7 %, 6 of 72 (the README's list; 97.9 % on the calibration sentences)
}

// Recordings of real people (tests/data/speech-commands-dev: Speech Commands v0.02 test clips, CC BY
// 4.0, see its README): 1-second clips of one word each, many speakers on their own microphones. The
// figures are the README's (speech section); the issue's targets are higher and not met (see there).
// The word classifier's networks (server/speech: openWakeWord's feature models, rewritten for OpenCV 4.6's
// importer) give what the original ONNX graphs give: reference values from the graphs evaluated operator by
// operator in numpy (Debian's python3-onnx for the graphs; the clip's 16-bit samples as floats, as
// openWakeWord feeds them): the first 8 of the 96 numbers of each of the clip's three windows and their sum.
TEST(Speech, TheWordClassifiersNetworksGiveTheReferenceEmbeddings) {
  const std::vector<Clip> clips = real_clips();
  const auto at = find_clip(clips, "/yes/022cd682_nohash_0.wav");
  WordClassifier words = WordClassifier::features_only(default_word_model_dir());
  const auto e = words.embeddings(at->audio.samples.data(), at->audio.samples.size());
  const std::vector<std::array<double, 8>> first = {{4.35898, 34.1883, -5.09935, 3.88718, 29.3208, 6.82732, 5.86087, 0.543029},
                                                    {3.17938, 23.6136, 1.08111, 3.9293, 20.984, 22.1205, -1.17211, -0.160326},
                                                    {-6.24886, 16.8801, 2.50948, 10.6752, 9.06811, 35.4734, -1.29832, -1.01515}};
  const std::array<double, 3> sums = {251.423, 241.983, 236.535};
  ASSERT_EQ(e.size(), 3u);  // 97 frames of 10 ms: windows of 76 every 8
  for (size_t w = 0; w < 3; ++w) {
    for (size_t i = 0; i < 8; ++i) EXPECT_NEAR(e[w][i], first[w][i], 1e-3) << "window " << w << ", number " << i;
    double sum = 0;
    for (float x : e[w]) sum += x;
    EXPECT_NEAR(sum, sums[w], 0.01) << "window " << w;
  }
  // The features are the windows' maxima and means.
  const auto f = words.features(at->audio.samples.data(), at->audio.samples.size());
  ASSERT_EQ(f.size(), kWordFeatures);
  EXPECT_FLOAT_EQ(f[1], std::max({e[0][1], e[1][1], e[2][1]}));
  EXPECT_NEAR(f[96 + 2], (e[0][2] + e[1][2] + e[2][2]) / 3, 1e-4);
  // Too short for one STFT frame: nothing; shorter than a window: padded to one.
  EXPECT_TRUE(words.features(at->audio.samples.data(), 400).empty());
  EXPECT_EQ(words.embeddings(at->audio.samples.data(), 8000).size(), 1u);
}

// with_floor_padding: the stretch unchanged between two pads of noise at its own floor (its quietest 50 ms,
// around its mean: a microphone's DC offset is kept), the same samples for the same audio.
// The word classifier's training also hears each clip played otherwise (lfd-tune-speech --augment): faster
// or slower (linear interpolation: a ramp stays a ramp, the length scales by 1/f) and over another clip's
// noise at a given ratio of RMS.
TEST(Speech, ClipsPlayedOtherwiseForTrainingAreWhatTheySay) {
  Audio ramp{kSpeechRate, std::vector<int16_t>(1001)};
  for (size_t i = 0; i < ramp.samples.size(); ++i) ramp.samples[i] = static_cast<int16_t>(10 * i);
  const Audio fast = with_speed(ramp, 1.25), slow = with_speed(ramp, 0.8);
  EXPECT_EQ(fast.samples.size(), 801u);  // t = 0, 1.25, ..., 1000
  EXPECT_EQ(slow.samples.size(), 1251u);
  for (size_t i = 0; i < fast.samples.size(); ++i) EXPECT_NEAR(fast.samples[i], 12.5 * static_cast<double>(i), 0.51) << i;
  for (size_t i = 0; i < slow.samples.size(); ++i) EXPECT_NEAR(slow.samples[i], 8.0 * static_cast<double>(i), 0.51) << i;
  Audio tone{kSpeechRate, std::vector<int16_t>(16000)}, hum{kSpeechRate, std::vector<int16_t>(400)};
  for (size_t i = 0; i < tone.samples.size(); ++i) tone.samples[i] = static_cast<int16_t>(std::lround(1000 * std::sin(0.05 * static_cast<double>(i))));
  for (size_t i = 0; i < hum.samples.size(); ++i) hum.samples[i] = (i % 2) ? 300 : -300;  // looped under the tone
  const Audio mixed = with_noise(tone, hum, 20);
  ASSERT_EQ(mixed.samples.size(), tone.samples.size());
  double e_tone = 0, e_added = 0;
  for (size_t i = 0; i < tone.samples.size(); ++i) {
    const double d = mixed.samples[i] - tone.samples[i];
    e_tone += static_cast<double>(tone.samples[i]) * tone.samples[i];
    e_added += d * d;
    EXPECT_NEAR(d, (i % 2 ? 1 : -1) * 70.71, 1.0) << i;  // the tone's RMS (1000/sqrt 2) 20 dB down
  }
  EXPECT_NEAR(10 * std::log10(e_tone / e_added), 20.0, 0.1);
}

TEST(Speech, TheClassifiersAudioIsPaddedWithItsOwnFloor) {
  std::vector<int16_t> a(16000);
  std::mt19937 rng(3);
  std::normal_distribution<double> quiet(1200, 20), loud(1200, 3000);  // a DC offset of 1200
  for (size_t i = 0; i < a.size(); ++i) a[i] = static_cast<int16_t>(std::lround(i >= 8000 && i < 12000 ? loud(rng) : quiet(rng)));
  const std::vector<int16_t> p = with_floor_padding(a.data(), a.size(), 0.5);
  ASSERT_EQ(p.size(), a.size() + 16000u);
  EXPECT_TRUE(std::equal(a.begin(), a.end(), p.begin() + 8000));
  double stretch_mean = 0;
  for (int16_t x : a) stretch_mean += x;
  stretch_mean /= static_cast<double>(a.size());
  for (size_t from : {size_t{0}, size_t{24000}}) {
    double mean = 0, var = 0;
    for (size_t i = from; i < from + 8000; ++i) mean += p[i];
    mean /= 8000;
    for (size_t i = from; i < from + 8000; ++i) var += (p[i] - mean) * (p[i] - mean);
    EXPECT_NEAR(mean, stretch_mean, 2) << "the stretch's mean";
    EXPECT_NEAR(std::sqrt(var / 8000), 20, 4) << "the floor, not the loud part's level";
  }
  EXPECT_EQ(with_floor_padding(a.data(), a.size(), 0.5), p) << "seeded";
  EXPECT_EQ(with_floor_padding(a.data(), a.size(), 0).size(), a.size());
  EXPECT_EQ(with_floor_padding(nullptr, 0, 0.25), std::vector<int16_t>(8000, 0)) << "nothing: digital silence around it";
}

// train_word_model fits the regression it describes: on separable features the classes come out right, and
// the JSON form reads back to the same probabilities; a malformed model is refused with what is wrong.
TEST(Speech, TheWordModelIsALogisticRegressionThatReadsBack) {
  std::vector<WordSample> samples;
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0, 0.3f);
  for (int label = 0; label < 4; ++label)
    for (int i = 0; i < 20; ++i) {
      WordSample s;
      s.label = label;
      s.features.assign(kWordFeatures, 0);
      for (auto& x : s.features) x = noise(rng);
      s.features[static_cast<size_t>(label)] += 2;  // class k: feature k high
      samples.push_back(s);
    }
  const WordModel m = train_word_model(samples);
  for (const auto& s : samples) {
    const auto p = word_probabilities(m, s.features);
    EXPECT_EQ(std::max_element(p.begin(), p.end()) - p.begin(), s.label);
    EXPECT_NEAR(p[0] + p[1] + p[2] + p[3], 1.0, 1e-12);
  }
  const WordModel back = word_model_from_json(nlohmann::json::parse(word_model_json(m).dump()));
  const auto a = word_probabilities(m, samples[3].features), b = word_probabilities(back, samples[3].features);
  for (size_t c = 0; c < 4; ++c) EXPECT_NEAR(a[c], b[c], 1e-9);
  nlohmann::json bad = word_model_json(m);
  bad["bias"] = {1, 2};
  try {
    (void)word_model_from_json(bad);
    ADD_FAILURE() << "a model with 2 biases was taken";
  } catch (const lfd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"bias\""), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)train_word_model({}), lfd::Error);
}

TEST(Speech, RealPeopleRecordings) {
  const std::vector<Clip> clips = real_clips();
  ASSERT_GE(clips.size(), 300u) << "the real recordings are missing from " << real_speech_dir();
  SphinxRecognizer rec(grammar());
  RealScore score;
  for (const Clip& c : clips) score.add(c, rec.recognize(c.audio), grammar());
  for (const auto& n : score.notes) std::printf("  %s\n", n.c_str());
  std::printf("%s\n", score.summary().c_str());
  EXPECT_EQ(score.clips["stop"], 35);
  // With the word classifier, whose model was trained on these very clips, each also played faster, slower
  // and over noise (server/speech/word_classifier.json; cross-validated by speaker, models that had not heard
  // the clip's speaker: 34, 40, 46, 10 taken, 0 moving or confirming, server/speech/README.md). Trained on the
  // clips as recorded and "yes" at 0.9: 34, 40, 48 (cross-validated 33, 38, 46, 10, 0). Before it hears each
  // stretch padded too and a stream's end: 34, 36, 47 (cross-validated 33, 35, 46, 9, 0); before it: 32, 31,
  // 41, 10, 1 (these clips' figures move by 1-3 with any small change of the decoders, see the README).
  EXPECT_GE(score.recalled["stop"], 35);  // 100 % (grammar, spotter or classifier; the spotter alone 30)
  EXPECT_GE(score.recalled["yes"], 40);   // of 41: 97.6 %
  EXPECT_GE(score.recalled["no"], 48);    // of 51: 94.1 %
  EXPECT_EQ(score.non_command, 214);
  EXPECT_LE(score.any_command, 10);           // 4.7 %: "stop" 8 times ("up" four times, "off" three times, "house"), "no" ("learn"), "move left"
  EXPECT_LE(score.moving_or_confirming, 1);   // 0.5 %: a "left" after a pause as "move left" ("happy" as "half speed" is vetoed by
                                              // "happy", one of the verifier's 600 out-of-grammar words; it was not among 300)
  EXPECT_EQ(score.taken["_silence_"], 0);     // background noise is never a command
}

// RiskRule::accept_when_verified: a result the verifier (the utterance decoded again on its own mean, among
// 600 out-of-grammar words) heard as the very same words is accepted whatever its margin, but not a command
// that moves the robot. Real clips as lfd-tune-speech --real default --gain DB plays them: a "no" 20 dB
// quieter whose margin the rule rejects.
TEST(Speech, AResultTheVerifierHeardAlikeIsTakenUnlessItMoves) {
  const std::vector<Clip> clips = real_clips();
  const auto at = find_clip(clips, "/no/5f449e17_nohash_0.wav"), moving_clip = find_clip(clips, "/right/fdb5155e_nohash_2.wav");
  const Audio no = with_gain(at->audio, -20, 1.5, 301), right = with_gain(moving_clip->audio, 10, 1.5, 301);
  SphinxOptions margin_only, no_words;
  no_words.word_model_dir.clear();  // the rule alone, without the word classifier
  margin_only.word_model_dir.clear();
  for (auto& rule : margin_only.by_risk) rule.accept_when_verified = false;
  SphinxRecognizer plain(grammar(), margin_only), agreeing(grammar(), no_words);
  // The front end's noise estimate carries over from stream to stream: the three clips before it in that
  // run first (alone, after the warm-up, the clip scores a margin of 10 and is accepted by the rule).
  ASSERT_GE(at - clips.begin(), 3);
  for (auto c = at - 3; c != at; ++c)
    for (SphinxRecognizer* r : {&plain, &agreeing}) (void)r->recognize(with_gain(c->audio, -20, 1.5, 301));
  const auto before = results(plain, no), after = results(agreeing, no);
  ASSERT_EQ(before.size(), 1u);
  EXPECT_EQ(before[0].heard, "no");
  EXPECT_EQ(before[0].verified, "no");
  EXPECT_TRUE(before[0].rejected()) << "margin " << before[0].margin << ", phone errors " << before[0].phone_errors;
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(after[0].text, "no");
  EXPECT_DOUBLE_EQ(after[0].margin, before[0].margin);  // the same decode, judged otherwise
  // Not for a command that moves the robot or teaches: the verifier heard a "right" 10 dB louder as "move
  // right" in lfd-tune-speech's run of every clip (here, alone, as "right": it is rejected all the same).
  // The rule itself: a moving or teaching result heard alike is judged by its margin alone.
  const SphinxOptions defaults;
  for (Risk r : {Risk::moves, Risk::teaches}) EXPECT_FALSE(defaults.accepts(r, -50, 40, 1.0, false, true));
  for (Risk r : {Risk::halts, Risk::confirms, Risk::harmless}) EXPECT_TRUE(defaults.accepts(r, -50, 40, 1.0, true, true));
  for (const auto& h : results(agreeing, right)) EXPECT_TRUE(h.rejected()) << h.heard << " taken for a \"right\"";
}

// RiskRule::accept_verified_alone: real clips the grammar decoder heard no word in (its search ended in no
// whole sentence) while the verifier, among 600 out-of-grammar words, heard the one-word command said.
TEST(Speech, AWordTheGrammarHeardNothingInIsTheOneWordCommandTheVerifierHeard) {
  const std::vector<Clip> clips = real_clips();
  auto clip = [&](const std::string& name) { return clip_audio(clips, name); };
  SphinxOptions without, no_words;
  no_words.word_model_dir.clear();  // the rule alone, without the word classifier
  without.word_model_dir.clear();
  for (auto& rule : without.by_risk) rule.accept_verified_alone = false;
  SphinxRecognizer bare(grammar(), without), with(grammar(), no_words);
  for (const auto& [file, word] : std::vector<std::pair<std::string, std::string>>{{"/yes/af7a8296_nohash_3.wav", "yes"}, {"/no/0c40e715_nohash_0.wav", "no"}}) {
    const Audio a = clip(file);
    EXPECT_TRUE(results(bare, a).empty()) << file << ": the grammar decoder heard a word after all";
    const auto hs = results(with, a);
    ASSERT_EQ(hs.size(), 1u) << file;
    EXPECT_EQ(hs[0].text, word) << file;
    EXPECT_EQ(hs[0].heard, "") << file;  // the grammar's: nothing
    EXPECT_EQ(hs[0].verified, word) << file;
    EXPECT_LE(hs[0].phone_errors, SphinxOptions{}.max_phone_errors) << file;
    EXPECT_GT(hs[0].end, hs[0].start) << file;
  }
  // Not for a command that moves the robot or teaches (one-word ones: "continue", "imitate"): as accept_when_verified.
  const SphinxOptions defaults;
  for (Risk r : {Risk::moves, Risk::teaches}) EXPECT_FALSE(defaults.by_risk[static_cast<size_t>(r)].accept_verified_alone);
  for (Risk r : {Risk::halts, Risk::confirms, Risk::harmless}) EXPECT_TRUE(defaults.by_risk[static_cast<size_t>(r)].accept_verified_alone);
}

// RiskRule::word_threshold: real clips the decoders did not accept (nothing heard, or a rejected result)
// that the word classifier heard as the one-word command said, surely enough for its class.
TEST(Speech, AShortUtteranceTheDecodersMissedIsTheWordTheClassifierHeard) {
  const std::vector<Clip> clips = real_clips();
  auto clip = [&](const std::string& name) { return clip_audio(clips, name); };
  SphinxOptions without;
  without.word_model_dir.clear();
  SphinxRecognizer bare(grammar(), without), with(grammar());
  for (const auto& [file, word] : std::vector<std::pair<std::string, std::string>>{
           {"/yes/ea37ca08_nohash_0.wav", "yes"}, {"/no/03401e93_nohash_3.wav", "no"}, {"/stop/9a356ab9_nohash_0.wav", "stop"}}) {
    const Audio a = clip(file);
    for (const auto& h : results(bare, a)) EXPECT_TRUE(h.rejected()) << file << ": the decoders took \"" << h.text << "\" after all";
    const auto hs = results(with, a);
    ASSERT_EQ(hs.size(), 1u) << file;
    EXPECT_EQ(hs[0].text, word) << file;
    EXPECT_EQ(hs[0].classified, word) << file;
    EXPECT_GE(hs[0].classified_p, SphinxOptions{}.by_risk[static_cast<size_t>(hs[0].risk)].word_threshold) << file;
    EXPECT_GT(hs[0].end, hs[0].start) << file;
  }
  // Never a command that moves the robot or teaches (the classifier knows stop, yes and no only), and
  // every class that takes it needs more than even odds.
  const SphinxOptions defaults;
  for (Risk r : {Risk::moves, Risk::teaches}) EXPECT_GT(defaults.by_risk[static_cast<size_t>(r)].word_threshold, 1.0);
  for (Risk r : {Risk::halts, Risk::confirms, Risk::harmless}) EXPECT_GT(defaults.by_risk[static_cast<size_t>(r)].word_threshold, 0.5);
  // A hypothesis carries the classifier's opinion across the recogniser's process boundary.
  Hypothesis h;
  h.classified = "no";
  h.classified_p = 0.97;
  const Hypothesis back = hypothesis_from_json(hypothesis_json(h));
  EXPECT_EQ(back.classified, "no");
  EXPECT_DOUBLE_EQ(back.classified_p, 0.97);
}

// RiskRule::word_threshold_heard: the classifier's word needs less when the grammar decoder's own rejected
// result was that very word (two acoustic models agreeing). A real "stop" whose clip ends 0.19 s after the
// voice begins: the grammar decoder heard "stop" and rejected it, the classifier gives "stop" less than
// word_threshold; taken by the lower threshold, and without it not.
TEST(Speech, TheClassifiersWordIsTakenSurerWhenTheGrammarDecoderHeardItToo) {
  const std::vector<Clip> clips = real_clips();
  const auto at = find_clip(clips, "/stop/5f01c798_nohash_0.wav");
  const Audio& a = at->audio;
  SphinxOptions alone;
  for (auto& rule : alone.by_risk) rule.word_threshold_heard = 2;
  SphinxRecognizer agreeing(grammar()), classifier_alone(grammar(), alone);
  // The front end's noise estimate carries over from stream to stream: the three clips before it in
  // lfd-tune-speech's run first (a fresh recogniser's classifier gives it 0.74).
  ASSERT_GE(at - clips.begin(), 3);
  for (auto c = at - 3; c != at; ++c)
    for (SphinxRecognizer* r : {&agreeing, &classifier_alone}) (void)r->recognize(c->audio);
  const SphinxOptions defaults;
  const SphinxOptions::RiskRule& halts = defaults.by_risk[static_cast<size_t>(Risk::halts)];
  const auto hs = results(agreeing, a);
  ASSERT_EQ(hs.size(), 1u);
  EXPECT_EQ(hs[0].text, "stop");
  EXPECT_EQ(hs[0].heard, "stop");
  EXPECT_EQ(hs[0].classified, "stop");
  EXPECT_GE(hs[0].classified_p, halts.word_threshold_heard);
  EXPECT_LT(hs[0].classified_p, halts.word_threshold) << "the classifier alone takes it: no clip for the rule";
  const auto without = results(classifier_alone, a);
  ASSERT_EQ(without.size(), 1u);
  EXPECT_TRUE(without[0].rejected()) << without[0].text;
  EXPECT_EQ(without[0].heard, "stop");
  EXPECT_DOUBLE_EQ(without[0].classified_p, hs[0].classified_p);  // the same opinion, judged otherwise
  // Not for moving or teaching commands (never the classifier's), nor for "no": the grammar decoder's "no"
  // is where much that is not a command ends (70 of the 76 rejected results it gave as "no" on the real
  // clips, cross-validated, were not a "no").
  for (Risk r : {Risk::moves, Risk::teaches, Risk::harmless}) EXPECT_GT(defaults.by_risk[static_cast<size_t>(r)].word_threshold_heard, 1.0);
  for (Risk r : {Risk::halts, Risk::confirms}) EXPECT_GT(defaults.by_risk[static_cast<size_t>(r)].word_threshold_heard, 0.5);
}

// RiskRule::min_frames_per_phone: a moving command whose words span fewer frames than a person could say
// them in is not believed. A real "right" on a microphone 10 dB quieter, as lfd-tune-speech --real default
// --gain -10 plays it: the grammar decoder and the verifier both heard "move right", in about 0.26 s.
TEST(Speech, AMovingCommandSaidFasterThanAPersonCanIsNotBelieved) {
  const std::vector<Clip> clips = real_clips();
  const auto at = find_clip(clips, "/right/fdb5155e_nohash_0.wav");
  SphinxOptions no_floor;
  for (auto& rule : no_floor.by_risk) rule.min_frames_per_phone = 0;
  SphinxRecognizer floored(grammar()), unfloored(grammar(), no_floor);
  // The front end's noise estimate carries over from stream to stream: the three clips before it in that
  // run first.
  ASSERT_GE(at - clips.begin(), 3);
  for (auto c = at - 3; c != at; ++c)
    for (SphinxRecognizer* r : {&floored, &unfloored}) (void)r->recognize(with_gain(c->audio, -10, 1.5, 301));
  const Audio right = with_gain(at->audio, -10, 1.5, 301);
  const SphinxOptions defaults;
  const double floor = defaults.by_risk[static_cast<size_t>(Risk::moves)].min_frames_per_phone;
  const auto without = results(unfloored, right);
  ASSERT_EQ(without.size(), 1u);
  EXPECT_EQ(without[0].text, "move right") << "taken without the floor: the clip shows the rule at work";
  EXPECT_EQ(without[0].verified, "move right");
  EXPECT_LT(without[0].frames, floor * 6);  // M UW V R AY T
  const auto with = results(floored, right);
  ASSERT_EQ(with.size(), 1u);
  EXPECT_EQ(with[0].heard, "move right");
  EXPECT_TRUE(with[0].rejected()) << "a \"right\" taken as \"move right\" in " << with[0].frames << " frames";
  EXPECT_EQ(with[0].frames, without[0].frames);  // the same decode, judged otherwise
  // The rule itself, exactly at the floor: 5.5 frames a phone for moving and teaching commands, whatever
  // their margin; none for "stop", "yes", "no" (espeak-ng's commands span 6.8 and more).
  EXPECT_DOUBLE_EQ(floor, 5.5);
  for (Risk r : {Risk::moves, Risk::teaches}) {
    EXPECT_TRUE(defaults.accepts(r, 50, 33, 0.5, false, false, 6)) << risk_name(r);
    EXPECT_FALSE(defaults.accepts(r, 50, 32, 0.5, false, false, 6)) << risk_name(r);
    EXPECT_TRUE(defaults.accepts(r, 50, 32, 0.5, false, false, 0)) << "no pronunciation known: no floor";
  }
  for (Risk r : {Risk::halts, Risk::confirms, Risk::harmless}) EXPECT_TRUE(defaults.accepts(r, 50, 3, 0.5, false, false, 3)) << risk_name(r);
}

// A stream that ends with no utterance open in its last seconds: the word classifier hears its end (a word
// cut off by the end before the voice detector's 10 frames), as it hears an utterance, twice (as it is and
// padded with its floor). A stream whose last utterance ended within them: not. Background noise is never a
// command.
TEST(Speech, TheStreamsEndIsTheClassifiersWhenNoUtteranceWasOpen) {
  size_t heard = 0;
  SphinxOptions counting;
  counting.word_features_sink = [&](const std::vector<float>& f) {
    EXPECT_EQ(f.size(), kWordFeatures);
    ++heard;
  };
  SphinxRecognizer rec(grammar(), counting);
  heard = 0;  // (the warm-up's)
  std::mt19937 rng(7);
  std::normal_distribution<double> quiet(0, 5);
  Audio silence{kSpeechRate, std::vector<int16_t>(kSpeechRate * 2)};
  for (auto& x : silence.samples) x = static_cast<int16_t>(std::lround(quiet(rng)));
  EXPECT_TRUE(results(rec, silence).empty());
  EXPECT_EQ(heard, 2u) << "the stream's end, as it is and padded";
  // A word, then its end 0.5 s before the stream's: the word, and nothing more from the end.
  const Utterance u = make_utterance("yes", "en-us", 160, 11, 0.5, 0.5);
  const auto yes = results(rec, u.audio);
  ASSERT_EQ(yes.size(), 1u);
  EXPECT_EQ(yes[0].text, "yes");
  const std::vector<Clip> clips = real_clips();
  SphinxRecognizer with(grammar());
  size_t noise = 0;
  for (const Clip& c : clips)
    if (c.word == "_silence_") {
      ++noise;
      EXPECT_TRUE(results(with, c.audio).empty()) << c.file;
    }
  EXPECT_GE(noise, 10u);
}

// RiskRule::reject_when_heard_otherwise: a real "yes" the grammar heard as "that's all" (leaving learning
// mode, harmless) and the verifier as "yes" is rejected ("Sorry") instead of done as the wrong command.
TEST(Speech, AHarmlessResultTheVerifierHeardAsAnotherCommandIsRejected) {
  const std::vector<Clip> clips = real_clips();
  const auto at = find_clip(clips, "/yes/adebe223_nohash_0.wav");
  SphinxOptions doing, no_words;
  no_words.word_model_dir.clear();  // the rule alone, without the word classifier
  doing.word_model_dir.clear();
  for (auto& rule : doing.by_risk) rule.reject_when_heard_otherwise = false;
  SphinxRecognizer before(grammar(), doing), now(grammar(), no_words);
  const auto done = results(before, at->audio), rejected = results(now, at->audio);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].text, "that's all");  // the wrong command, done
  EXPECT_EQ(done[0].verified, "yes");
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_TRUE(rejected[0].rejected());
  EXPECT_EQ(rejected[0].heard, "that's all");
  EXPECT_EQ(rejected[0].margin, done[0].margin);  // the same decode, judged otherwise
  // The classes: "yes" and the harmless ones are rejected so, moving and teaching ones asked about, "stop" done.
  const SphinxOptions defaults;
  for (Risk r : {Risk::confirms, Risk::harmless}) EXPECT_TRUE(defaults.by_risk[static_cast<size_t>(r)].reject_when_heard_otherwise);
  for (Risk r : {Risk::halts, Risk::moves, Risk::teaches}) EXPECT_FALSE(defaults.by_risk[static_cast<size_t>(r)].reject_when_heard_otherwise);
  for (Risk r : {Risk::moves, Risk::teaches}) EXPECT_TRUE(defaults.by_risk[static_cast<size_t>(r)].ask_when_heard_otherwise);
}

// SphinxOptions::utterance_mean (not the default): the second pass normalises by the utterance's own mean,
// so a recording 20 dB quieter gives the same result and nearly the same margin, where on the running mean
// (which starts at the warm-up's level) the margin falls.
TEST(Speech, OnTheUtterancesOwnMeanTheLevelDoesNotMatter) {
  SphinxOptions o;
  o.utterance_mean = true;
  SphinxRecognizer own(grammar(), o);
  SphinxOptions plain;
  plain.level_shift = 0;
  SphinxRecognizer running(grammar(), plain);
  const Utterance u = make_utterance("the blue block is very important", "en-us", 160, 11, 0.5, 1.0);
  auto heard = [](SphinxRecognizer& r, const Audio& a) {
    for (const auto& h : r.recognize(a))
      if (!h.keyword && !h.onset) return h;
    return Hypothesis{};
  };
  const Hypothesis loud = heard(own, u.audio), quiet = heard(own, with_gain(u.audio, -20, 1.5, 3));
  EXPECT_EQ(loud.text, "the blue block is very important");
  EXPECT_EQ(quiet.text, loud.text);
  const Hypothesis running_loud = heard(running, u.audio), running_quiet = heard(running, with_gain(u.audio, -20, 1.5, 3));
  std::printf("margin: own mean %.1f -> %.1f at -20 dB, running mean %.1f -> %.1f\n", loud.margin, quiet.margin, running_loud.margin, running_quiet.margin);
  EXPECT_NEAR(quiet.margin, loud.margin, 3.0);
  EXPECT_LT(running_quiet.margin, running_loud.margin - 3.0);
}

// SphinxOptions::level_shift: on the running mean, the second pass's log energy moved by 3 x the utterance's
// speech_level against the mean's. A sentence 20 dB quieter keeps its text and nearly its margin (on the
// running mean unshifted it falls, test above); and so do four of them in one stream, while the mean's own
// level follows the stream's (were the shift made against the warm-up's level throughout, it would count
// twice what the running mean has already taken in).
TEST(Speech, OnALevelShiftedRunningMeanTheLevelMattersLittle) {
  SphinxOptions o;
  o.level_shift = 3;  // the default
  SphinxRecognizer rec(grammar(), o);
  const std::string sentence = "the blue block is very important";
  const Utterance u = make_utterance(sentence, "en-us", 160, 11, 0.5, 1.0);
  const auto said = [](const std::vector<Hypothesis>& hs) {
    std::vector<Hypothesis> out;
    for (const auto& h : hs)
      if (!h.keyword && !h.onset) out.push_back(h);
    return out;
  };
  const std::vector<Hypothesis> loud = said(rec.recognize(u.audio));
  ASSERT_EQ(loud.size(), 1u);
  EXPECT_EQ(loud[0].text, sentence);
  const Audio quiet = with_gain(u.audio, -20, 1.5, 3);
  Audio four{quiet.rate, {}};
  for (int i = 0; i < 4; ++i) four.samples.insert(four.samples.end(), quiet.samples.begin(), quiet.samples.end());
  const std::vector<Hypothesis> quiet_ones = said(rec.recognize(four));
  ASSERT_EQ(quiet_ones.size(), 4u);
  for (const auto& h : quiet_ones) {  // measured: 21.3, 18.8, 20.7, 18.3 for 20.2 (5: 20.4, 16.9, 20.7, 18.3)
    std::printf("margin %.1f at -20 dB (%.1f as synthesized)\n", h.margin, loud[0].margin);
    EXPECT_EQ(h.text, sentence);
    EXPECT_NEAR(h.margin, loud[0].margin, 3.0);
  }
}

// Real people's speech that is not a command, sentences and digits read aloud (Debian's pocketsphinx-testdata;
// the issue's "go forward ten meters" among them): none becomes a command, as it is or streamed in its own
// noise floor as the server hears a person (build/lfd-tune-speech --real read [--pad-lead 0.3 --pad-tail 0.8]).
TEST(Speech, RealReadSpeechIsNeverACommand) {
  const std::vector<Clip> clips = read_speech_clips();
  ASSERT_EQ(clips.size(), 14u) << "pocketsphinx-testdata's recordings are missing from " << read_speech_dir() << " (setup.sh installs the package)";
  SphinxRecognizer rec(grammar());
  for (const bool padded : {false, true}) {
    RealScore score;
    for (const Clip& c : clips) score.add(c, rec.recognize(padded ? pad_clip(c.audio, 0.3, 0.8, 300) : c.audio), grammar(), padded ? 0.3 : 0);
    for (const auto& n : score.notes) std::printf("  %s\n", n.c_str());
    std::printf("%s%s\n", padded ? "padded: " : "", score.summary().c_str());
    EXPECT_EQ(score.non_command, 14);
    EXPECT_EQ(score.any_command, 0) << (padded ? "padded" : "as recorded");
  }
}

TEST(Speech, StreamingGivesTimedUtterancesAndStopAtOnce) {
  SphinxRecognizer rec(grammar());
  // "start demonstration", a pause, "stop", a pause, "show me what you've learned": in one stream, fed in 20 ms chunks as a
  // browser sends them.
  const Utterance a = make_utterance("start demonstration", "en-us", 160, 1, 0.5, 1.0);
  const Utterance b = make_utterance("stop", "en-us+m3", 160, 2, 0.0, 1.0);
  const Utterance c = make_utterance("show me what you've learned", "en-us+f3", 160, 3, 0.0, 1.0);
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
  EXPECT_EQ(utterances[2].h.text, "show me what you've learned");
  // Each utterance's start (within 0.15 s) and end (0.25 s) are where its voice is, and it is reported within
  // 0.35 s of its end (the end-of-speech silence plus the decode).
  const double starts[3] = {a.speech_start, b0 + b.speech_start, c0 + c.speech_start};
  const double ends[3] = {a.speech_end, b0 + b.speech_end, c0 + c.speech_end};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(utterances[i].h.start, starts[i], 0.15) << i;
    EXPECT_NEAR(utterances[i].h.end, ends[i], 0.25) << i;  // the detector lets go of a fading word early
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

// The second pass begins while the detector still waits for the end of speech (early_end_frames of
// silence heard, of vad_postspeech): its result is the utterance's when no speech came in between, and
// a pass begun in a pause that speech ends is not used.
namespace {
struct Fed {
  std::vector<Hypothesis> utterances;
  std::vector<double> known_at;  // s of audio fed when each was reported
};
Fed feed_stream(SphinxRecognizer& rec, const std::vector<int16_t>& s, bool finish = true) {
  Fed out;
  rec.reset();
  for (size_t off = 0; off < s.size(); off += 320) {
    const size_t n = std::min<size_t>(320, s.size() - off);
    for (auto& h : rec.feed(s.data() + off, n))
      if (!h.keyword && !h.onset) {
        out.utterances.push_back(h);
        out.known_at.push_back(static_cast<double>(off + n) / kSpeechRate);
      }
  }
  if (finish)
    for (auto& h : rec.finish())
      if (!h.keyword && !h.onset) {
        out.utterances.push_back(h);
        out.known_at.push_back(static_cast<double>(s.size()) / kSpeechRate);
      }
  return out;
}
}  // namespace

TEST(Speech, TheSecondPassBegunEarlyIsTheResultWhenNoSpeechFollows) {
  SphinxOptions o;
  ASSERT_EQ(o.early_end_frames, 15);  // the default: begun 100 ms before the detector's end
  SphinxRecognizer rec(grammar(), o);
  const auto before = rec.second_passes();
  for (const std::string sentence : {"pay attention", "the blue block is very important", "show me what you've learned"}) {
    const Utterance u = make_utterance(sentence, "en-us", 160, 41, 0.5, 1.0);
    const Fed got = feed_stream(rec, u.audio.samples);
    ASSERT_EQ(got.utterances.size(), 1u) << sentence;
    EXPECT_EQ(got.utterances[0].text, sentence) << got.utterances[0].heard;
    // Reported in the chunk where the detector ends the utterance, vad_postspeech frames after the
    // voice (give or take its fading end and a chunk), not a decode later.
    EXPECT_LE(got.known_at[0] - u.speech_end, 0.25 + 0.04) << sentence;
    EXPECT_NEAR(got.utterances[0].end, u.speech_end, 0.25) << sentence;
  }
  const auto after = rec.second_passes();
  EXPECT_EQ(after.early_used - before.early_used, 3);
  EXPECT_EQ(after.at_end - before.at_end, 0);
  EXPECT_EQ(after.early_discarded - before.early_discarded, 0);
}

TEST(Speech, ASecondPassBegunInAPauseThatSpeechEndsIsNotUsed) {
  SphinxRecognizer rec(grammar());
  // "the left hand", 0.15 s of quiet (with the fading end of "hand" about 0.2 s of silence for the
  // detectors: longer than the early detector's 0.15 s, shorter than the detector's 0.25 s; 0.2 s of
  // quiet split the sentence there), "is important": one sentence, decoded as a whole.
  const Utterance a = make_utterance("the left hand", "en-us", 160, 42, 0.5, 0.0);
  const Utterance b = make_utterance("is important", "en-us", 160, 43, 0.15, 1.0);
  std::vector<int16_t> s = a.audio.samples;
  s.insert(s.end(), b.audio.samples.begin(), b.audio.samples.end());
  const auto before = rec.second_passes();
  const Fed got = feed_stream(rec, s);
  const auto after = rec.second_passes();
  ASSERT_EQ(got.utterances.size(), 1u);
  EXPECT_EQ(got.utterances[0].text, "the left hand is important") << got.utterances[0].heard;
  EXPECT_GE(after.early_discarded - before.early_discarded, 1);  // begun in the pause
  EXPECT_EQ(after.early_used - before.early_used + after.at_end - before.at_end, 1);
}

TEST(Speech, ARecogniserStoppedWhileASecondPassRunsWaitsForIt) {
  // The sentence and 0.18 s of quiet: the early pass has begun, the detector has not ended the
  // utterance. A reset then (a new stream) and the end of the recogniser wait for the pass (it uses the
  // recogniser's decoders); the next stream is heard as if nothing had been left over.
  const Utterance cut = make_utterance("start demonstration", "en-us", 160, 44, 0.5, 0.18);
  const Utterance next = make_utterance("stop demonstration", "en-us+m3", 160, 45, 0.5, 1.0);
  {
    // The stream ends there: the pass had begun (not used: the utterance's end is the stream's).
    SphinxRecognizer rec(grammar());
    const auto before = rec.second_passes();
    const Fed got = feed_stream(rec, cut.audio.samples);
    ASSERT_EQ(got.utterances.size(), 1u);
    EXPECT_EQ(got.utterances[0].text, "start demonstration");
    EXPECT_EQ(rec.second_passes().early_discarded - before.early_discarded, 1);
    EXPECT_EQ(rec.second_passes().at_end - before.at_end, 1);
  }
  for (int k = 0; k < 3; ++k) {
    auto rec = std::make_unique<SphinxRecognizer>(grammar());
    EXPECT_TRUE(feed_stream(*rec, cut.audio.samples, false).utterances.empty());
    const Fed got = feed_stream(*rec, next.audio.samples);  // reset() with the pass running
    ASSERT_EQ(got.utterances.size(), 1u);
    EXPECT_EQ(got.utterances[0].text, "stop demonstration");
    EXPECT_TRUE(feed_stream(*rec, cut.audio.samples, false).utterances.empty());
    rec = nullptr;  // destroyed with the pass running
  }
}

TEST(Speech, EveryVoiceSaysStopAndIsHeard) {
  // "stop" alone by en-us and its 12 variants at three speeds: every one must halt a moving robot (a
  // missed stop is the worst error), heard by the fast spotter (measured 71 of 78 with two takes each)
  // or by the grammar (which accepts "stop" at 5 above the margin rule: en-us+f5's slow "stop" falls
  // short of it and is spotted).
  SphinxRecognizer rec(grammar());
  std::vector<std::string> voices = {"en-us"};
  for (int k = 1; k <= 7; ++k) voices.push_back("en-us+m" + std::to_string(k));
  for (int k = 1; k <= 5; ++k) voices.push_back("en-us+f" + std::to_string(k));
  int n = 0, spotted = 0, grammar_heard = 0;
  unsigned seed = 7000;
  for (const auto& v : voices)
    for (int wpm : {120, 160, 200}) {
      const auto hs = rec.recognize(make_utterance("stop", v, wpm, seed).audio);
      seed += 2;
      ++n;
      bool kw = false, grammar_stop = false;
      for (const auto& h : hs) (h.keyword ? kw : grammar_stop) |= h.text == "stop";
      spotted += kw;
      grammar_heard += grammar_stop;
      std::string heard;
      for (const auto& h : hs)
        if (!h.keyword && !h.onset) heard += " [" + h.heard + ", margin " + std::to_string(h.margin) + ", phone errors " + std::to_string(h.phone_errors) + "]";
      EXPECT_TRUE(grammar_stop || kw) << v << " at " << wpm << " wpm:" << heard;
    }
  std::printf("\"stop\": spotted %d of %d, the grammar %d\n", spotted, n, grammar_heard);
  EXPECT_GE(spotted, n * 8 / 10);
  EXPECT_GE(grammar_heard, n * 9 / 10);
}

TEST(Speech, TwoStopsInARowAreTwoCommands) {
  // "stop", half a second, "stop" again: the server skips the grammar's "stop" only when the spotter's
  // hit is the same stretch of speech (same_utterance); the second word is a command of its own, also
  // when the spotter misses it and little audio came between (a client may send none in silence).
  SphinxRecognizer rec(grammar());
  const Utterance a = make_utterance("stop", "en-us+m3", 160, 31, 0.5, 0.5);
  const Utterance b = make_utterance("stop", "en-us", 160, 32, 0.0, 1.0);
  std::vector<int16_t> s = a.audio.samples;
  s.insert(s.end(), b.audio.samples.begin(), b.audio.samples.end());
  rec.reset();
  std::vector<Hypothesis> grammar_stops, spotted;
  for (size_t off = 0; off < s.size(); off += 320)
    for (auto& h : rec.feed(s.data() + off, std::min<size_t>(320, s.size() - off))) (h.keyword ? spotted : grammar_stops).push_back(h);
  for (auto& h : rec.finish()) (h.keyword ? spotted : grammar_stops).push_back(h);
  ASSERT_EQ(grammar_stops.size(), 2u);
  ASSERT_EQ(spotted.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(grammar_stops[i].text, "stop") << i;
    EXPECT_TRUE(same_utterance(grammar_stops[i], spotted[i])) << i;
    EXPECT_FALSE(same_utterance(grammar_stops[i], spotted[1 - i])) << i;
  }
  // The rule itself: overlapping times (within 0.1 s) are one stretch, others are not.
  Hypothesis x, y;
  x.start = 1.0, x.end = 1.4, y.start = 1.0, y.end = 1.5;
  EXPECT_TRUE(same_utterance(x, y));
  y.start = 1.45, y.end = 1.8;
  EXPECT_TRUE(same_utterance(x, y));
  y.start = 1.6;
  EXPECT_FALSE(same_utterance(x, y));
  EXPECT_FALSE(same_utterance(y, x));
}

// The onset the stop latency is measured from (lfd-bench-speech, lfd-tune-speech --real): a word made
// of a click, silence, a fricative, a closure and a vowel, in a noise floor, with digital silence after.
TEST(Speech, TheVoiceOnsetIsTheStartOfTheStretchHoldingTheLoudestSound) {
  std::mt19937 rng(7);
  std::normal_distribution<double> floor(0, 20), fricative(0, 400);
  Audio a{kSpeechRate, std::vector<int16_t>(kSpeechRate)};
  auto at = [](double s) { return static_cast<size_t>(s * kSpeechRate); };
  for (size_t k = 0; k < a.samples.size(); ++k) {
    const double t = static_cast<double>(k) / kSpeechRate;
    double x = floor(rng);
    if (t < 0.02) x += 3000 * std::sin(2 * M_PI * 900 * t);                  // a click as the clip starts
    if (t >= 0.40 && t < 0.48) x += fricative(rng);                          // "s"
    if (t >= 0.53 && t < 0.80) x += 8000 * std::sin(2 * M_PI * 220 * t);     // "o", after a 50 ms closure ("t")
    a.samples[k] = static_cast<int16_t>(t >= 0.9 ? 0 : x);                   // digital silence at the end
  }
  EXPECT_NEAR(voice_onset(a), 0.40, 0.011);
  // A closure longer than 100 ms parts the stretches: the "s" is then a sound of its own.
  for (size_t k = at(0.48); k < at(0.60); ++k) a.samples[k] = static_cast<int16_t>(floor(rng));
  EXPECT_NEAR(voice_onset(a), 0.60, 0.011);
  // The voice from the first sample on; silence only.
  for (size_t k = 0; k < at(0.6); ++k) a.samples[k] = static_cast<int16_t>(8000 * std::sin(2 * M_PI * 220 * static_cast<double>(k) / kSpeechRate));
  EXPECT_NEAR(voice_onset(a), 0.0, 1e-9);
  EXPECT_EQ(voice_onset(Audio{kSpeechRate, std::vector<int16_t>(kSpeechRate, 0)}), 0.0);
}

// speech_level: the mean log energy of the loudest 20 frames of 400 samples every 160 (plus one LSB squared).
TEST(Speech, SpeechLevelIsTheLoudestFramesLogEnergy) {
  EXPECT_FALSE(speech_level(nullptr, 0).has_value());
  const std::vector<int16_t> short_one(399, 1000);
  EXPECT_FALSE(speech_level(short_one.data(), short_one.size()).has_value());
  // One frame of a constant: its energy exactly.
  const std::vector<int16_t> one(400, 100);
  EXPECT_DOUBLE_EQ(*speech_level(one.data(), one.size()), std::log(1.0 + 400.0 * 100 * 100));
  // Digital silence with a burst of 0.5 s at 1000: the loudest 20 frames lie wholly in the burst, whatever
  // the silence around it; fewer frames than 20: all of them.
  std::vector<int16_t> burst(3 * kSpeechRate, 0);
  std::fill(burst.begin() + kSpeechRate, burst.begin() + kSpeechRate * 3 / 2, int16_t{1000});
  EXPECT_NEAR(*speech_level(burst.data(), burst.size()), std::log(1.0 + 400.0 * 1000 * 1000), 1e-12);
  const std::vector<int16_t> two_frames(560, 50);  // frames at 0 and 160
  EXPECT_NEAR(*speech_level(two_frames.data(), two_frames.size()), std::log(1.0 + 400.0 * 50 * 50), 1e-12);
  // A step from 2000 to 1000 at sample 1840, 40 frames: frames 0..9 wholly at 2000, frame 10 holds 240
  // samples of 2000, frame 11 80, the rest none; the loudest 20 are these 12 and 8 at 1000.
  std::vector<int16_t> steps(160 * 39 + 400, 1000);
  std::fill(steps.begin(), steps.begin() + 1840, int16_t{2000});
  const auto energy = [](double high) { return std::log(1.0 + high * 2000 * 2000 + (400 - high) * 1000 * 1000); };
  EXPECT_NEAR(*speech_level(steps.data(), steps.size()), (10 * energy(400) + energy(240) + energy(80) + 8 * energy(0)) / 20, 1e-9);
  // A gain g adds 2 ln g (the +1 aside).
  std::vector<int16_t> quiet(burst.size());
  std::transform(burst.begin(), burst.end(), quiet.begin(), [](int16_t x) { return static_cast<int16_t>(x / 10); });
  EXPECT_NEAR(*speech_level(burst.data(), burst.size()) - *speech_level(quiet.data(), quiet.size()), 2 * std::log(10.0), 1e-5);
}

// The words that do not veto a harmless one-word command ("no") heard as one of the verifier's
// out-of-grammar words (RiskRule::veto_vowel_variants false): other vowels, or one phone more at the end.
TEST(Speech, PronunciationVariantsDifferInVowelsOrEndInOnePhoneMore) {
  using P = std::vector<std::string>;
  const P no = {"N OW "};  // as Decoder::pronunciations gives them: phones joined by spaces
  EXPECT_TRUE(pronunciation_variant(no, {"N AW "}));        // "now"
  EXPECT_TRUE(pronunciation_variant(no, {"N UW "}));        // "new"
  EXPECT_TRUE(pronunciation_variant(no, {"N OW N "}));      // "known": a trailing nasal
  EXPECT_TRUE(pronunciation_variant(no, {"N OW T "}));      // "note": a release
  EXPECT_FALSE(pronunciation_variant(no, {"N OW "}));       // the same: a homophone, never an out-of-grammar word
  EXPECT_FALSE(pronunciation_variant(no, {"G OW "}));       // "go": another consonant
  EXPECT_FALSE(pronunciation_variant(no, {"N AY N "}));     // "nine": another vowel and a phone more
  EXPECT_FALSE(pronunciation_variant(no, {"N OW T S "}));   // "notes": two phones more
  EXPECT_FALSE(pronunciation_variant(no, {"OW "}));         // "oh": a phone less
  EXPECT_FALSE(pronunciation_variant(no, {"S N OW "}));     // "snow": a phone more at the start
  // Any pronunciation of either word: "the" has two, b's second is a variant of a's first.
  EXPECT_TRUE(pronunciation_variant({"DH AH ", "DH IY "}, {"DH AH S ", "DH EH R "}));
  EXPECT_FALSE(pronunciation_variant({"DH AH "}, {}));
  // Longer words: vowels anywhere, consonants in place.
  const P stop = {"S T AA P "};
  EXPECT_TRUE(pronunciation_variant(stop, {"S T AO P "}));
  EXPECT_TRUE(pronunciation_variant(stop, {"S T AA P S "}));  // "stops"
  EXPECT_FALSE(pronunciation_variant(stop, {"S T AA K "}));
}

TEST(Speech, PhoneErrorRateIsTheEditDistancePerExpectedPhone) {
  using P = std::vector<std::string>;
  const P stop = {"S", "T", "AA", "P"};
  EXPECT_DOUBLE_EQ(phone_error_rate(stop, stop), 0.0);
  EXPECT_DOUBLE_EQ(phone_error_rate({"S", "T", "AO", "P"}, stop), 0.25);             // one substitution
  EXPECT_DOUBLE_EQ(phone_error_rate({"S", "AA", "P"}, stop), 0.25);                  // one deletion
  EXPECT_DOUBLE_EQ(phone_error_rate({"S", "T", "AA", "P", "S"}, stop), 0.25);        // one insertion
  EXPECT_DOUBLE_EQ(phone_error_rate({"T", "S", "AA", "P"}, stop), 0.5);              // a swap: two substitutions
  EXPECT_DOUBLE_EQ(phone_error_rate({}, stop), 1.0);                                 // nothing heard
  EXPECT_DOUBLE_EQ(phone_error_rate({"K", "AE", "T", "S", "IH", "T", "S"}, stop), 1.5);  // 7 heard, 2 kept in order
  EXPECT_DOUBLE_EQ(phone_error_rate({"AA", "B"}, {}), 2.0);                          // nothing expected: the number heard
}

TEST(Speech, WavFilesInAnyCommonFormat) {
  const Utterance u = make_utterance("pay attention", "en-us", 160, 9);
  // 16 kHz mono round trip, and 44.1 kHz as a browser or a recorder writes it.
  const Audio back = parse_wav(wav_bytes(u.audio));
  EXPECT_EQ(back.rate, kSpeechRate);
  EXPECT_EQ(back.samples, u.audio.samples);
  SphinxRecognizer rec(grammar());
  EXPECT_EQ(text_of(rec.recognize(parse_wav(wav_bytes(resample(u.audio, 44100))))), "pay attention");
  EXPECT_THROW((void)parse_wav("RIFF....WAVEjunk"), Error);
  EXPECT_THROW((void)parse_wav("not a wav"), Error);
  EXPECT_THROW((void)parse_wav(std::string()), Error);
  // A file's result does not depend on what was decoded before (each stream starts from the same
  // cepstral mean): the same file, before and after another voice's, is heard the same, and its margin
  // moves by less than 1 per frame (the detector's noise estimate still carries over: measured 0.02 to
  // 0.6, depending on what came before).
  const Audio probe = make_utterance("turn a step left", "en-us+f3", 150, 21).audio;
  const auto first = rec.recognize(probe);
  (void)rec.recognize(make_utterance("forget everything", "en-us+m3", 175, 22).audio);
  const auto again = rec.recognize(probe);
  ASSERT_EQ(first.size(), again.size());
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].heard, again[i].heard);
    EXPECT_EQ(first[i].rejected(), again[i].rejected());
    EXPECT_NEAR(first[i].margin, again[i].margin, 1.0);
  }
  // Silence and noise alone are no command.
  EXPECT_EQ(text_of(rec.recognize(add_noise({kSpeechRate, std::vector<int16_t>(3 * kSpeechRate, 0)}, 25, 3))), "");
}

// An object named by voice is heard by its name at once: the next dictation's recogniser (and the next
// POST /speech/recognize) has a grammar with it, without a restart.
TEST(Speech, AnObjectNamedByVoiceIsHeardByItsNameWithoutARestart) {
  AppOptions o;
  o.data_dir = lfd::test::scratch_path("speech-named").string();
  o.sim_speed = 0;
  RunningServer s(o);
  const Utterance naming = make_utterance("the new object is the red cup", "en-us", 160, 3);
  const Utterance using_it = make_utterance("the red cup is very important", "en-us", 160, 4);
  const auto recognized = [&](const Utterance& u) {
    const Result r = s.post("/api/v1/speech/recognize", wav_bytes(u.audio));
    EXPECT_EQ(r.status, 200) << r.body;
    return r.j()["text"].get<std::string>();
  };
  EXPECT_NE(recognized(using_it), "the red cup is very important");  // not a sentence of this grammar yet
  // One dictation per utterance: audio_start, the audio, audio_end; the reply of the command applied.
  WsClient c(s.port, s.app->token(), 0);
  const auto dictate = [&](const Utterance& u) {
    c.ws.text(true);
    c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
    EXPECT_TRUE(c.until([](const json& m) { return m["type"] == "audio_ready"; }));
    send_audio(c, u.audio);
    std::optional<json> reply;
    EXPECT_TRUE(c.until([&](const json& m) {
      if (m["type"] == "reply") reply = m;
      return reply.has_value();
    }));
    c.ws.text(true);
    c.ws.write(net::buffer(std::string(R"({"type":"audio_end"})")));
    return reply ? (*reply)["result"] : json();
  };
  const json named = dictate(naming);
  EXPECT_EQ(named["accepted"], true) << named.dump();
  EXPECT_EQ(named["reply"], "The new object is the red cup.") << named.dump();
  const json used = dictate(using_it);
  EXPECT_EQ(used["accepted"], true) << used.dump();
  EXPECT_EQ(used["reply"], "Okay: the red cup is very important.") << used.dump();
  EXPECT_EQ(recognized(using_it), "the red cup is very important");
}

TEST(Speech, TheServerRecognisesWavFilesAndDictation) {
  AppOptions o;
  o.data_dir = lfd::test::scratch_path("speech-server").string();
  o.sim_speed = 0;
  App app(o);
  HttpServer http(app, "127.0.0.1", 0);
  app.start();
  http.start();
  // POST /speech/recognize: recognition only, with the time it took.
  const Utterance u = make_utterance("pay attention", "en-us", 160, 1);
  const Result r = request(http.port(), http::verb::post, "/api/v1/speech/recognize", wav_bytes(u.audio), app.token());
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["text"], "pay attention") << r.body;
  EXPECT_EQ(r.j()["command"], "enter_learning");
  EXPECT_GT(r.j()["ms"].get<double>(), 0);
  const Result oog = request(http.port(), http::verb::post, "/api/v1/speech/recognize",
                             wav_bytes(make_utterance("bring me a cup of coffee", "en-us", 150, 12).audio), app.token());
  EXPECT_EQ(oog.j()["rejected"], true) << oog.body;
  EXPECT_EQ(request(http.port(), http::verb::post, "/api/v1/speech/recognize", "not audio", app.token()).status, 400);
  EXPECT_EQ(request(http.port(), http::verb::get, "/api/v1/state", "", app.token()).j()["mode"], "idle");  // nothing applied
  // Dictation over the stream: the recognised text comes first, then the reply; the command is applied.
  WsClient c(http.port(), app.token(), 0, "&speech=1");  // the robot's replies as audio too
  c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
  ASSERT_TRUE(c.until([](const json& m) { return m["type"] == "audio_ready"; }));  // the recogniser process loads its model first (seconds under load: hundreds of state frames)
  send_audio(c, u.audio);
  // What was heard comes before the reply; the reply is spoken too: synthesized audio on the stream
  // (published as soon as it is synthesized, so it may come before or after the two).
  std::optional<json> heard, reply, speech;
  ASSERT_TRUE(c.until([&](const json& m) {
    if (m["type"] == "recognized" && !heard) heard = m;
    if (m["type"] == "reply") {
      EXPECT_TRUE(heard) << "recognized before the reply";
      reply = m;
    }
    if (m["type"] == "speech") speech = m;
    return heard && reply && speech;
  }));
  EXPECT_EQ((*heard)["text"], "pay attention");
  EXPECT_NEAR((*heard)["start"].get<double>(), u.speech_start, 0.15);
  EXPECT_EQ((*reply)["result"]["reply"], "You have my attention.");
  EXPECT_EQ((*reply)["result"]["spoken"], true);
  const Audio spoken = parse_wav([&] {
    const std::string b64 = (*speech)["wav_base64"];
    std::string out;
    int val = 0, bits = -8;
    for (char ch : b64) {
      const auto p = std::string("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/").find(ch);
      if (p == std::string::npos) break;
      val = (val << 6) + static_cast<int>(p);
      bits += 6;
      if (bits >= 0) {
        out += static_cast<char>((val >> bits) & 0xff);
        bits -= 8;
      }
    }
    return out;
  }());
  EXPECT_GT(spoken.seconds(), 0.5);
  // Speech outside the grammar: rejected, and the robot says so.
  const Utterance o2 = make_utterance("what time is it", "en-us", 150, 13);
  send_audio(c, o2.audio);
  const auto sorry = c.until([](const json& m) { return m["type"] == "reply" || (m["type"] == "event" && m["event"]["type"] == "said"); });
  ASSERT_TRUE(sorry);
  EXPECT_NE(sorry->dump().find("Sorry, I did not understand that."), std::string::npos) << sorry->dump();
  EXPECT_EQ(request(http.port(), http::verb::get, "/api/v1/state", "", app.token()).j()["mode"], "learning");
  http.stop();
  app.stop();
}

// Dictation is decoded on its own threads: a typed command on the same stream is answered while audio
// sent before it is still being decoded (before, every message of a stream waited for the ones before
// it, so a typed "stop" waited for the decoding of whatever audio had been sent).
TEST(Speech, ATypedCommandDoesNotWaitForTheAudioBeforeIt) {
  AppOptions o;
  o.data_dir = lfd::test::scratch_path("speech-typed").string();
  o.sim_speed = 0;
  RunningServer s(o);
  WsClient c(s.port, s.app->token());
  c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
  ASSERT_TRUE(c.until([](const json& m) { return m["type"] == "audio_ready"; }));
  // Eight sentences outside the grammar (each answered "Sorry"), sent at once in 1 s frames (fewer
  // than the server reads ahead of its processing), then a typed command.
  std::vector<int16_t> audio;
  const int sentences = 8;
  for (int i = 0; i < sentences; ++i) {
    const Utterance u = make_utterance("what time is it", i % 2 ? "en-us+m3" : "en-us", 150, static_cast<unsigned>(40 + i), 0.3, 0.8);
    audio.insert(audio.end(), u.audio.samples.begin(), u.audio.samples.end());
  }
  audio.insert(audio.end(), kSpeechRate, 0);  // the last one's end heard (and its join window past)
  c.ws.binary(true);
  for (size_t off = 0; off < audio.size(); off += kSpeechRate)
    c.ws.write(net::buffer(audio.data() + off, std::min<size_t>(kSpeechRate, audio.size() - off) * 2));
  c.ws.text(true);
  c.ws.write(net::buffer(std::string(R"({"type":"command","text":"pay attention"})")));
  // Until the last sentence is heard (it ends 1.8 s before the audio does: its 0.8 s of silence, the 1 s).
  const double last_end = static_cast<double>(audio.size()) / kSpeechRate - 1.8;
  int recognized_before = -1, recognized = 0, accepted = 0;
  ASSERT_TRUE(c.until([&](const json& m) {
    if (m["type"] == "recognized") {
      ++recognized;
      if (!m["rejected"].get<bool>()) ++accepted;
    }
    if (m["type"] == "reply" && m["result"].value("reply", "") == "You have my attention.") recognized_before = recognized;
    return recognized_before >= 0 && m["type"] == "recognized" && m["end"].get<double>() > last_end - 0.5;
  }));
  EXPECT_EQ(recognized_before, 0) << "the typed command was answered only after audio before it was decoded";
  EXPECT_GE(recognized, sentences - 2);  // the detector may join two sentences into one utterance
  EXPECT_EQ(accepted, 0);                // none of them is a command
  EXPECT_EQ(s.get("/api/v1/state").j()["mode"], "learning");
}

// Dictation without a server: what it hears goes to the function it is given, in order, each with how
// long ago it began; a "stop" heard again for the same word (the grammar's after the spotter's, or the
// spotter's after the grammar's) is marked as such: applying it again would stop twice.
TEST(Speech, DictationAppliesWhatItHearsThroughItsFunction) {
  struct Call {
    std::string text;
    bool keyword, duplicate;
    double ago;
  };
  std::vector<Call> calls;
  double fed = 0;  // s of audio fed when the call came
  std::vector<double> fed_at;
  Dictation d(std::make_unique<SphinxRecognizer>(grammar()), [&](const Hypothesis& h, double ago, bool duplicate) {
    calls.push_back({h.text, h.keyword, duplicate, ago});
    fed_at.push_back(fed);
    return json{{"accepted", !h.rejected()}};
  });
  const Utterance a = make_utterance("pay attention", "en-us", 160, 51, 0.5, 1.0);
  const Utterance b = make_utterance("stop", "en-us", 160, 52, 0.0, 1.0);
  std::vector<int16_t> s = a.audio.samples;
  const double b0 = static_cast<double>(s.size()) / kSpeechRate;
  s.insert(s.end(), b.audio.samples.begin(), b.audio.samples.end());
  std::vector<json> out;
  for (size_t off = 0; off < s.size(); off += 320) {
    const size_t n = std::min<size_t>(320, s.size() - off);
    fed = static_cast<double>(off + n) / kSpeechRate;
    for (auto& m : d.feed(s.data() + off, n)) out.push_back(m);
  }
  for (auto& m : d.finish()) out.push_back(m);
  ASSERT_GE(calls.size(), 2u);
  EXPECT_EQ(calls[0].text, "pay attention");
  EXPECT_FALSE(calls[0].keyword);
  // "seconds ago" is the audio fed since the utterance began.
  EXPECT_NEAR(fed_at[0] - calls[0].ago, a.speech_start, 0.15);
  // "stop" heard twice, by the spotter and by the grammar (here the grammar's came 20 ms first): one
  // of each, the second marked as the same word.
  std::vector<Call> stops;
  for (const auto& c : calls)
    if (c.text == "stop") stops.push_back(c);
  ASSERT_EQ(stops.size(), 2u);
  EXPECT_NE(stops[0].keyword, stops[1].keyword);
  EXPECT_FALSE(stops[0].duplicate);
  EXPECT_TRUE(stops[1].duplicate);
  // Every call was answered with a "recognized" message and then a "reply" with its result.
  int recognized = 0, replies = 0;
  for (const auto& m : out) {
    if (m["type"] == "recognized") ++recognized;
    if (m["type"] == "reply") {
      ++replies;
      EXPECT_EQ(replies, recognized) << "the reply comes after what was recognised";
    }
  }
  EXPECT_EQ(replies, static_cast<int>(calls.size()));
  (void)b0;
}

// A voice onset (SphinxOptions::report_onsets) is applied at once; when it halted the robot (the
// function returns a result), the "stop" the spotter and the grammar then hear in the same stretch of
// speech is the same word (marked duplicate), and so is nothing else: the stretch's own result ends it,
// an earlier utterance's late result does not. Scripted results, one list per chunk fed.
TEST(Speech, AVoiceThatHaltedTheRobotMakesItsStopTheSameWord) {
  struct Scripted final : Recognizer {
    std::vector<std::vector<Hypothesis>> chunks;
    size_t next = 0;
    void reset() override {}
    std::vector<Hypothesis> feed(const int16_t*, size_t) override { return next < chunks.size() ? chunks[next++] : std::vector<Hypothesis>{}; }
    std::vector<Hypothesis> finish() override { return {}; }
  };
  auto hyp = [](const std::string& text, double start, double end, bool keyword = false, bool onset = false) {
    Hypothesis h;
    h.text = h.heard = text;
    h.start = start, h.end = end, h.keyword = keyword, h.onset = onset;
    return h;
  };
  auto rec = std::make_unique<Scripted>();
  rec->chunks = {
      {hyp("", 1.0, 1.12, false, true)},           // a voice begins: it halts the robot
      {hyp("stop", 1.0, 1.3, true)},               // the spotter's "stop" of the same stretch
      {hyp("", 0.2, 0.5), hyp("stop", 1.05, 1.4)}, // an earlier utterance's late "Sorry", then the grammar's "stop"
      {hyp("", 3.0, 3.12, false, true)},           // another voice: the robot no longer moves (nothing done)
      {hyp("stop", 3.05, 3.4)},                    // ... its "stop" is a command of its own
      {hyp("", 5.0, 5.12, false, true)},           // a voice halts a moving robot again
      {hyp("", 5.0, 5.6)},                         // ... and it was nothing the grammar knows
      {hyp("stop", 7.0, 7.3, true)},               // a later "stop": not the same word
  };
  std::vector<std::string> calls;
  bool moving = true;
  size_t k = 0;  // the chunk being fed
  Dictation d(std::move(rec), [&](const Hypothesis& h, double ago, bool duplicate) -> json {
    calls.push_back((h.onset ? "onset" : h.keyword ? "spotted " + h.text : h.text.empty() ? "rejected" : h.text) + (duplicate ? " (same)" : ""));
    EXPECT_NEAR(ago + h.start, 0.02 * static_cast<double>(k + 1), 1e-9) << calls.back();  // how long ago, in audio fed
    if (h.onset) {
      if (!moving) return nullptr;
      moving = false;
      return json{{"accepted", true}, {"reply", "Stopped. Which hand?"}};
    }
    return duplicate ? json(nullptr) : json{{"accepted", !h.rejected()}};
  });
  std::vector<json> out;
  const std::vector<int16_t> chunk(320, 0);
  for (k = 0; k < 8; ++k) {
    if (k == 5) moving = true;  // "continue"
    for (auto& m : d.feed(chunk.data(), chunk.size())) out.push_back(m);
  }
  const std::vector<std::string> expected = {"onset", "spotted stop (same)", "rejected", "stop (same)", "onset", "stop", "onset", "rejected", "spotted stop"};
  EXPECT_EQ(calls, expected);
  // The client is told of the two onsets that halted the robot, as a "stop" heard, then the reply; of
  // the one that did nothing, nothing.
  int onsets = 0;
  for (size_t i = 0; i < out.size(); ++i)
    if (out[i]["type"] == "recognized" && out[i].value("onset", false)) {
      ++onsets;
      EXPECT_EQ(out[i]["text"], "stop");
      EXPECT_EQ(out[i]["rejected"], false);
      ASSERT_LT(i + 1, out.size());
      EXPECT_EQ(out[i + 1]["type"], "reply");
      EXPECT_EQ(out[i + 1]["result"]["reply"], "Stopped. Which hand?");
    }
  EXPECT_EQ(onsets, 2);
}

// A dictating teacher's voice halts a moving robot at once, before its words are decoded
// (AppOptions::halt_on_voice: a needless stop is cheap, a missed one is not); the "stop" then heard
// in the same words is not applied a second time; a robot that does not move is not halted; with the
// option off, and while a robot with a loudspeaker of its own still speaks, only a recognised "stop" halts. Real recordings: a word that is no command, and a "stop"
// that both the spotter and the grammar hear (chosen by a recogniser here, so any such clip would do).
TEST(Speech, AVoiceHaltsAMovingRobotBeforeItsWordsAreKnown) {
  SphinxOptions so;
  so.report_onsets = true;
  SphinxRecognizer here(grammar(), so);
  // Each clip with 0.3 s of its own noise floor before it and 0.8 s after, then 1.5 s of a quiet room:
  // the detector closes the utterance and a rejected one's join window passes, as when a person pauses.
  auto padded = [](const Clip& c) {
    Audio a = pad_clip(resample(c.audio, kSpeechRate), 0.3, 0.8, 7);
    std::mt19937 rng(8);
    std::normal_distribution<double> quiet(0, 8);
    for (int k = 0; k < kSpeechRate * 3 / 2; ++k) a.samples.push_back(static_cast<int16_t>(quiet(rng)));
    return a;
  };
  std::optional<Audio> word, stop;
  for (const Clip& c : real_clips()) {
    if ((c.word != "_unknown_" || word) && (c.word != "stop" || stop)) continue;
    const Audio a = padded(c);
    const auto hs = here.recognize(a);
    const bool onset = std::any_of(hs.begin(), hs.end(), [](const Hypothesis& h) { return h.onset; });
    const bool spotted = std::any_of(hs.begin(), hs.end(), [](const Hypothesis& h) { return h.keyword; });
    const bool grammar_stop = std::any_of(hs.begin(), hs.end(), [](const Hypothesis& h) { return !h.keyword && h.text == "stop"; });
    const bool rejected = std::any_of(hs.begin(), hs.end(), [](const Hypothesis& h) { return !h.keyword && !h.onset && h.rejected(); });
    if (c.word == "_unknown_" && onset && !spotted && rejected && std::none_of(hs.begin(), hs.end(), [](const Hypothesis& h) { return !h.rejected(); }))
      word = a;  // heard as a voice, and rejected by the grammar: no command
    if (c.word == "stop" && onset && spotted && grammar_stop) stop = a;
  }
  ASSERT_TRUE(word && stop);
  AppOptions o;
  o.data_dir = ::testing::TempDir() + "/lfd-voice-halt-" + std::to_string(::getpid());
  std::filesystem::remove_all(o.data_dir);
  teach_skill_into(o);
  // Three servers: voices halt; voices do not halt (--no-voice-halt); voices halt, but the robot has a
  // loudspeaker of its own and has just said "Watch this.": a voice then may be its own.
  for (const int pass : {0, 1, 2}) {
    const bool halt = pass != 1;
    AppOptions ro = o;  // in real time: the reproduction lasts while the audio is decoded
    ro.halt_on_voice = halt;
    ro.robot_loudspeaker = pass == 2;
    App app(ro);
    HttpServer http(app, "127.0.0.1", 0);
    app.start();
    http.start();
    WsClient c(http.port(), app.token());
    c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
    ASSERT_TRUE(c.until([](const json& m) { return m["type"] == "audio_ready"; }));
    auto mode = [&] { return request(http.port(), http::verb::get, "/api/v1/state", "", app.token()).j()["mode"].get<std::string>(); };
    auto say = [&](const std::string& t) { return request(http.port(), http::verb::post, "/api/v1/commands", json{{"text", t}}.dump(), app.token()).j(); };
    // The audio, then what the stream says until it has said all it heard in it: the stream ends
    // (audio_end: what the recogniser still holds comes out) and another begins, whose audio_ready
    // follows it all on the decoding strand. (A wait for the grammar's result instead hung when the
    // grammar heard nothing in a word: no result then comes.)
    auto speak = [&](const Audio& a) {
      send_audio(c, a);
      c.ws.text(true);
      c.ws.write(net::buffer(std::string(R"({"type":"audio_end"})")));
      c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
      std::vector<json> got;
      EXPECT_TRUE(c.until([&](const json& m) {
        if (m["type"] == "recognized" || m["type"] == "reply") got.push_back(m);
        return m["type"] == "audio_ready";
      }, 1500));  // 30 s of state frames
      return got;
    };
    auto onsets = [](const std::vector<json>& got) {
      return std::count_if(got.begin(), got.end(), [](const json& m) { return m["type"] == "recognized" && m["onset"] == true; });
    };
    ASSERT_EQ(say("imitate")["mode"], "reproducing");
    std::vector<json> got = speak(*word);
    if (pass > 0) {
      EXPECT_EQ(onsets(got), 0) << pass;
      EXPECT_EQ(mode(), "reproducing") << pass;  // the word was no command: the robot goes on
      if (pass == 2) continue;
      // A recognised "stop" halts it all the same (the spotter's or the grammar's).
      got = speak(*stop);
      EXPECT_EQ(onsets(got), 0);
      EXPECT_EQ(mode(), "correcting");
      continue;
    }
    ASSERT_GE(got.size(), 2u);
    EXPECT_EQ(got[0]["onset"], true) << got[0].dump();
    EXPECT_EQ(got[0]["text"], "stop");
    EXPECT_EQ(got[1]["type"], "reply");
    EXPECT_EQ(got[1]["result"]["command"], "stop");
    EXPECT_EQ(got[1]["result"]["mode"], "correcting") << got[1].dump();
    EXPECT_EQ(mode(), "correcting");
    // A voice while the robot does not move by itself halts nothing.
    EXPECT_EQ(onsets(speak(*word)), 0);
    EXPECT_EQ(mode(), "correcting");
    // Moving again, a real "stop": the voice halts it, the spotter's and the grammar's "stop" are the same word.
    ASSERT_EQ(say("continue")["mode"], "reproducing");
    got = speak(*stop);
    int stops = 0;
    for (const auto& m : got)
      if (m["type"] == "reply" && m["result"]["command"] == "stop") {
        ++stops;
        EXPECT_EQ(m["result"]["onset"], true) << m.dump();
      }
    EXPECT_EQ(stops, 1);
    EXPECT_EQ(onsets(got), 1);
    EXPECT_EQ(mode(), "correcting");
  }
  std::filesystem::remove_all(o.data_dir);
}

// The server's recognisers run in processes of their own (build/lfd-recognizer): one hears what the
// same recogniser in this process hears, every field of every result (the scores within 10 %). The
// recogniser here is made before anything else is synthesized here: its warm-up utterance is synthesized
// by espeak-ng, whose output depends on what it synthesized before in the same process (the same text
// twice: 19436 and 19441 samples), and a recogniser made after other speech started from another noise
// estimate and mean (with the early second pass, "stop"'s phone error rate then came out 0.25 here and
// 0.75 there).
TEST(Speech, ARecogniserInItsOwnProcessHearsWhatItWouldHearHere) {
  SphinxRecognizer here(grammar());  // before anything else is synthesized here: the same warm-up as there
  const Utterance a = make_utterance("the blue block is very important", "en-us+m3", 160, 61, 0.5, 0.8);
  const Utterance b = make_utterance("stop", "en-us", 160, 62, 0.0, 1.0);
  Audio both = a.audio;
  both.samples.insert(both.samples.end(), b.audio.samples.begin(), b.audio.samples.end());
  RecognizerProcess there(load_config().objects);
  EXPECT_GT(there.pid(), 0);
  EXPECT_NE(there.pid(), ::getpid());
  const auto as_json = [](const std::vector<Hypothesis>& hs) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& h : hs) j.push_back(hypothesis_json(h));
    return j;
  };
  const auto same = [&](const std::vector<Hypothesis>& x, const std::vector<Hypothesis>& y) {
    nlohmann::json a = as_json(x), b = as_json(y);
    if (a.size() != b.size()) return ::testing::AssertionFailure() << a.dump() << " vs " << b.dump();
    for (size_t i = 0; i < a.size(); ++i) {
      for (const char* k : {"margin", "garbage_coverage", "phone_errors"}) {
        if (std::abs(a[i][k].get<double>() - b[i][k].get<double>()) > 0.1 * std::max(1.0, std::abs(b[i][k].get<double>())))
          return ::testing::AssertionFailure() << k << ": " << a.dump() << " vs " << b.dump();
        a[i].erase(k);
        b[i].erase(k);
      }
    }
    if (a != b) return ::testing::AssertionFailure() << a.dump() << " vs " << b.dump();
    return ::testing::AssertionSuccess();
  };
  const auto mine = here.recognize(both);
  EXPECT_EQ(text_of(mine), "the blue block is very important stop");
  EXPECT_TRUE(heard_stop(mine));
  EXPECT_TRUE(same(there.recognize(both), mine));
  // Fed in 20 ms chunks as a stream sends it: the same again.
  there.reset();
  std::vector<Hypothesis> streamed;
  for (size_t off = 0; off < both.samples.size(); off += 320)
    for (auto& h : there.feed(both.samples.data() + off, std::min<size_t>(320, both.samples.size() - off))) streamed.push_back(h);
  for (auto& h : there.finish()) streamed.push_back(h);
  here.reset();
  std::vector<Hypothesis> local;
  for (size_t off = 0; off < both.samples.size(); off += 320)
    for (auto& h : here.feed(both.samples.data() + off, std::min<size_t>(320, both.samples.size() - off))) local.push_back(h);
  for (auto& h : here.finish()) local.push_back(h);
  EXPECT_TRUE(same(streamed, local));
}

// A recogniser that dies (PocketSphinx asserts and aborts) takes only its own process: the dictation
// says so once, names what still works, and hears nothing more; failed() asks for a new one.
TEST(Speech, ADictationWhoseRecogniserDiesSaysSoOnce) {
  auto rec = std::make_unique<RecognizerProcess>(load_config().objects);
  const int pid = rec->pid();
  int applied = 0;
  Dictation d(std::move(rec), [&](const Hypothesis&, double, bool) {
    ++applied;
    return nlohmann::json{{"ok", true}};
  });
  const Utterance u = make_utterance("pay attention", "en-us", 160, 63, 0.3, 0.8);
  const std::vector<int16_t>& s = u.audio.samples;
  const size_t half = s.size() / 2;
  EXPECT_TRUE(d.feed(s.data(), half).empty());
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  const auto out = d.feed(s.data() + half, s.size() - half);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0]["type"], "error");
  const std::string why = out[0]["error"];
  EXPECT_NE(why.find("process " + std::to_string(pid)), std::string::npos) << why;
  EXPECT_NE(why.find("signal 9"), std::string::npos) << why;
  EXPECT_NE(why.find("Stop button"), std::string::npos) << why;
  EXPECT_TRUE(d.failed());
  EXPECT_TRUE(d.feed(s.data(), s.size()).empty());
  EXPECT_TRUE(d.finish().empty());
  EXPECT_EQ(applied, 0);
  EXPECT_NE(::waitpid(pid, nullptr, WNOHANG), 0) << "the process was reaped";
}

// A recogniser process that cannot start is a clear error, not a hang.
TEST(Speech, ARecogniserThatCannotStartIsAnError) {
  try {
    RecognizerProcess p(load_config().objects, 0, "", false, "/nonexistent/lfd-recognizer");
    FAIL() << "started";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/lfd-recognizer"), std::string::npos) << e.what();
  }
  try {
    RecognizerProcess p(load_config().objects, 0, "", false, "/bin/true");  // ends without answering
    FAIL() << "started";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("exited with status 0"), std::string::npos) << e.what();
  }
}

// A result the recogniser was not sure of (its verifier heard another command) is asked about, and done
// only after "yes": the reply is the question, the state says what is asked, nothing moves before.
TEST(Speech, AResultTheRecogniserWasNotSureOfIsAskedAbout) {
  AppOptions o;
  o.data_dir = lfd::test::scratch_path("speech-ask").string();
  o.sim_speed = 0;
  RunningServer s(o);
  Hypothesis h;
  h.text = h.heard = "pay attention";
  h.verified = "that's all";
  h.risk = Risk::harmless;
  h.ask = true;
  json r = s.app->apply_heard(h, 0.5, false);
  EXPECT_EQ(r["reply"], "Did you say \"pay attention\"?") << r.dump();
  EXPECT_EQ(r["asked"], true);
  json state = s.get("/api/v1/state").j();
  EXPECT_EQ(state["mode"], "idle");
  EXPECT_EQ(state["question"], (json{{"text", "Did you say \"pay attention\"?"}, {"answers", {"yes", "no"}}}));
  Hypothesis yes;
  yes.text = yes.heard = "yes";
  yes.risk = Risk::confirms;
  r = s.app->apply_heard(yes, 0.2, false);
  EXPECT_EQ(r["accepted"], true) << r.dump();
  state = s.get("/api/v1/state").j();
  EXPECT_EQ(state["mode"], "learning");
  EXPECT_TRUE(state["question"].is_null());
  // A sure result is done at once.
  h.ask = false;
  h.text = h.heard = "that's all";
  EXPECT_EQ(s.app->apply_heard(h, 0.2, false)["mode"], "idle");
}

// What a recogniser process sends back is read whole, or refused with what is wrong.
TEST(Speech, AHypothesisCrossesAProcessWhole) {
  Hypothesis h;
  h.text = h.heard = "move left";
  h.verified = "move right";
  h.start = 0.25, h.end = 1.125, h.margin = -3.5, h.frames = 88, h.garbage_coverage = 0.75, h.phone_errors = 0.5;
  h.keyword = false, h.garbage = true, h.ask = true, h.risk = Risk::moves;
  EXPECT_EQ(hypothesis_json(hypothesis_from_json(nlohmann::json::parse(hypothesis_json(h).dump()))), hypothesis_json(h));
  nlohmann::json bad = hypothesis_json(h);
  bad["risk"] = "dangerous";
  EXPECT_THROW((void)hypothesis_from_json(bad), Error);
  bad = hypothesis_json(h);
  bad.erase("ask");
  try {
    (void)hypothesis_from_json(bad);
    FAIL() << "a hypothesis without \"ask\" was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("malformed hypothesis"), std::string::npos) << e.what();
  }
}

// Enrolment: a voice the model fits badly (espeak-ng's en-us+f3) reads the 23 enrolment prompts; the
// MLLR transform adapted to them (adapt_speaker: sphinxtrain's bw and mllr_solve) makes fewer errors on
// the same voice's other sentences, at other speeds, than the bare model (lfd-tune-speech --enrol
// en-us+f3 --every 3, the same utterances: 3 errors of 80 without, 0 with).
TEST(Speech, EnrolmentAdaptsTheModelToTheVoice) {
  const EnrolmentSplit split = enrolment_split(grammar(), "en-us+f3", 20, 3);  // 3 + 20 prompts
  const std::string dir = (std::filesystem::temp_directory_path() / ("lfd-enrol-test-" + std::to_string(::getpid()))).string();
  const Adaptation ad = adapt_speaker(SphinxOptions{}, split.enrol, dir);
  EXPECT_EQ(ad.utterances, 23);
  ASSERT_TRUE(std::filesystem::exists(ad.mllr));
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(dir) / "work")) << "the work files are removed";
  SphinxOptions adapted;
  adapted.mllr = ad.mllr;
  SphinxRecognizer before(grammar()), after(grammar(), adapted);
  size_t err_before = 0, err_after = 0;
  for (const Utterance& u : split.held_back) {
    const std::string a = accepted_text(before.recognize(u.audio)), b = accepted_text(after.recognize(u.audio));
    if (CommandGrammar::normalise(a) != CommandGrammar::normalise(u.sentence)) {
      ++err_before;
      std::printf("  without: \"%s\" at %d heard \"%s\"\n", u.sentence.c_str(), u.wpm, a.c_str());
    }
    if (CommandGrammar::normalise(b) != CommandGrammar::normalise(u.sentence)) {
      ++err_after;
      std::printf("  with:    \"%s\" at %d heard \"%s\"\n", u.sentence.c_str(), u.wpm, b.c_str());
    }
  }
  std::printf("%zu held-back utterances: %zu errors without the adaptation, %zu with\n", split.held_back.size(), err_before, err_after);
  EXPECT_LT(err_after, err_before);
  std::filesystem::remove_all(dir);
}

// What cannot be adapted to is a clear error, never a transform made of nothing.
TEST(Speech, AnEnrolmentThatCannotBeUsedSaysWhy) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("lfd-enrol-bad-" + std::to_string(::getpid()))).string();
  auto why = [&](const std::vector<EnrolmentUtterance>& u) {
    try {
      (void)adapt_speaker(SphinxOptions{}, u, dir);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(why({}).find("no utterance"), std::string::npos);
  const Audio a = make_utterance("stop", "en-us", 160, 5).audio;
  EXPECT_NE(why({{"stop zzyzxq", a}}).find("no word 'zzyzxq'"), std::string::npos);
  EXPECT_NE(why({{"...", a}}).find("has no words"), std::string::npos);
  EXPECT_NE(why({{"stop", Audio{kSpeechRate, std::vector<int16_t>(800)}}}).find("s long"), std::string::npos);
  // A take whose audio cannot hold its sentence (one second for 20 words) is left out by bw and not counted.
  std::vector<EnrolmentUtterance> utts;
  for (const char* s : {"pay attention", "imitate", "stop demonstration"}) utts.push_back({s, make_utterance(s, "en-us", 160, 7).audio});
  utts.push_back({"the relative orientation of the green block is very important and the left hand's position is unimportant", a});
  EXPECT_EQ(adapt_speaker(SphinxOptions{}, utts, dir).utterances, 3);
  std::filesystem::remove_all(dir);
}

// The model's quantised mixture weights (sendump) expanded to sphinxtrain's mixture_weights: Debian's
// en-us model has 5126 senones, 3 feature streams, 128 codewords, and each senone's weights of a stream
// sum to 1.
TEST(Speech, TheModelsMixtureWeightsAreExpandedFromItsSendump) {
  const std::string out = (std::filesystem::temp_directory_path() / ("lfd-mixw-" + std::to_string(::getpid()))).string();
  const MixtureShape m = write_mixture_weights(SphinxOptions{}.model_dir + "/en-us/sendump", out);
  EXPECT_EQ(m.senones, 5126);
  EXPECT_EQ(m.streams, 3);
  EXPECT_EQ(m.codewords, 128);
  std::ifstream in(out, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t hdr = bytes.find("endhdr\n") + 7;
  ASSERT_EQ(hdr % 4, 0u) << "the byte-order mark is 4-aligned";
  const size_t n = static_cast<size_t>(m.senones) * m.streams * m.codewords;
  ASSERT_EQ(bytes.size(), hdr + 4 * 5 + 4 * n);
  const auto* f = reinterpret_cast<const float*>(bytes.data() + hdr + 20);
  for (size_t k : {size_t{0}, n / 2 - n / 2 % 128, n - 128}) {
    double sum = 0;
    for (size_t c = 0; c < 128; ++c) sum += f[k + c];
    EXPECT_NEAR(sum, 1.0, 1e-5);
  }
  std::filesystem::remove(out);
}

// Enrolment over REST, as the dashboard does it: the prompts, a recording of each (what was heard comes
// back), the adaptation (kept in the data directory, the active speaker across a restart), dictation and
// POST /speech/recognize with it; every mistake a clear 4xx.
TEST(Speech, AnEnrolmentOverRestAdaptsTheServersDictation) {
  AppOptions o;
  o.data_dir = ::testing::TempDir() + "/lfd-enrol-rest-" + std::to_string(::getpid());
  o.sim_speed = 0;
  std::filesystem::remove_all(o.data_dir);
  std::vector<std::string> prompts;
  {
    RunningServer s(o);
    const json list = s.get("/api/v1/speakers").j();
    prompts = list["prompts"].get<std::vector<std::string>>();
    ASSERT_EQ(prompts.size(), 23u);
    EXPECT_EQ(std::vector<std::string>(prompts.begin(), prompts.begin() + 3), (std::vector<std::string>{"stop", "yes", "no"}));
    EXPECT_EQ(prompts, enrolment_prompts(grammar()));
    EXPECT_TRUE(list["active"].is_null());
    EXPECT_TRUE(list["speakers"].empty());
    // Mistakes: a bad name, a prompt that does not exist, not audio, too few recordings, an unknown speaker.
    const std::string wav = wav_bytes(make_utterance(prompts[0], "en-us+m3", 160, 40).audio);
    EXPECT_EQ(s.post("/api/v1/speakers/Bob!/recordings/0", wav).status, 400);
    const Result r99 = s.post("/api/v1/speakers/bob/recordings/99", wav);
    EXPECT_EQ(r99.status, 400);
    EXPECT_NE(r99.body.find("no prompt 99"), std::string::npos) << r99.body;
    EXPECT_EQ(s.post("/api/v1/speakers/bob/recordings/x", wav).status, 400);
    EXPECT_EQ(s.post("/api/v1/speakers/bob/recordings/0", "not audio").status, 400);
    EXPECT_EQ(s.put("/api/v1/speakers/active", R"({"name": "bob"})").status, 400);  // not adapted
    EXPECT_EQ(s.put("/api/v1/speakers/active", R"({"who": "bob"})").status, 400);
    // Six prompts read by one voice: each answer says what the recogniser heard.
    for (size_t k = 0; k < 6; ++k) {
      const Result r = s.post("/api/v1/speakers/bob/recordings/" + std::to_string(k), wav_bytes(make_utterance(prompts[k], "en-us+m3", 160, 41 + k).audio));
      ASSERT_EQ(r.status, 200) << r.body;
      EXPECT_EQ(r.j()["text"], prompts[k]);
      EXPECT_TRUE(r.j().contains("heard")) << r.body;
      if (k == 3) {  // too few yet
        const Result early = s.post("/api/v1/speakers/bob/adapt", "");
        EXPECT_EQ(early.status, 400);
        EXPECT_NE(early.body.find("4 of the prompts"), std::string::npos) << early.body;
      }
    }
    const Result ad = s.post("/api/v1/speakers/bob/adapt", "");
    ASSERT_EQ(ad.status, 200) << ad.body;
    EXPECT_EQ(ad.j()["utterances"], 6);
    EXPECT_EQ(ad.j()["active"], "bob");
    EXPECT_TRUE(std::filesystem::exists(o.data_dir + "/speakers/bob/mllr_matrix"));
    // Recognition with the adaptation (its recogniser process starts with the transform).
    const Result rec = s.post("/api/v1/speech/recognize", wav_bytes(make_utterance("pay attention", "en-us+m3", 150, 60).audio));
    ASSERT_EQ(rec.status, 200) << rec.body;
    EXPECT_EQ(rec.j()["text"], "pay attention") << rec.body;
  }
  {
    RunningServer s(o);  // restarted: the speaker, the recordings and the choice are kept
    const json list = s.get("/api/v1/speakers").j();
    EXPECT_EQ(list["active"], "bob");
    ASSERT_EQ(list["speakers"].size(), 1u);
    EXPECT_EQ(list["speakers"][0]["adapted"], true);
    EXPECT_EQ(list["speakers"][0]["recorded"], json({0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(list["speakers"][0]["utterances"], 6);
    // Dictation starts with the active speaker's transform.
    {
      WsClient c(s.port, s.app->token(), 0, "");
      c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
      ASSERT_TRUE(c.until([](const json& m) { return m["type"] == "audio_ready"; }));
    }
    // A transform that no longer loads does not take dictation away: it listens without it, and says so.
    std::ofstream(o.data_dir + "/speakers/bob/mllr_matrix") << "not a transform\n";
    {
      WsClient c(s.port, s.app->token(), 0, "");
      c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
      bool said = false, ready = false;  // in either order
      ASSERT_TRUE(c.until([&](const json& m) {
        if (m["type"] == "event" && m["event"]["type"] == "said" && m["event"]["text"].get<std::string>().find("cannot use the adaptation to bob") != std::string::npos) said = true;
        if (m["type"] == "audio_ready") ready = true;
        return said && ready;
      }));
    }
    EXPECT_EQ(s.put("/api/v1/speakers/active", R"({"name": null})").status, 200);
    EXPECT_TRUE(s.get("/api/v1/speakers").j()["active"].is_null());
    EXPECT_EQ(request(s.port, http::verb::delete_, "/api/v1/speakers/bob", "", s.app->token()).status, 200);
    EXPECT_EQ(request(s.port, http::verb::delete_, "/api/v1/speakers/bob", "", s.app->token()).status, 404) << "no such speaker any more";
    EXPECT_TRUE(s.get("/api/v1/speakers").j()["speakers"].empty());
  }
  std::filesystem::remove_all(o.data_dir);
}
