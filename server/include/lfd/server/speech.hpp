#pragma once
// Offline speech: recognition of dictated commands with PocketSphinx (5prealpha C API) on a JSGF grammar
// generated from core's command grammar, and the robot's spoken replies with espeak-ng.
//
// How the recogniser works (SphinxRecognizer), on a 16 kHz mono stream fed in chunks:
//   - the grammar decoder (JSGF search, voice activity detection) closes an utterance when speech
//     ends (vad_postspeech of silence) and decodes it; the utterance's start and end are the first and
//     last word's frames, in seconds from the start of the stream;
//   - out-of-grammar rejection: a phone-loop decoder (allphone search, the model's phone language
//     model, the same voice activity detection, so both hear the same frames) hears the same utterance
//     unconstrained; a sentence of the grammar scores nearly as well per frame as the phone loop, while
//     speech outside the grammar, forced onto the nearest command, scores far worse. A second measure
//     does not depend on how well the voice fits the model: the phone loop's phones against the
//     hypothesis' pronunciation (phone_error_rate). SphinxOptions::accepts() weighs both (or takes a
//     one-word result the verifier heard alike); a result it does not accept is rejected — except
//     "stop": a needless stop is safe, a missed one is not;
//   - a rejected utterance waits join_window: if speech resumes, the two are decoded again as one
//     (a pause inside "the left ... hand is important" closed the first half at the detector);
//   - "stop" is heard fast: a keyword-spotting decoder ("stop") runs beside them on every chunk and
//     reports a hit at once, with the time the word began — the correction refers to the robot's
//     state at that time (thesis §7.3), and the robot halts without waiting for the end of the
//     utterance and the grammar decode;
//   - warm-up: the model's feat.params forces batch cepstral normalisation, which makes a cold first
//     utterance unreliable; a synthesized utterance is decoded at construction, and every stream
//     (reset()) starts from the cepstral mean it leaves.
#include <functional>
#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/server/word_classifier.hpp"

#include "lfd/command.hpp"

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
  int frames = 0;           // frames (10 ms) from the first word's start to the last word's end
  std::string verified;     // the verifier's hypothesis: the grammar with out-of-grammar words beside it
  bool garbage = false;     // ... made of out-of-grammar words
  double garbage_coverage = 0;  // the verifier's word's frames / the grammar's words' frames
  Risk risk = Risk::moves;  // of the command heard (what accepting it wrongly would cost; halts for the spotter's)
  double phone_errors = 0;  // phone_error_rate of the phone loop's decode against the hypothesis' pronunciation
  bool ask = false;         // accepted, but the verifier heard another command: ask "Did you say ...?" before doing it
  // The voice detector heard speech begin (SphinxOptions::report_onsets), reported at once: not a
  // command (text empty), but what halts a moving robot before any word is known (App::apply_heard).
  // start: where the speech began; end: when the detector said so.
  bool onset = false;
  // The word classifier's class of a short utterance the decoders did not accept ("stop", "yes", "no",
  // "other"; "" when it did not run) and its probability (SphinxOptions::word_model_dir).
  std::string classified;
  double classified_p = 0;
  [[nodiscard]] bool rejected() const { return text.empty(); }
};

/// Every field of a hypothesis, and back (between the server and its recogniser processes). from_json
/// throws lfd::Error for a malformed one.
[[nodiscard]] nlohmann::json hypothesis_json(const Hypothesis& h);
[[nodiscard]] Hypothesis hypothesis_from_json(const nlohmann::json& j);

/// Edit distance (substitutions, insertions, deletions: 1 each) from the phones `heard` to the phones
/// `expected`, divided by the number expected (0: the same; an empty `expected`: the number heard).
[[nodiscard]] double phone_error_rate(const std::vector<std::string>& heard, const std::vector<std::string>& expected);
/// Whether one of word b's pronunciations (each its phones joined by spaces, "N OW N") is a variant of one
/// of word a's, as a real speaker's word gives it: as many phones, and where they differ both are vowels (ARPAbet
/// vowels begin with A, E, I, O or U: "now" N AW, "new" N UW for "no" N OW); or a's phones and one more at
/// the end (a trailing nasal or release heard as a consonant: "known" N OW N). Not the same pronunciation,
/// nor another consonant ("go" G OW), nor a vowel and a phone more ("nine" N AY N).
[[nodiscard]] bool pronunciation_variant(const std::vector<std::string>& a, const std::vector<std::string>& b);
/// The level of the speech in 16 kHz audio: the mean natural log of the energy (sum of squared samples)
/// of its loudest 20 frames of 25 ms, every 10 ms (all of them when there are fewer); the frames the
/// front end cuts. A gain g on the audio adds 2 ln g. nullopt: less than one frame.
[[nodiscard]] std::optional<double> speech_level(const int16_t* pcm, size_t n);

