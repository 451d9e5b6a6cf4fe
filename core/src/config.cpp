#include "lfd/config.hpp"

#include <filesystem>
#include <fstream>

#include "lfd/error.hpp"
#include "lfd/json.hpp"

namespace lfd {

using nlohmann::json;

std::vector<std::string> Config::object_names() const {
  std::vector<std::string> v;
  for (const auto& [k, _] : objects) v.push_back(k);
  return v;
}

namespace {
double num(const json& j, const char* key, double def, const std::string& where) {
  if (!j.contains(key)) return def;
  if (!j[key].is_number()) throw Error("config: " + where + "." + key + " must be a number");
  return j[key].get<double>();
}
}  // namespace

Config config_from_json(const json& j) {
  if (!j.is_object()) throw Error("config: the document must be a JSON object");
  Config c;
  if (j.contains("objects")) {
    const json& o = j["objects"];
    if (!o.is_object()) throw Error("config: 'objects' must map internal names to lists of spoken names");
    for (auto it = o.begin(); it != o.end(); ++it) {
      if (!it.value().is_array()) throw Error("config: objects." + it.key() + " must be a list of spoken names");
      for (const auto& s : it.value()) {
        if (!s.is_string()) throw Error("config: objects." + it.key() + " must be a list of strings");
        c.objects[it.key()].push_back(s.get<std::string>());
      }
    }
  }
  c.n_points = static_cast<int>(num(j, "n_points", 1000, "config"));
  if (c.n_points < 2) throw Error("config: n_points must be >= 2");
  if (j.contains("basis")) {
    const json& b = j["basis"];
    c.learn.basis.num_basis = static_cast<int>(num(b, "num_basis", c.learn.basis.num_basis, "basis"));
    c.learn.basis.width = num(b, "width", c.learn.basis.width, "basis");
    c.learn.basis.ridge = num(b, "ridge", c.learn.basis.ridge, "basis");
    if (c.learn.basis.num_basis < 1) throw Error("config: basis.num_basis must be >= 1");
  }
  if (j.contains("dtw")) {
    c.learn.dtw.band = num(j["dtw"], "band", c.learn.dtw.band, "dtw");
    c.learn.dtw.max_points = static_cast<int>(num(j["dtw"], "max_points", c.learn.dtw.max_points, "dtw"));
    if (j["dtw"].contains("features")) {
      if (!j["dtw"]["features"].is_string()) throw Error("config: 'dtw.features' must be a string", "\"values\" or \"derivatives\"");
      c.learn.dtw.features = dtw_features_from_name(j["dtw"]["features"].get<std::string>());
    }
  }
  if (j.contains("timing")) {
    if (!j["timing"].is_string()) throw Error("config: 'timing' must be a string", "\"reference\" or \"phase\"");
    c.learn.timing = timing_from_name(j["timing"].get<std::string>());
  }
  if (j.contains("covariance")) {
    if (!j["covariance"].is_string()) throw Error("config: 'covariance' must be a string", "\"sample\" or \"shrinkage\"");
    c.learn.covariance = covariance_from_name(j["covariance"].get<std::string>());
  }
  if (!j.contains("precision")) throw Error("config: missing 'precision' (p_max, sigma_max per task-map kind)");
  c.learn.precision = precision_config_from_json(j["precision"]);
  if (j.contains("controller")) {
    const json& k = j["controller"];
    auto& cc = c.controller;
    cc.kp = num(k, "kp", cc.kp, "controller");
    cc.kd = num(k, "kd", cc.kd, "controller");
    cc.regulariser = num(k, "regulariser", cc.regulariser, "controller");
    cc.joint_damping = num(k, "joint_damping", cc.joint_damping, "controller");
    cc.dt = num(k, "dt", cc.dt, "controller");
    cc.limit_margin = num(k, "limit_margin", cc.limit_margin, "controller");
    cc.brake_accel = num(k, "brake_accel", cc.brake_accel, "controller");
    if (!(cc.dt > 0) || !(cc.regulariser > 0)) throw Error("config: controller.dt and controller.regulariser must be positive");
  }
  return c;
}

namespace {
json read_config_document(const std::filesystem::path& path, int depth) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read config file '" + path.string() + "'");
  json j;
  try {
    j = parse_json(in);
  } catch (const json::parse_error& e) {
    throw Error("config '" + path.string() + "': malformed JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("extends")) return j;
  if (!j["extends"].is_string())
    throw Error("config '" + path.string() + "': 'extends' must be a file name", "a config file, relative to this one's folder (e.g. \"lfd.json\")");
  if (depth >= 8) throw Error("config '" + path.string() + "': more than 8 files extend one another (a cycle?)");
  const std::filesystem::path base = path.parent_path() / j["extends"].get<std::string>();
  j.erase("extends");
  json doc = read_config_document(base, depth + 1);
  doc.merge_patch(j);
  return doc;
}
}  // namespace

json read_config_json(const std::string& path) { return read_config_document(path, 0); }

Config load_config(const std::string& path) { return config_from_json(read_config_json(path)); }

}  // namespace lfd
