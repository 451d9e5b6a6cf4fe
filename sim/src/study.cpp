#include "lfd/sim/study.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "lfd/config.hpp"
#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/skill.hpp"
#include "lfd/sim/experiment_cli.hpp"
#include "lfd/sim/plots.hpp"

namespace lfd::sim {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Options of lfd-experiment that are not a study's: where its output goes and how many threads run it.
const std::set<std::string> kNotStudyOptions = {"--json", "--plots", "--threads", "--help"};
const std::set<std::string> kMetrics = {"d_min", "d_max", "l", "peak_speed"};

json read_json(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read " + what + " '" + path + "'");
  try {
    return parse_json(in);
  } catch (const json::exception& e) {
    throw Error(what + " '" + path + "' is not JSON: " + e.what());
  }
}

// The leaves of the default config as dotted paths ("precision.kinds.position.sigma_max"), but the
// objects (a study does not rename the scene), and the optional keys the file does not spell out.
void leaves(const json& j, const std::string& prefix, std::map<std::string, json>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (key == "objects") continue;
    if (it.value().is_object()) leaves(it.value(), key, out);
    else out[key] = it.value();
  }
}
const std::map<std::string, json>& config_keys() {
  static const std::map<std::string, json> keys = [] {
    std::map<std::string, json> k;
    leaves(read_config_json(LFD_DEFAULT_CONFIG), "", k);
    k["timing"] = "reference";
    k["covariance"] = "sample";
    k["dtw.features"] = "values";
    return k;
  }();
  return keys;
}

// lfd-experiment's options a study may set (without their dashes), each with whether it takes a value.
const std::map<std::string, bool>& experiment_keys() {
  static const std::map<std::string, bool> keys = [] {
    std::map<std::string, bool> k;
    ExperimentCli c;
    const Options cli = experiment_options(c);
    std::stringstream names(cli.names());
    for (std::string n; std::getline(names, n, ',');) {
      n.erase(0, n.find_first_not_of(' '));
      if (n.rfind("--", 0) == 0 && !kNotStudyOptions.count(n)) k[n.substr(2)] = *cli.takes_value(n);
    }
    return k;
  }();
  return keys;
}
bool is_experiment_key(const std::string& key) { return experiment_keys().count(key) > 0; }

// What a run's file and the merged result keep of an experiment's JSON (experiment_json): its summary,
// sigma_max and calibration.
json kept_of(const StudyRun& run, const json& experiment) {
  return {{"id", run.id}, {"options", run.options}, {"summary", experiment.at("summary")}, {"sigma_max", experiment.at("sigma_max")},
          {"calibrated", experiment.at("calibrated")}};
}

// A scalar as lfd-experiment's command line spells it: 2 (not 2.0), 0.5, a string as it is.
std::string as_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 1e15) return std::to_string(static_cast<long long>(d));
    return v.dump();
  }
  return v.dump();
}

std::string file_safe(const std::string& s) {
  std::string o;
  for (char ch : s) o += (std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '-') ? ch : '-';
  return o;
}

// The run's experiment options: its experiment keys as argv, parsed by lfd-experiment's own options.
ExperimentCli experiment_of(const json& options) {
  ExperimentCli c;
  const Options cli = experiment_options(c);
  std::vector<std::string> args{"lfd-experiment"};
  for (auto it = options.begin(); it != options.end(); ++it) {
    if (!is_experiment_key(it.key())) continue;
    const std::string name = "--" + it.key();
    if (!experiment_keys().at(it.key())) {
      if (!it.value().is_boolean()) throw Error("study: '" + it.key() + "' is a switch", "true or false");
      if (it.value().get<bool>()) args.push_back(name);
      continue;
    }
    if (!it.value().is_primitive() || it.value().is_null() || it.value().is_boolean())
      throw Error("study: '" + it.key() + "' takes a number or a string, not " + it.value().dump());
    args.push_back(name);
    args.push_back(as_text(it.value()));
  }
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  try {
    cli.parse(static_cast<int>(argv.size()), argv.data());
    check_experiment_options(c);
  } catch (const Error& e) {
    throw Error(std::string("study: ") + e.what(), e.accepted());
  }
  return c;
}

