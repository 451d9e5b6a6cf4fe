#pragma once
// Named skills kept beside the session (issue 18: "name and keep skills"): <data-dir>/skills/<name>.json,
// {"format_version": 1, "name", "skill": the skill (skill.json's format), "demonstrations": [the
// demonstrations it was learned from, with their samples and "excluded" flags]}. A file with no
// demonstrations (an uploaded skill.json) is a skill to reproduce as it is. Writes are atomic and durable
// (write_file_atomic); every file read is validated (lfd::Error says what is wrong). Thread-safe.
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/demonstration.hpp"
#include "lfd/skill.hpp"

namespace lfd::server {

struct StoredSkill {
  std::string name;
  Skill skill;
  std::vector<Demonstration> demonstrations;
};

class SkillLibrary {
 public:
  /// dir: <data-dir>/skills (created 0700 when the first skill is saved).
  explicit SkillLibrary(std::filesystem::path dir);

  /// lfd::Error unless name is 1-64 of a-z, 0-9, '_', '-' (starting with a letter or digit).
  static void check_name(const std::string& name);
  /// [{"name", "demonstrations", "learned", "task_spaces"}] in name order (unreadable files are listed
  /// with "error").
  [[nodiscard]] nlohmann::json list() const;
  /// Save (or replace) a skill with its demonstrations. Throws lfd::Error saying why not.
  void save(const StoredSkill& s);
  /// The file's document, validated (the download; GET /skills/{name}). lfd::Error: none, or unusable.
  [[nodiscard]] nlohmann::json document(const std::string& name) const;
  [[nodiscard]] StoredSkill read(const std::string& name) const;
  /// Store an uploaded document: the library's own format, or a bare skill (skill.json's format, no
  /// demonstrations). Validated first (lfd::Error says what is wrong; nothing is written then).
  void upload(const std::string& name, const nlohmann::json& document);
  /// Forget a stored skill; false when there is none.
  bool remove(const std::string& name);
  [[nodiscard]] bool contains(const std::string& name) const;

  /// Which stored skill the session holds (saved as or loaded from), kept across a restart in
  /// <data-dir>/held_skill.json with a fingerprint of what the session held then (its demonstrations,
  /// labels, corrections): a restart that finds another fingerprint holds the name as changed. Atomic;
  /// lfd::Error when it cannot be written.
  struct Held {
    std::string name;
    nlohmann::json fingerprint;
  };
  void hold(const Held& held);
  /// None held (forgotten, or its skill deleted). lfd::Error when the file cannot be removed.
  void release();
  /// What is held, if its skill is still in the library (an unreadable file: none).
  [[nodiscard]] std::optional<Held> held() const;

  /// The stored form of a skill and its demonstrations, and its validation (both directions).
  [[nodiscard]] static nlohmann::json to_document(const StoredSkill& s);
  [[nodiscard]] static StoredSkill from_document(const std::string& name, const nlohmann::json& j);

 private:
  [[nodiscard]] std::filesystem::path file(const std::string& name) const { return dir_ / (name + ".json"); }
  [[nodiscard]] std::filesystem::path held_file() const { return dir_.parent_path() / "held_skill.json"; }
  std::filesystem::path dir_;
  mutable std::mutex mu_;
};

}  // namespace lfd::server
