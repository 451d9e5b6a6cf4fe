#pragma once
// Objects named at run time. The configuration names the objects the robot knows from the start
// (core/config/lfd.json: internal name -> spoken names, Table 5.2). A marker the camera sees that no
// configured object carries is in the scene as "marker_<id>" (marker_key); the teacher names it ("the
// new object is the red cup"), and from then on it is in the scene under its name ("red_cup"), in the
// command grammar ("the red cup", "the red cup's") and in the task-space pool of the next skill.
//
// The catalog is the one place of this rule: what is named, how a marker's key becomes the name
// (rename), and which markers in a scene are new (unnamed). It is a value: the owner keeps the
// current one, saves it (to_json) and replaces it.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/task_space.hpp"

namespace lfd {

/// The scene key of a marker no object carries ("marker_7").
[[nodiscard]] std::string marker_key(int id);
/// The marker id of such a key; nullopt for any other name.
[[nodiscard]] std::optional<int> marker_of_key(const std::string& key);

struct NamedObject {
  std::string name;                 // internal: "red_cup"
  std::vector<std::string> spoken;  // "the red cup", "the red cup's"
  int marker = -1;                  // the marker it carries
};

class ObjectCatalog {
 public:
  /// configured: Config::objects (never renamed, never removed).
  explicit ObjectCatalog(std::map<std::string, std::vector<std::string>> configured = {});

  /// Configured and named objects, internal name -> spoken names (what CommandGrammar takes).
  [[nodiscard]] std::map<std::string, std::vector<std::string>> objects() const;
  /// Their internal names, in name order (what TaskSpacePool::full takes).
  [[nodiscard]] std::vector<std::string> names() const;
  [[nodiscard]] const std::vector<NamedObject>& named() const { return named_; }
  /// The object a marker was named, if any.
  [[nodiscard]] const NamedObject* by_marker(int marker) const;

  /// The name a scene key stands for: "marker_3" -> "red_cup" once named; any other key unchanged.
  [[nodiscard]] std::string name_of(const std::string& key) const;
  /// The scene with every named marker under its name (other keys unchanged).
  [[nodiscard]] Scene rename(const Scene& scene) const;
  /// A name back to the key the camera (or the simulator) knows it by: "red_cup" -> "marker_3"; any
  /// other name unchanged.
  [[nodiscard]] std::string key_of(const std::string& name) const;
  /// The keys of a (renamed) scene that are markers nobody named yet, in marker order.
  [[nodiscard]] static std::vector<std::string> unnamed(const Scene& scene);

  /// Name a marker by the words after "the new object is": "the red cup" -> {"red_cup", ["the red
  /// cup", "the red cup's"], marker}. Throws lfd::Error for a marker named already, a name in use (by
  /// a configured or a named object), or words that make no name.
  NamedObject name(int marker, const std::string& words);

  /// {"objects": [{"name", "spoken", "marker"}, ...]}: the named objects only.
  [[nodiscard]] nlohmann::json to_json() const;
  /// The catalog with named objects read from to_json()'s form; throws lfd::Error naming what is wrong
  /// (the same checks as name()).
  [[nodiscard]] static ObjectCatalog from_json(std::map<std::string, std::vector<std::string>> configured, const nlohmann::json& j);

 private:
  std::map<std::string, std::vector<std::string>> configured_;
  std::vector<NamedObject> named_;
};

}  // namespace lfd
