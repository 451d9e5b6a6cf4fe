#pragma once
// A second acoustic opinion on short utterances: is it "stop", "yes", "no" or something else?
//
// PocketSphinx's acoustic model (Debian's en-us, trained on read speech) misses a quarter of real people's
// one-word answers. This classifier hears them through a speech embedding trained on far more, and far
// more varied, speech: Google's speech_embedding (Apache-2.0, as openWakeWord re-implemented it, its
// ONNX files made loadable by OpenCV 4.6's importer; server/speech/README.md). The audio's log-mel
// spectrogram (32 bands, 10 ms hop) is cut into windows of 76 frames every 8 frames (0.76 s every 80 ms);
// each window gives a 96-dimensional embedding; the utterance's features are their maximum and mean over
// its windows (192 numbers); a multinomial logistic regression (train_word_model, from real recordings)
// turns them into the probabilities of the four classes.
//
// A WordClassifier holds its networks' state (OpenCV's Net is not const to run): one per thread.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lfd::server {

/// The classes, in the order of WordModel's rows and of WordClassifier::probabilities.
inline constexpr std::array<const char*, 4> kWordClasses = {"stop", "yes", "no", "other"};
inline constexpr size_t kWordFeatures = 192;  // 96 maxima, 96 means

/// The logistic regression: p = softmax(weights * ((features - mean) / scale) + bias).
struct WordModel {
  std::vector<double> mean, scale;               // kWordFeatures each
  std::vector<std::vector<double>> weights;      // 4 rows of kWordFeatures
  std::vector<double> bias;                      // 4
  std::string trained_on;                        // what it was trained on (for the record)
  [[nodiscard]] bool empty() const { return weights.empty(); }
};
/// Throws lfd::Error naming what is missing or of the wrong size.
[[nodiscard]] WordModel word_model_from_json(const nlohmann::json& j);
[[nodiscard]] nlohmann::json word_model_json(const WordModel& m);
/// The four classes' probabilities of one utterance's features.
[[nodiscard]] std::array<double, 4> word_probabilities(const WordModel& m, const std::vector<float>& features);

/// One training utterance: its features and its class (an index into kWordClasses).
struct WordSample {
  std::vector<float> features;
  int label = 3;
};
/// Fits the regression (L2 penalty `lambda` on the weights of the standardised features, full-batch
/// gradient descent from zero: deterministic). Throws lfd::Error without samples or with features of the
/// wrong size.
[[nodiscard]] WordModel train_word_model(const std::vector<WordSample>& samples, double lambda = 1e-2, int iterations = 3000);

class WordClassifier {
 public:
  /// Loads word_mel.onnx and word_embedding.onnx from `dir`, and the model `model` (JSON; empty: `dir`'s
  /// word_classifier.json). Throws lfd::Error naming the file that cannot be read.
  explicit WordClassifier(const std::filesystem::path& dir, const std::filesystem::path& model = {});
  /// Only the feature networks (for training a model): probabilities() then throws.
  static WordClassifier features_only(const std::filesystem::path& dir);
  ~WordClassifier();
  WordClassifier(WordClassifier&&) noexcept;
  WordClassifier& operator=(WordClassifier&&) noexcept;

  /// The utterance's features (kWordFeatures) from 16 kHz audio; audio shorter than one window is padded
  /// with the quietest band energies it has (at least 512 samples are needed: else empty).
  [[nodiscard]] std::vector<float> features(const int16_t* pcm, size_t n);
  /// The embeddings (rows of 96) of the windows of 16 kHz audio (for tests of the port).
  [[nodiscard]] std::vector<std::array<float, 96>> embeddings(const int16_t* pcm, size_t n);
  [[nodiscard]] std::array<double, 4> probabilities(const int16_t* pcm, size_t n);
  [[nodiscard]] const WordModel& model() const;

 private:
  WordClassifier();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How the classifier hears a stretch of a stream, and how its model was trained: the stretch with `pad`
/// seconds of noise at its own floor on both sides (normal, around its mean, with the RMS of its quietest
/// 50 ms; seeded, so the same audio gives the same samples). The embedding's 0.76 s windows then centre on
/// a word wherever it lies, also one cut off by the stretch's edge (checked offline on the real clips, each
/// classified whole, cross-validated by speaker: 36 of 41 "yes" padded against 23 unpadded).
[[nodiscard]] std::vector<int16_t> with_floor_padding(const int16_t* pcm, size_t n, double pad = 0.5);

/// Where the models are (the source tree's server/speech, set by the build).
[[nodiscard]] std::filesystem::path default_word_model_dir();

}  // namespace lfd::server