// The run's config document: the base config (its "config" key, else the project's) with the run's
// config keys set; validated by the config's own reader.
std::optional<json> config_of(const json& options, const std::string& base) {
  json doc;
  bool changed = false;
  for (auto it = options.begin(); it != options.end(); ++it) {
    const auto known = config_keys().find(it.key());
    if (known == config_keys().end()) continue;
    if (!changed) doc = read_config_json(base);  // "extends" resolved: the run's file stands alone
    changed = true;
    const json& v = it.value();
    const bool same = (known->second.is_number() && v.is_number()) || (known->second.is_string() && v.is_string());
    if (!same) throw Error("study: config key '" + it.key() + "' takes a " + (known->second.is_number() ? "number" : "string") + ", not " + v.dump());
    json* at = &doc;
    std::stringstream path(it.key());
    for (std::string part; std::getline(path, part, '.');) at = &(*at)[part];
    *at = v;
  }
  if (!changed) return std::nullopt;
  try {
    (void)config_from_json(doc);
  } catch (const Error& e) {
    throw Error(std::string("study: ") + e.what(), e.accepted());
  }
  return doc;
}

void check_key(const std::string& key) {
  if (is_experiment_key(key) || config_keys().count(key)) return;
  std::string known;
  for (const auto& k : study_keys()) known += (known.empty() ? "" : ", ") + k.substr(0, k.find(':'));
  throw Error("study: unknown key '" + key + "'", known);
}

}  // namespace

std::vector<std::string> study_keys() {
  std::vector<std::string> keys;
  for (const auto& [k, _] : experiment_keys()) keys.push_back(k + ": as lfd-experiment --" + k);
  for (const auto& [k, v] : config_keys()) keys.push_back(k + ": config, a " + (v.is_number() ? "number" : "string"));
  return keys;
}

Study parse_study(const json& document) {
  if (!document.is_object()) throw Error("study: the document must be a JSON object", "{\"axes\": {...}, \"fixed\": {...}}");
  for (auto it = document.begin(); it != document.end(); ++it)
    if (!std::set<std::string>{"axes", "fixed", "metric", "replicate", "x"}.count(it.key()))
      throw Error("study: unknown field '" + it.key() + "'", "axes, fixed, metric, replicate, x");
  Study s;
  s.document = document;
  const json axes = document.value("axes", json::object()), fixed = document.value("fixed", json::object());
  if (!axes.is_object() || !fixed.is_object()) throw Error("study: 'axes' and 'fixed' must be objects", "{\"seed\": [1, 2]}, {\"demos\": 2}");
  for (auto it = axes.begin(); it != axes.end(); ++it) {
    check_key(it.key());
    if (!it.value().is_array() || it.value().empty())
      throw Error("study: axis '" + it.key() + "' must be a non-empty list of values", "\"" + it.key() + "\": [1, 2]");
    if (fixed.contains(it.key())) throw Error("study: '" + it.key() + "' is both an axis and fixed");
    std::set<std::string> seen;
    for (const auto& v : it.value())
      if (!seen.insert(v.dump()).second) throw Error("study: axis '" + it.key() + "' has " + v.dump() + " twice");
    s.axes.push_back(it.key());
  }
  for (auto it = fixed.begin(); it != fixed.end(); ++it) check_key(it.key());
  if (!fixed.contains("condition") && !axes.contains("condition"))
    throw Error("study: no 'condition'", "\"fixed\": {\"condition\": \"spoken\"} or an axis of conditions");
  s.metric = document.value("metric", "d_min");
  if (!kMetrics.count(s.metric)) throw Error("study: unknown metric '" + s.metric + "'", "d_min, d_max, l, peak_speed");
  s.replicate = document.value("replicate", axes.contains("seed") ? "seed" : "");
  if (!s.replicate.empty() && !axes.contains(s.replicate)) throw Error("study: the replicate '" + s.replicate + "' is not an axis");
  if (document.contains("x")) {
    s.x = document["x"].get<std::string>();
    if (!axes.contains(s.x) || s.x == s.replicate) throw Error("study: the plot's x '" + s.x + "' must be an axis other than the replicate");
  } else {
    for (const auto& a : s.axes)
      if (a != s.replicate && a != "condition" && std::all_of(axes[a].begin(), axes[a].end(), [](const json& v) { return v.is_number(); })) {
        s.x = a;
        break;
      }
  }
  // The cartesian product, the last axis fastest.
  std::vector<size_t> at(s.axes.size(), 0);
  std::set<std::string> ids;
  for (bool more = true; more;) {
    StudyRun r;
    r.options = fixed;
    for (size_t k = 0; k < s.axes.size(); ++k) {
      const json& v = axes[s.axes[k]][at[k]];
      r.options[s.axes[k]] = v;
      r.id += (r.id.empty() ? "" : "_") + file_safe(s.axes[k]) + "-" + file_safe(as_text(v));
    }
    if (r.id.empty()) r.id = "run";
    if (!ids.insert(r.id).second) throw Error("study: two runs would have the id '" + r.id + "'", "axis values that differ in letters or digits");
    (void)experiment_of(r.options);  // what lfd-experiment would refuse is refused before anything runs
    (void)config_of(r.options, r.options.value("config", std::string(LFD_DEFAULT_CONFIG)));
    s.runs.push_back(std::move(r));
    more = false;
    for (size_t k = s.axes.size(); k-- > 0;) {
      if (++at[k] < axes[s.axes[k]].size()) {
        more = true;
        break;
      }
      at[k] = 0;
    }
  }
  return s;
}

