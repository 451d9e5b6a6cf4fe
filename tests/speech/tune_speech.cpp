// lfd-tune-speech: the speech test corpus decoded with the recogniser's options given on the command
// line; one JSON line per utterance (every hypothesis with its scores) on stdout, the sentence accuracy
// and out-of-grammar rejection on stderr. For calibrating SphinxOptions: the figures in speech.hpp
// were measured with it.
//   build/lfd-tune-speech [--set in|oog|all] [--postspeech N] [--vad X] [--reject M] [--reject-short M]
//                         [--reject-slope S] [--join S] [--every N] [--only SENTENCE] [--calibration]
//                         [--voices V1,V2,...] [--warp W] [--carry-mean] [--kws T] [--kws-delay F]
//                         [--phone-weight W] [--phone-ref R] [--max-phone-errors E]
//                         [--arg -name=value] [--grammar-arg -name=value] [--loop-arg -name=value] [--kws-arg -name=value]
//                         [--real DIR|default|read] [--gain DB] [--onsets] [--no-batch-cmn] [--cmn-pad S] [--model DIR] [--garbage N]
//                         [--utterance-mean] [--level-shift K] [--risk halts|confirms|moves|teaches|harmless=VETO,OFFSET]
// --real: the recordings of people in DIR's class folders (as tests/data/speech-commands-dev; "default":
// that folder; "read": pocketsphinx-testdata's read sentences, none a command) instead, one JSON line per
// clip with every hypothesis and its scores (the summary on stderr); --gain: each clip as a microphone DB
// louder (negative: quieter) would have recorded it. --help lists every flag.
// --set stop: the word "stop" alone, by 13 voices (en-us and its m1-m7, f1-f5 variants) at 120, 160 and 200
// words/min, twice each: how often the spotter and the grammar hear it. With the in-grammar and
// out-of-grammar sets the spotter's false alarms (a hit in an utterance without "stop") are counted.
// --calibration decodes two other voices and other out-of-grammar sentences than the tests do: the
// thresholds are set on those, the tests then measure them.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "lfd/cli.hpp"
#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include <unistd.h>

#include "lfd/error.hpp"
#include "lfd/server/adapt.hpp"
#include "lfd/server/word_classifier.hpp"
#include "speech/corpus.hpp"

using namespace lfd;
using namespace lfd::server;
using namespace lfd::test;


