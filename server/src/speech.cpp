#include "lfd/server/speech.hpp"

#include <algorithm>
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif
#include <cctype>
#include <cmath>
#include <functional>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <random>
#include <sstream>
#include <system_error>
#include <thread>

#include <unistd.h>

#include <espeak-ng/speak_lib.h>
#include <pocketsphinx.h>
#include <sphinxbase/cmn.h>
#include <sphinxbase/ngram_model.h>
#include <sphinxbase/feat.h>
#include <samplerate.h>

#include "lfd/error.hpp"
#include "sphinx_decoder.hpp"

namespace lfd::server {

// ---- audio ---------------------------------------------------------------------------------------

namespace {
uint32_t u32(const std::string& b, size_t at) {
  return static_cast<uint8_t>(b[at]) | static_cast<uint8_t>(b[at + 1]) << 8 | static_cast<uint8_t>(b[at + 2]) << 16 |
         static_cast<uint32_t>(static_cast<uint8_t>(b[at + 3])) << 24;
}
uint16_t u16(const std::string& b, size_t at) { return static_cast<uint16_t>(static_cast<uint8_t>(b[at]) | static_cast<uint8_t>(b[at + 1]) << 8); }
void put32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s += static_cast<char>((v >> (8 * i)) & 0xff);
}
void put16(std::string& s, uint16_t v) {
  s += static_cast<char>(v & 0xff);
  s += static_cast<char>(v >> 8);
}
}  // namespace

Audio parse_wav(const std::string& b) {
  const std::string accepted = "a RIFF/WAVE file with PCM 8/16-bit or float 32-bit samples, any rate, mono or multi-channel";
  if (b.size() < 12 || b.compare(0, 4, "RIFF") != 0 || b.compare(8, 4, "WAVE") != 0) throw Error("not a WAV file (no RIFF/WAVE header)", accepted);
  int format = 0, channels = 0, bits = 0;
  uint32_t rate = 0;
  size_t at = 12;
  while (at + 8 <= b.size()) {
    std::string id = b.substr(at, 4);
    for (char& c : id)  // named in errors: printable only
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) c = '?';
    const uint32_t size = u32(b, at + 4);
    const size_t body = at + 8;
    if (body + size > b.size() && id != "data") throw Error("WAV chunk '" + id + "' runs past the end of the file", accepted);
    if (id == "fmt ") {
      if (size < 16) throw Error("WAV fmt chunk too short", accepted);
      format = u16(b, body);
      channels = u16(b, body + 2);
      rate = u32(b, body + 4);
      bits = u16(b, body + 14);
      if (format == 0xFFFE && size >= 26) format = u16(b, body + 24);  // WAVE_FORMAT_EXTENSIBLE: the sub-format
    } else if (id == "data") {
      if (!channels || !rate) throw Error("WAV data before its fmt chunk", accepted);
      if (channels > 32) throw Error("WAV with " + std::to_string(channels) + " channels", "1 to 32 channels");
      if (rate < 1000 || rate > 384000) throw Error("WAV sample rate " + std::to_string(rate) + " Hz", "1000 to 384000 Hz");
      if (!((format == 1 && (bits == 16 || bits == 8)) || (format == 3 && bits == 32)))
        throw Error("unsupported WAV sample format " + std::to_string(format) + " with " + std::to_string(bits) + " bits", accepted);
      const size_t n = std::min<size_t>(size, b.size() - body);
      const size_t frame = static_cast<size_t>(channels) * bits / 8;
      Audio a;
      a.rate = static_cast<int>(rate);
      a.samples.reserve(n / frame);
      for (size_t f = 0; f + frame <= n; f += frame) {
        double sum = 0;
        for (int c = 0; c < channels; ++c) {
          const size_t p = body + f + static_cast<size_t>(c) * bits / 8;
          if (bits == 16) sum += static_cast<int16_t>(u16(b, p));
          else if (bits == 8) sum += (static_cast<uint8_t>(b[p]) - 128) * 256.0;
          else {
            float v;
            const uint32_t raw = u32(b, p);
            std::memcpy(&v, &raw, 4);
            if (std::isfinite(v)) sum += v * 32767.0;  // NaN and infinities (a broken file) are silence
          }
        }
        a.samples.push_back(static_cast<int16_t>(std::clamp(sum / channels, -32768.0, 32767.0)));
      }
      return a;
    }
    at = body + size + (size & 1);
  }
  throw Error("WAV file without a data chunk", accepted);
}

std::string wav_bytes(const Audio& a) {
  std::string s = "RIFF";
  put32(s, static_cast<uint32_t>(36 + 2 * a.samples.size()));
  s += "WAVEfmt ";
  put32(s, 16);
  put16(s, 1);
  put16(s, 1);
  put32(s, static_cast<uint32_t>(a.rate));
  put32(s, static_cast<uint32_t>(a.rate * 2));
  put16(s, 2);
  put16(s, 16);
  s += "data";
  put32(s, static_cast<uint32_t>(2 * a.samples.size()));
  for (int16_t v : a.samples) put16(s, static_cast<uint16_t>(v));
  return s;
}

Audio resample(const Audio& a, int rate) {
  if (a.rate <= 0 || rate <= 0) throw Error("cannot resample from " + std::to_string(a.rate) + " Hz to " + std::to_string(rate) + " Hz", "positive rates");
  if (a.rate == rate || a.samples.empty()) return {rate, a.samples};
  std::vector<float> in(a.samples.size()), out(static_cast<size_t>(std::ceil(a.samples.size() * static_cast<double>(rate) / a.rate)) + 64);
  src_short_to_float_array(a.samples.data(), in.data(), static_cast<int>(in.size()));
  SRC_DATA d{};
  d.data_in = in.data();
  d.input_frames = static_cast<long>(in.size());
  d.data_out = out.data();
  d.output_frames = static_cast<long>(out.size());
  d.src_ratio = static_cast<double>(rate) / a.rate;
  if (const int err = src_simple(&d, SRC_SINC_BEST_QUALITY, 1)) throw Error(std::string("resampling failed: ") + src_strerror(err));
  Audio r{rate, std::vector<int16_t>(static_cast<size_t>(d.output_frames_gen))};
  src_float_to_short_array(out.data(), r.samples.data(), static_cast<int>(r.samples.size()));
  return r;
}

