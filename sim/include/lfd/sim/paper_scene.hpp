#pragma once
// The paper's scene as JSON, as the operator server shows it and lfd-sim-ros reports it (one place for
// both): {"cells": {block: [column, row]}, "pencil_cm": [x, y] (the pencil tip on the paper),
// "target_cm": [x, y] (the centre of target_cell(), the cell below the blue block; absent when the
// blue block is on the last row)}.
#include <nlohmann/json.hpp>

#include "lfd/sim/world.hpp"

namespace lfd::sim {

[[nodiscard]] inline nlohmann::json paper_scene(const World& w) {
  nlohmann::json j = nlohmann::json::object();
  for (const char* b : {"blue_block", "green_block"}) j["cells"][b] = w.block_cell(b);
  if (const auto target = w.target_cell()) {
    const Eigen::Vector2d t = w.paper().cell_center_paper((*target)[0], (*target)[1]);
    j["target_cm"] = {100 * t.x(), 100 * t.y()};
  }
  const Eigen::Vector2d p = w.paper().to_paper(w.pencil_tip());
  j["pencil_cm"] = {100 * p.x(), 100 * p.y()};
  return j;
}

}  // namespace lfd::sim
