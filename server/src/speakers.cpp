#include "lfd/server/speakers.hpp"

#include <algorithm>
#include <cmath>
#include <system_error>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/server/storage.hpp"
#include "lfd/skill.hpp"

namespace lfd::server {
namespace fs = std::filesystem;

std::vector<std::string> enrolment_prompts(const CommandGrammar& g, size_t n) {
  // The commands only: a naming sentence ("the new object is the red cup") is said once per object.
  std::vector<std::string> all;
  for (const auto& s : g.sentences())
    if (g.parse(s).type != CommandType::name_object) all.push_back(s);
  std::vector<std::string> out;
  for (const char* w : {"stop", "yes", "no"})
    if (std::find(all.begin(), all.end(), w) != all.end()) out.push_back(w);
  const size_t safety = out.size();
  const size_t k = std::max<size_t>(1, all.size() / std::max<size_t>(1, n));
  for (size_t i = 0; i < all.size() && out.size() < safety + n; i += k)
    if (std::find(out.begin(), out.end(), all[i]) == out.end()) out.push_back(all[i]);
  return out;
}

SpeakerStore::SpeakerStore(fs::path dir, std::vector<std::string> prompts, Adapt adapt)
    : dir_(std::move(dir)), prompts_(std::move(prompts)), adapt_(std::move(adapt)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (!ec) fs::permissions(dir_, fs::perms::owner_all, ec);  // the speakers' voices: theirs and the operator's only
  if (ec) throw Error("cannot create " + dir_.string() + ": " + ec.message(), "a writable data directory");
  // The active speaker, if still adapted (a removed or unusable one is forgotten, the file kept aside).
  const fs::path f = dir_ / "active";
  if (fs::exists(f)) {
    std::string name;
    try {
      name = read_text_file(f, 64);
      while (!name.empty() && (name.back() == '\n' || name.back() == ' ')) name.pop_back();
      if (!name.empty()) check_name(name);
      if (!name.empty() && !fs::exists(speaker_dir(name) / "mllr_matrix")) throw Error("speaker '" + name + "' is not adapted", "an adapted speaker");
      active_ = name;
    } catch (const Error& e) {
      keep_file_aside(f, e.what());
    }
  }
}

void SpeakerStore::check_name(const std::string& name) {
  const bool ok = !name.empty() && name.size() <= 32 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
  });
  if (!ok) throw Error("'" + name.substr(0, 40) + "' is not a speaker's name", "1-32 of a-z, 0-9, '-' and '_'");
}

nlohmann::json SpeakerStore::list() const {
  std::lock_guard<std::mutex> lock(mu_);
  nlohmann::json speakers = nlohmann::json::array();
  std::vector<fs::path> dirs;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir_, ec))
    if (e.is_directory()) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  for (const auto& d : dirs) {
    const std::string name = d.filename().string();
    try {
      check_name(name);
    } catch (const Error&) {
      continue;
    }
    nlohmann::json recorded = nlohmann::json::array();
    for (size_t k = 0; k < prompts_.size(); ++k)
      if (take_of(d, k)) recorded.push_back(k);
    nlohmann::json s = {{"name", name}, {"recorded", recorded}, {"adapted", fs::exists(d / "mllr_matrix")}};
    if (fs::exists(d / "adaptation.json")) {
      try {
        const auto a = parse_json(read_text_file(d / "adaptation.json", 4096));
        s["utterances"] = a.value("utterances", 0);
        s["seconds"] = a.value("seconds", 0.0);
      } catch (const std::exception&) {
      }
    }
    speakers.push_back(std::move(s));
  }
  return {{"prompts", prompts_}, {"active", active_.empty() ? nlohmann::json(nullptr) : nlohmann::json(active_)}, {"speakers", speakers}};
}

