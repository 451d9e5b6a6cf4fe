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
[[nodiscard]] Config load_config(const std::string& path = LFD_DEFAULT_CONFIG);

}  // namespace lfd
