#include "lfd/objects.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "lfd/error.hpp"

namespace lfd {

using nlohmann::json;

namespace {
constexpr const char* kMarkerPrefix = "marker_";
constexpr int kMaxMarker = 1000;  // ArUco dictionaries hold at most 1000 ids
}  // namespace

std::string marker_key(int id) { return kMarkerPrefix + std::to_string(id); }

std::optional<int> marker_of_key(const std::string& key) {
  const std::string p = kMarkerPrefix;
  if (key.size() <= p.size() || key.size() > p.size() + 3 || key.compare(0, p.size(), p) != 0) return std::nullopt;
  int id = 0;
  for (size_t i = p.size(); i < key.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(key[i]))) return std::nullopt;
    id = id * 10 + (key[i] - '0');
  }
  if (key.size() > p.size() + 1 && key[p.size()] == '0') return std::nullopt;  // one key per id: no "marker_07"
  return id;
}

ObjectCatalog::ObjectCatalog(std::map<std::string, std::vector<std::string>> configured) : configured_(std::move(configured)) {}

std::map<std::string, std::vector<std::string>> ObjectCatalog::objects() const {
  auto all = configured_;
  for (const auto& o : named_) all[o.name] = o.spoken;
  return all;
}

std::vector<std::string> ObjectCatalog::names() const {
  std::vector<std::string> v;
  for (const auto& [name, _] : objects()) v.push_back(name);
  return v;
}

const NamedObject* ObjectCatalog::by_marker(int marker) const {
  for (const auto& o : named_)
    if (o.marker == marker) return &o;
  return nullptr;
}

std::string ObjectCatalog::name_of(const std::string& key) const {
  const auto id = marker_of_key(key);
  const NamedObject* o = id ? by_marker(*id) : nullptr;
  return o ? o->name : key;
}

Scene ObjectCatalog::rename(const Scene& scene) const {
  if (named_.empty()) return scene;
  Scene out;
  for (const auto& [key, T] : scene) out[name_of(key)] = T;
  return out;
}

std::string ObjectCatalog::key_of(const std::string& name) const {
  for (const auto& o : named_)
    if (o.name == name) return marker_key(o.marker);
  return name;
}

std::vector<std::string> ObjectCatalog::unnamed(const Scene& scene) {
  std::vector<std::pair<int, std::string>> found;
  for (const auto& [key, _] : scene)
    if (const auto id = marker_of_key(key)) found.emplace_back(*id, key);
  std::sort(found.begin(), found.end());
  std::vector<std::string> keys;
  for (auto& [_, k] : found) keys.push_back(std::move(k));
  return keys;
}

NamedObject ObjectCatalog::name(int marker, const std::string& words) {
  if (marker < 0 || marker >= kMaxMarker) throw Error("marker " + std::to_string(marker) + " is not a marker id", "0 .. 999");
  if (const NamedObject* o = by_marker(marker))
    throw Error("marker " + std::to_string(marker) + " is " + o->spoken.front() + " already", "a marker nobody named");
  std::vector<std::string> w;
  {
    std::string lower;
    for (char ch : words) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    std::istringstream in(lower);
    for (std::string t; in >> t;) w.push_back(t);
  }
  if (!w.empty() && (w.front() == "the" || w.front() == "a" || w.front() == "an")) w.erase(w.begin());
  const std::string example = "words such as \"the red cup\" (letters only, one to four words)";
  if (w.empty() || w.size() > 4) throw Error("\"" + words + "\" is not a name for an object", example);
  for (const auto& t : w)
    for (char ch : t)
      if (ch < 'a' || ch > 'z') throw Error("\"" + words + "\" is not a name for an object", example);
  std::string internal, spoken = "the";
  for (const auto& t : w) {
    internal += (internal.empty() ? "" : "_") + t;
    spoken += " " + t;
  }
  const auto all = objects();
  if (all.count(internal)) throw Error(spoken + " is another object already", "a name no object has");
  for (const auto& [other, forms] : all)
    for (const auto& f : forms)
      if (f == spoken || f == spoken + "'s") throw Error(spoken + " is another object already", "a name no object has");
  if (internal == "right_hand" || internal == "left_hand") throw Error(spoken + " is one of my hands", "a name no object has");
  NamedObject o{internal, {spoken, spoken + "'s"}, marker};
  named_.push_back(o);
  return o;
}

json ObjectCatalog::to_json() const {
  json list = json::array();
  for (const auto& o : named_) list.push_back({{"name", o.name}, {"spoken", o.spoken}, {"marker", o.marker}});
  return {{"objects", list}};
}

ObjectCatalog ObjectCatalog::from_json(std::map<std::string, std::vector<std::string>> configured, const json& j) {
  ObjectCatalog c(std::move(configured));
  if (!j.is_object() || !j.contains("objects") || !j["objects"].is_array())
    throw Error("the named objects must be {\"objects\": [...]}", "{\"objects\": [{\"name\": \"red_cup\", \"spoken\": [\"the red cup\"], \"marker\": 3}]}");
  for (const auto& o : j["objects"]) {
    if (!o.is_object() || !o.contains("spoken") || !o["spoken"].is_array() || o["spoken"].empty() || !o["spoken"][0].is_string() ||
        !o.contains("marker") || !o["marker"].is_number_integer() || !o.contains("name") || !o["name"].is_string())
      throw Error("a named object needs \"name\", \"spoken\" (a list of names) and \"marker\" (an integer)", o.dump());
    const long long marker = o["marker"].get<long long>();
    if (marker < 0 || marker >= kMaxMarker) throw Error("marker " + o["marker"].dump() + " is not a marker id", "0 .. 999");
    const NamedObject made = c.name(static_cast<int>(marker), o["spoken"][0].get<std::string>());
    if (made.name != o["name"].get<std::string>())
      throw Error("the named object \"" + o["name"].get<std::string>() + "\" is not what \"" + made.spoken.front() + "\" names", made.name);
  }
  return c;
}

}  // namespace lfd
