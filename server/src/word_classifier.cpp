#include "lfd/server/word_classifier.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "lfd/error.hpp"
#include "lfd/json.hpp"

namespace lfd::server {

namespace {

constexpr int kBands = 32;
constexpr int kWindow = 76;  // mel frames per embedding window
constexpr int kStep = 8;     // mel frames between windows
constexpr int kEmbedding = 96;
constexpr size_t kMinSamples = 512;  // one STFT frame
constexpr double kSampleRate = 16000;  // the networks' audio

std::vector<double> numbers(const nlohmann::json& j, const char* key, size_t n) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != n)
    throw Error(std::string("the word model's \"") + key + "\" is missing or not " + std::to_string(n) + " numbers",
                "a word_classifier.json as lfd-tune-speech --train-words writes it");
  std::vector<double> v;
  for (const auto& x : j[key]) {
    if (!x.is_number()) throw Error(std::string("the word model's \"") + key + "\" holds a value that is not a number");
    v.push_back(x.get<double>());
  }
  return v;
}

cv::dnn::Net load_net(const std::filesystem::path& file) {
  if (!std::filesystem::is_regular_file(file)) throw Error("the word classifier's network " + file.string() + " is missing", "server/speech/README.md says how it is made");
  try {
    cv::dnn::Net net = cv::dnn::readNetFromONNX(file.string());
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    return net;
  } catch (const cv::Exception& e) {
    throw Error("the word classifier's network " + file.string() + " cannot be loaded: " + e.what());
  }
}

}  // namespace

WordModel word_model_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("the word model is not a JSON object");
  WordModel m;
  m.mean = numbers(j, "mean", kWordFeatures);
  m.scale = numbers(j, "scale", kWordFeatures);
  if (!j.contains("weights") || !j["weights"].is_array() || j["weights"].size() != kWordClasses.size())
    throw Error("the word model's \"weights\" is missing or not 4 rows");
  for (const auto& row : j["weights"]) {
    nlohmann::json wrap = {{"row", row}};
    m.weights.push_back(numbers(wrap, "row", kWordFeatures));
  }
  m.bias = numbers(j, "bias", kWordClasses.size());
  for (double s : m.scale)
    if (!(s > 0)) throw Error("the word model's \"scale\" holds a value that is not positive");
  m.trained_on = j.value("trained_on", "");
  return m;
}

nlohmann::json word_model_json(const WordModel& m) {
  return {{"classes", kWordClasses}, {"mean", m.mean}, {"scale", m.scale}, {"weights", m.weights}, {"bias", m.bias}, {"trained_on", m.trained_on}};
}

std::array<double, 4> word_probabilities(const WordModel& m, const std::vector<float>& features) {
  std::array<double, 4> p{0, 0, 0, 1};
  if (m.empty() || features.size() != kWordFeatures) return p;
  double top = -INFINITY;
  for (size_t c = 0; c < p.size(); ++c) {
    double z = m.bias[c];
    for (size_t i = 0; i < kWordFeatures; ++i) z += m.weights[c][i] * (features[i] - m.mean[i]) / m.scale[i];
    p[c] = z;
    top = std::max(top, z);
  }
  double sum = 0;
  for (double& x : p) sum += (x = std::exp(x - top));
  for (double& x : p) x /= sum;
  return p;
}

