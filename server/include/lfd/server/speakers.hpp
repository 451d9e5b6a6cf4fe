#pragma once
// The speakers the recogniser is adapted to (enrolment, issue 13): per speaker, the recordings of the
// enrolment prompts they read and the MLLR transform made from them (adapt.hpp), in the data directory:
//   speakers/<name>/<k>.wav      the k-th prompt as they said it (the last take), <k>.txt its sentence
//   speakers/<name>/mllr_matrix  the transform (once adapted)
//   speakers/active              the name whose transform dictation uses ("" or absent: none)
// The recordings are kept: a speaker can read a prompt again and be adapted again. One adaptation runs
// at a time (a second one is refused while it runs). Thread-safe; no sockets (the App's routes call it).
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/command.hpp"
#include "lfd/error.hpp"
#include "lfd/server/adapt.hpp"
#include "lfd/server/speech.hpp"

namespace lfd::server {

/// The sentences an enrolment asks for: first the three words that must never be missed or mistaken
/// ("stop", "yes", "no"), then n of the grammar's command sentences, every k-th of its list (k =
/// size/n), so that they cover its words and sounds (naming sentences, said once per object, left out).
[[nodiscard]] std::vector<std::string> enrolment_prompts(const CommandGrammar& g, size_t n = 20);

/// What adapt() and remove() throw while an adaptation runs (the server answers 409: try again later).
struct SpeakerBusy : lfd::Error {
  using Error::Error;
};

class SpeakerStore {
 public:
  /// How a speaker is adapted (adapt_speaker, or a test's stand-in).
  using Adapt = std::function<Adaptation(const std::vector<EnrolmentUtterance>&, const std::string& dir)>;
  SpeakerStore(std::filesystem::path dir, std::vector<std::string> prompts, Adapt adapt);

  /// A speaker's name: 1-32 of a-z, 0-9, '-', '_' (lfd::Error otherwise, saying what is accepted).
  static void check_name(const std::string& name);

  /// {"prompts", "active", "speakers": [{"name", "recorded": [k...], "adapted", "utterances", "seconds"}]}
  [[nodiscard]] nlohmann::json list() const;
  /// Keep a recording of prompt k (0-based) by this speaker, replacing an earlier take; lfd::Error for a
  /// bad name, prompt or recording (shorter than 0.3 s or longer than 15 s, or silent).
  void record(const std::string& name, size_t k, const Audio& a);
  /// Adapt to the speaker's recordings (at least `min_prompts` of them) and make them the active speaker.
  /// SpeakerBusy while another adaptation runs; lfd::Error when there are too few or it fails.
  Adaptation adapt(const std::string& name, size_t min_prompts);
  [[nodiscard]] bool busy() const;
  /// Dictation uses this speaker's transform from now on ("": none). lfd::Error for one not adapted.
  void choose(const std::string& name);
  /// Forget a speaker (recordings and transform); the active one becomes none. false: there is none of
  /// that name (nothing changed); SpeakerBusy while a speaker is being adapted; lfd::Error when the files
  /// cannot go.
  bool remove(const std::string& name);
  /// The active speaker's transform file, "" when none.
  [[nodiscard]] std::string active_mllr() const;
  [[nodiscard]] std::string active() const;
  [[nodiscard]] const std::vector<std::string>& prompts() const { return prompts_; }

 private:
  [[nodiscard]] std::filesystem::path speaker_dir(const std::string& name) const { return dir_ / name; }
  /// Whether speaker directory d holds a take of prompt k as it is now (k.wav, and k.txt with its sentence).
  [[nodiscard]] bool take_of(const std::filesystem::path& d, size_t k) const;
  void write_active(const std::string& name);
  std::filesystem::path dir_;
  std::vector<std::string> prompts_;
  Adapt adapt_;
  mutable std::mutex mu_;
  std::string active_;
  bool adapting_ = false;
};

}  // namespace lfd::server
