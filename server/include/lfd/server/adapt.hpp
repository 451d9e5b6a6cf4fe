#pragma once
// Speaker adaptation (enrolment): an MLLR transform of the acoustic model's means estimated from a few
// utterances of one speaker whose words are known, as the CMU Sphinx adaptation tutorial does it with
// Debian's sphinxtrain (bw, mllr_solve) and pocketsphinx's -mllr:
//   1. the model's mixture weights: Debian's en-us model ships them only in PocketSphinx's quantised
//      form (sendump); they are expanded to sphinxtrain's mixture_weights (w = 1.0001^-(byte << 10));
//   2. each utterance's cepstra from the same front end the recogniser uses (SphinxOptions: model, warp);
//   3. bw collects the statistics of the utterances forced onto their words, mllr_solve solves one
//      global mean transform (a 39-dimensional affine map per feature stream);
//   4. SphinxOptions::mllr names the transform; every decoder of the recogniser loads it.
// One transform per speaker: the data directory keeps it (speakers/<name>/mllr_matrix).
#include <string>
#include <vector>

#include "lfd/server/speech.hpp"

namespace lfd::server {

/// One utterance of an enrolment: the sentence the speaker was asked to say, and what they said.
struct EnrolmentUtterance {
  std::string text;
  Audio audio;  // any rate (resampled)
};

struct Adaptation {
  std::string mllr;   // the transform's file (SphinxOptions::mllr)
  int utterances = 0;  // used (aligned by bw)
  double seconds = 0;  // of audio
};

/// The sphinxtrain programs' directory (Debian's sphinxtrain package), or "" when it is not installed.
[[nodiscard]] std::string sphinxtrain_dir();

/// Estimate a speaker's transform from `utts` into `dir` (created; its work files removed afterwards).
/// Throws lfd::Error naming what is wrong: no utterance, a word the dictionary does not have, sphinxtrain
/// missing, or the tools' own failure (with the end of their log).
Adaptation adapt_speaker(const SphinxOptions& o, const std::vector<EnrolmentUtterance>& utts, const std::string& dir);

/// The model's mixture weights (sendump, PocketSphinx's quantised form) written as sphinxtrain's
/// mixture_weights file; returns the dimensions (senones, feature streams, codewords).
struct MixtureShape {
  int senones = 0, streams = 0, codewords = 0;
};
MixtureShape write_mixture_weights(const std::string& sendump, const std::string& out);

}  // namespace lfd::server