void SpeakerStore::record(const std::string& name, size_t k, const Audio& a) {
  check_name(name);
  if (k >= prompts_.size()) throw Error("there is no prompt " + std::to_string(k), "0.." + std::to_string(prompts_.size() - 1));
  if (a.seconds() < 0.3 || a.seconds() > 15)
    throw Error("the recording is " + std::to_string(a.seconds()) + " s long", "one prompt read aloud, 0.3-15 s");
  double peak = 0;
  for (const int16_t s : a.samples) peak = std::max(peak, std::abs(static_cast<double>(s)));
  if (peak < 100) throw Error("the recording is silent (peak " + std::to_string(static_cast<int>(peak)) + " of 32767)", "a microphone that hears the speaker");
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  fs::create_directories(speaker_dir(name), ec);
  if (ec) throw Error("cannot create " + speaker_dir(name).string() + ": " + ec.message(), "a writable data directory");
  // The sentence beside the take: a take counts only for the prompt it was read for (a grammar with other
  // objects has other prompts at the same numbers).
  write_file_atomic((speaker_dir(name) / (std::to_string(k) + ".txt")).string(), prompts_[k] + "\n");
  write_file_atomic((speaker_dir(name) / (std::to_string(k) + ".wav")).string(), wav_bytes(a.rate == kSpeechRate ? a : resample(a, kSpeechRate)));
}

bool SpeakerStore::take_of(const fs::path& d, size_t k) const {
  const fs::path wav = d / (std::to_string(k) + ".wav"), txt = d / (std::to_string(k) + ".txt");
  if (!fs::exists(wav) || !fs::exists(txt)) return false;
  try {
    return read_text_file(txt, 4096) == prompts_[k] + "\n";
  } catch (const Error&) {
    return false;
  }
}

Adaptation SpeakerStore::adapt(const std::string& name, size_t min_prompts) {
  check_name(name);
  std::vector<EnrolmentUtterance> utts;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (adapting_) throw SpeakerBusy("another speaker is being adapted", "wait until that adaptation ends");
    for (size_t k = 0; k < prompts_.size(); ++k) {
      if (take_of(speaker_dir(name), k)) utts.push_back({prompts_[k], parse_wav(read_text_file(speaker_dir(name) / (std::to_string(k) + ".wav"), 16u << 20))});
    }
    if (utts.size() < min_prompts)
      throw Error("speaker '" + name + "' has read " + std::to_string(utts.size()) + " of the prompts", "at least " + std::to_string(min_prompts) + " recorded");
    adapting_ = true;
  }
  Adaptation a;
  try {
    a = adapt_(utts, speaker_dir(name).string());
  } catch (...) {
    std::lock_guard<std::mutex> lock(mu_);
    adapting_ = false;
    throw;
  }
  std::lock_guard<std::mutex> lock(mu_);
  adapting_ = false;
  write_file_atomic((speaker_dir(name) / "adaptation.json").string(), nlohmann::json{{"utterances", a.utterances}, {"seconds", a.seconds}}.dump());
  write_active(name);
  return a;
}

bool SpeakerStore::busy() const {
  std::lock_guard<std::mutex> lock(mu_);
  return adapting_;
}

void SpeakerStore::choose(const std::string& name) {
  if (!name.empty()) check_name(name);
  std::lock_guard<std::mutex> lock(mu_);
  if (!name.empty() && !fs::exists(speaker_dir(name) / "mllr_matrix"))
    throw Error("speaker '" + name + "' is not adapted", "a speaker whose enrolment was adapted (POST /speakers/{name}/adapt), or null for none");
  write_active(name);
}

bool SpeakerStore::remove(const std::string& name) {
  check_name(name);
  std::lock_guard<std::mutex> lock(mu_);
  if (!fs::exists(speaker_dir(name))) return false;
  if (adapting_) throw SpeakerBusy("a speaker is being adapted", "wait until that adaptation ends");
  std::error_code ec;
  fs::remove_all(speaker_dir(name), ec);
  if (ec) throw Error("cannot remove " + speaker_dir(name).string() + ": " + ec.message(), "a writable data directory");
  if (active_ == name) write_active("");
  return true;
}

void SpeakerStore::write_active(const std::string& name) {  // mu_ held
  write_file_atomic((dir_ / "active").string(), name + "\n");
  active_ = name;
}

std::string SpeakerStore::active_mllr() const {
  std::lock_guard<std::mutex> lock(mu_);
  return active_.empty() ? "" : (speaker_dir(active_) / "mllr_matrix").string();
}

std::string SpeakerStore::active() const {
  std::lock_guard<std::mutex> lock(mu_);
  return active_;
}

}  // namespace lfd::server