WordModel train_word_model(const std::vector<WordSample>& samples, double lambda, int iterations) {
  if (samples.empty()) throw Error("no utterances to train the word model on");
  const auto n = static_cast<Eigen::Index>(samples.size());
  const Eigen::Index d = kWordFeatures, k = kWordClasses.size();
  Eigen::MatrixXd x(n, d);
  Eigen::MatrixXd y = Eigen::MatrixXd::Zero(n, k);
  for (Eigen::Index r = 0; r < n; ++r) {
    const WordSample& s = samples[static_cast<size_t>(r)];
    if (s.features.size() != kWordFeatures) throw Error("a training utterance has " + std::to_string(s.features.size()) + " features, not 192");
    if (s.label < 0 || s.label >= k) throw Error("a training utterance's class " + std::to_string(s.label) + " is not 0-3");
    for (Eigen::Index c = 0; c < d; ++c) x(r, c) = s.features[static_cast<size_t>(c)];
    y(r, s.label) = 1;
  }
  const Eigen::RowVectorXd mean = x.colwise().mean();
  Eigen::RowVectorXd scale = ((x.rowwise() - mean).array().square().colwise().sum() / static_cast<double>(n)).sqrt();
  scale = scale.array() + 1e-6;
  const Eigen::MatrixXd z = (x.rowwise() - mean).array().rowwise() / scale.array();
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(d, k);
  Eigen::RowVectorXd b = Eigen::RowVectorXd::Zero(k);
  const double rate = 0.05;
  for (int it = 0; it < iterations; ++it) {
    Eigen::MatrixXd p = (z * w).rowwise() + b;
    p = (p.colwise() - p.rowwise().maxCoeff()).array().exp();
    p = p.array().colwise() / p.rowwise().sum().array();
    const Eigen::MatrixXd g = (p - y) / static_cast<double>(n);
    w -= rate * (z.transpose() * g + lambda * w);
    b -= rate * g.colwise().sum();
  }
  WordModel m;
  m.mean.assign(mean.data(), mean.data() + d);
  m.scale.assign(scale.data(), scale.data() + d);
  for (Eigen::Index c = 0; c < k; ++c) {
    m.weights.emplace_back(d);
    for (Eigen::Index i = 0; i < d; ++i) m.weights.back()[static_cast<size_t>(i)] = w(i, c);
  }
  m.bias.assign(b.data(), b.data() + k);
  return m;
}

struct WordClassifier::Impl {
  cv::dnn::Net mel, embedding;
  WordModel model;

  // Log-mel frames (T x 32), as openWakeWord feeds its embedding: 10 log10 of the band powers, clamped
  // 80 dB below their maximum, then / 10 + 2.
  std::vector<std::array<float, kBands>> mel_frames(const int16_t* pcm, size_t n) {
    std::vector<std::array<float, kBands>> frames;
    if (n < kMinSamples) return frames;
    cv::Mat in;  // the 16-bit samples as floats, as openWakeWord feeds them
    cv::Mat(1, static_cast<int>(n), CV_16S, const_cast<int16_t*>(pcm)).convertTo(in, CV_32F);
    mel.setInput(in);
    const cv::Mat out = mel.forward();
    const size_t t = out.total() / kBands;
    const float* p = out.ptr<float>();
    const float top = *std::max_element(p, p + out.total());
    frames.resize(t);
    for (size_t f = 0; f < t; ++f)
      for (int b = 0; b < kBands; ++b) frames[f][static_cast<size_t>(b)] = std::max(p[f * kBands + static_cast<size_t>(b)], top - 80.f) / 10.f + 2.f;
    return frames;
  }

  std::vector<std::array<float, kEmbedding>> embed(std::vector<std::array<float, kBands>> frames) {
    std::vector<std::array<float, kEmbedding>> out;
    if (frames.empty()) return out;
    if (frames.size() < kWindow) {  // pad in front with the quietest band energies heard
      std::array<float, kBands> floor = frames[0];
      for (const auto& f : frames)
        for (size_t b = 0; b < kBands; ++b) floor[b] = std::min(floor[b], f[b]);
      frames.insert(frames.begin(), kWindow - frames.size(), floor);
    }
    const int windows = static_cast<int>((frames.size() - kWindow) / kStep + 1);
    int shape[4] = {windows, kWindow, kBands, 1};
    cv::Mat in(4, shape, CV_32F);
    float* dst = in.ptr<float>();
    for (int w = 0; w < windows; ++w)
      for (int f = 0; f < kWindow; ++f) std::copy(frames[static_cast<size_t>(w * kStep + f)].begin(), frames[static_cast<size_t>(w * kStep + f)].end(), dst + (w * kWindow + f) * kBands);
    embedding.setInput(in);
    const cv::Mat e = embedding.forward();
    const float* p = e.ptr<float>();
    out.resize(static_cast<size_t>(windows));
    for (size_t w = 0; w < out.size(); ++w) std::copy(p + w * kEmbedding, p + (w + 1) * kEmbedding, out[w].begin());
    return out;
  }
};

