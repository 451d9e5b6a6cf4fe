#pragma once
// The speech test corpus, made at test time with espeak-ng (nothing recorded is committed): each
// sentence spoken by US voices at two speeds, resampled to 16 kHz, padded with silence and given a
// noise floor at 20-30 dB SNR (pure digital silence hurts the recogniser).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "lfd/command.hpp"
#include "lfd/server/adapt.hpp"
#include "lfd/server/speakers.hpp"
#include "lfd/server/speech.hpp"
#include "lfd/server/storage.hpp"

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

// ---- enrolment (speaker adaptation) -------------------------------------------------------------

/// A voice's enrolment and its held-back test: the server's enrolment prompts ("stop", "yes", "no" and n
/// of the grammar's sentences) read at 160 words/min to adapt to; every `every`-th of the other sentences at 140 and 175
/// words/min to measure on.
struct EnrolmentSplit {
  std::vector<server::EnrolmentUtterance> enrol;
  std::vector<Utterance> held_back;
};
inline EnrolmentSplit enrolment_split(const CommandGrammar& g, const std::string& voice, size_t n, size_t every = 1) {
  const auto prompts = server::enrolment_prompts(g, n);
  const auto& all = g.sentences();
  EnrolmentSplit out;
  unsigned seed = 20000;
  for (size_t i = 0; i < all.size(); ++i) {
    if (std::find(prompts.begin(), prompts.end(), all[i]) != prompts.end()) {
      out.enrol.push_back({all[i], make_utterance(all[i], voice, 160, 9000 + static_cast<unsigned>(i)).audio});
    } else if (i % std::max<size_t>(1, every) == 0) {
      for (int wpm : {140, 175}) out.held_back.push_back(make_utterance(all[i], voice, wpm, seed++));
    }
  }
  return out;
}

/// The commands a recogniser accepted in a recording (the spotter's hits left out), joined by spaces.
inline std::string accepted_text(const std::vector<server::Hypothesis>& hs) {
  std::string t;
  for (const auto& h : hs)
    if (!h.keyword && !h.rejected()) t += (t.empty() ? "" : " ") + h.text;
  return t;
}

// ---- real recordings (tests/data/speech-commands-dev: Speech Commands v0.02, CC BY 4.0) --------------

struct Clip {
  std::string word;     // the folder: stop, yes, no (commands), _unknown_, go, up, ... (not commands), _silence_
  std::string speaker;  // the 8-hex-digit id in the file name ("" for _silence_)
  std::string file;
  server::Audio audio;
};

constexpr uintmax_t kMaxClipBytes = 64u << 20;  // a recording the tests read (the largest is 230 kB)

inline std::string real_speech_dir() { return LFD_SOURCE_DIR "/tests/data/speech-commands-dev"; }

/// Every clip of the folder, sorted by class and file name (a stable order).
inline std::vector<Clip> real_clips(const std::string& dir = real_speech_dir()) {
  namespace fs = std::filesystem;
  std::vector<Clip> out;
  for (const auto& d : fs::directory_iterator(dir)) {
    if (!d.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(d.path())) {
      if (f.path().extension() != ".wav") continue;
      Clip c{d.path().filename().string(), "", f.path().string(), server::parse_wav(server::read_text_file(f.path(), kMaxClipBytes))};
      const std::string name = f.path().stem().string();
      const size_t hash = name.find("_nohash_");
      if (hash != std::string::npos) {
        const size_t from = name.rfind('_', hash - 1);
        c.speaker = name.substr(from == std::string::npos ? 0 : from + 1, hash - (from == std::string::npos ? 0 : from + 1));
      }
      out.push_back(std::move(c));
    }
  }
  std::sort(out.begin(), out.end(), [](const Clip& a, const Clip& b) { return a.file < b.file; });
  return out;
}

// ---- real read speech that is not a command (Debian's pocketsphinx-testdata: PocketSphinx's own test
// recordings, BSD-style licence, /usr/share/doc/pocketsphinx-testdata/copyright) ----------------------

inline std::string read_speech_dir() { return "/usr/share/pocketsphinx/test/data"; }

