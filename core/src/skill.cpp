#include "lfd/skill.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "lfd/demonstration.hpp"
#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/names.hpp"

namespace lfd {

using nlohmann::json;

Eigen::VectorXd Skill::times() const { return Eigen::VectorXd::LinSpaced(n_points, 0.0, duration); }

const char* covariance_name(Covariance c) { return c == Covariance::shrinkage ? "shrinkage" : "sample"; }
Covariance covariance_from_name(const std::string& s) {
  return by_name(s, {Covariance::sample, Covariance::shrinkage}, covariance_name, "covariance", "sample or shrinkage");
}
const char* timing_name(Timing t) { return t == Timing::phase ? "phase" : "reference"; }
Timing timing_from_name(const std::string& s) { return by_name(s, {Timing::reference, Timing::phase}, timing_name, "timing", "reference or phase"); }

namespace {

const json& need(const json& j, const char* name, const std::string& where) {
  if (!j.is_object() || !j.contains(name)) throw Error("skill: " + where + " lacks the field '" + name + "'");
  return j.at(name);
}

double number(const json& j, const char* name, const std::string& where) {
  const json& v = need(j, name, where);
  if (!v.is_number()) throw Error("skill: " + where + "." + name + " must be a number");
  return v.get<double>();
}

std::string text(const json& j, const char* name, const std::string& where) {
  const json& v = need(j, name, where);
  if (!v.is_string()) throw Error("skill: " + where + "." + name + " must be a string");
  return v.get<std::string>();
}

json correction_to_json(const Correction& c) {
  json ex = json::array();
  for (const auto& e : c.examples) ex.push_back({{"positive", e.positive}, {"y", to_json(e.y)}});
  json verdict = json::array();
  for (auto v : c.verdict) verdict.push_back(violation_name(v));
  return {{"t", c.t},          {"hand", hand_name(c.hand)}, {"desired", to_json(c.desired)},
          {"stopped", to_json(c.stopped)}, {"examples", ex}, {"verdict", verdict}};
}

Correction correction_from_json(const json& j, int D, int n_spaces, const std::string& where) {
  Correction c;
  c.t = number(j, "t", where);
  const std::string hand = text(j, "hand", where);
  if (hand == "right_hand") c.hand = Hand::right;
  else if (hand == "left_hand") c.hand = Hand::left;
  else throw Error("skill: " + where + ".hand must be right_hand or left_hand, is '" + hand + "'");
  c.desired = vector_from_json(need(j, "desired", where), where + ".desired", D);
  c.stopped = vector_from_json(need(j, "stopped", where), where + ".stopped", D);
  const json& ex = need(j, "examples", where);
  if (!ex.is_array()) throw Error("skill: " + where + ".examples must be an array");
  for (size_t k = 0; k < ex.size(); ++k) {
    const std::string w = where + ".examples[" + std::to_string(k) + "]";
    const json& p = need(ex[k], "positive", w);
    if (!p.is_boolean()) throw Error("skill: " + w + ".positive must be true or false");
    c.examples.push_back({vector_from_json(need(ex[k], "y", w), w + ".y", D), p.get<bool>()});
  }
  const json& v = need(j, "verdict", where);
  if (!v.is_array() || static_cast<int>(v.size()) != n_spaces)
    throw Error("skill: " + where + ".verdict must have one entry per task space (" + std::to_string(n_spaces) + ")");
  for (const auto& e : v) {
    const auto got = e.is_string() ? find_by_name(e.get<std::string>(), {Violation::none, Violation::corrected, Violation::demonstration, Violation::both}, violation_name)
                                   : std::nullopt;
    if (!got) throw Error("skill: " + where + ".verdict entries must be none, corrected, demonstration or both");
    c.verdict.push_back(*got);
  }
  return c;
}

}  // namespace

json precision_config_to_json(const PrecisionConfig& c) {
  json kinds = json::object();
  for (int k = 0; k < kNumTaskKinds; ++k) {
    const KindParams& p = c.kinds[k];
    kinds[kind_name(static_cast<TaskKind>(k))] = {
        {"p_max", p.p_max}, {"sigma_max", p.sigma_max}, {"prior_std", p.prior_std}, {"violation", p.violation}};
  }
  return {{"kinds", kinds}, {"smoothing_sigma", c.smoothing_sigma}, {"selection", selection_name(c.selection)},
          {"correction_window", correction_window_name(c.correction_window)}};
}

PrecisionConfig precision_config_from_json(const json& j) {
  PrecisionConfig c;
  const json& kinds = need(j, "kinds", "precision");
  for (int k = 0; k < kNumTaskKinds; ++k) {
    const char* n = kind_name(static_cast<TaskKind>(k));
    const std::string w = std::string("precision.kinds.") + n;
    const json& kj = need(kinds, n, "precision.kinds");
    KindParams& p = c.kinds[k];
    p.p_max = number(kj, "p_max", w);
    p.sigma_max = number(kj, "sigma_max", w);
    p.prior_std = number(kj, "prior_std", w);
    p.violation = number(kj, "violation", w);
    if (!(p.p_max >= 0) || !(p.sigma_max > 0) || !(p.prior_std > 0) || !(p.violation > 0))
      throw Error("skill: " + w + " needs p_max >= 0 and positive sigma_max, prior_std, violation");
  }
  c.smoothing_sigma = number(j, "smoothing_sigma", "precision");
  if (!(c.smoothing_sigma > 0)) throw Error("skill: precision.smoothing_sigma must be positive");
  if (j.contains("selection")) {  // optional: skills stored before it was added use the thesis's rule
    if (!j["selection"].is_string()) throw Error("skill: precision.selection must be a string", "thesis, inverse_variance or leave_one_out");
    c.selection = selection_from_name(j["selection"].get<std::string>());
  }
  if (j.contains("correction_window")) {  // optional as "selection"
    if (!j["correction_window"].is_string()) throw Error("skill: precision.correction_window must be a string", "fixed or adaptive");
    c.correction_window = correction_window_from_name(j["correction_window"].get<std::string>());
  }
  return c;
}

json skill_to_json(const Skill& s) {
  json spaces = json::array();
  for (size_t i = 0; i < s.pool.spaces().size(); ++i) {
    const TaskSpace& ts = s.pool.spaces()[i];
    json js = {{"name", ts.name}, {"importance", importance_name(s.importance.at(i))}};
    if (s.learned()) {
      const ProMP& p = s.promps.at(i);
      js["mu_w"] = to_json(p.mu);
      js["sigma_w"] = to_json(p.sigma);
      if (p.shrinkage != 0) js["shrinkage"] = p.shrinkage;
      js["precision"] = to_json(Eigen::VectorXd(s.precision.col(i)));
      if (s.loo_error.size() > 0) js["loo_error"] = to_json(Eigen::VectorXd(s.loo_error.col(i)));
    }
    spaces.push_back(std::move(js));
  }
  json corr = json::array();
  for (const auto& c : s.corrections) corr.push_back(correction_to_json(c));
  return {{"format", "lfd-skill"},
          {"format_version", Skill::kFormatVersion},
          {"robot", s.robot},
          {"basis", {{"num_basis", s.basis.num_basis}, {"width", s.basis.width}, {"ridge", s.basis.ridge}}},
          {"precision_config", precision_config_to_json(s.precision_config)},
          {"n_points", s.n_points},
          {"duration", s.duration},
          {"timing", s.learned() ? json{{"rule", timing_name(s.timing)}, {"phase_rate", to_json(s.phase_rate)}}
                                 : json{{"rule", timing_name(s.timing)}}},
          {"task_spaces", spaces},
          {"corrections", corr},
          {"demonstrations", s.demonstrations}};
}

Skill skill_from_json(const json& j) {
  if (!j.is_object()) throw Error("skill: the document must be a JSON object", "an lfd-skill JSON object");
  if (!j.contains("format_version") || !j["format_version"].is_number_integer())
    throw Error("skill: missing integer 'format_version'", "format_version " + std::to_string(Skill::kFormatVersion));
  const int version = j["format_version"].get<int>();
  if (version != Skill::kFormatVersion)
    throw Error("skill: format_version " + std::to_string(version) + " is not supported",
                "format_version " + std::to_string(Skill::kFormatVersion));
  if (text(j, "format", "skill") != "lfd-skill") throw Error("skill: 'format' must be \"lfd-skill\"");
  Skill s;
  s.robot = text(j, "robot", "skill");
  const json& b = need(j, "basis", "skill");
  // Counts are range-checked as numbers before they become ints (a cast of 1e300 is undefined, and a
  // count of 2e9 would allocate without bound).
  auto count = [](double v, double lo, double hi, const char* what) {
    if (!(v >= lo && v <= hi) || v != std::floor(v))
      throw Error(std::string("skill: ") + what + " must be an integer " + std::to_string(static_cast<long>(lo)) + " .. " +
                  std::to_string(static_cast<long>(hi)));
    return static_cast<int>(v);
  };
  s.basis.num_basis = count(number(b, "num_basis", "basis"), 1, 1000, "basis.num_basis");
  s.basis.width = number(b, "width", "basis");
  s.basis.ridge = number(b, "ridge", "basis");
  s.precision_config = precision_config_from_json(need(j, "precision_config", "skill"));
  s.n_points = count(number(j, "n_points", "skill"), 2, Skill::kMaxPoints, "n_points");
  s.duration = number(j, "duration", "skill");
  if (!(s.duration >= 0 && std::isfinite(s.duration))) throw Error("skill: duration must be a finite number >= 0");
  const json& spaces = need(j, "task_spaces", "skill");
  if (!spaces.is_array() || spaces.empty()) throw Error("skill: 'task_spaces' must be a non-empty array");
  std::vector<std::string> names;
  for (size_t i = 0; i < spaces.size(); ++i) names.push_back(text(spaces[i], "name", "task_spaces[" + std::to_string(i) + "]"));
  s.pool = TaskSpacePool::from_names(names);
  const bool learned = spaces[0].contains("mu_w");
  if (learned) s.precision.resize(s.n_points, s.pool.size());
  const int K = s.basis.num_basis;
  for (size_t i = 0; i < spaces.size(); ++i) {
    const std::string w = "task_spaces[" + std::to_string(i) + "] (" + names[i] + ")";
    const std::string imp = text(spaces[i], "importance", w);
    auto im = importance_from_name(imp);
    if (!im) throw Error("skill: " + w + ".importance '" + imp + "' is unknown", "none, important, very_important, unimportant");
    s.importance.push_back(*im);
    if (learned != spaces[i].contains("mu_w")) throw Error("skill: " + w + " must have mu_w like the other task spaces");
    if (!learned) continue;
    const int dk = s.pool.spaces()[i].dim * K;
    ProMP p;
    p.dim = s.pool.spaces()[i].dim;
    p.num_basis = K;
    p.mu = vector_from_json(need(spaces[i], "mu_w", w), w + ".mu_w", dk);
    p.sigma = matrix_from_json(need(spaces[i], "sigma_w", w), w + ".sigma_w", dk, dk);
    // Optional (covariance shrinkage): absent is 0, the sample covariance.
    if (spaces[i].contains("shrinkage")) {
      p.shrinkage = number(spaces[i], "shrinkage", w);
      if (!(p.shrinkage >= 0 && p.shrinkage <= 1)) throw Error("skill: " + w + ".shrinkage must be a number in [0, 1]", "0 (the sample covariance) .. 1");
    }
    s.precision.col(i) = vector_from_json(need(spaces[i], "precision", w), w + ".precision", s.n_points);
    // Optional (selection leave_one_out): all task spaces have it or none.
    if (spaces[i].contains("loo_error") != spaces[0].contains("loo_error")) throw Error("skill: " + w + " must have loo_error like the other task spaces");
    if (spaces[i].contains("loo_error")) {
      if (s.loo_error.size() == 0) s.loo_error.resize(s.n_points, s.pool.size());
      s.loo_error.col(i) = vector_from_json(spaces[i]["loo_error"], w + ".loo_error", s.n_points);
    }
    s.promps.push_back(std::move(p));
  }
  // Optional (skills written before it: the reference timing with an even phase rate).
  if (j.contains("timing")) {
    const json& t = j["timing"];
    s.timing = timing_from_name(text(t, "rule", "timing"));
    if (t.contains("phase_rate")) {
      s.phase_rate = vector_from_json(t["phase_rate"], "timing.phase_rate", s.n_points);
      if ((s.phase_rate.array() <= 0).any()) throw Error("skill: timing.phase_rate must be positive", "seconds per unit phase > 0");
    }
  }
  if (learned && s.phase_rate.size() == 0) s.phase_rate = Eigen::VectorXd::Constant(s.n_points, std::max(s.duration, 1e-3));
  const json& corr = need(j, "corrections", "skill");
  if (!corr.is_array()) throw Error("skill: 'corrections' must be an array");
  for (size_t k = 0; k < corr.size(); ++k)
    s.corrections.push_back(correction_from_json(corr[k], s.pool.total_dim(), s.pool.size(), "corrections[" + std::to_string(k) + "]"));
  const json& demos = need(j, "demonstrations", "skill");
  if (!demos.is_array()) throw Error("skill: 'demonstrations' must be an array of ids");
  for (const auto& d : demos) {
    if (!d.is_string()) throw Error("skill: 'demonstrations' must be an array of ids");
    s.demonstrations.push_back(d.get<std::string>());
  }
  return s;
}

Skill skill_from_text(const std::string& t) {
  json j;
  try {
    j = parse_json(t);
  } catch (const json::exception& e) {  // parse errors and numbers out of range (1e400)
    throw Error(std::string("skill: malformed JSON: ") + e.what(), "an lfd-skill JSON document");
  }
  try {
    return skill_from_json(j);
  } catch (const json::exception& e) {  // a value of a type or range the checks did not expect
    throw Error(std::string("skill: bad value: ") + e.what(), "an lfd-skill JSON document");
  }
}

Skill load_skill_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read skill file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return skill_from_text(ss.str());
}

void write_file_atomic(const std::string& path, const std::string& content) {
  // Created 0600 (never readable by others, not even for a moment), written whole, fsync'd, renamed
  // over the old file, and the directory fsync'd: the new content survives a power cut, and a crash at
  // any point leaves the old file or the new one, never a mix.
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) throw Error("cannot write '" + tmp + "': " + std::strerror(errno));
  (void)::fchmod(fd, 0600);  // a stale temporary file of another mode
  size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(n < 0 ? errno : EIO);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Error("writing '" + tmp + "' failed: " + why);
    }
    done += static_cast<size_t>(n);
  }
  const int synced = ::fsync(fd) == 0 ? 0 : errno;
  const int closed = ::close(fd) == 0 ? 0 : errno;  // closed whatever fsync said: no descriptor is leaked
  if (synced != 0 || closed != 0) {
    ::unlink(tmp.c_str());
    throw Error("writing '" + tmp + "' failed: " + std::strerror(synced != 0 ? synced : closed));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error("cannot rename '" + tmp + "' to '" + path + "': " + why);
  }
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

void save_skill_file(const Skill& s, const std::string& path) { write_file_atomic(path, skill_to_json(s).dump()); }

}  // namespace lfd