WordClassifier::WordClassifier() : impl_(std::make_unique<Impl>()) {}

WordClassifier::WordClassifier(const std::filesystem::path& dir, const std::filesystem::path& model) : WordClassifier(features_only(dir)) {
  const std::filesystem::path file = model.empty() ? dir / "word_classifier.json" : model;
  std::ifstream in(file);
  if (!in) throw Error("the word classifier's model " + file.string() + " cannot be read", "lfd-tune-speech --real default --train-words FILE writes one");
  try {
    impl_->model = word_model_from_json(parse_json(in));
  } catch (const nlohmann::json::exception& e) {
    throw Error("the word classifier's model " + file.string() + " is not JSON: " + e.what());
  }
}

WordClassifier WordClassifier::features_only(const std::filesystem::path& dir) {
  WordClassifier c;
  c.impl_->mel = load_net(dir / "word_mel.onnx");
  c.impl_->embedding = load_net(dir / "word_embedding.onnx");
  return c;
}

WordClassifier::~WordClassifier() = default;
WordClassifier::WordClassifier(WordClassifier&&) noexcept = default;
WordClassifier& WordClassifier::operator=(WordClassifier&&) noexcept = default;

std::vector<std::array<float, 96>> WordClassifier::embeddings(const int16_t* pcm, size_t n) {
  return impl_->embed(impl_->mel_frames(pcm, n));
}

std::vector<float> WordClassifier::features(const int16_t* pcm, size_t n) {
  const auto e = embeddings(pcm, n);
  if (e.empty()) return {};
  std::vector<float> f(kWordFeatures, -INFINITY);
  std::fill(f.begin() + kEmbedding, f.end(), 0.f);
  for (const auto& w : e)
    for (size_t i = 0; i < kEmbedding; ++i) {
      f[i] = std::max(f[i], w[i]);
      f[kEmbedding + i] += w[i] / static_cast<float>(e.size());
    }
  return f;
}

std::array<double, 4> WordClassifier::probabilities(const int16_t* pcm, size_t n) {
  if (impl_->model.empty()) throw Error("the word classifier has no model (loaded for its features only)");
  return word_probabilities(impl_->model, features(pcm, n));
}

const WordModel& WordClassifier::model() const { return impl_->model; }

std::vector<int16_t> with_floor_padding(const int16_t* pcm, size_t n, double pad) {
  constexpr size_t kBlock = 800;  // 50 ms
  double mean = 0;
  for (size_t i = 0; i < n; ++i) mean += pcm[i];
  mean = n ? mean / static_cast<double>(n) : 0.0;
  double floor = INFINITY;
  for (size_t at = 0; at < n; at += kBlock) {
    const size_t to = std::min(n, at + kBlock);
    if (to - at < kBlock && at > 0) break;  // a short last block is not the floor
    double e = 0;
    for (size_t i = at; i < to; ++i) e += (pcm[i] - mean) * (pcm[i] - mean);
    floor = std::min(floor, std::sqrt(e / static_cast<double>(to - at)));
  }
  if (!std::isfinite(floor)) floor = 0;
  const size_t k = static_cast<size_t>(std::max(0.0, pad) * kSampleRate);
  std::mt19937 rng(0x5eed);
  std::normal_distribution<double> noise(mean, std::max(floor, 1e-9));
  auto sample = [&] { return static_cast<int16_t>(std::clamp(std::lround(noise(rng)), -32768L, 32767L)); };
  std::vector<int16_t> out;
  out.reserve(n + 2 * k);
  for (size_t i = 0; i < k; ++i) out.push_back(sample());
  out.insert(out.end(), pcm, pcm + n);
  for (size_t i = 0; i < k; ++i) out.push_back(sample());
  return out;
}

std::filesystem::path default_word_model_dir() { return LFD_WORD_MODEL_DIR; }

}  // namespace lfd::server