Audio add_noise(const Audio& a, double snr_db, unsigned seed) {
  // Signal power over the voiced samples (above 1 % of full scale), so leading silence does not count.
  double power = 0;
  size_t voiced = 0;
  for (int16_t v : a.samples)
    if (std::abs(v) > 327) {
      power += static_cast<double>(v) * v;
      ++voiced;
    }
  const double rms = voiced ? std::sqrt(power / voiced) : 1000.0;
  const double noise_rms = rms / std::pow(10.0, snr_db / 20.0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise_rms);
  Audio out = a;
  for (auto& v : out.samples) v = static_cast<int16_t>(std::clamp(v + n(rng), -32768.0, 32767.0));
  return out;
}

// ---- synthesis -----------------------------------------------------------------------------------

namespace {
std::mutex espeak_mu;
int espeak_rate = 0;
int collect(short* wav, int n, espeak_EVENT* events) {
  auto* out = static_cast<std::vector<int16_t>*>(events->user_data);
  if (wav && n > 0) out->insert(out->end(), wav, wav + n);
  return 0;
}
}  // namespace

Audio synthesize(const std::string& text, const std::string& voice, int words_per_minute) {
  std::lock_guard<std::mutex> lock(espeak_mu);
  if (!espeak_rate) {
    espeak_rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr, 0);
    if (espeak_rate <= 0) throw Error("espeak-ng could not be initialised (is espeak-ng-data installed?)");
    espeak_SetSynthCallback(collect);
  }
  if (espeak_SetVoiceByName(voice.c_str()) != EE_OK) throw Error("espeak-ng has no voice '" + voice + "'", "en-us, en-us+m3, en-us+f3, ...");
  espeak_SetParameter(espeakRATE, words_per_minute, 0);
  std::vector<int16_t> samples;
  if (espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr, &samples) != EE_OK)
    throw Error("espeak-ng could not speak \"" + text + "\"");
  return {espeak_rate, std::move(samples)};
}

// ---- recognition ---------------------------------------------------------------------------------

bool pronunciation_variant(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  auto phones = [](const std::string& p) {
    std::vector<std::string> out;
    std::istringstream in(p);
    for (std::string ph; in >> ph;) out.push_back(ph);
    return out;
  };
  auto vowel = [](const std::string& ph) { return !ph.empty() && std::strchr("AEIOU", ph[0]) != nullptr; };
  for (const auto& pa : a)
    for (const auto& pb : b) {
      const auto x = phones(pa), y = phones(pb);
      if (y.size() == x.size() + 1 && std::equal(x.begin(), x.end(), y.begin())) return true;
      if (x.size() != y.size() || x == y) continue;
      bool only_vowels = true;
      for (size_t i = 0; i < x.size() && only_vowels; ++i) only_vowels = x[i] == y[i] || (vowel(x[i]) && vowel(y[i]));
      if (only_vowels) return true;
    }
  return false;
}