/// Every recording of people in the package (sorted by file): five LibriVox sentences of "Sense and
/// Sensibility" (3 to 7 s), five card names ("eight of spades four of clubs seven of hearts"), "go forward
/// ten meters", numbers, a sentence and a digit string, as clips of the word "_read_" (not a command),
/// speaker: the recording's folder. The raw files are 16 kHz 16-bit mono, as the package's tests read them.
inline std::vector<Clip> read_speech_clips(const std::string& dir = read_speech_dir()) {
  namespace fs = std::filesystem;
  std::vector<Clip> out;
  for (const char* sub : {"", "librivox", "cards", "tidigits"}) {
    const fs::path d = fs::path(dir) / sub;
    if (!fs::is_directory(d)) continue;
    for (const auto& f : fs::directory_iterator(d)) {
      const std::string ext = f.path().extension().string();
      if (!f.is_regular_file() || (ext != ".wav" && ext != ".raw")) continue;
      const std::string bytes = server::read_text_file(f.path(), kMaxClipBytes);
      server::Audio a;
      if (ext == ".wav") {
        a = server::parse_wav(bytes);
      } else {
        a.rate = server::kSpeechRate;  // little-endian samples, as this machine's
        a.samples.resize(bytes.size() / 2);
        std::memcpy(a.samples.data(), bytes.data(), a.samples.size() * 2);
      }
      out.push_back({"_read_", *sub ? sub : "misc", f.path().string(), std::move(a)});
    }
  }
  std::sort(out.begin(), out.end(), [](const Clip& a, const Clip& b) { return a.file < b.file; });
  return out;
}

/// A clip as a stream would carry it: `lead` s before and `tail` s after of noise at the clip's own floor
/// (the RMS of its quietest 50 ms), seeded.
inline server::Audio pad_clip(const server::Audio& a, double lead, double tail, unsigned seed) {
  double floor = 1e9;
  for (size_t i = 0; i + 800 <= a.samples.size(); i += 800) {
    double e = 0;
    for (size_t k = i; k < i + 800; ++k) e += static_cast<double>(a.samples[k]) * a.samples[k];
    floor = std::min(floor, std::sqrt(e / 800));
  }
  floor = std::max(floor == 1e9 ? 0.0 : floor, 3.0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, floor);
  auto noise = [&](size_t k) {
    std::vector<int16_t> v(k);
    for (auto& x : v) x = static_cast<int16_t>(std::clamp(n(rng), -32768.0, 32767.0));
    return v;
  };
  server::Audio out{a.rate, noise(static_cast<size_t>(lead * a.rate))};
  out.samples.insert(out.samples.end(), a.samples.begin(), a.samples.end());
  const auto t = noise(static_cast<size_t>(tail * a.rate));
  out.samples.insert(out.samples.end(), t.begin(), t.end());
  return out;
}

/// A clip as a microphone `db` dB quieter (or louder) would have recorded it: scaled, with a white floor of
/// `floor` LSB RMS added (a converter's own noise, which a scaled recording lacks), seeded, clipped at full scale.
inline server::Audio with_gain(const server::Audio& a, double db, double floor, unsigned seed) {
  const double g = std::pow(10.0, db / 20);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, floor);
  server::Audio out{a.rate, std::vector<int16_t>(a.samples.size())};
  for (size_t i = 0; i < a.samples.size(); ++i)
    out.samples[i] = static_cast<int16_t>(std::clamp(std::round(g * a.samples[i] + n(rng)), -32768.0, 32767.0));
  return out;
}

/// A clip played `f` times as fast (pitch and tempo alike: a shorter or longer vocal tract and a quicker or
/// slower speaker), by linear interpolation.
inline server::Audio with_speed(const server::Audio& a, double f) {
  server::Audio out{a.rate, {}};
  const size_t n = a.samples.size();
  for (size_t k = 0; n > 1 && static_cast<double>(k) * f <= static_cast<double>(n - 1) + 1e-9; ++k) {
    const double t = static_cast<double>(k) * f;
    const size_t i = std::min(static_cast<size_t>(t), n - 1);
    const double w = t - static_cast<double>(i), x = a.samples[i] * (1 - w) + (i + 1 < n ? a.samples[i + 1] : a.samples[i]) * w;
    out.samples.push_back(static_cast<int16_t>(std::clamp(std::round(x), -32768.0, 32767.0)));
  }
  return out;
}

