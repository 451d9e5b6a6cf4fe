#include "lfd/server/views.hpp"

#include <cmath>

#include "lfd/learn.hpp"
#include "lfd/skill.hpp"

namespace lfd::server {

using nlohmann::json;

namespace {

// Trajectory views are for plots: 1e-5 (0.01 mm, 1e-5 rad) is far below what a plot shows.
double rounded(double v) { return std::round(v * 1e5) / 1e5; }

json rows_json(const Eigen::MatrixXd& m, const std::vector<Eigen::Index>& rows, int col0, int dim) {
  json out = json::array();
  for (Eigen::Index r : rows) {
    json row = json::array();
    for (int d = 0; d < dim; ++d) row.push_back(rounded(m(r, col0 + d)));
    out.push_back(std::move(row));
  }
  return out;
}

// `points` rows spread evenly over n (all of them when points <= 0 or >= n).
std::vector<Eigen::Index> spread(Eigen::Index n, int points) {
  std::vector<Eigen::Index> rows;
  if (points <= 0 || points >= n) {
    for (Eigen::Index i = 0; i < n; ++i) rows.push_back(i);
  } else {
    for (int k = 0; k < points; ++k) rows.push_back(std::lround(static_cast<double>(k) * (n - 1) / (points - 1)));
  }
  return rows;
}

}  // namespace

json instruction_groups_view(const CommandGrammar& grammar, const TaskSpacePool& pool) {
  json out = json::array();
  for (const auto& g : grammar.instruction_groups(pool)) {
    json sentences = json::object();
    for (const auto& [imp, sentence] : g.sentences) sentences[importance_name(imp)] = sentence;
    out.push_back({{"subject", g.subject}, {"task_spaces", g.task_spaces}, {"sentences", sentences}});
  }
  return out;
}

json precision_view(const Skill& s, const json& instructions, const json& groups) {
  json spaces = json::object();
  if (s.learned())
    for (int i = 0; i < s.pool.size(); ++i) {
      const std::string& name = s.pool.spaces()[i].name;
      spaces[name] = {{"importance", importance_name(s.importance[i])},
                      {"kind", kind_name(s.pool.spaces()[i].kind)},
                      {"precision", to_json(Eigen::VectorXd(s.precision.col(i)))},
                      {"instructions", instructions.value(name, json::object())}};
    }
  return {{"learned", s.learned()}, {"times", s.learned() ? to_json(s.times()) : json::array()}, {"task_spaces", spaces},
          {"instruction_groups", groups}};
}

json calibration_view(const TeachingSession& session, const PrecisionConfig& configured) {
  json sm = json::object(), conf = json::object();
  for (int k = 0; k < kNumTaskKinds; ++k) {
    sm[kind_name(static_cast<TaskKind>(k))] = session.precision_config().kinds[k].sigma_max;
    conf[kind_name(static_cast<TaskKind>(k))] = configured.kinds[k].sigma_max;
  }
  return {{"motions", session.calibration_motions().size()}, {"calibrated", session.calibrated()},
          {"recording", session.mode() == Mode::recording && session.calibrating()},
          {"sigma_max", sm}, {"configured", conf}, {"divisor", session.options().calibration_divisor}};
}

json trajectories_view(const Skill& s, const std::vector<Eigen::MatrixXd>& aligned, const Recorded& reproduction,
                       const std::vector<std::string>& names, int points) {
  json out = json::object();
  if (!s.learned()) return out;
  for (const auto& name : names) {
    const int i = s.pool.index(name);
    if (i < 0) continue;
    const TaskSpace& ts = s.pool.spaces()[i];
    const TrajectoryBand b = trajectory_band(s, i);
    const auto rows = spread(b.times.size(), points);
    json times = json::array();
    for (auto r : rows) times.push_back(rounded(b.times[r]));
    json demos = json::array();
    for (const auto& a : aligned) {
      if (a.cols() != s.pool.total_dim()) continue;
      demos.push_back(rows_json(a, spread(a.rows(), points > 0 ? std::min<int>(points, a.rows()) : a.rows()), ts.offset, ts.dim));
    }
    json rep = nullptr;
    if (!reproduction.times.empty()) {
      const Eigen::Index n = static_cast<Eigen::Index>(reproduction.times.size());
      json rt = json::array(), rv = json::array();
      for (auto r : spread(n, points)) {
        rt.push_back(rounded(reproduction.times[r]));
        json row = json::array();
        for (int d = 0; d < ts.dim; ++d) row.push_back(rounded(reproduction.values[r][ts.offset + d]));
        rv.push_back(std::move(row));
      }
      rep = {{"times", rt}, {"values", rv}};
    }
    out[name] = {{"kind", kind_name(ts.kind)}, {"dim", ts.dim}, {"importance", importance_name(s.importance[i])},
                 {"times", times}, {"mean", rows_json(b.mean, rows, 0, ts.dim)}, {"std", rows_json(b.std, rows, 0, ts.dim)},
                 {"demonstrations", demos}, {"reproduction", rep}};
  }
  return out;
}

json drawing_change(const std::vector<sim::Stroke>& strokes, long epoch, DrawingCursor& cursor) {
  const bool reset = cursor.epoch != epoch || strokes.size() < cursor.strokes ||
                     (cursor.strokes > 0 && strokes[cursor.strokes - 1].points.size() < cursor.points);
  const size_t first = reset ? 0 : (cursor.strokes > 0 ? cursor.strokes - 1 : 0);
  json changed = json::array();
  for (size_t i = first; i < strokes.size(); ++i) {
    const size_t from = !reset && i + 1 == cursor.strokes ? cursor.points : 0;
    if (from >= strokes[i].points.size()) continue;
    json pts = json::array();
    for (size_t k = from; k < strokes[i].points.size(); ++k)
      pts.push_back({rounded(100 * strokes[i].points[k].x()), rounded(100 * strokes[i].points[k].y())});
    changed.push_back({{"index", i}, {"points", pts}});
  }
  cursor = {epoch, strokes.size(), strokes.empty() ? 0 : strokes.back().points.size()};
  if (!reset && changed.empty()) return nullptr;
  return {{"type", "drawing"}, {"reset", reset}, {"strokes", changed}};
}

json plan_view(const std::array<PlannedPath, 2>& paths, int points, bool running) {
  json out = {{"running", running}};
  for (int h = 0; h < 2; ++h) {
    const PlannedPath& p = paths[h];
    json times = json::array(), pts = json::array();
    for (const auto r : spread(static_cast<Eigen::Index>(p.points.size()), points)) {
      times.push_back(rounded(p.times[r]));
      pts.push_back({rounded(p.points[r].x()), rounded(p.points[r].y()), rounded(p.points[r].z())});
    }
    out[h == 0 ? "right_hand" : "left_hand"] = {{"times", times}, {"points", pts}};
  }
  return out;
}

json reproduction_result(const json& scene, const std::vector<sim::Stroke>& strokes, double time) {
  json poly = json::array();
  for (const auto& s : strokes) {
    json stroke = json::array();
    for (const auto& p : s.points) stroke.push_back({100 * p.x(), 100 * p.y()});
    poly.push_back(stroke);
  }
  json r = {{"strokes_cm", poly}, {"time", time}};
  if (scene["cells"].contains("blue_block")) r["blue_block"] = scene["cells"]["blue_block"];
  if (scene.contains("target_cm")) {
    const Eigen::Vector2d target(scene["target_cm"][0].get<double>() / 100, scene["target_cm"][1].get<double>() / 100);
    const sim::DrawingMetrics m = sim::drawing_metrics(strokes, target);
    r["target_cm"] = scene["target_cm"];
    r["drawn"] = m.drawn;
    if (m.drawn) {
      r["d_min_cm"] = 100 * m.d_min;
      r["d_max_cm"] = 100 * m.d_max;
      r["length_cm"] = 100 * m.length;
    }
  }
  return r;
}

}  // namespace lfd::server
