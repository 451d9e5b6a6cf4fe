#include "lfd/server/skill_library.hpp"

#include <algorithm>
#include <fstream>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/server/storage.hpp"

namespace lfd::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
constexpr uintmax_t kMaxSkillFile = 256u << 20;  // ten long demonstrations with their samples
}  // namespace

SkillLibrary::SkillLibrary(fs::path dir) : dir_(std::move(dir)) {}

void SkillLibrary::check_name(const std::string& name) {
  const bool ok = !name.empty() && name.size() <= 64 && std::isalnum(static_cast<unsigned char>(name[0])) &&
                  std::all_of(name.begin(), name.end(), [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-'; });
  if (!ok) throw Error("'" + name.substr(0, 80) + "' is not a skill name", "1 to 64 of a-z, 0-9, _ and -, e.g. drawing-below-blue");
}

json SkillLibrary::to_document(const StoredSkill& s) {
  json demos = json::array();
  for (const auto& d : s.demonstrations) demos.push_back(to_json(d));
  return {{"format_version", 1}, {"name", s.name}, {"skill", skill_to_json(s.skill)}, {"demonstrations", demos}};
}

StoredSkill SkillLibrary::from_document(const std::string& name, const json& j) {
  if (!j.is_object()) throw Error("a skill document must be a JSON object", "GET /api/v1/skills/{name}'s answer, or a skill.json");
  StoredSkill s;
  s.name = name;
  if (!j.contains("skill")) {  // a bare skill.json: reproduced as it is
    s.skill = skill_from_json(j);
    if (!s.skill.learned()) throw Error("the skill has not been learned (no ProMPs)", "a learned skill");
    return s;
  }
  if (j.value("format_version", 0) != 1) throw Error("format_version must be 1");
  s.skill = skill_from_json(j["skill"]);
  if (!j.contains("demonstrations") || !j["demonstrations"].is_array()) throw Error("'demonstrations' must be an array");
  for (const auto& dj : j["demonstrations"]) {
    Demonstration d = demonstration_from_json(dj);
    if (d.task_spaces != s.skill.pool.names()) throw Error("demonstration '" + d.id + "' was recorded with another task-space pool than the skill's");
    if (d.values.rows() != s.skill.n_points)
      throw Error("demonstration '" + d.id + "' has " + std::to_string(d.values.rows()) + " points", std::to_string(s.skill.n_points));
    s.demonstrations.push_back(std::move(d));
  }
  // The skill was learned from the demonstrations not left out, by their ids.
  std::vector<std::string> learned;
  for (const auto& d : s.demonstrations)
    if (!d.excluded) learned.push_back(d.id);
  if (!s.demonstrations.empty() && learned != s.skill.demonstrations)
    throw Error("the skill was not learned from these demonstrations", "a document saved by POST /api/v1/skills/{name}");
  if (s.demonstrations.empty() && !s.skill.learned()) throw Error("the skill has neither demonstrations nor ProMPs");
  return s;
}

json SkillLibrary::list() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir_, ec))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  json out = json::array();
  for (const auto& p : files) {
    const std::string name = p.stem().string();
    try {
      const StoredSkill s = from_document(name, parse_json(read_text_file(p, kMaxSkillFile)));
      out.push_back({{"name", name}, {"demonstrations", s.demonstrations.size()}, {"learned", s.skill.learned()}, {"task_spaces", s.skill.pool.size()}});
    } catch (const std::exception& e) {
      out.push_back({{"name", name}, {"error", e.what()}});
    }
  }
  return out;
}

void SkillLibrary::save(const StoredSkill& s) {
  check_name(s.name);
  const std::string text = to_document(s).dump();
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (!ec) fs::permissions(dir_, fs::perms::owner_all, ec);
  if (ec) throw Error("cannot create " + dir_.string() + ": " + ec.message(), "a writable data directory");
  write_file_atomic(file(s.name).string(), text);
}

json SkillLibrary::document(const std::string& name) const {
  check_name(name);
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  if (!fs::exists(file(name), ec)) throw Error("no skill '" + name + "'", "a name from GET /api/v1/skills");
  json j = parse_json(read_text_file(file(name), kMaxSkillFile));
  (void)from_document(name, j);
  return j;
}

StoredSkill SkillLibrary::read(const std::string& name) const { return from_document(name, document(name)); }

void SkillLibrary::upload(const std::string& name, const json& document) {
  check_name(name);
  StoredSkill s = from_document(name, document);
  save(s);
}

bool SkillLibrary::remove(const std::string& name) {
  check_name(name);
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  return fs::remove(file(name), ec);
}

bool SkillLibrary::contains(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  return fs::exists(file(name), ec);
}

void SkillLibrary::hold(const Held& held) {
  check_name(held.name);
  std::lock_guard<std::mutex> lock(mu_);
  write_file_atomic(held_file().string(), nlohmann::json{{"name", held.name}, {"fingerprint", held.fingerprint}}.dump() + "\n");
}

void SkillLibrary::release() {
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  fs::remove(held_file(), ec);
  if (ec) throw Error("cannot remove '" + held_file().string() + "': " + ec.message());
}

std::optional<SkillLibrary::Held> SkillLibrary::held() const {
  nlohmann::json j;
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::ifstream in(held_file());
    if (!in) return std::nullopt;
    j = parse_json_or_discarded(in);
  }
  if (!j.is_object() || !j.contains("name") || !j["name"].is_string()) return std::nullopt;
  Held h{j["name"].get<std::string>(), j.value("fingerprint", nlohmann::json())};
  try {
    check_name(h.name);
  } catch (const Error&) {
    return std::nullopt;
  }
  if (!contains(h.name)) return std::nullopt;
  return h;
}

}  // namespace lfd::server
