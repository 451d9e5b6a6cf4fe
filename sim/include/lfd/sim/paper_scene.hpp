#pragma once
// The paper's scene as JSON, as the operator server shows it and lfd-sim-ros reports it (one place for
// both): {"cells": {block: [column, row]}, "pencil_cm": [x, y] (the pencil tip on the paper),
// "target_cm": [x, y] (the centre of target_cell(), the cell below the target block, the blue one unless
// set otherwise; absent when that block is on the last row), "target_of": the target block, "geometry": {"paper": [x, y, z, qw, qx, qy, qz] (its frame in the base
// frame: origin at the far-left corner, x down the rows, y along the columns), "cols", "rows", "cell_m",
// "table": {"center_paper": [x, y, z], "size_m": [x, y, z]}, "block_m"} (what the 3D view draws), "true_objects":
// {block: pose} (where the simulator really has them, beside what the camera perceives)}.
#include <nlohmann/json.hpp>

#include "lfd/demonstration.hpp"
#include "lfd/sim/world.hpp"

namespace lfd::sim {

[[nodiscard]] inline nlohmann::json paper_scene(const World& w) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& b : w.blocks()) j["cells"][b] = w.block_cell(b);
  j["target_of"] = w.target_block();
  if (const auto target = w.target_cell()) {
    const Eigen::Vector2d t = w.paper().cell_center_paper((*target)[0], (*target)[1]);
    j["target_cm"] = {100 * t.x(), 100 * t.y()};
  }
  const Eigen::Vector2d p = w.paper().to_paper(w.pencil_tip());
  j["pencil_cm"] = {100 * p.x(), 100 * p.y()};
  const Paper& paper = w.paper();
  const Eigen::Vector3d tc = TableBox::center_paper();
  j["geometry"] = {{"paper", pose_to_json(paper.pose)}, {"cols", paper.cols}, {"rows", paper.rows}, {"cell_m", paper.cell},
                   {"table", {{"center_paper", {tc.x(), tc.y(), tc.z()}}, {"size_m", {TableBox::kSize[0], TableBox::kSize[1], TableBox::kSize[2]}}}},
                   {"block_m", w.options().block_size}};
  for (const auto& b : w.blocks()) j["true_objects"][b] = pose_to_json(w.block_pose(b));
  return j;
}

}  // namespace lfd::sim