Study load_study(const std::string& path) { return parse_study(read_json(path, "the study")); }

json run_study_run(const std::string& dir, const StudyRun& run, int threads, const std::function<bool()>& cancelled) {
  ExperimentCli c = experiment_of(run.options);
  if (const auto config = config_of(run.options, c.opt.config_path)) {
    fs::create_directories(fs::path(dir) / "runs");
    c.opt.config_path = (fs::path(dir) / "runs" / (run.id + ".config.json")).string();
    write_file_atomic(c.opt.config_path, config->dump(2) + "\n");
  }
  c.opt.threads = threads;
  c.opt.cancelled = cancelled;
  const RobotModel model = RobotModel::from_urdf_file(c.urdf);
  const ExperimentResult r = run_experiment(model, c.opt);
  const json full = experiment_json(r, c.opt);
  json kept = kept_of(run, full);
  kept["timing"] = full["timing"];  // in the run's file only
  return kept;
}

std::string run_file(const std::string& dir, const StudyRun& run) { return (fs::path(dir) / "runs" / (run.id + ".json")).string(); }

std::optional<json> finished_run(const std::string& dir, const StudyRun& run) {
  std::ifstream in(run_file(dir, run));
  if (!in) return std::nullopt;
  const json j = parse_json_or_discarded(in);
  if (j.is_discarded() || !j.is_object() || j.value("options", json()) != run.options ||
      !(j.contains("summary") && j.contains("sigma_max") && j.contains("calibrated")))
    return std::nullopt;
  return j;
}

void store_run(const std::string& dir, const StudyRun& run, const json& result) {
  fs::create_directories(fs::path(dir) / "runs");
  write_file_atomic(run_file(dir, run), result.dump(2) + "\n");
}

void store_study(const std::string& dir, const Study& study) {
  fs::create_directories(dir);
  write_file_atomic((fs::path(dir) / "study.json").string(), study.document.dump(2) + "\n");
}

std::vector<const StudyRun*> shard(const Study& study, int k, int n) {
  if (n < 1 || k < 0 || k >= n) throw Error("shard " + std::to_string(k) + "/" + std::to_string(n) + " does not exist", "K/N with 0 <= K < N");
  std::vector<const StudyRun*> v;
  for (size_t i = static_cast<size_t>(k); i < study.runs.size(); i += static_cast<size_t>(n)) v.push_back(&study.runs[i]);
  return v;
}

namespace {

struct Group {
  std::vector<double> values;
  int not_drawn = 0;
  std::optional<double> thesis;
};

}  // namespace

