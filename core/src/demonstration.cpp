#include "lfd/demonstration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lfd/error.hpp"

namespace lfd {

using nlohmann::json;

Demonstration make_demonstration(const std::string& id, const RobotModel& model, const TaskSpacePool& pool,
                                 std::vector<Sample> samples, int n_points) {
  if (samples.size() < 2) throw Error("demonstration '" + id + "' has fewer than two samples", "a recording of at least 20 ms");
  if (n_points < 2) throw Error("n_points must be at least 2", "n_points >= 2 (1000 by default)");
  for (size_t k = 0; k < samples.size(); ++k) {
    if (samples[k].q.size() != RobotModel::kNq)
      throw Error("demonstration '" + id + "': sample " + std::to_string(k) + " has " + std::to_string(samples[k].q.size()) +
                      " joint values", "16 values in RobotModel order");
    if (k > 0 && !(samples[k].t > samples[k - 1].t))
      throw Error("demonstration '" + id + "': sample times must increase (sample " + std::to_string(k) + ")");
  }
  // Fill objects missing from a sample with the nearest sighting in time.
  for (const auto& obj : pool.objects()) {
    std::vector<int> seen;
    for (size_t k = 0; k < samples.size(); ++k)
      if (samples[k].objects.count(obj)) seen.push_back(static_cast<int>(k));
    if (seen.empty())
      throw Error("object '" + obj + "' was never seen during demonstration '" + id + "'",
                  "a scene where every object of the task-space pool is visible");
    size_t s = 0;
    for (size_t k = 0; k < samples.size(); ++k) {
      while (s + 1 < seen.size() && std::abs(seen[s + 1] - static_cast<int>(k)) <= std::abs(seen[s] - static_cast<int>(k))) ++s;
      if (!samples[k].objects.count(obj)) samples[k].objects[obj] = samples[seen[s]].objects.at(obj);
    }
  }
  ModelData data(model);
  PoolValues pv;
  const int D = pool.total_dim();
  Eigen::MatrixXd raw(D, samples.size());
  Eigen::VectorXd times(samples.size());
  for (size_t k = 0; k < samples.size(); ++k) {
    data.set_torso(samples[k].torso);
    Eigen::VectorXd prev;
    if (k > 0) prev = raw.col(k - 1);
    evaluate(model, data, pool, samples[k].q, samples[k].objects, k > 0 ? &prev : nullptr, pv, false);
    raw.col(k) = pv.y;
    times[k] = samples[k].t;
  }
  Demonstration d;
  d.id = id;
  d.duration = times[times.size() - 1] - times[0];
  d.task_spaces = pool.names();
  // Resample in time (samples need not be exactly periodic).
  d.values.resize(n_points, D);
  size_t k = 0;
  for (int i = 0; i < n_points; ++i) {
    const double t = times[0] + d.duration * i / (n_points - 1);
    while (k + 2 < samples.size() && times[k + 1] < t) ++k;
    const double f = std::clamp((t - times[k]) / (times[k + 1] - times[k]), 0.0, 1.0);
    d.values.row(i) = ((1 - f) * raw.col(k) + f * raw.col(k + 1)).transpose();
  }
  d.samples = std::move(samples);
  return d;
}

json to_json(const Eigen::VectorXd& v) { return json(std::vector<double>(v.data(), v.data() + v.size())); }

json to_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(to_json(Eigen::VectorXd(m.row(r).transpose())));
  return rows;
}

json pose_to_json(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  const auto& p = T.translation();
  return json::array({p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()});
}

Eigen::VectorXd vector_from_json(const json& j, const std::string& what, long expected) {
  if (!j.is_array()) throw Error("'" + what + "' must be an array of numbers");
  if (expected >= 0 && static_cast<long>(j.size()) != expected)
    throw Error("'" + what + "' has " + std::to_string(j.size()) + " entries", std::to_string(expected) + " numbers");
  Eigen::VectorXd v(j.size());
  for (size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number()) throw Error("'" + what + "' entry " + std::to_string(i) + " is not a number");
    v[i] = j[i].get<double>();
    if (!std::isfinite(v[i])) throw Error("'" + what + "' entry " + std::to_string(i) + " is not finite");
  }
  return v;
}

Eigen::MatrixXd matrix_from_json(const json& j, const std::string& what, long rows, long cols) {
  if (!j.is_array()) throw Error("'" + what + "' must be an array of rows");
  if (rows >= 0 && static_cast<long>(j.size()) != rows)
    throw Error("'" + what + "' has " + std::to_string(j.size()) + " rows", std::to_string(rows) + " rows");
  Eigen::MatrixXd m;
  for (size_t r = 0; r < j.size(); ++r) {
    const Eigen::VectorXd row = vector_from_json(j[r], what + "[" + std::to_string(r) + "]", r == 0 ? cols : m.cols());
    if (r == 0) m.resize(j.size(), row.size());
    m.row(r) = row.transpose();
  }
  if (j.empty()) m.resize(0, std::max(0L, cols));
  return m;
}

