#pragma once
// Offline speech: recognition of dictated commands with PocketSphinx (5prealpha C API) on a JSGF grammar
// generated from core's command grammar, and the robot's spoken replies with espeak-ng.
//
// How the recogniser works (SphinxRecognizer), on a 16 kHz mono stream fed in chunks:
//   - the grammar decoder (JSGF search, voice activity detection) closes an utterance when speech
//     ends (vad_postspeech of silence) and decodes it; the utterance's start and end are the first and
//     last word's frames, in seconds from the start of the stream;
//   - out-of-grammar rejection: a phone-loop decoder (allphone search, the model's phone language
//     model) hears the same utterance unconstrained; a sentence of the grammar scores nearly as well
//     per frame as the phone loop, while speech outside the grammar, forced onto the nearest command,
//     scores far worse. Below `reject_margin` (per speech frame) the result is rejected — except
//     "stop": a needless stop is safe, a missed one is not;
//   - "stop" is heard fast: a keyword-spotting decoder ("stop") runs beside them on every chunk and
//     reports a hit at once, with the time the word began — the correction refers to the robot's
//     state at that time (thesis §7.3), and the robot halts without waiting for the end of the
//     utterance and the grammar decode;
//   - warm-up: the model's feat.params forces batch cepstral normalisation, which makes a cold first
//     utterance unreliable; a synthesized utterance is decoded at construction.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace lfd::server {

constexpr int kSpeechRate = 16000;

struct Audio {
  int rate = kSpeechRate;
  std::vector<int16_t> samples;  // mono
  [[nodiscard]] double seconds() const { return rate > 0 ? static_cast<double>(samples.size()) / rate : 0; }
};

/// Read a RIFF/WAVE file's bytes (PCM 16-bit, or 8-bit, or 32-bit float; any rate; channels mixed to
/// mono). Throws lfd::Error naming what is wrong and what is accepted.
[[nodiscard]] Audio parse_wav(const std::string& bytes);
[[nodiscard]] std::string wav_bytes(const Audio& a);
/// Resample (libsamplerate, best sinc) to `rate`.
[[nodiscard]] Audio resample(const Audio& a, int rate);
/// Add white noise at the given SNR (dB, relative to the signal's RMS over its voiced part), seeded.
[[nodiscard]] Audio add_noise(const Audio& a, double snr_db, unsigned seed);

/// A recognised utterance (or a keyword hit).
struct Hypothesis {
  std::string text;         // the command sentence; empty when rejected as out of grammar
  std::string heard;        // what the grammar decoder made of it (also when rejected)
  double start = 0, end = 0;  // s since the start of the stream: first and last word
  bool keyword = false;     // the fast "stop" path
  double margin = 0;        // per-frame score of the grammar path relative to the phone loop (higher: surer)
  [[nodiscard]] bool rejected() const { return text.empty(); }
};

/// Audio in, timed hypotheses out: the interface another offline engine would implement.
class Recognizer {
 public:
  virtual ~Recognizer() = default;
  /// Start a new stream (time 0 at its next sample).
  virtual void reset() = 0;
  /// 16 kHz mono samples; returns keyword hits at once and utterances once their end is heard.
  virtual std::vector<Hypothesis> feed(const int16_t* pcm, size_t n) = 0;
  /// The stream ended: decode what is left.
  virtual std::vector<Hypothesis> finish() = 0;
};

struct SphinxOptions {
  std::string model_dir = "/usr/share/pocketsphinx/model/en-us";
  int vad_postspeech = 25;        // frames (10 ms) of silence that end an utterance
  double vad_threshold = 2.5;     // the detector's speech/noise ratio. At 2.0 (the default) a 20 dB noise floor
                                  // opened "speech" at the first frame and the noise spoilt the rejection score
                                  // (corpus accuracy 93.8 %); at 3.0 sentences broke at weak syllables (89.8 %);
                                  // 2.5: 95.0 %, out-of-grammar rejection 91.7 %
  double reject_margin = 2.0;     // per-frame score over the phone loop below which an utterance is rejected
                                  // (calibrated on the espeak voice en-us+m1, which the tests do not use)
  double confirm_margin = -25;    // between this and reject_margin: accepted if the spotter finds the phrase
  double confirm_threshold = 1e-5;   // the confirming spotter's threshold (1e-10 and 1e-20 took more
                                     // out-of-grammar speech for commands)
  double keyword_threshold = 1e-10;  // 1e-20 took the "start" of "start demonstration" for "stop"
  bool warm_up = true;
};

class SphinxRecognizer final : public Recognizer {
 public:
  /// Throws lfd::Error when the model or the grammar cannot be loaded (naming the file or the line).
  SphinxRecognizer(const std::string& jsgf, const SphinxOptions& opt = {});
  ~SphinxRecognizer() override;
  void reset() override;
  std::vector<Hypothesis> feed(const int16_t* pcm, size_t n) override;
  std::vector<Hypothesis> finish() override;
  /// Decode a whole recording (reset, feed, finish).
  std::vector<Hypothesis> recognize(const Audio& a);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// espeak-ng synthesis (its native 22050 Hz); one process-wide engine, serialised.
[[nodiscard]] Audio synthesize(const std::string& text, const std::string& voice = "en-us", int words_per_minute = 160);

}  // namespace lfd::server
