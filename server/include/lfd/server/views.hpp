#pragma once
// Views of the session for the dashboard and the REST API: pure functions from what the session holds
// to the JSON the routes and the stream send (no locks, no threads; the App copies what they read on
// the control loop's thread and calls them anywhere).
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "lfd/session.hpp"
#include "lfd/sim/world.hpp"

namespace lfd::server {

/// A recorded trajectory of the pool's values (a reproduction, 100 Hz).
struct Recorded {
  std::vector<double> times;
  std::vector<Eigen::VectorXd> values;
};

/// GET /skill/precision: per task space its importance, kind, precision over the skill's times and
/// the sentences that set its importance (instructions: task space -> level -> {"sentence", ...}).
/// groups: instruction_groups_view (every selection the grammar can say, with its task spaces).
nlohmann::json precision_view(const Skill& s, const nlohmann::json& instructions, const nlohmann::json& groups);
/// [{"subject", "task_spaces", "sentences": {level: sentence}}] of CommandGrammar::instruction_groups.
nlohmann::json instruction_groups_view(const CommandGrammar& grammar, const TaskSpacePool& pool);

/// GET /calibration: the motions recorded, sigma_max per kind (calibrated and configured), the divisor.
nlohmann::json calibration_view(const TeachingSession& session, const PrecisionConfig& configured);

/// GET /skill/trajectories for each of `names` (unknown ones left out): the skill's mean and sigma,
/// the demonstrations as aligned for it, the last reproduction; `points` rows spread evenly over each
/// (all when points <= 0). Values rounded to 1e-5 (far below what a plot shows). {} before a skill.
nlohmann::json trajectories_view(const Skill& s, const std::vector<Eigen::MatrixXd>& aligned, const Recorded& reproduction,
                                 const std::vector<std::string>& names, int points);

/// What the stream has sent of the drawing: the paper's clearing count and the strokes and points of
/// the last stroke seen.
struct DrawingCursor {
  long epoch = -1;
  size_t strokes = 0, points = 0;
};
/// The drawing's change since `cursor` as a stream message ({"type": "drawing", "reset", "strokes":
/// [{"index", "points": [[x_cm, y_cm], ...]}]}, with reset when the paper was cleared or what was
/// seen is gone), or null when nothing changed; `cursor` moves to what the message brings.
/// The planned hand paths (planned_hand_paths) at most `points` points each (evenly spread, the last kept):
/// {"right_hand": {"times": [...], "points": [[x, y, z], ...]}, "left_hand": ..., "running": bool}.
nlohmann::json plan_view(const std::array<PlannedPath, 2>& paths, int points, bool running);

nlohmann::json drawing_change(const std::vector<sim::Stroke>& strokes, long epoch, DrawingCursor& cursor);

/// A finished reproduction: its strokes (cm), the time, the blue block's cell and, when the scene has
/// a target, whether it was drawn and d_min, d_max, length (cm; sim::drawing_metrics).
nlohmann::json reproduction_result(const nlohmann::json& scene, const std::vector<sim::Stroke>& strokes, double time);

}  // namespace lfd::server