Eigen::Isometry3d pose_from_json(const json& j, const std::string& what) {
  const Eigen::VectorXd v = vector_from_json(j, what, 7);
  Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
  if (q.norm() < 1e-9) throw Error("'" + what + "' has a zero quaternion", "[x, y, z, qw, qx, qy, qz] with a unit quaternion");
  q.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = v.head<3>();
  return T;
}

Demonstration without_samples(const Demonstration& d) { return {d.id, {}, d.duration, d.task_spaces, d.values, d.excluded}; }

std::vector<Demonstration> learned_from(const std::vector<Demonstration>& demos) {
  std::vector<Demonstration> out;
  out.reserve(demos.size());
  for (const Demonstration& d : demos)
    if (!d.excluded) out.push_back(without_samples(d));
  return out;
}

json to_json(const Demonstration& d) {
  json samples = json::array();
  for (const auto& s : d.samples) {
    json objs = json::object();
    for (const auto& [name, T] : s.objects) objs[name] = pose_to_json(T);
    json js = {{"t", s.t}, {"q", to_json(s.q)}, {"torso", s.torso}, {"objects", objs}};
    if (s.qd.size()) js["qd"] = to_json(s.qd);
    samples.push_back(std::move(js));
  }
  json j = {{"id", d.id}, {"duration", d.duration}, {"task_spaces", d.task_spaces}, {"values", to_json(d.values)},
            {"samples", samples}};
  if (d.excluded) j["excluded"] = true;  // absent: learned from (files written before exclusion existed)
  return j;
}

namespace {
const json& field(const json& j, const char* name, const std::string& where) {
  if (!j.is_object() || !j.contains(name)) throw Error(where + ": missing field '" + name + "'");
  return j.at(name);
}
}  // namespace

Demonstration demonstration_from_json(const json& j) {
  const std::string where = "demonstration";
  Demonstration d;
  const json& id = field(j, "id", where);
  if (!id.is_string()) throw Error(where + ": 'id' must be a string");
  d.id = id.get<std::string>();
  const json& dur = field(j, "duration", where);
  if (!dur.is_number() || dur.get<double>() < 0) throw Error(where + " '" + d.id + "': 'duration' must be a number >= 0");
  d.duration = dur.get<double>();
  if (j.contains("excluded")) {
    if (!j["excluded"].is_boolean()) throw Error(where + " '" + d.id + "': 'excluded' must be true or false");
    d.excluded = j["excluded"].get<bool>();
  }
  const json& ts = field(j, "task_spaces", where);
  if (!ts.is_array()) throw Error(where + " '" + d.id + "': 'task_spaces' must be an array of names");
  for (const auto& n : ts) {
    if (!n.is_string()) throw Error(where + " '" + d.id + "': 'task_spaces' must be an array of names");
    d.task_spaces.push_back(n.get<std::string>());
  }
  const TaskSpacePool pool = TaskSpacePool::from_names(d.task_spaces);
  d.values = matrix_from_json(field(j, "values", where), "values", -1, pool.total_dim());
  const json& samples = field(j, "samples", where);
  if (!samples.is_array()) throw Error(where + " '" + d.id + "': 'samples' must be an array");
  for (size_t k = 0; k < samples.size(); ++k) {
    const std::string sw = "samples[" + std::to_string(k) + "]";
    Sample s;
    const json& t = field(samples[k], "t", sw);
    if (!t.is_number()) throw Error(sw + ": 't' must be a number");
    s.t = t.get<double>();
    s.q = vector_from_json(field(samples[k], "q", sw), sw + ".q", RobotModel::kNq);
    if (samples[k].contains("qd")) s.qd = vector_from_json(samples[k]["qd"], sw + ".qd", RobotModel::kNq);
    if (samples[k].contains("torso") && samples[k]["torso"].is_number()) s.torso = samples[k]["torso"].get<double>();
    if (samples[k].contains("objects")) {
      const json& o = samples[k]["objects"];
      if (!o.is_object()) throw Error(sw + ": 'objects' must map names to poses");
      for (auto it = o.begin(); it != o.end(); ++it) s.objects[it.key()] = pose_from_json(it.value(), sw + ".objects." + it.key());
    }
    d.samples.push_back(std::move(s));
  }
  return d;
}

}  // namespace lfd