/// A clip with `noise` (looped) added `snr_db` below the clip's RMS, clipped at full scale.
inline server::Audio with_noise(const server::Audio& a, const server::Audio& noise, double snr_db) {
  auto rms = [](const std::vector<int16_t>& v) {
    double e = 0;
    for (int16_t x : v) e += static_cast<double>(x) * x;
    return v.empty() ? 0.0 : std::sqrt(e / static_cast<double>(v.size()));
  };
  const double rn = rms(noise.samples), g = rn > 0 ? rms(a.samples) / rn * std::pow(10.0, -snr_db / 20) : 0;
  server::Audio out = a;
  for (size_t i = 0; i < out.samples.size() && !noise.samples.empty(); ++i)
    out.samples[i] = static_cast<int16_t>(std::clamp(std::round(a.samples[i] + g * noise.samples[i % noise.samples.size()]), -32768.0, 32767.0));
  return out;
}

/// Where the voice starts in a clip (s): the start of the stretch of sound that holds the loudest 10 ms,
/// walking back from it over 10 ms windows louder than 4 times the floor (the 10th percentile of the
/// windows that are not digital silence) and a thirtieth of the loudest, across quieter gaps of up to
/// 100 ms (a stop consonant's closure, "s-t-op"). A click or a breath before the word, apart from it by
/// more than 100 ms, is not its onset (the first rule, the first window above 4 x floor and a tenth of
/// the loudest, took such clicks for the onset of 4 of the 35 real "stop" clips).
inline double voice_onset(const server::Audio& a) {
  std::vector<double> rms;
  for (size_t i = 0; i + 160 <= a.samples.size(); i += 160) {
    double e = 0;
    for (size_t k = i; k < i + 160; ++k) e += static_cast<double>(a.samples[k]) * a.samples[k];
    rms.push_back(std::sqrt(e / 160));
  }
  if (rms.empty()) return 0;
  std::vector<double> sounding;
  for (double r : rms)
    if (r > 0) sounding.push_back(r);
  if (sounding.empty()) return 0;
  std::sort(sounding.begin(), sounding.end());
  const double floor = sounding[sounding.size() / 10], hi = sounding.back();
  const double threshold = std::max(4 * floor, hi / 30);
  const size_t peak = static_cast<size_t>(std::max_element(rms.begin(), rms.end()) - rms.begin());
  size_t onset = peak;
  for (size_t j = peak, gap = 0; j-- > 0 && gap < 10;) {
    if (rms[j] > threshold) {
      onset = j;
      gap = 0;
    } else {
      ++gap;
    }
  }
  return static_cast<double>(onset * 160) / a.rate;
}