/// Whether two results of one stream are the same stretch of speech (their times overlap, within 0.1 s):
/// the grammar's "stop" after the spotter's for the same word is one command, a later "stop" is another
/// (however little audio came between them: a client may send none during silence).
[[nodiscard]] inline bool same_utterance(const Hypothesis& a, const Hypothesis& b) {
  return a.start <= b.end + 0.1 && b.start <= a.end + 0.1;
}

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
  /// Decode a whole recording (any rate: resampled): reset, feed, finish.
  std::vector<Hypothesis> recognize(const Audio& a);
};

struct SphinxOptions {
  std::string model_dir = "/usr/share/pocketsphinx/model/en-us";
  int vad_postspeech = 25;        // frames (10 ms) of silence that end an utterance
  double vad_threshold = 2.5;     // the detector's speech/noise ratio. At 2.0 (the default) a 20 dB noise floor
                                  // opened "speech" at the first frame and the noise spoilt the rejection score
                                  // (corpus accuracy 93.8 %); at 3.0 sentences broke at weak syllables (89.8 %);
                                  // 2.5: 95.0 %, out-of-grammar rejection 91.7 % (measured with the earlier
                                  // fixed margin, before the joining of split utterances)
  // Rejection: an utterance is accepted when its margin over the phone loop, plus phone_error_weight
  // times (phone_error_ref - its phone error rate), reaches a threshold that rises with the words'
  // length, from reject_margin_short (at 0.5 s and less) by reject_margin_slope per frame up to
  // reject_margin, and its phone error rate is at most max_phone_errors. A short command scores lower:
  // the silence and noise around it, whose score difference the margin counts too, weigh more per
  // frame of its words. The margin alone could not meet both of the targets: the voices that
  // fit the model worse score lower throughout (en-us+f3, f4: margins 5 lower), and thresholds low
  // enough for them let out-of-grammar speech through (on the calibration voices, the best margin-only
  // thresholds that reject 92 % of their out-of-grammar speech took 8 of the test's 72). The phone
  // error rate hardly depends on the voice (correct sentences: median 0.67 for en-us, m3 and f3 alike;
  // out-of-grammar speech forced onto a command: median 1.0). Calibrated with build/lfd-tune-speech
  // --calibration --voices en-us+m1,en-us+f2,en-us+f4,en-us+m7 (1168 utterances, 96 out-of-grammar,
  // none of them the tests'): the thresholds with the fewest errors that take at most 1 of the 96.
  double reject_margin_short = -15;
  double reject_margin_slope = 0.2;
  double reject_margin = 0;
  double phone_error_weight = 20;
  double phone_error_ref = 0.7;
  double max_phone_errors = 1.0;
  [[nodiscard]] double required_margin(int frames) const {
    return std::min(reject_margin, reject_margin_short + reject_margin_slope * std::max(0, frames - 50));
  }
  // Per class of risk (lfd::Risk, in its order: halts, confirms, moves, teaches, harmless): whether a
  // result the verifier heard as an out-of-grammar word is rejected, and how much higher (or lower)
  // than required_margin the score must be. Calibrated with build/lfd-tune-speech --real and the
  // synthesized calibration voices (see the README's speech section).
  struct RiskRule {
    bool veto_out_of_grammar = true;
    double offset = 0;
    // An accepted result that the verifier (the same utterance decoded again as a whole, with its own
    // mean and out-of-grammar words beside the commands) heard as another command of the grammar is
    // asked about ("Did you say ...?", Hypothesis::ask) instead of done: two decoders disagreeing about
    // which command it was is the competing hypothesis a score margin cannot see (en-us+f1's "very
    // important" heard as "unimportant" had good margins and phone error rates alike).
    bool ask_when_heard_otherwise = false;
    // Whether an out-of-grammar word that is a variant of the one-word command heard
    // (pronunciation_variant: other vowels, "now", "new" for "no"; or one phone more at the end, "known")
    // vetoes it too. Real speakers' vowels vary with their accent far more than their consonants; on the
    // real recordings the verifier heard "now" or "new" for 10 of the 15 "no" it vetoed (9 accepted now),
    // and never for a clip that was not "no" ("go", "though", "oh": other consonants, still vetoed). With
    // 600 out-of-grammar words "known" came in and vetoed 10 real "no"s; it also took one clip, "learn".
    bool veto_vowel_variants = true;
    // Whether a one-word result the verifier heard as the very same word is accepted whatever its margin
    // and phone errors: two decodes that differ in their normalisation (the running mean and the
    // utterance's own) and in their words (600 out-of-grammar words beside the commands) agreeing on one
    // word. Not for longer commands: the verifier's competitors are single words, so a sentence out of
    // the grammar leaves it a command too (both heard the synthesized "good morning everyone" as
    // "learning mode").
    // On the real recordings (lfd-tune-speech --real default [--gain -20|-10|10] [--no-agreement]) it
    // took no non-command clip in any of the four gains (as "halts", "confirms" or "harmless") and
    // recalled 3 "stop", 1 "yes", 1 "no" more at -20 dB or +10 dB (at 0 dB: none); for a moving command
    // it would take a "right" heard as "move right" by both (+10 dB): not for moving or teaching commands.
    bool accept_when_verified = true;
    // Whether an utterance the grammar decoder heard no word in (its search ended in no whole sentence)
    // is taken as the one-word command the verifier heard in it alone: "stop", "yes" or "no" found among
    // 600 out-of-grammar words, spanning at least garbage_coverage of the voice, with at most
    // max_phone_errors against the phone loop. On the real recordings the verifier's one-word "stop",
    // "yes" and "no" were wrong once in 214 non-command clips (a "go" as "no", which the grammar heard too)
    // however they were played (lfd-tune-speech --real default [--pad-lead 0.3 --pad-tail 0.8]); the
    // grammar heard no word in 1 real "yes" and 1 "no" that the verifier heard right. Not for moving or
    // teaching commands (as accept_when_verified).
    bool accept_verified_alone = true;
    // Whether an accepted result that the verifier heard as another command of the grammar is rejected
    // instead (the robot says "Sorry"): for a class where doing the wrong command costs more than saying
    // it again and asking is not worth it ("yes", "no", learning mode). On the real recordings a "yes"
    // was done as "that's all" (leaving learning mode) where the verifier heard "yes", at 0, -10 and
    // -20 dB; on the synthesized corpora no result of these classes was heard otherwise (1092 + 728).
    bool reject_when_heard_otherwise = false;
    // The probability with which the word classifier must have heard this class's one-word command
    // (lfd/server/word_classifier.hpp: a speech embedding of far more speech than the acoustic model's)
    // in a short utterance that the decoders did not accept (rejected, or no word heard) for it to be
    // taken; above 1: never. Moving and teaching commands: never (it knows "stop", "yes", "no" only).
    // Chosen on the real recordings cross-validated by speaker (server/speech/README.md; the classifier
    // hearing each stretch as it is and padded, the higher of the two; its model trained on each clip
    // also played 10 % faster, slower and over noise): of the 214 non-command clips, models that had not
    // heard their speakers gave "stop" at most 0.71 ("up"), "yes" to none, "no" 0.81-0.88 three times and
    // once 0.97 ("learn"); the "stop" they recalled came at 0.97-1.0, the "yes" at 0.89-1.0.
    double word_threshold = 2;
    // The probability the classifier's word needs when the grammar decoder's own (rejected) result was
    // that very word: two opinions, from different acoustic models, agreeing on it (the lower of the two
    // thresholds applies). Cross-validated by speaker, the grammar decoder's rejected "stop" was a "stop"
    // 2 times in 27 and its "yes" 4 in 7, and the classifier gave none of the others its word; its "no"
    // was a "no" 6 times in 76, and the classifier gave 4 of the 70 others "no" (0.81-0.97): "no" is where
    // much that is not a command ends, so not for "no". With the model trained without the played-
    // otherwise clips (server/speech/README.md) the rule (at 0.7, "no" at 0.85) took 2 "yes" (0.72, 0.88)
    // and a "no" (0.93) more and nothing else; with today's it takes nothing more on those folds, and in-sample one cut-off
    // "stop" (0.80).
    double word_threshold_heard = 2;
    // The fewest frames (10 ms) per phone of its pronunciation the result's words may span: a command said
    // faster is not believed. The grammar decoder fits a whole command into a short word: real people's
    // "right" was heard as "move right" in 0.26 and 0.31 s (4.3 and 5.2 frames per phone; the verifier
    // heard it so too), and a "three" as "turn right" in 0.23 s (3.8), where the HMMs' own floor is 3. espeak-ng's
    // commands at 175 words a minute span 6.8 frames per phone and more (its moving ones 7.8: lfd-tune-speech
    // --set in); natural fast speech is about 15 phones a second (6.7). 0: no floor.
    double min_frames_per_phone = 0;
  };  // Chosen on the real recordings and the calibration voices (1168 synthesized utterances): "stop" may
  // be out of the grammar's words if it scores 5 above the rule (a needless stop is cheap; with
  // level_shift 3, 8 of the 214 non-command clips stop the robot, 32 of 35 "stop" heard with the
  // spotter; 6 or 7 above would stop it on fewer clips, but the grammar then misses a synthesized "stop"
  // the spotter misses too, en-us+f4's slow one in Speech.EveryVoiceSaysStopAndIsHeard, and a real one
  // at -20 dB: lfd-tune-speech --real default [--gain DB], --set stop); "yes" 10 below the rule
  // (30 of 41 by the rule, 31 with accept_verified_alone; none of the 214 confirms); "no" 10 below but not out of the grammar's words; moving and
  // teaching commands exactly at the rule and never out of the grammar's words (none of the 214 moves
  // the robot: 40 "left"/"right" clips took "move left/right" 18 times before).
  // Moving and teaching commands are asked about when the verifier heard another command; "stop" never
  // waits for a question, and asking "did you say yes?" or about a harmless command is not worth it:
  // those are rejected then ("Sorry"), "stop" is done. "no" (harmless) is not vetoed by a word that
  // differs from it only in its vowels.
  // Fields: veto_out_of_grammar, offset, ask_when_heard_otherwise, veto_vowel_variants,
  // accept_when_verified, accept_verified_alone, reject_when_heard_otherwise, word_threshold,
  // word_threshold_heard, min_frames_per_phone. Moving and teaching commands need 5.5 frames a phone
  // (18 phones a second); the others none ("stop" is never refused for being quick, and "yes"/"no" are
  // one word the decoders cannot squeeze a longer command into).
  std::array<RiskRule, 5> by_risk{{{false, 5, false, true, true, true, false, 0.85, 0.75, 0},
                                   {false, -10, false, true, true, true, true, 0.85, 0.75, 0},
                                   {true, 0, true, true, false, false, false, 2, 2, 5.5},
                                   {true, 0, true, true, false, false, false, 2, 2, 5.5},
                                   {true, -10, false, false, true, true, true, 0.95, 2, 0}}};
  // `verified_alike`: the result is one word and the verifier heard that very word (accept_when_verified).
  // `phones`: the phones of the result's pronunciation (0: unknown, no floor on its frames).
  [[nodiscard]] bool accepts(Risk r, double margin, int frames, double phone_errors, bool out_of_grammar, bool verified_alike = false,
                             size_t phones = 0) const {
    const RiskRule& rule = by_risk[static_cast<size_t>(r)];
    if (frames < rule.min_frames_per_phone * static_cast<double>(phones)) return false;
    if (rule.accept_when_verified && verified_alike) return true;
    if (rule.veto_out_of_grammar && out_of_grammar) return false;
    return phone_errors <= max_phone_errors &&
           margin + phone_error_weight * (phone_error_ref - phone_errors) >= required_margin(frames) + rule.offset;
  }
  double keyword_threshold = 1e-12;  // "stop" alone by 13 voices x 3 speeds x 2 (lfd-tune-speech --set stop --kws T):
                                     // 1e-10 spotted 67 of 78, 1e-12 71, 1e-15 75, 1e-20 77 (the grammar heard all 78);
                                     // false alarms in the 924 corpus utterances without "stop": 0, 3, 7 (1e-12: m3's
                                     // "start demonstration/recording", said where a spotted stop is not applied)
  int keyword_delay = 0;             // frames the spotter waits for a better-scoring end of "stop" before it reports
                                     // one (PocketSphinx's -kws_delay, default 10). Real people's "stop" (lfd-tune-speech
                                     // --real default, the 35 clips): with 10, spotted in 25, voice onset -> fired p50
                                     // 530 ms, p95 860 ms; with 0, in 30, p50 300, p95 450 ms (1: 370 / 520 ms); of
                                     // the 214 non-command clips 5 halt with 0 and the voice-detector gate in feed(),
                                     // 4 with 10
  double warp = 1.0;                 // front-end frequency warp (-warp_type inverse_linear), 1: none. Measured with
                                     // lfd-tune-speech --warp: 1.1 helps the tests' en-us+f3 (15 errors of 292 for 17)
                                     // but not the calibration voices (m1, f2, f4, m7: 31 errors and 7 of 96
                                     // out-of-grammar taken, for 32 and 5), nor does the best margin of 1.0/1.1/1.2
                                     // per utterance (23 errors, 10 taken): left at 1
  // Each utterance is decoded again as a whole once its end is heard (normalised as utterance_mean
  // says). On the real recordings (build/lfd-tune-speech --real default) "yes" heard 29 -> 32 of 41 when
  // it was introduced (it then ran on the running mean, which was not known). false: the live pass only.
  bool batch_cmn = true;
  double batch_cmn_pad = 0.3;      // s of audio before and after the speech kept for it
  // Whether the second pass's grammar and phone-loop decoders normalise by the utterance's own cepstral
  // mean (PocketSphinx's batch CMN, as the verifier does) instead of the stream's running mean (they
  // follow the live grammar decoder's: follow_mean). A running mean begins at the warm-up's and moves by
  // a fraction of each utterance, and its first coefficient is the log energy: a microphone 20 dB quieter
  // than the recordings (build/lfd-tune-speech --real default --gain -20) heard "stop" 20, "yes" 13, "no"
  // 29 times of 35/41/51, against 28, 31, 39 on the utterance's mean (with by_risk's "stop" at 0 and "yes"
  // at -5: --risk halts=0,0 --risk confirms=0,-5). Not the default: on the utterance's mean the grammar
  // heard the synthesized "stop" alone 33 times of 78 instead of 76 (short words in a clean noise floor,
  // as a browser's noise suppression gives: the silence around them weighs on the mean), and the tests'
  // voices' corpus lost 3 of 1092 (lfd-tune-speech --utterance-mean; README, speech section). With
  // early_end_frames 0 the live decoders run the pass: their mean is then the last utterance's until
  // their running mean next updates (their live results are not used).
  bool utterance_mean = false;
  // On the running mean, the second pass moves the mean's first coefficient (the log energy) by
  // level_shift x (the utterance's speech_level - the level the running mean stands for) before it
  // decodes: the running mean lags a microphone louder or quieter than the warm-up by several utterances,
  // and en-us's front end (-transform dct over 25 mel filters) makes c0 the sum of the filters' log
  // energies over sqrt(25), so a gain that adds D to every log energy adds 5 D to c0: 5 undoes a gain
  // exactly (noise removal aside). The level the mean stands for follows the mean: the warm-up's, then
  // weighted as the running mean weighs each utterance's frames; the shift stays in the pass (the live
  // decoders go on from the running mean unshifted). 0: no shift. 3, not 5: measured on the real
  // recordings (lfd-tune-speech --real default --gain DB, stop/yes/no of 35/41/51, non-command clips
  // taken of 214, moving or confirming) at 0, -20, -10, +10 dB:
  //   0: 31/27/40 10 2, 20/13/29 4 0, 31/23/36 6 2, 30/26/37 13 2
  //   3: 32/30/40 10 2, 27/29/40 8 2, 32/29/40 12 3, 31/27/37 15 2
  //   5: 32/30/38 11 2, 29/30/34 17 1, 32/30/38 15 3, 30/31/37 16 2
  // (the 0 and 5 rows, and the 3 row but its first two, were measured before a pass begun early and then
  // discarded stopped moving the level too: as recorded it took 11 clips then) and on the synthesized corpora (--set all, 1092; --calibration --set all, 728): 0: 15 and 0 errors;
  // 3: 16 ("forget everything" once rejected) and 0; 5: 17 and 1, among them two wrong commands done
  // (en-us+f3's "the relative orientation of the left hand ..." as "... right hand ...", f2's "orange
  // bowl" as "orange ball"): a full shift also moves the noise floor around the voice.
  double level_shift = 3;
  // The second pass begins before the detector ends the utterance: a second detector, the same but for
  // ending speech after early_end_frames of silence (the live phone loop's, whose live result the second
  // pass replaces), starts it then on decoders of its own, on the audio until that moment (the speech and
  // early_end_frames after it). When the detector ends the utterance vad_postspeech - early_end_frames
  // frames later without speech in between, that result is the utterance's; if speech resumed, the
  // utterance is decoded again at its end, on the same decoders and the same stretch around its speech.
  // 0: the second pass runs after the end, on the live decoders (vad_postspeech frames after the speech).
  int early_end_frames = 15;
  // The decoders but the grammar's load a dictionary of only the words they use (written from the
  // model's at start): the model's 134,000 words cost 22 MB per decoder. false: every decoder the model's.
  bool small_dictionary = true;
  // Out-of-grammar words: a verifier decoder hears each whole utterance with garbage_words of them
  // beside the commands: the most frequent words of the model's language model (en-us.lm.bin's
  // unigrams) and the grammar's own words ("left" alone is not "move left"), but no one-word command
  // nor a word that sounds like one (the same pronunciation). Whether a result it heard as one of them
  // is rejected depends on the command's risk (by_risk). 300 -> 600 (lfd-tune-speech --garbage N): of
  // the 214 real non-command clips 2 -> 1 moving or confirming (a "happy" as "half speed": "happy" is
  // not among the first 300), the synthesized corpus 16 -> 18 errors of 1092 (two of en-us+f3's commands
  // rejected, one wrong command of its rejected: "turn a step right" as "move a step right"); 1000: the
  // same results; 2000: real "no" 40 -> 36 of 51.
  int garbage_words = 600;
  double garbage_coverage = 0.25;  // the out-of-grammar word must span this part of the command's frames (en-us+f3: "million"
                                   // for a whole "the left hand's ... is important" spans 0.11-0.13; the vetoed real clips 0.3 and more)
  // A speaker's MLLR transform of the model's means (adapt_speaker, lfd/server/adapt.hpp; "": none): every
  // decoder (grammar, phone loop, verifier, spotter) uses it.
  std::string mllr;
  // More PocketSphinx options ("-name", "value") for the grammar decoder, the phone loop and the "stop" spotter (tuning).
  std::vector<std::pair<std::string, std::string>> grammar_args, phone_loop_args, keyword_args;
  bool warm_up = true;
  // Report each voice onset at once (Hypothesis::onset): a dictation halts a moving robot on it, before
  // any word is decoded (the recogniser's part: the detector's vad_startspeech, 10 frames, and a 20 ms
  // chunk). Off for whole files: a transcript has no use for it.
  bool report_onsets = false;
  // The word classifier (lfd/server/word_classifier.hpp): the directory of its networks and model ("":
  // none), and the longest voice it hears (s; a one-word command is shorter, a sentence is the
  // decoders'). The probability its word needs to be taken: RiskRule::word_threshold.
  std::string word_model_dir = default_word_model_dir().string();
  std::string word_model;  // the model (JSON), "": word_model_dir's word_classifier.json
  double word_max_voice = 1.2;
  // Called with the word classifier's features of every utterance it hears (tuning: training a model;
  // with word_model "", the classifier then computes the features only, whatever word_model_dir holds).
  std::function<void(const std::vector<float>&)> word_features_sink;
  bool fresh_mean_per_stream = true;  // reset() restores the warmed-up cepstral mean (else it carries over)
  double join_window = 0.4;          // s: a rejected utterance followed by speech within this is decoded again
                                     // together with it (a pause inside a sentence split it at the detector);
                                     // its "Sorry" comes this much later (or at the end of the stream)
};

class SphinxRecognizer final : public Recognizer {
 public:
  /// Throws lfd::Error when the model or the grammar cannot be loaded (naming the file or the line).
  SphinxRecognizer(const CommandGrammar& grammar, const SphinxOptions& opt = {});
  ~SphinxRecognizer() override;
  void reset() override;
  std::vector<Hypothesis> feed(const int16_t* pcm, size_t n) override;
  std::vector<Hypothesis> finish() override;
  /// How the utterances' second passes went since construction (SphinxOptions::early_end_frames): begun
  /// early and used, begun early but not used (speech resumed: decoded again at the end), run at the end.
  struct SecondPasses {
    int early_used = 0, early_discarded = 0, at_end = 0;
  };
  [[nodiscard]] SecondPasses second_passes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// espeak-ng synthesis (its native 22050 Hz); one process-wide engine, serialised.
[[nodiscard]] Audio synthesize(const std::string& text, const std::string& voice = "en-us", int words_per_minute = 160);

}  // namespace lfd::server