json merge_study(const std::string& dir) {
  const Study study = load_study((fs::path(dir) / "study.json").string());
  json runs = json::array();
  std::vector<std::string> missing;
  for (const auto& r : study.runs) {
    const auto done = finished_run(dir, r);
    if (!done) {
      missing.push_back(r.id);
      continue;
    }
    runs.push_back(kept_of(r, *done));
  }
  if (!missing.empty()) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 10; ++i) list += (i ? ", " : "") + missing[i];
    throw Error(std::to_string(missing.size()) + " of " + std::to_string(study.runs.size()) + " runs in '" + dir + "' are not finished (" + list +
                (missing.size() > 10 ? ", ..." : "") + ")", "run the study again to finish them: lfd-study " + dir + "/study.json --out " + dir);
  }
  std::sort(runs.begin(), runs.end(), [](const json& a, const json& b) { return a["id"] < b["id"]; });
  // Tables: the metric of each run (its mean over cells) for each condition, N and corrections, grouped
  // by the axes but the replicate; mean and sample standard deviation over the replicates.
  const std::string unit = study.metric == "peak_speed" ? "_pct" : "_cm";
  std::map<std::string, std::pair<json, Group>> groups;  // key: condition, n, corrections, the other axes
  for (const auto& r : runs) {
    json others = json::object();
    for (const auto& a : study.axes)
      if (a != study.replicate && a != "condition") others[a] = r["options"][a];
    for (auto c = r["summary"].begin(); c != r["summary"].end(); ++c)
      for (const auto& e : c.value()) {
        const json head = {{"condition", c.key()}, {"n", e["n"]}, {"corrections", e["corrections"]}, {"axes", others}};
        auto& [h, g] = groups[json::array({c.key(), e["n"], e["corrections"], others}).dump()];  // by condition, N, ...
        h = head;
        const std::string mean = study.metric + "_mean" + unit;
        if (e.contains(mean)) g.values.push_back(e[mean].get<double>());
        else ++g.not_drawn;
        if (e.contains(study.metric + "_thesis_mean_cm")) g.thesis = e[study.metric + "_thesis_mean_cm"].get<double>();
      }
  }
  json tables = json::array();
  for (auto& [key, hg] : groups) {
    auto& [head, g] = hg;
    json row = head;
    row["runs"] = g.values.size();
    row["runs_not_drawn"] = g.not_drawn;
    if (!g.values.empty()) {
      double m = 0;
      for (double v : g.values) m += v;
      m /= static_cast<double>(g.values.size());
      double ss = 0;
      for (double v : g.values) ss += (v - m) * (v - m);
      row["mean" + unit] = m;
      row["sigma" + unit] = g.values.size() > 1 ? std::sqrt(ss / static_cast<double>(g.values.size() - 1)) : 0.0;
    }
    if (g.thesis) row["thesis_mean_cm"] = *g.thesis;
    tables.push_back(std::move(row));
  }
  json merged = {{"study", study.document}, {"metric", study.metric}, {"replicate", study.replicate}, {"x", study.x},
                 {"runs", runs}, {"tables", tables}};
  merged["plots"] = write_study_plot(merged, (fs::path(dir) / "plots").string());
  write_file_atomic((fs::path(dir) / "merged.json").string(), merged.dump(2) + "\n");
  return merged;
}

std::string format_study_tables(const json& merged) {
  std::ostringstream o;
  const std::string metric = merged["metric"], unit = metric == "peak_speed" ? "_pct" : "_cm";
  o << metric << (unit == "_cm" ? " [cm]" : " [%]") << ": mean +- sigma over " << (merged["replicate"].get<std::string>().empty() ? std::string("runs") : merged["replicate"].get<std::string>())
    << " (" << merged["runs"].size() << " runs)\n";
  char buf[160];
  for (const auto& row : merged["tables"]) {
    std::string axes;
    for (auto it = row["axes"].begin(); it != row["axes"].end(); ++it) axes += " " + it.key() + "=" + as_text(it.value());
    std::snprintf(buf, sizeof buf, "  %-12s N=%-2d corr=%d%-28s ", row["condition"].get<std::string>().c_str(), row["n"].get<int>(),
                  row["corrections"].get<int>(), axes.c_str());
    o << buf;
    if (row.contains("mean" + unit)) {
      std::snprintf(buf, sizeof buf, "%7.2f +- %5.2f (%d runs", row["mean" + unit].get<double>(), row["sigma" + unit].get<double>(), row["runs"].get<int>());
      o << buf;
      if (row["runs_not_drawn"].get<int>()) o << ", " << row["runs_not_drawn"].get<int>() << " not drawn";
      o << ")";
    } else {
      o << "   none drawn";
    }
    if (row.contains("thesis_mean_cm")) {
      std::snprintf(buf, sizeof buf, "   thesis %.2f", row["thesis_mean_cm"].get<double>());
      o << buf;
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace lfd::sim