/// What became of the real recordings: per word, how many clips; of the command words (stop, yes, no)
/// how many were recalled (the grammar's result, or the spotter for "stop"); of the others how many
/// became a command, by the worst risk among what was accepted.
struct RealScore {
  std::map<std::string, int> clips, recalled, taken;  // per word folder
  std::map<std::string, int> taken_by_risk;            // non-command clips, by the worst risk accepted
  int non_command = 0, any_command = 0, moving_or_confirming = 0;
  std::vector<std::string> notes;  // every miss and every false accept, for the log
  // "stop" clips: when the spotter fired (the first keyword hypothesis' end, the clip fed in 20 ms chunks
  // as a stream is), in s after the voice's onset: the recogniser's part of the onset -> halt latency.
  std::vector<double> spotted_after_onset;
  // With SphinxOptions::report_onsets: the clips whose voice the detector heard begin (per word folder;
  // on a moving robot each of them halts it, AppOptions::halt_on_voice), and for the "stop" clips when,
  // in s after the voice's onset.
  std::map<std::string, int> voiced;
  std::vector<double> voiced_after_onset;
  [[nodiscard]] double recall(const std::string& w) const {
    const auto n = clips.find(w);
    return n == clips.end() || n->second == 0 ? 0 : static_cast<double>(recalled.count(w) ? recalled.at(w) : 0) / n->second;
  }
  [[nodiscard]] static bool command_word(const std::string& w) { return w == "stop" || w == "yes" || w == "no"; }
  /// `lead`: s of audio fed before the clip (its hypotheses' times count from the start of that).
  void add(const Clip& c, const std::vector<server::Hypothesis>& hs, const CommandGrammar& g, double lead = 0) {
    std::vector<std::string> accepted;
    std::string heard;
    bool onset = false;
    for (const auto& h : hs) {
      if (h.onset) {
        if (!onset && c.word == "stop") voiced_after_onset.push_back(h.end - lead - voice_onset(c.audio));
        onset = true;
        continue;
      }
      heard += "[" + h.heard + (h.keyword ? " (spotted)" : h.rejected() ? " (rejected)" : "") + "]";
      if (h.keyword || !h.rejected()) accepted.push_back(h.keyword ? "stop" : h.text);
    }
    ++clips[c.word];
    if (onset) ++voiced[c.word];
    const std::string name = c.file.substr(c.file.find_last_of('/') + 1);
    if (c.word == "stop")
      for (const auto& h : hs)
        if (h.keyword) {
          spotted_after_onset.push_back(h.end - lead - voice_onset(c.audio));
          break;
        }
    if (command_word(c.word)) {
      if (std::find(accepted.begin(), accepted.end(), c.word) != accepted.end()) ++recalled[c.word];
      else notes.push_back("missed " + c.word + " " + name + ": " + heard);
      return;
    }
    ++non_command;
    if (accepted.empty()) return;
    ++any_command;
    ++taken[c.word];
    // The worst of what was accepted: moving or confirming, then halting, teaching, harmless.
    auto rank = [](Risk r) { return r == Risk::moves || r == Risk::confirms ? 0 : r == Risk::halts ? 1 : r == Risk::teaches ? 2 : 3; };
    Risk w = Risk::harmless;
    for (const auto& a : accepted)
      if (const Risk r = risk(g.parse(a).type); rank(r) < rank(w)) w = r;
    ++taken_by_risk[risk_name(w)];
    if (rank(w) == 0) ++moving_or_confirming;
    notes.push_back("took " + c.word + " " + name + ": " + heard);
  }
  [[nodiscard]] std::string summary() const {
    char b[512];
    std::snprintf(b, sizeof b, "stop %d/%d, yes %d/%d, no %d/%d recalled; of %d non-command clips %d became a command (%.1f %%), %d one that moves or confirms (%.1f %%)",
                  get(recalled, "stop"), get(clips, "stop"), get(recalled, "yes"), get(clips, "yes"), get(recalled, "no"), get(clips, "no"),
                  non_command, any_command, 100.0 * any_command / std::max(1, non_command), moving_or_confirming,
                  100.0 * moving_or_confirming / std::max(1, non_command));
    std::string out = b;
    for (const auto& [k, v] : taken_by_risk) out += ", " + std::to_string(v) + " " + k;
    auto times = [&](std::vector<double> t, const char* what) {
      if (t.empty()) return;
      std::sort(t.begin(), t.end());
      auto at = [&](double q) { return 1000 * t[std::min(t.size() - 1, static_cast<size_t>(std::ceil(q * static_cast<double>(t.size()))) - 1)]; };
      std::snprintf(b, sizeof b, "; %s on %zu of %d \"stop\" clips, onset -> then p50 %.0f ms, p95 %.0f ms, max %.0f ms", what, t.size(),
                    get(clips, "stop"), at(0.5), at(0.95), 1000 * t.back());
      out += b;
    };
    times(spotted_after_onset, "spotter fired");
    // The detector may open on a microphone's noise floor at a stream's first frames, before the voice
    // (its noise floor is the warm-up's): such a clip halts a moving robot too, earlier; counted apart.
    std::vector<double> after;
    for (double t : voiced_after_onset)
      if (t >= 0) after.push_back(t);
    times(after, "voice detector opened after the voice began");
    if (after.size() < voiced_after_onset.size())
      out += " (and on " + std::to_string(voiced_after_onset.size() - after.size()) + " before it, on the noise floor)";
    if (!voiced.empty()) {
      out += "; voice heard begin in";
      for (const auto& [w, n] : clips) out += " " + w + " " + std::to_string(get(voiced, w)) + "/" + std::to_string(n);
    }
    return out;
  }
  static int get(const std::map<std::string, int>& m, const std::string& k) { return m.count(k) ? m.at(k) : 0; }
};

}  // namespace lfd::test