double phone_error_rate(const std::vector<std::string>& heard, const std::vector<std::string>& expected) {
  // Levenshtein distance, one row at a time.
  std::vector<size_t> row(expected.size() + 1);
  for (size_t j = 0; j < row.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= heard.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= expected.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({above + 1, row[j - 1] + 1, diagonal + (heard[i - 1] == expected[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return static_cast<double>(row.back()) / static_cast<double>(std::max<size_t>(1, expected.size()));
}

std::optional<double> speech_level(const int16_t* pcm, size_t n) {
  constexpr size_t kFrame = 400, kHop = 160, kLoudest = 20;  // 25 ms, 10 ms at 16 kHz
  if (n < kFrame) return std::nullopt;
  std::vector<double> log_energy;
  for (size_t at = 0; at + kFrame <= n; at += kHop) {
    double e = 1.0;  // one LSB squared: digital silence has a level too
    for (size_t i = at; i < at + kFrame; ++i) e += static_cast<double>(pcm[i]) * pcm[i];
    log_energy.push_back(std::log(e));
  }
  const size_t k = std::min(kLoudest, log_energy.size());
  std::nth_element(log_energy.begin(), log_energy.begin() + static_cast<long>(k - 1), log_energy.end(), std::greater<>());
  double sum = 0;
  for (size_t i = 0; i < k; ++i) sum += log_energy[i];
  return sum / static_cast<double>(k);
}

namespace {
using detail::Decoder;
using detail::IeeeFloats;
using detail::sphinx_mu;

// The n most frequent words of the model's language model (its unigrams), most frequent first; read
// once per model directory.
std::vector<std::string> frequent_words(const std::string& model_dir, size_t n) {
  static std::mutex mu;
  static std::map<std::string, std::vector<std::string>> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto& words = cache[model_dir];
  if (words.empty()) {
    logmath_t* lmath = logmath_init(1.0001, 0, 0);
    ngram_model_t* lm = ngram_model_read(nullptr, (model_dir + "/en-us.lm.bin").c_str(), NGRAM_AUTO, lmath);
    if (!lm) {
      logmath_free(lmath);
      throw Error("PocketSphinx could not load the language model " + model_dir + "/en-us.lm.bin", "install pocketsphinx-en-us");
    }
    std::vector<std::pair<int32, std::string>> scored;
    const int32 count = static_cast<int32>(ngram_model_get_counts(lm)[0]);
    for (int32 wid = 0; wid < count; ++wid) {
      const char* w = ngram_word(lm, wid);
      if (!w || w[0] == '<' || !std::isalpha(static_cast<unsigned char>(w[0]))) continue;
      scored.emplace_back(ngram_score(lm, w, nullptr), w);
    }
    ngram_model_free(lm);
    logmath_free(lmath);
    std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (auto& [score, w] : scored) words.push_back(std::move(w));
  }
  return {words.begin(), words.begin() + static_cast<long>(std::min(n, words.size()))};
}

// A pronunciation dictionary of only the words a recogniser's decoders use (every pronunciation the
// model's has), in a file of its own while they load it: a decoder holds its dictionary whole, and the
// model's 134,000 words cost 22 MB and 0.15 s per decoder (pocketsphinx_continuous, maximum resident
// 37 MB with it, 14.5 MB with two words). Without a file to write, path() is empty: the model's.
class SmallDictionary {
 public:
  SmallDictionary(Decoder& full, const std::set<std::string>& words) {
    if (words.empty()) return;
    std::string text;
    for (const auto& w : words) {
      const auto said = full.pronunciations(w);
      for (size_t k = 0; k < said.size(); ++k) text += (k == 0 ? w : w + "(" + std::to_string(k + 1) + ")") + " " + said[k] + "\n";
    }
    std::error_code ec;
    std::string path = (std::filesystem::temp_directory_path(ec) / "lfd-dict-XXXXXX").string();
    const int fd = ec ? -1 : ::mkstemp(path.data());
    if (fd < 0) return;
    bool written = true;
    for (size_t at = 0; at < text.size() && written;) {
      const ssize_t n = ::write(fd, text.data() + at, text.size() - at);
      written = n > 0;
      at += written ? static_cast<size_t>(n) : 0;
    }
    ::close(fd);
    if (written) path_ = path;
    else std::remove(path.c_str());
  }
  SmallDictionary(const SmallDictionary&) = delete;
  SmallDictionary& operator=(const SmallDictionary&) = delete;
  ~SmallDictionary() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace

// Frames of speech before the voice activity detector says "speech" (its -vad_startspeech).
constexpr int kStartSpeech = 10;
constexpr long kKeywordAfterSpeech = kSpeechRate * 3 / 10;  // samples: 0.3 s

struct SphinxRecognizer::Impl {
  SphinxOptions opt;
  CommandGrammar commands;
  explicit Impl(const CommandGrammar& g) : commands(g) {}
  Decoder grammar, phones, keyword;
  Decoder verifier;       // the grammar with out-of-grammar words beside the commands (garbage_words > 0)
  std::unique_ptr<WordClassifier> words;  // SphinxOptions::word_model_dir; used by one pass at a time
  std::set<std::string> garbage_words;  // the verifier's out-of-grammar words
  std::vector<int16_t> utterance;  // the audio of the grammar decoder's open utterance
  long samples = 0;          // fed so far in this stream
  bool speaking = false;     // the grammar decoder's VAD
  // Times come from the detector's transitions: with silence removal the decoder's frame numbers
  // do not map to stream time. Speech began startspeech frames before the detector said so; it
  // ended postspeech frames before the detector said silence.
  long speech_start = 0, speech_end = 0;
  bool keyword_fired = false;  // one hit per stretch of speech
  long silence_since = -(1L << 40);  // stream sample at which the detector last said silence after speech
  // A rejected utterance waits join_window for more speech: a pause inside a sentence ("the left ...
  // hand") must not split it into two rejected halves.
  struct Pending {
    Hypothesis h;                 // heard empty: nothing decodable yet
    std::vector<int16_t> audio;   // from its decoder utterance's start to its close
    long start = 0, closed = 0;   // stream samples
    bool joining = false;         // speech resumed within the window: the next close decodes both
  };
  std::optional<Pending> pending;

  // The second pass begun early (SphinxOptions::early_end_frames): its own grammar and phone-loop
  // decoders (the live ones go on listening meanwhile), the pass running, and the early detector's state.
  Decoder grammar_whole, phones_whole;
  [[nodiscard]] bool early() const { return opt.batch_cmn && opt.early_end_frames > 0 && opt.early_end_frames < opt.vad_postspeech; }
  struct Early {
    long start = 0, end = 0;  // the speech it decodes, stream samples
    std::optional<Hypothesis> result;
    bool failed = false;
    std::atomic<bool> done{false};
    std::thread worker;
  };
  std::unique_ptr<Early> early_pass;
  SphinxRecognizer::SecondPasses passes;
  bool early_speaking = false;  // the live phone loop's detector, which ends speech after early_end_frames
  std::vector<int16_t> untracked;  // live audio the second pass's front ends have not heard yet (a pass ran)
  // The speech level the live decoders' running mean stands for (SphinxOptions::level_shift): the
  // warm-up's, then each pass's weighted about as the mean weighs its frames; nullopt until a first pass.
  // `pass_level`: the level the second pass's own decoders' mean stands for after their pass, taken
  // when the live decoders take their mean (live_hear_again; a pass begun early and discarded is not).
  // `level_warm`: restored with the warmed-up mean per stream.
  std::optional<double> level, pass_level, level_warm;

  ~Impl() { settle(); }
  // Wait for the pass begun early, if one runs (one pass at a time: they share the verifier).
  void settle() {
    if (early_pass && early_pass->worker.joinable()) early_pass->worker.join();
  }
  // The second pass's front ends hear the live stream too, so that their noise estimate is this
  // microphone's, as the live decoders' is (it decides the noise removal: on the real recordings, a
  // second pass whose estimate and running mean came from its earlier passes only heard 2 "stop"s fewer
  // and took "yes" from 3 clips that were not); while a pass runs, what they have not heard waits.
  void track(const int16_t* p, size_t n) {
    untracked.insert(untracked.end(), p, p + n);
    if (early_pass && !early_pass->done.load(std::memory_order_acquire)) return;
    catch_up();
  }
  void catch_up() {
    settle();
    for (Decoder* d : {&grammar_whole, &phones_whole}) d->front_end(untracked.data(), untracked.size());
    untracked.clear();
  }

  // The second pass's own decoders take the live grammar decoder's running mean, unless they normalise
  // by the utterance's own (SphinxOptions::utterance_mean).
  void pass_follows_live() {
    if (!opt.utterance_mean)
      for (Decoder* d : {&grammar_whole, &phones_whole}) d->follow_mean(grammar);
  }

  // After a second pass on its own decoders: the live ones' front ends hear its audio again as a whole, as
  // when they decoded it themselves (their noise estimate then evolves as without the early pass), and on
  // the running mean they go on from the mean the pass ended with.
  void live_hear_again(const std::vector<int16_t>& audio) {
    for (Decoder* d : {&grammar, &phones}) {
      d->front_end(audio.data(), audio.size(), true);
      if (!opt.utterance_mean) d->follow_mean(grammar_whole);
    }
    if (pass_level) level = std::exchange(pass_level, std::nullopt);
  }

  // Samples of the stream's end the word classifier hears when it ended with no utterance open: the
  // longest voice it hears, with the second pass's padding on both sides.
  [[nodiscard]] long word_tail() const { return static_cast<long>((opt.word_max_voice + 2 * opt.batch_cmn_pad) * kSpeechRate); }

  // Start the grammar and phone-loop decoders' next utterance at stream sample `at`.
  void restart(long at) {
    utterance.clear();
    grammar.start(at);
    phones.start(at);
    early_speaking = false;  // a new utterance starts its detectors in silence
  }

  // End the decoders' utterance and judge it; nullopt when nothing was heard. `g` and `p`: the grammar and
  // phone-loop decoders that heard it (the live ones, or the second pass's).
  // A hypothesis of the speech from stream sample `start` to `end` (s).
  static Hypothesis timed(long start, long end) {
    Hypothesis h;
    h.start = static_cast<double>(start) / kSpeechRate;
    h.end = static_cast<double>(std::max(start, end)) / kSpeechRate;
    return h;
  }

  std::optional<Hypothesis> judge(Decoder& g, Decoder& p, long start, long end) {
    int32 gs = 0, ps = 0;
    int sf = 0, ef = 0, psf = 0, pef = 0;
    std::vector<std::string> words, loop;
    const std::string heard = g.end(gs, sf, ef, &words);
    p.end(ps, psf, pef, &loop);
    int32 vs = 0;  // the verifier's score: not comparable with the grammar's (its grammar differs)
    std::vector<std::string> vwords;
    std::string verified;
    const bool verifying = verifier.in_utt;
    int vsf = -1, vef = -1;
    if (verifying) verified = verifier.end(vs, vsf, vef, &vwords);
    const int frames = ps_get_n_frames(g.ps);
    if (frames <= 0) return std::nullopt;
    if (heard.empty() || sf < 0) return verified_alone(loop, verified, vwords, vsf, vef, start, end);
    Hypothesis h = timed(start, end);
    h.heard = heard;
    h.frames = ef - sf + 1;
    h.margin = static_cast<double>(gs - ps) / std::max(1, h.frames);
    std::vector<std::string> expected;
    for (const auto& w : words)
      for (auto& ph : g.pronunciation(w)) expected.push_back(std::move(ph));
    h.phone_errors = phone_error_rate(loop, expected);
    if (verifying) {
      h.verified = verified;
      // One out-of-grammar word that spans most of what the grammar heard as a command: a word said
      // instead of a command. One that spans a part of it only ("left" in f3's weak "move left") is the
      // larger search pruning the command, not a better explanation of the utterance.
      const double coverage = vsf < 0 ? 0.0 : static_cast<double>(vef - vsf + 1) / std::max(1, h.frames);
      h.garbage = vwords.size() == 1 && garbage_words.count(vwords[0].substr(0, vwords[0].find('('))) > 0 &&
                  coverage >= opt.garbage_coverage;
      h.garbage_coverage = coverage;
    }
    Risk r = Risk::moves;
    try {
      r = risk(commands.parse(heard).type);
    } catch (const Error&) {
      return h;  // not one command (the grammar decoder keeps to the grammar: not expected)
    }
    h.risk = r;
    const SphinxOptions::RiskRule& rule = opt.by_risk[static_cast<size_t>(r)];
    bool out_of_grammar = h.garbage;
    if (out_of_grammar && words.size() == 1 && !rule.veto_vowel_variants)
      out_of_grammar = !pronunciation_variant(g.pronunciations(words[0].substr(0, words[0].find('('))), verifier.pronunciations(vwords[0].substr(0, vwords[0].find('('))));
    if (opt.accepts(r, h.margin, h.frames, h.phone_errors, out_of_grammar, verifying && words.size() == 1 && verified == heard, expected.size())) h.text = heard;
    if (!h.text.empty() && verifying && !h.garbage && (rule.ask_when_heard_otherwise || rule.reject_when_heard_otherwise)) {
      try {
        if (!same_meaning(commands.parse(verified), commands.parse(heard))) {
          if (rule.reject_when_heard_otherwise) h.text.clear();  // "Sorry": said again rather than done wrong
          else h.ask = true;
        }
      } catch (const Error&) {  // the verifier heard no one command: nothing to ask about
      }
    }
    return h;
  }

  // The grammar decoder heard no word in the utterance: the one-word command the verifier heard in it
  // alone, if its class takes that (RiskRule::accept_verified_alone), else nothing (as before: no "Sorry"
  // for a stretch the grammar heard nothing in, which is as often a noise as a word). `loop`: the phone
  // loop's phones; `vsf`, `vef`: the verifier's word's first and last frame.
  std::optional<Hypothesis> verified_alone(const std::vector<std::string>& loop, const std::string& verified, const std::vector<std::string>& vwords,
                                           int vsf, int vef, long start, long end) {
    if (!verifier.ps || vwords.size() != 1 || vsf < 0 || vef < vsf) return std::nullopt;
    const std::string word = vwords[0].substr(0, vwords[0].find('('));
    if (garbage_words.count(word)) return std::nullopt;
    Risk r = Risk::moves;
    try {
      r = risk(commands.parse(verified).type);
    } catch (const Error&) {
      return std::nullopt;
    }
    if (!opt.by_risk[static_cast<size_t>(r)].accept_verified_alone) return std::nullopt;
    Hypothesis h = timed(start, end);
    h.verified = verified;
    h.risk = r;
    h.frames = vef - vsf + 1;  // the verifier's word's (margin stays 0: there is no grammar path to compare)
    h.phone_errors = phone_error_rate(loop, verifier.pronunciation(vwords[0]));
    const int voice = static_cast<int>((std::max(start, end) - start) / 160);
    if (h.phone_errors > opt.max_phone_errors || h.frames < opt.garbage_coverage * std::max(1, voice)) return std::nullopt;
    h.text = verified;
    return h;
  }

  // The word classifier's opinion of a short utterance the decoders did not accept: recorded on its
  // result, and its word taken when the classifier is as sure as the word's class needs (RiskRule::word_threshold,
  // or word_threshold_heard when the grammar decoder's rejected result was the same word).
  std::optional<Hypothesis> with_word(std::optional<Hypothesis> h, const std::array<double, 4>& p, long start, long end) {
    const size_t c = static_cast<size_t>(std::max_element(p.begin(), p.end()) - p.begin());
    if (h) {
      h->classified = kWordClasses[c];
      h->classified_p = p[c];
    }
    if (c + 1 == kWordClasses.size() || (h && !h->text.empty())) return h;  // "other", or accepted
    const std::string word = kWordClasses[c];
    Risk r = Risk::moves;
    try {
      r = risk(commands.parse(word).type);
    } catch (const Error&) {
      return h;  // a grammar without the word
    }
    const SphinxOptions::RiskRule& rule = opt.by_risk[static_cast<size_t>(r)];
    const bool heard_alike = h && h->heard == word;  // the grammar decoder's rejected result was this word
    if (p[c] < (heard_alike ? std::min(rule.word_threshold, rule.word_threshold_heard) : rule.word_threshold)) return h;
    if (!h) h = timed(start, end);
    h->classified = word;
    h->classified_p = p[c];
    h->risk = r;
    h->text = word;
    h->ask = false;
    return h;
  }

  // The word classifier's opinion of `audio` (stream samples `start` to `end`) beside the decoders'
  // result `h`, when they did not accept it (and its features to the sink, accepted or not). It hears the
  // stretch twice, as it is and padded with its own floor (with_floor_padding: a word at the stretch's
  // edge), and takes each class' higher probability (cross-validated on the real clips, either framing
  // alone lost a "stop" or three "yes" the other heard; server/speech/README.md).
  std::optional<Hypothesis> classify(std::optional<Hypothesis> h, const std::vector<int16_t>& audio, long start, long end) {
    if (!words || (!opt.word_features_sink && h && !h->text.empty())) return h;
    const std::vector<int16_t> padded = with_floor_padding(audio.data(), audio.size());
    std::optional<std::array<double, 4>> p;
    for (const auto* heard : {&audio, &padded}) {
      const std::vector<float> f = words->features(heard->data(), heard->size());
      if (f.empty()) continue;
      if (opt.word_features_sink) opt.word_features_sink(f);
      if (words->model().empty()) continue;
      const auto q = word_probabilities(words->model(), f);
      if (!p) p = q;
      for (size_t c = 0; c < q.size(); ++c) (*p)[c] = std::max((*p)[c], q[c]);
    }
    return p ? with_word(std::move(h), *p, start, end) : h;
  }

  // Decode a stretch of the stream again as one utterance (the decoders are between utterances): on
  // the second pass's own decoders when it may begin early, else on the live ones.
  std::optional<Hypothesis> decode(const std::vector<int16_t>& audio, long start, long end) {
    Decoder& g = early() ? grammar_whole : grammar;
    Decoder& p = early() ? phones_whole : phones;
    std::vector<Decoder*> decoders;
    for (Decoder* d : {&g, &p, &verifier})
      if (d->ps) {
        d->start(start);
        decoders.push_back(d);
      }
    if (!opt.batch_cmn) {
      for (Decoder* d : decoders) d->process(audio.data(), audio.size());
      return judge(g, p, start, end);
    }
    // On the running mean, the pass's mean moved to the utterance's level (SphinxOptions::level_shift):
    // the first coefficient only, not its sum, so that the mean the pass ends with (PocketSphinx
    // recomputes it from the sum at the end of the utterance) is the running mean unshifted. A whole
    // utterance is one block of the front end: it is normalised by the shifted mean throughout.
    const double heard_level = opt.level_shift > 0 && !opt.utterance_mean ? speech_level(audio.data(), audio.size()).value_or(NAN) : NAN;
    const int32 frames_before = ps_get_feat(g.ps)->cmn_struct->nframe;
    if (std::isfinite(heard_level) && level) {
      const auto shift = static_cast<mfcc_t>(opt.level_shift * (heard_level - *level));
      for (Decoder* d : {&g, &p})
        if (d->ps) ps_get_feat(d->ps)->cmn_struct->cmn_mean[0] += shift;
    }
    // The utterance's own mean (PocketSphinx's batch CMN, for a whole utterance at once; the next live
    // audio switches a live decoder back to its running mean).
    if (opt.utterance_mean)
      for (Decoder* d : decoders) ps_get_feat(d->ps)->cmn = CMN_BATCH;
    // The whole-utterance passes are independent (one decoder each): side by side, the reply comes
    // sooner after the end of the voice. Without a thread to spare, one after the other.
    std::vector<std::thread> helpers;
    for (size_t i = 1; i < decoders.size(); ++i) {
      try {
        helpers.emplace_back([d = decoders[i], &audio] {
          const IeeeFloats ieee;
          d->process_whole(audio.data(), audio.size());
        });
      } catch (const std::system_error&) {
        decoders[i]->process_whole(audio.data(), audio.size());
      }
    }
    decoders[0]->process_whole(audio.data(), audio.size());
    for (auto& t : helpers) t.join();
    std::optional<Hypothesis> h = judge(g, p, start, end);
    // The word classifier hears a short utterance the decoders did not accept (an accepted one costs the
    // reply nothing: its ~20 ms per second of audio, twice and once padded, come after the decoders, on
    // the rejected path only).
    if (std::max(start, end) - start <= static_cast<long>(opt.word_max_voice * kSpeechRate)) h = classify(std::move(h), audio, start, end);
    if (std::isfinite(heard_level)) {
      // The mean took in the pass's frames with the weight frames / (frames + the frames it stood for)
      // (about: PocketSphinx leaves out frames of negative log energy). The live decoders' own pass
      // moved their mean; the second pass's decoders' mean is the live ones' once they take it.
      const double n = ps_get_n_frames(g.ps), before = std::max(0, frames_before);
      (early() ? pass_level : level) = level ? (before * *level + n * heard_level) / std::max(1.0, before + n) : heard_level;
    }
    return h;
  }

  // The audio of the open utterance around its speech, which ended at `end`: what the second pass
  // decodes, batch_cmn_pad before it and as much after it, or early_end_frames when the pass may begin
  // early (then it is the same stretch whether it began early or at the end).
  std::vector<int16_t> speech_audio(long end) const {
    const long pad = static_cast<long>(opt.batch_cmn_pad * kSpeechRate);
    const long tail = early() ? std::min(pad, opt.early_end_frames * 160L) : pad;
    const long from = std::clamp(speech_start - pad - grammar.utt_start, 0L, static_cast<long>(utterance.size()));
    const long to = std::clamp(std::max(speech_start, end) + tail - grammar.utt_start, from, static_cast<long>(utterance.size()));
    return {utterance.begin() + from, utterance.begin() + to};
  }

  // The early detector ended speech at `end` while the utterance's detector still waits: decode it now,
  // beside the live decoders.
  void begin_early(long end) {
    if (early_pass) ++passes.early_discarded;  // speech resumed since it began
    catch_up();
    pass_follows_live();
    auto e = std::make_unique<Early>();
    e->start = speech_start;
    e->end = end;
    Early* pass = e.get();
    try {
      e->worker = std::thread([this, pass, audio = speech_audio(end)] {
        const IeeeFloats ieee;
        try {
          pass->result = decode(audio, pass->start, pass->end);
        } catch (...) {  // decoded again at the end
          pass->failed = true;
        }
        pass->done.store(true, std::memory_order_release);
      });
    } catch (const std::system_error&) {
      return;  // no thread to spare: decoded at the end
    }
    early_pass = std::move(e);
  }

  // The utterance's result: the early pass's when it decoded this very speech (the same start, and the
  // detector ended vad_postspeech frames after its end, give or take the chunk's rounding: no speech
  // in between, which would have restarted the count), else decoded now.
  std::optional<Hypothesis> early_or_decode(long start, long end) {
    settle();
    std::unique_ptr<Early> e = std::move(early_pass);
    if (e && !e->failed && e->start == start && std::abs(e->end - end) <= 160) {
      ++passes.early_used;
      if (e->result) e->result->end = static_cast<double>(std::max(start, end)) / kSpeechRate;
      return std::move(e->result);
    }
    if (e) ++passes.early_discarded;
    ++passes.at_end;
    catch_up();
    pass_follows_live();
    return decode(speech_audio(end), start, end);
  }

  // The grammar decoder heard the end of speech (or the stream ended): judge the utterance, join it
  // to a waiting rejected one, or make it wait. Leaves both decoders between utterances.
  void close_utterance(std::vector<Hypothesis>& out) {
    const long start = speech_start, end = std::max(speech_start, speech_end);
    std::optional<Hypothesis> h;
    if (opt.batch_cmn) {
      int32 score;
      int sf, ef;
      grammar.end(score, sf, ef);
      phones.end(score, sf, ef);
      if (early()) {
        h = early_or_decode(start, end);
        live_hear_again(speech_audio(end));
      } else {
        ++passes.at_end;
        h = decode(speech_audio(end), start, end);
      }
    } else {
      h = judge(grammar, phones, start, end);
    }
    if (pending && pending->joining) {
      std::vector<int16_t> both = pending->audio;
      both.insert(both.end(), utterance.begin(), utterance.end());
      const long joined_start = pending->h.heard.empty() ? start : pending->start;
      if (early()) {
        catch_up();
        pass_follows_live();
      }
      std::optional<Hypothesis> j = decode(both, joined_start, end);
      if (early()) live_hear_again(both);
      if (j && !j->rejected()) {
        pending.reset();
        out.push_back(std::move(*j));
        return;
      }
      if (h && !h->rejected()) {  // the second part is a command of its own
        if (!pending->h.heard.empty()) out.push_back(std::move(pending->h));
        pending.reset();
        out.push_back(std::move(*h));
        return;
      }
      // Both rejected: the joined stretch waits in its turn (a sentence may pause twice).
      pending = Pending{j ? std::move(*j) : Hypothesis{}, std::move(both), joined_start, samples, false};
      if (pending->audio.size() > static_cast<size_t>(12 * kSpeechRate)) flush(out);
      return;
    }
    flush(out);
    if (h && !h->rejected()) out.push_back(std::move(*h));
    else if (opt.join_window > 0) pending = Pending{h ? std::move(*h) : Hypothesis{}, utterance, start, samples, false};
    else if (h) out.push_back(std::move(*h));
  }

  // Report the waiting rejected utterance, if any.
  void flush(std::vector<Hypothesis>& out) {
    if (pending && !pending->h.heard.empty()) out.push_back(std::move(pending->h));
    pending.reset();
  }
};

SphinxRecognizer::SphinxRecognizer(const CommandGrammar& command_grammar, const SphinxOptions& opt)
    : impl_(std::make_unique<Impl>(command_grammar)) {
  const std::string jsgf = command_grammar.jsgf();
  const IeeeFloats ieee;
  impl_->opt = opt;
  // Both decoders hear the same frames: the same voice activity detection.
  const Decoder::Args vad = {{"-vad_postspeech", std::to_string(opt.vad_postspeech)}, {"-vad_startspeech", std::to_string(kStartSpeech)},
                             {"-vad_threshold", std::to_string(opt.vad_threshold)}};
  std::unique_lock<std::mutex> loading(sphinx_mu());
  impl_->grammar.init(opt, vad, opt.grammar_args);
  if (ps_set_jsgf_string(impl_->grammar.ps, "grammar", jsgf.c_str()) != 0) throw Error("PocketSphinx rejected the JSGF grammar", "a grammar from CommandGrammar::jsgf()");
  ps_set_search(impl_->grammar.ps, "grammar");
  std::string full = jsgf;
  if (opt.garbage_words > 0) {
    // A word that is a command on its own (and what sounds like it) is not out of the grammar; any
    // other word alone is, also a word of the grammar ("left" is not "move left").
    std::set<std::string> vocabulary;
    for (const auto& sentence : command_grammar.sentences())
      if (sentence.find(' ') == std::string::npos) vocabulary.insert(sentence);
    std::set<std::string> sounds;  // the one-word commands' pronunciations
    for (const auto& w : vocabulary)
      for (auto& p : impl_->grammar.pronunciations(w)) sounds.insert(std::move(p));
    // The grammar's own words first (alone, "left" or "hand" is not a command), then the most frequent.
    std::vector<std::string> candidates;
    for (const auto& sentence : command_grammar.sentences()) {
      std::istringstream ws(sentence);
      for (std::string w; ws >> w;) candidates.push_back(w);
    }
    const size_t own = candidates.size();
    for (auto& w : frequent_words(opt.model_dir, static_cast<size_t>(opt.garbage_words) * 2)) candidates.push_back(std::move(w));
    std::string alts;
    size_t frequent = 0;
    for (size_t i = 0; i < candidates.size() && frequent < static_cast<size_t>(opt.garbage_words); ++i) {
      const std::string& w = candidates[i];
      if (vocabulary.count(w) || impl_->garbage_words.count(w)) continue;
      const auto said = impl_->grammar.pronunciations(w);
      const bool homophone = std::any_of(said.begin(), said.end(), [&](const std::string& p) { return sounds.count(p) > 0; });
      if (said.empty() || homophone) continue;
      alts += (alts.empty() ? "" : " | ") + w;
      impl_->garbage_words.insert(w);
      if (i >= own) ++frequent;
    }
    const size_t pub = full.find("public <command> =");
    if (pub == std::string::npos || alts.empty()) throw Error("cannot add out-of-grammar words to the grammar", "a grammar from CommandGrammar::jsgf()");
    full.replace(pub, 18, "<command> =");
    full += "<garbage> = " + alts + ";\npublic <utterance> = <command> | <garbage>;\n";
  }
  // The other decoders load only the words they use: the grammar's (every token of its JSGF text: rule
  // names and keywords too, which are left out if the dictionary does not have them), the verifier's
  // and "stop".
  std::set<std::string> used(impl_->garbage_words.begin(), impl_->garbage_words.end());
  used.insert("stop");
  for (size_t i = 0; i < jsgf.size();) {
    auto in_word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '\'' || c == '-' || c == '_' || c == '.'; };
    size_t j = i;
    while (j < jsgf.size() && in_word(jsgf[j])) ++j;
    if (j > i) used.insert(jsgf.substr(i, j - i));
    i = j + 1;
  }
  const SmallDictionary dict(impl_->grammar, opt.small_dictionary ? used : std::set<std::string>{});
  if (opt.garbage_words > 0) {
    impl_->verifier.init(opt, vad, opt.grammar_args, dict.path());
    if (ps_set_jsgf_string(impl_->verifier.ps, "verifier", full.c_str()) != 0) throw Error("PocketSphinx rejected the grammar with out-of-grammar words");
    ps_set_search(impl_->verifier.ps, "verifier");
  }
  if (!opt.word_model_dir.empty())
    impl_->words = std::make_unique<WordClassifier>(opt.word_features_sink && opt.word_model.empty() ? WordClassifier::features_only(opt.word_model_dir)
                                                                                                   : WordClassifier(opt.word_model_dir, opt.word_model));
  Decoder::Args loop = {{"-allphone_ci", "yes"}};  // context-dependent phones: 50x slower
  loop.insert(loop.end(), opt.phone_loop_args.begin(), opt.phone_loop_args.end());
  // With the early pass, the live phone loop's detector is the early one (its live result is not used:
  // the second pass's is), and the pass has decoders of its own, set up as the live ones were.
  const Decoder::Args early_vad = {{"-vad_postspeech", std::to_string(opt.early_end_frames)}, {"-vad_startspeech", std::to_string(kStartSpeech)},
                                   {"-vad_threshold", std::to_string(opt.vad_threshold)}};
  const auto phone_loop = [&](Decoder& d, const Decoder::Args& detector) {
    d.init(opt, detector, loop, dict.path());
    if (ps_set_allphone_file(d.ps, "phones", (opt.model_dir + "/en-us-phone.lm.bin").c_str()) != 0)
      throw Error("PocketSphinx could not load the phone model " + opt.model_dir + "/en-us-phone.lm.bin");
    ps_set_search(d.ps, "phones");
  };
  phone_loop(impl_->phones, impl_->early() ? early_vad : vad);
  if (impl_->early()) phone_loop(impl_->phones_whole, vad);
  if (impl_->early()) {
    impl_->grammar_whole.init(opt, vad, opt.grammar_args, dict.path());
    if (ps_set_jsgf_string(impl_->grammar_whole.ps, "grammar", jsgf.c_str()) != 0) throw Error("PocketSphinx rejected the JSGF grammar", "a grammar from CommandGrammar::jsgf()");
    ps_set_search(impl_->grammar_whole.ps, "grammar");
  }
  char threshold[32];
  std::snprintf(threshold, sizeof threshold, "%g", opt.keyword_threshold);
  impl_->keyword.init(opt, {{"-kws_threshold", threshold}, {"-kws_delay", std::to_string(opt.keyword_delay)}}, opt.keyword_args, dict.path());
  if (ps_set_keyphrase(impl_->keyword.ps, "stop", "stop") != 0) throw Error("PocketSphinx rejected the keyphrase \"stop\"");
  ps_set_search(impl_->keyword.ps, "stop");
  loading.unlock();
  if (opt.warm_up) {
    // Two warm-up utterances with a noise floor: the first one after ps_init is unreliable. Synthesized
    // once per process: espeak-ng's output depends on what it spoke before, and every recogniser of a
    // process (and one in a process of its own) must start from the same warmed-up mean.
    static const Audio warm = [] {
      Audio w = resample(synthesize("pay attention", "en-us", 160), kSpeechRate);
      w.samples.insert(w.samples.begin(), 4000, 0);
      w.samples.insert(w.samples.end(), 8000, 0);
      return add_noise(w, 30, 1);
    }();
    impl_->level = speech_level(warm.samples.data(), warm.samples.size());
    for (int i = 0; i < 2; ++i) (void)recognize(warm);
  }
  impl_->level_warm = impl_->level;
  if (opt.fresh_mean_per_stream)
    for (Decoder* d : {&impl_->grammar, &impl_->phones, &impl_->keyword}) d->save_mean();
  reset();
}

SphinxRecognizer::~SphinxRecognizer() = default;

SphinxRecognizer::SecondPasses SphinxRecognizer::second_passes() const { return impl_->passes; }

void SphinxRecognizer::reset() {
  const IeeeFloats ieee;
  Impl& m = *impl_;
  // A pass begun early is finished (its result dropped with the stream); what the second pass's front
  // ends have not heard yet they hear now (the noise estimate carries over to the next stream, as the
  // live decoders' does).
  if (m.early()) m.catch_up();
  m.early_pass.reset();
  int32 s;
  int a, b;
  if (m.grammar.in_utt) m.grammar.end(s, a, b);
  if (m.verifier.in_utt) m.verifier.end(s, a, b);
  if (m.phones.in_utt) m.phones.end(s, a, b);
  if (m.keyword.in_utt) m.keyword.end(s, a, b);
  // Each stream starts from the same cepstral mean (the warmed-up one): a file's result does not
  // depend on what was decoded before, nor a new speaker's first words on the last one's voice.
  for (Decoder* d : {&m.grammar, &m.phones, &m.keyword}) d->restore_mean();
  if (m.opt.fresh_mean_per_stream) m.level = m.level_warm;
  m.pass_level.reset();
  m.samples = 0;
  m.speaking = false;
  m.keyword_fired = false;
  m.speech_start = m.speech_end = 0;
  m.silence_since = -(1L << 40);
  m.pending.reset();
  m.restart(0);
  m.keyword.start(0);
}

std::vector<Hypothesis> SphinxRecognizer::feed(const int16_t* pcm, size_t n) {
  const IeeeFloats ieee;
  Impl& m = *impl_;
  std::vector<Hypothesis> out;
  // In chunks of 20 ms: the grammar decoder's speech/silence state is watched between them.
  for (size_t off = 0; off < n;) {
    const size_t k = std::min<size_t>(320, n - off);
    const int16_t* p = pcm + off;
    m.grammar.process(p, k);
    m.phones.process(p, k);
    m.utterance.insert(m.utterance.end(), p, p + k);
    m.keyword.process(p, k);
    if (m.early()) m.track(p, k);
    m.samples += static_cast<long>(k);
    off += k;
    const bool speaking = ps_get_in_speech(m.grammar.ps) != 0;
    const long window = static_cast<long>(m.opt.join_window * kSpeechRate);
    if (speaking && !m.speaking) {
      m.speech_start = std::max(0L, m.samples - kStartSpeech * 160L - static_cast<long>(k));
      m.keyword_fired = false;
      if (m.pending && m.samples - m.pending->closed <= window) m.pending->joining = true;
      if (m.opt.report_onsets) {
        Hypothesis h;
        h.onset = true;
        h.risk = Risk::halts;
        h.start = static_cast<double>(m.speech_start) / kSpeechRate;
        h.end = static_cast<double>(m.samples) / kSpeechRate;
        out.push_back(h);
      }
    }
    if (m.pending && !m.pending->joining && m.samples - m.pending->closed > window) m.flush(out);
    // The keyword: reported at once, with the time its stretch of speech began; only while the voice
    // detector hears speech or within kKeywordAfterSpeech of its end (real people's "stop", 35 clips:
    // every one of the 30 spotted was heard as speech; the one background-noise clip of 20 spotted as
    // "stop" with keyword_delay 0 was not; a slow synthesized "stop" was spotted just after the end).
    int32 score = 0;
    const char* kw = ps_get_hyp(m.keyword.ps, &score);
    if (kw && *kw) {
      const bool voiced = speaking || m.speaking || m.samples - m.silence_since <= kKeywordAfterSpeech;
      if (!m.keyword_fired && voiced) {
        Hypothesis h;
        h.text = h.heard = "stop";
        h.keyword = true;
        h.risk = Risk::halts;
        h.start = static_cast<double>(m.speech_start) / kSpeechRate;
        h.end = static_cast<double>(m.samples) / kSpeechRate;
        out.push_back(h);
        m.keyword_fired = true;
      }
      int32 s;
      int a, b;
      m.keyword.end(s, a, b);
      m.keyword.start(m.samples);
    }
    // The early detector's end of speech begins the second pass while the utterance's detector waits.
    if (m.early()) {
      const bool early_speaking = ps_get_in_speech(m.phones.ps) != 0;
      if (m.early_speaking && !early_speaking && speaking) m.begin_early(m.samples - m.opt.early_end_frames * 160L);
      m.early_speaking = early_speaking;
    }
    // The grammar decoder's end of speech closes the utterance.
    if (m.speaking && !speaking) {
      m.silence_since = m.samples;
      m.speech_end = m.samples - m.opt.vad_postspeech * 160L;
      m.close_utterance(out);
      m.restart(m.samples);
    } else if (!speaking && m.samples - m.grammar.utt_start > 10 * kSpeechRate) {
      // A long silence: start afresh so that an utterance never drags seconds of silence along.
      int32 s;
      int a, b;
      m.grammar.end(s, a, b);
      m.phones.end(s, a, b);
      m.restart(m.samples);
    }
    m.speaking = speaking;
    if (!m.speaking && m.samples - m.keyword.utt_start > 10 * kSpeechRate) {
      int32 s;
      int a, b;
      m.keyword.end(s, a, b);
      m.keyword.start(m.samples);
    }
  }
  return out;
}

std::vector<Hypothesis> SphinxRecognizer::finish() {
  const IeeeFloats ieee;
  Impl& m = *impl_;
  std::vector<Hypothesis> out;
  // An open utterance with speech in it ends with the stream (without speech since the last end
  // there is nothing to decode).
  if (m.grammar.in_utt && m.speaking) {
    m.speech_end = m.samples;
    m.close_utterance(out);
  } else if (m.words && !m.pending && m.samples - m.silence_since > m.word_tail() && !m.utterance.empty()) {
    // The stream ended with no utterance in its last seconds: a word the voice detector never opened
    // one for (cut off by the end before its kStartSpeech frames) is the word classifier's alone, on the
    // stream's last seconds.
    m.settle();
    const long n = std::min(static_cast<long>(m.utterance.size()), m.word_tail());
    const std::vector<int16_t> tail(m.utterance.end() - n, m.utterance.end());
    if (auto h = m.classify(std::nullopt, tail, m.samples - n, m.samples); h && !h->text.empty()) out.push_back(std::move(*h));
  }
  m.flush(out);
  int32 s;
  int a, b;
  if (m.keyword.in_utt) m.keyword.end(s, a, b);
  m.speaking = false;
  return out;
}

std::vector<Hypothesis> Recognizer::recognize(const Audio& a) {
  const Audio in = a.rate == kSpeechRate ? a : resample(a, kSpeechRate);
  reset();
  std::vector<Hypothesis> out = feed(in.samples.data(), in.samples.size());
  for (auto& h : finish()) out.push_back(std::move(h));
  return out;
}

nlohmann::json hypothesis_json(const Hypothesis& h) {
  return {{"text", h.text},         {"heard", h.heard},     {"start", h.start},       {"end", h.end},
          {"keyword", h.keyword},   {"margin", h.margin},   {"frames", h.frames},     {"verified", h.verified},
          {"garbage", h.garbage},   {"garbage_coverage", h.garbage_coverage},         {"risk", risk_name(h.risk)},
          {"phone_errors", h.phone_errors}, {"ask", h.ask}, {"onset", h.onset},
          {"classified", h.classified}, {"classified_p", h.classified_p}};
}

Hypothesis hypothesis_from_json(const nlohmann::json& j) {
  try {
    Hypothesis h;
    h.text = j.at("text").get<std::string>();
    h.heard = j.at("heard").get<std::string>();
    h.start = j.at("start").get<double>();
    h.end = j.at("end").get<double>();
    h.keyword = j.at("keyword").get<bool>();
    h.margin = j.at("margin").get<double>();
    h.frames = j.at("frames").get<int>();
    h.verified = j.at("verified").get<std::string>();
    h.garbage = j.at("garbage").get<bool>();
    h.garbage_coverage = j.at("garbage_coverage").get<double>();
    h.phone_errors = j.at("phone_errors").get<double>();
    h.ask = j.at("ask").get<bool>();
    h.onset = j.at("onset").get<bool>();
    h.classified = j.at("classified").get<std::string>();
    h.classified_p = j.at("classified_p").get<double>();
    const std::string r = j.at("risk").get<std::string>();
    const auto risk = risk_from_name(r);
    if (!risk) throw Error("malformed hypothesis: unknown risk '" + r + "'", "halts, confirms, moves, teaches or harmless");
    h.risk = *risk;
    return h;
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("malformed hypothesis: ") + e.what(), "every field of hypothesis_json()");
  }
}

}  // namespace lfd::server