int main(int argc, char** argv) {
  SphinxOptions o;
  std::string set = "all";
  size_t every = 1;  // decode every n-th utterance only (a quick look)
  // --calibration: voices and out-of-grammar sentences the tests do not use, to set thresholds on
  bool calibration = false;
  std::string only;  // decode this sentence only
  std::string voices_given;  // comma-separated espeak-ng voices instead of the set's own
  std::string real;          // --real DIR: the recordings of people in DIR's class folders instead
  double pad_lead = 0, pad_tail = 0;  // --pad: s of the clip's own noise floor before and after it
  double gain_db = 0;                 // --gain: the real clips as a microphone this much louder (dB) recorded them
  std::string enrol;                  // --enrol VOICE: adapt to this voice, then compare
  std::string fold;                   // --real-fold K/N: adapt to the other folds' speakers, score fold K's
  double word_threshold = -1;
  double word_threshold_heard = -1;
  double min_frames_per_phone = -1;   // --min-frames-per-phone: for the classes that have a floor (moving, teaching)
  std::string train_words;            // --train-words FILE: train the word classifier on the real clips (of the other folds)
  std::string augment;                // --augment speed,noise: ... each also played 10 % slower and faster, over another clip's noise
  long enrol_n = 20;
  long every_n = 1;
  bool full_dictionary = false;
  const double big = 1e9;
  lfd::Options cli("lfd-tune-speech", "[options]: decode the speech corpora with given recogniser settings (one JSON line per utterance)");
  cli.text("--set", &set, "in|oog|all|stop", "which synthesized sentences")
      .integer("--postspeech", &o.vad_postspeech, 1, 1000, "frames of silence that end an utterance")
      .flag("--full-dictionary", &full_dictionary, "every decoder loads the model's whole dictionary")
      .integer("--early", &o.early_end_frames, 0, 1000, "frames of silence after which the second pass begins (0: at the end)")
      .number("--vad", &o.vad_threshold, 0, big, "the voice detector's threshold")
      .number("--reject", &o.reject_margin, -big, big, "the margin a long utterance needs")
      .number("--reject-short", &o.reject_margin_short, -big, big, "the margin a short utterance needs")
      .number("--reject-slope", &o.reject_margin_slope, -big, big, "the margin's rise per frame")
      .number("--join", &o.join_window, 0, 60, "s a rejected utterance waits to be joined")
      .integer("--every", &every_n, 1, 1000000, "decode every n-th utterance only")
      .text("--only", &only, "SENTENCE", "decode this sentence only")
      .flag("--calibration", &calibration, "the calibration voices and sentences instead of the tests'")
      .text("--voices", &voices_given, "V1,V2", "espeak-ng voices instead of the set's own")
      .text("--real", &real, "DIR|default|read", "recordings of people (class folders; read: pocketsphinx-testdata's sentences, none a command) instead")
      .text("--enrol", &enrol, "VOICE", "adapt to an espeak-ng voice from its first --enrol-n sentences, then decode the rest with and without")
      .text("--mllr", &o.mllr, "FILE", "a speaker's adaptation (an MLLR transform)")
      .text("--train-words", &train_words, "FILE", "with --real: train the word classifier on the clips (with --real-fold: of the other folds' speakers, then score fold K's with it) and write its model")
      .action("--no-words", [&] { o.word_model_dir.clear(); }, "no word classifier")
      .number("--word-threshold", &word_threshold, 0, 2, "the probability the word classifier's word needs (every class that takes it)")
      .text("--augment", &augment, "speed,noise", "with --train-words: each training clip also played 10 % slower and 10 % faster (speed), over a background-noise clip at 10 dB (noise)")
      .number("--word-threshold-heard", &word_threshold_heard, 0, 2, "... when the grammar decoder's rejected result was that word (2: the other threshold only)")
      .number("--min-frames-per-phone", &min_frames_per_phone, 0, 20, "the fewest frames per phone a moving or teaching command may span (0: no floor)")
      .text("--word-model", &o.word_model, "FILE", "the word classifier's model (JSON)")
      .number("--word-max-voice", &o.word_max_voice, 0, 10, "s: the longest voice the word classifier hears")
      .text("--real-fold", &fold, "K/N", "with --real: adapt to the clips of the speakers not in fold K of N, then score fold K's clips")
      .integer("--enrol-n", &enrol_n, 1, 1000, "sentences of the enrolment (every k-th of the grammar's)")
      .number("--gain", &gain_db, -60, 30, "dB: each real clip scaled so, with a 1.5 LSB noise floor (a quieter or louder microphone)")
      .number("--pad-lead", &pad_lead, 0, 10, "s of the clip's own noise floor fed before each real clip")
      .number("--pad-tail", &pad_tail, 0, 10, "... and after it")
      .action("--no-batch-cmn", [&] { o.batch_cmn = false; }, "no whole-utterance second pass")
      .action("--onsets", [&] { o.report_onsets = true; }, "report voice onsets (as a dictation does): with --real, which clips would halt a moving robot")
      .number("--cmn-pad", &o.batch_cmn_pad, 0, 10, "s of audio around an utterance in the second pass")
      .text("--model", &o.model_dir, "DIR", "the acoustic model")
      .integer("--garbage", &o.garbage_words, 0, 100000, "the verifier's competitor words")
      .action("--utterance-mean", [&] { o.utterance_mean = true; }, "the second pass normalises by the utterance's own cepstral mean, not the stream's running mean")
      .number("--level-shift", &o.level_shift, 0, 100, "the second pass moves the running mean's c0 by K x the utterance's level against the mean's (0: not)")
      .number("--garbage-coverage", &o.garbage_coverage, 0, 1, "a competitor's share of the command that vetoes it")
      .custom("--risk", "NAME=VETO,OFFSET[,ASK]", [&](const std::string& v) {
         const size_t eq = v.find('='), comma = v.find(','), comma2 = comma == std::string::npos ? comma : v.find(',', comma + 1);
         const std::string accepted = "NAME=VETO,OFFSET[,ASK] with NAME halts|confirms|moves|teaches|harmless, VETO and ASK 0|1";
         for (int r = 0; r < 5 && eq != std::string::npos && comma != std::string::npos; ++r)
           if (v.substr(0, eq) == risk_name(static_cast<Risk>(r))) {
             auto& rule = o.by_risk[static_cast<size_t>(r)];
             rule.veto_out_of_grammar = v.substr(eq + 1, comma - eq - 1) == "1";
             rule.offset = lfd::parse_number(v.substr(comma + 1, comma2 == std::string::npos ? std::string::npos : comma2 - comma - 1), -big, big,
                                             "--risk's offset");
             if (comma2 != std::string::npos) rule.ask_when_heard_otherwise = v.substr(comma2 + 1) == "1";
             return;
           }
         throw Error("--risk takes " + accepted + ", not '" + v + "'", accepted);
       }, "the acceptance rule of one risk class")
      .action("--no-agreement", [&] { for (auto& rule : o.by_risk) rule.accept_when_verified = false; },
              "a result the verifier heard as the same words is not accepted unless its margin is (RiskRule::accept_when_verified)")
      .action("--no-verified-alone", [&] { for (auto& rule : o.by_risk) rule.accept_verified_alone = false; },
              "an utterance the grammar heard no word in is not taken as the verifier's one-word command (RiskRule::accept_verified_alone)")
      .action("--no-reject-otherwise", [&] { for (auto& rule : o.by_risk) rule.reject_when_heard_otherwise = false; },
              "a result the verifier heard as another command is done, not rejected (RiskRule::reject_when_heard_otherwise)")
      .number("--warp", &o.warp, 0, 10, "frequency warp")
      .action("--carry-mean", [&] { o.fresh_mean_per_stream = false; }, "keep the cepstral mean between streams")
      .number("--kws", &o.keyword_threshold, 0, 1, "the \"stop\" spotter's threshold")
      .integer("--kws-delay", &o.keyword_delay, 0, 100, "frames the spotter waits for a better end of \"stop\"")
      .number("--phone-weight", &o.phone_error_weight, -big, big, "weight of the phone error rate")
      .number("--phone-ref", &o.phone_error_ref, -big, big, "reference phone error rate")
      .number("--max-phone-errors", &o.max_phone_errors, 0, big, "highest phone error rate accepted");
  auto decoder_arg = [&](bool grammar, bool loop, bool keyword = false) {
    return [&o, grammar, loop, keyword](const std::string& kv) {
      const size_t eq = kv.find('=');
      if (eq == std::string::npos) throw Error("takes -name=value, not '" + kv + "'", "-name=value");
      const std::pair<std::string, std::string> p{kv.substr(0, eq), kv.substr(eq + 1)};
      if (grammar) o.grammar_args.push_back(p);
      if (loop) o.phone_loop_args.push_back(p);
      if (keyword) o.keyword_args.push_back(p);
    };
  };
  cli.custom("--arg", "-name=value", decoder_arg(true, true), "a PocketSphinx argument of the grammar and phone-loop decoders")
      .custom("--grammar-arg", "-name=value", decoder_arg(true, false), "... of the grammar decoder only")
      .custom("--loop-arg", "-name=value", decoder_arg(false, true), "... of the phone-loop decoder only")
      .custom("--kws-arg", "-name=value", decoder_arg(false, false, true), "... of the \"stop\" spotter (e.g. -kws_plp=1e-2)");
  if (const auto code = cli.run(argc, argv)) return *code;
  if (word_threshold >= 0)
    for (auto& rule : o.by_risk)
      if (rule.word_threshold <= 1) rule.word_threshold = word_threshold;
  bool augment_speed = false, augment_noise = false;
  std::stringstream ways(augment);
  for (std::string w; std::getline(ways, w, ',');) {
    if (w == "speed") augment_speed = true;
    else if (w == "noise") augment_noise = true;
    else {
      std::fprintf(stderr, "lfd-tune-speech: --augment %s: '%s' is not a way to play a clip (speed, noise, or both: speed,noise)\n", augment.c_str(), w.c_str());
      return 2;
    }
  }
  if (!augment.empty() && (train_words.empty() || real.empty())) {
    std::fprintf(stderr, "lfd-tune-speech: --augment plays the training clips otherwise: it needs --real DIR and --train-words FILE\n");
    return 2;
  }
  if (word_threshold_heard >= 0)
    for (auto& rule : o.by_risk)
      if (rule.word_threshold <= 1) rule.word_threshold_heard = word_threshold_heard;
  if (min_frames_per_phone >= 0)
    for (auto& rule : o.by_risk)
      if (rule.min_frames_per_phone > 0) rule.min_frames_per_phone = min_frames_per_phone;
  o.small_dictionary = !full_dictionary;
  every = static_cast<size_t>(every_n);
  const CommandGrammar g(load_config().objects);
  if (!enrol.empty()) {
    const EnrolmentSplit split = enrolment_split(g, enrol, static_cast<size_t>(enrol_n), every);
    const std::string dir = (std::filesystem::temp_directory_path() / ("lfd-enrol-" + std::to_string(::getpid()))).string();
    const Adaptation ad = adapt_speaker(o, split.enrol, dir);
    std::fprintf(stderr, "enrolled %s from %d of %zu utterances (%.1f s): %s\n", enrol.c_str(), ad.utterances, split.enrol.size(), ad.seconds, ad.mllr.c_str());
    SphinxOptions adapted = o;
    adapted.mllr = ad.mllr;
    SphinxRecognizer before(g, o), after(g, adapted);
    size_t err_before = 0, err_after = 0;
    for (const Utterance& u : split.held_back) {
      const std::string a = accepted_text(before.recognize(u.audio)), b = accepted_text(after.recognize(u.audio));
      err_before += CommandGrammar::normalise(a) != CommandGrammar::normalise(u.sentence);
      err_after += CommandGrammar::normalise(b) != CommandGrammar::normalise(u.sentence);
      std::printf("%s\n", nlohmann::json{{"sentence", u.sentence}, {"wpm", u.wpm}, {"without", a}, {"with", b}}.dump().c_str());
      std::fflush(stdout);
    }
    std::fprintf(stderr, "%s, %zu held-back utterances: %zu errors without the adaptation, %zu with\n", enrol.c_str(), split.held_back.size(), err_before, err_after);
    std::filesystem::remove_all(dir);
    return 0;
  }
  if (!real.empty()) {
    if (real == "default") real = real_speech_dir();
    std::vector<Clip> clips = real == "read" ? read_speech_clips() : real_clips(real);
    auto played = [&](const Clip& c) {
      const server::Audio level = gain_db != 0 ? with_gain(c.audio, gain_db, 1.5, 301) : c.audio;
      return pad_lead + pad_tail > 0 ? pad_clip(level, pad_lead, pad_tail, 300) : level;
    };
    // Speakers split by their id (a hash already): fold K of N is scored, the others adapted or trained on.
    std::function<bool(const Clip&)> in_fold = [](const Clip&) { return false; };
    if (!fold.empty()) {
      const size_t slash = fold.find('/');
      const unsigned long k = std::stoul(fold.substr(0, slash)), n = std::stoul(fold.substr(slash + 1));
      in_fold = [k, n](const Clip& c) { return !c.speaker.empty() && std::stoul(c.speaker, nullptr, 16) % n == k; };
      // (the background-noise clips have no speaker: with --train-words they are split by their place)
      if (!train_words.empty()) {
        std::set<std::string> noise_in_fold;  // every n-th of them, in the clips' (sorted) order
        for (size_t i = 0; i < clips.size(); ++i)
          if (clips[i].speaker.empty() && i % n == k) noise_in_fold.insert(clips[i].file);
        in_fold = [k, n, noise_in_fold](const Clip& c) {
          return c.speaker.empty() ? noise_in_fold.count(c.file) > 0 : std::stoul(c.speaker, nullptr, 16) % n == k;
        };
      }
    }
    if (!train_words.empty()) {
      // The word classifier's features of every utterance the recogniser hears in a clip (as it would
      // classify them), labelled with the clip's class: stop, yes, no, or other.
      SphinxOptions feats = o;
      feats.word_model.clear();
      std::vector<WordSample>* into = nullptr;
      int label = 3;
      feats.word_features_sink = [&](const std::vector<float>& f) {
        if (into) into->push_back({f, label});
      };
      if (feats.word_model_dir.empty()) feats.word_model_dir = default_word_model_dir().string();
      SphinxRecognizer collect(g, feats);
      std::vector<WordSample> samples;
      size_t used = 0;
      std::vector<const Clip*> noises;  // the training folds' background noise, for --augment noise
      for (const Clip& c : clips)
        if (c.word == "_silence_" && !in_fold(c)) noises.push_back(&c);
      for (const Clip& c : clips) {
        if (in_fold(c)) continue;
        label = static_cast<int>(std::find(kWordClasses.begin(), kWordClasses.end() - 1, c.word) - kWordClasses.begin());
        into = &samples;
        (void)collect.recognize(played(c));
        if (augment_speed)
          for (double f : {0.9, 1.1}) (void)collect.recognize(played(Clip{c.word, c.speaker, c.file, with_speed(c.audio, f)}));
        if (augment_noise && !noises.empty() && c.word != "_silence_")
          (void)collect.recognize(played(Clip{c.word, c.speaker, c.file, with_noise(c.audio, noises[used % noises.size()]->audio, 10)}));
        into = nullptr;
        ++used;
      }
      WordModel m = train_word_model(samples);
      const std::string source = LFD_SOURCE_DIR "/";
      m.trained_on = std::to_string(samples.size()) + " utterances of " + std::to_string(used) + " clips in " +
                     (real.rfind(source, 0) == 0 ? real.substr(source.size()) : real) + (fold.empty() ? "" : " (speakers not in fold " + fold + ")") +
                     (augment.empty() ? "" : ", each clip also played otherwise (--augment " + augment + ")");
      std::ofstream out(train_words);
      out << word_model_json(m).dump() << "\n";
      if (!out.flush()) {
        std::fprintf(stderr, "lfd-tune-speech: cannot write the word model to %s\n", train_words.c_str());
        return 1;
      }
      std::fprintf(stderr, "word classifier: trained on %s, written to %s\n", m.trained_on.c_str(), train_words.c_str());
      o.word_model = train_words;
      if (fold.empty()) return 0;
      clips.erase(std::remove_if(clips.begin(), clips.end(), [&](const Clip& c) { return !in_fold(c); }), clips.end());
    } else if (!fold.empty()) {
      std::vector<EnrolmentUtterance> utts;
      for (const Clip& c : clips) {
        if (c.speaker.empty() || in_fold(c)) continue;
        std::string word = c.word;
        if (word == "_unknown_") {
          const std::string name = c.file.substr(c.file.find_last_of('/') + 1);
          word = name.substr(0, name.find('_'));
        }
        utts.push_back({word, c.audio});
      }
      const std::string dir = (std::filesystem::temp_directory_path() / ("lfd-fold-" + std::to_string(::getpid()))).string();
      const Adaptation ad = adapt_speaker(o, utts, dir);
      std::fprintf(stderr, "adapted to %d of %zu clips of the other folds' speakers (%.0f s)\n", ad.utterances, utts.size(), ad.seconds);
      clips.erase(std::remove_if(clips.begin(), clips.end(), [&](const Clip& c) { return !in_fold(c) && !c.speaker.empty(); }), clips.end());
      // The fold's clips without the adaptation first (the baseline), then with it below.
      SphinxRecognizer bare(g, o);
      RealScore before;
      for (const Clip& c : clips) before.add(c, bare.recognize(c.audio), g);
      std::fprintf(stderr, "fold %s without the adaptation: %s\n", fold.c_str(), before.summary().c_str());
      o.mllr = ad.mllr;
    }
    SphinxRecognizer rec(g, o);
    RealScore score;
    for (const Clip& c : clips) {
      const auto hs = rec.recognize(played(c));
      score.add(c, hs, g, pad_lead);
      // onset: where the clip's voice begins (s), for the spotter's delay (a keyword hypothesis' end is
      // when it fired, fed in 20 ms chunks as a stream is).
      nlohmann::json j = {{"set", "real"}, {"word", c.word}, {"speaker", c.speaker}, {"file", c.file}, {"onset", pad_lead + voice_onset(c.audio)},
                          {"hyps", nlohmann::json::array()}};
      std::string text;
      for (const auto& h : hs) {
        j["hyps"].push_back(hypothesis_json(h));
        if (!h.keyword && !h.rejected()) text += (text.empty() ? "" : " ") + h.text;
      }
      j["text"] = text;
      std::printf("%s\n", j.dump().c_str());
      std::fflush(stdout);
    }
    for (const auto& n : score.notes) std::fprintf(stderr, "  %s\n", n.c_str());
    std::fprintf(stderr, "%s\n", score.summary().c_str());
    return 0;
  }
  std::vector<std::string> voices = calibration ? std::vector<std::string>{"en-us+m1", "en-us+f2"} : us_voices();
  if (!voices_given.empty()) {
    voices.clear();
    for (size_t at = 0; at <= voices_given.size();) {
      const size_t comma = std::min(voices_given.find(',', at), voices_given.size());
      voices.push_back(voices_given.substr(at, comma - at));
      at = comma + 1;
    }
  }
  const std::vector<std::string> oog = calibration ? std::vector<std::string>{
      "please pass the salt", "is it raining outside", "my phone is on the desk", "we need more paper",
      "turn off the radio", "where is the station", "I would like a sandwich", "the robot looks tired",
      "go to the kitchen and wait", "can you help me with this", "it is cold in here", "how old are you",
      "the train leaves at noon", "bring the red cup", "what did you say", "open the window",
      "my name is peter", "let's go outside", "the book is on the shelf", "see you tomorrow",
      "the green light is on", "hand me the pen", "we are late again", "that is a nice picture"} : out_of_grammar();
  SphinxRecognizer rec(g, o);
  nlohmann::json last;  // the last utterance's record
  auto run = [&](const std::string& which, const std::string& sentence, const std::string& voice, int wpm, unsigned seed) {
    const Utterance u = make_utterance(sentence, voice, wpm, seed);
    const auto hs = rec.recognize(u.audio);
    nlohmann::json j = {{"set", which}, {"sentence", sentence}, {"voice", voice}, {"wpm", wpm}, {"snr", u.snr_db}};
    std::string text;
    bool keyword = false;
    for (const auto& h : hs) {
      j["hyps"].push_back(hypothesis_json(h));
      if (h.keyword) keyword = true;
      else if (!h.rejected()) text += (text.empty() ? "" : " ") + h.text;
    }
    if (which == "in" && sentence == "stop" && text.empty() && keyword) text = "stop";
    j["text"] = text;
    last = j;
    std::printf("%s\n", j.dump().c_str());
    std::fflush(stdout);
    return text;
  };
  size_t n_in = 0, err_in = 0, n_oog = 0, acc_oog = 0, n_other = 0, false_alarms = 0;
  auto spotted = [](const nlohmann::json& j) {
    for (const auto& h : j.value("hyps", nlohmann::json::array()))
      if (h["keyword"].get<bool>()) return true;
    return false;
  };
  if (set == "in" || set == "all") {
    size_t i = 0;
    for (const auto& s : g.sentences())
      for (const auto& v : voices)
        for (int wpm : {140, 175}) {
          if (i % every || (!only.empty() && s != only)) {
            ++i;
            continue;
          }
          const std::string t = run("in", s, v, wpm, static_cast<unsigned>(1000 + i++));
          ++n_in;
          if (CommandGrammar::normalise(t) != CommandGrammar::normalise(s)) ++err_in;
          if (s.find("stop") == std::string::npos) {
            ++n_other;
            if (spotted(last)) ++false_alarms;
          }
        }
  }
  if (set == "oog" || set == "all") {
    size_t i = 0;
    for (const auto& s : oog)
      for (const auto& v : voices) {
        if (i % every) {
          ++i;
          continue;
        }
        ++n_oog;
        if (!run("oog", s, v, 150, static_cast<unsigned>(5000 + i++)).empty()) ++acc_oog;
        ++n_other;
        if (spotted(last)) ++false_alarms;
      }
  }
  size_t n_stop = 0, by_spotter = 0, by_grammar = 0;
  if (set == "stop") {
    unsigned seed = 7000;
    std::vector<std::string> stop_voices = {"en-us"};
    for (int k = 1; k <= 7; ++k) stop_voices.push_back("en-us+m" + std::to_string(k));
    for (int k = 1; k <= 5; ++k) stop_voices.push_back("en-us+f" + std::to_string(k));
    if (!voices_given.empty()) stop_voices = voices;
    for (const auto& v : stop_voices)
      for (int wpm : {120, 160, 200})
        for (int rep = 0; rep < 2; ++rep) {
          const std::string t = run("stop", "stop", v, wpm, seed++);
          ++n_stop;
          if (spotted(last)) ++by_spotter;
          if (t == "stop") ++by_grammar;
        }
    std::fprintf(stderr, "\"stop\" alone: the spotter heard %zu of %zu, the grammar %zu\n", by_spotter, n_stop, by_grammar);
  }
  if (n_other) std::fprintf(stderr, "spotter false alarms: %zu of %zu utterances without \"stop\"\n", false_alarms, n_other);
  if (n_in) std::fprintf(stderr, "sentence accuracy %.2f %% (%zu errors of %zu)\n", 100.0 * (1.0 - static_cast<double>(err_in) / n_in), err_in, n_in);
  if (n_oog) std::fprintf(stderr, "out of grammar rejected %.1f %% (%zu of %zu taken)\n", 100.0 * (1.0 - static_cast<double>(acc_oog) / n_oog), acc_oog, n_oog);
}
