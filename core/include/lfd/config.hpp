#pragma once
// The core's configuration file (core/config/lfd.json): objects and their spoken names (Table 5.2),
// basis, DTW, precision parameters per task-map kind, controller gains.
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/controller.hpp"
#include "lfd/learn.hpp"

namespace lfd {

struct Config {
  std::map<std::string, std::vector<std::string>> objects;  // internal name -> spoken names
  int n_points = 1000;
  LearnOptions learn;
  ControllerConfig controller;
  [[nodiscard]] std::vector<std::string> object_names() const;
};

/// Throws lfd::Error naming the bad field. Missing sections keep their defaults, except "precision".
[[nodiscard]] Config config_from_json(const nlohmann::json& j);
/// The config document at `path` with its "extends" resolved: a file may name another ("extends":
/// "lfd.json", relative to its own folder) and give only what differs; its keys are merged onto that
/// one's (RFC 7386 merge patch: objects key by key, any other value replaces, null removes). Throws
/// lfd::Error for an unreadable or malformed file, a non-string "extends" and a chain of more than 8.
[[nodiscard]] nlohmann::json read_config_json(const std::string& path);
/// config_from_json(read_config_json(path)).
[[nodiscard]] Config load_config(const std::string& path = LFD_DEFAULT_CONFIG);

}  // namespace lfd
