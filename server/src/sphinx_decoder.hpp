#pragma once
// What the recogniser (speech.cpp) and the speaker adaptation (adapt.cpp) share: one PocketSphinx decoder
// made from SphinxOptions, the lock its model loading needs, and IEEE float behaviour while decoding.
#include <xmmintrin.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <pocketsphinx.h>
#include <sphinxbase/cmn.h>
#include <sphinxbase/fe.h>
#include <sphinxbase/feat.h>

#include "lfd/error.hpp"
#include "lfd/server/speech.hpp"

namespace lfd::server::detail {

// PocketSphinx's front end and scores go wrong with denormals flushed to zero (a thread that stepped
// the ODE world has FTZ/DAZ set, and threads it starts inherit them): decode with IEEE behaviour.
struct IeeeFloats {
#if defined(__SSE2__)
  unsigned saved = _mm_getcsr();
  IeeeFloats() { _mm_setcsr(saved & ~0x8040u); }
  ~IeeeFloats() { _mm_setcsr(saved); }
#endif
};

// PocketSphinx's model loading and freeing are not thread-safe (ten recognisers made at once corrupted
// the heap in ps_init -> dict_init -> fclose): they run under this lock; decoding does not need it.
inline std::mutex& sphinx_mu() {
  static std::mutex mu;
  return mu;
}

// One PocketSphinx decoder with one search, in its own utterance over the stream.
struct Decoder {
  ps_decoder_t* ps = nullptr;
  long utt_start = 0;  // stream sample at ps_start_utt
  bool in_utt = false;
  Decoder() = default;
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;
  ~Decoder() {
    std::lock_guard<std::mutex> lock(sphinx_mu());
    if (ps) ps_free(ps);
  }
  using Args = std::vector<std::pair<std::string, std::string>>;
  // `dict`: a pronunciation dictionary other than the model's.
  void init(const SphinxOptions& o, const Args& extra, const Args& more = {}, const std::string& dict = {}) {
    std::vector<std::string> args = {"-hmm", o.model_dir + "/en-us", "-dict", dict.empty() ? o.model_dir + "/cmudict-en-us.dict" : dict, "-logfn", "/dev/null"};
    if (o.warp != 1.0) {
      char w[32];
      std::snprintf(w, sizeof w, "%g", o.warp);
      args.insert(args.end(), {"-warp_type", "inverse_linear", "-warp_params", w});
    }
    if (!o.mllr.empty()) args.insert(args.end(), {"-mllr", o.mllr});  // the speaker's adaptation (adapt_speaker)
    for (const Args* list : {&extra, &more})
      for (const auto& [k, v] : *list) {
        args.push_back(k);
        args.push_back(v);
      }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    cmd_ln_t* cfg = cmd_ln_parse_r(nullptr, ps_args(), static_cast<int32>(argv.size()), argv.data(), TRUE);
    if (!cfg) throw Error("PocketSphinx rejected its options", "the pocketsphinx-en-us model in " + o.model_dir);
    ps = ps_init(cfg);
    cmd_ln_free_r(cfg);
    if (!ps) throw Error("PocketSphinx could not load its model from " + o.model_dir, "install pocketsphinx-en-us");
  }
  // The live cepstral mean, carried from utterance to utterance: saved once, restored per stream.
  std::vector<mfcc_t> mean;
  void save_mean() {
    cmn_t* c = ps_get_feat(ps)->cmn_struct;
    mean.resize(static_cast<size_t>(c->veclen));
    cmn_live_get(c, mean.data());
  }
  void restore_mean() {
    if (!mean.empty()) cmn_live_set(ps_get_feat(ps)->cmn_struct, mean.data());
  }
  // Take over another decoder's running cepstral mean as it stands, with what it has heard of its open
  // utterance folded in (as the end of that utterance would), and normalise by the running mean from
  // then on. PocketSphinx switches a decoder that has heard audio live to the running mean for good
  // (feat_cmn: CMN_LIVE once a block is not a whole utterance), so the live decoders' whole-utterance
  // passes are normalised by it, not by the model's batch mean: a decoder of the second pass alone
  // does the same so.
  void follow_mean(const Decoder& live) {
    feat_t* f = ps_get_feat(ps);
    const cmn_t* from = ps_get_feat(live.ps)->cmn_struct;
    cmn_t* to = f->cmn_struct;
    std::copy(from->cmn_mean, from->cmn_mean + from->veclen, to->cmn_mean);
    std::copy(from->sum, from->sum + from->veclen, to->sum);
    to->nframe = from->nframe;
    f->cmn = CMN_LIVE;
    cmn_live_update(to);
  }
  void start(long at) {
    ps_start_utt(ps);
    utt_start = at;
    in_utt = true;
  }
  void process(const int16_t* pcm, size_t n) { ps_process_raw(ps, pcm, n, FALSE, FALSE); }
  // A whole utterance at once: the cepstral mean is the utterance's own (the model's batch CMN).
  void process_whole(const int16_t* pcm, size_t n) { ps_process_raw(ps, pcm, n, FALSE, TRUE); }
  // The front end alone over audio, which the search does not hear: its noise estimate (which its
  // noise removal and voice detector go by) follows that audio. `whole`: as one utterance, the way
  // process_whole runs it.
  void front_end(const int16_t* pcm, size_t n, bool whole = false) {
    fe_t* fe = ps_get_fe(ps);
    const int dim = fe_get_output_size(fe);
    constexpr int32 kRows = 64;
    std::vector<mfcc_t> cells(static_cast<size_t>(kRows * dim));
    std::vector<mfcc_t*> rows(kRows);
    for (int32 i = 0; i < kRows; ++i) rows[static_cast<size_t>(i)] = cells.data() + static_cast<size_t>(i * dim);
    if (whole) fe_start_utt(fe);
    const int16* p = pcm;
    for (size_t left = n; left > 0;) {
      int32 frames = kRows;
      const size_t before = left;
      if (fe_process_frames(fe, &p, &left, rows.data(), &frames, nullptr) < 0 || (left == before && frames == 0)) break;
    }
    if (whole) {
      int32 tail = 0;
      fe_end_utt(fe, rows[0], &tail);
    }
  }
  // End the utterance; the hypothesis, its score, the first/last word frames (-1 if none) and its
  // words (silence and fillers left out).
  std::string end(int32& score, int& sf, int& ef, std::vector<std::string>* words = nullptr) {
    ps_end_utt(ps);
    in_utt = false;
    score = 0;
    const char* h = ps_get_hyp(ps, &score);
    sf = ef = -1;
    for (ps_seg_t* seg = ps_seg_iter(ps); seg; seg = ps_seg_next(seg)) {
      const char* w = ps_seg_word(seg);
      if (!w || w[0] == '<' || w[0] == '[' || w[0] == '+' || std::strcmp(w, "SIL") == 0) continue;  // silence and fillers
      int s = 0, e = 0;
      ps_seg_frames(seg, &s, &e);
      if (sf < 0) sf = s;
      ef = e;
      if (words) words->emplace_back(w);
    }
    return h ? h : "";
  }
  // Every pronunciation of a word in the dictionary ("w", "w(2)", ...), each as its phones joined by spaces.
  std::vector<std::string> pronunciations(const std::string& word) {
    std::vector<std::string> out;
    for (int k = 1;; ++k) {
      const auto p = pronunciation(k == 1 ? word : word + "(" + std::to_string(k) + ")");
      if (p.empty()) return out;
      std::string joined;
      for (const auto& ph : p) joined += ph + " ";
      out.push_back(std::move(joined));
    }
  }
  // The phones of a word of the dictionary ("the(2)": its second pronunciation).
  std::vector<std::string> pronunciation(const std::string& word) {
    std::vector<std::string> out;
    char* p = ps_lookup_word(ps, word.c_str());
    if (!p) return out;
    std::istringstream phones(p);
    std::free(p);
    for (std::string ph; phones >> ph;) out.push_back(ph);
    return out;
  }
};

}  // namespace lfd::server::detail
