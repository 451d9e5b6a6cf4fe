#pragma once
// A study: the drawing experiment over a grid of options (DESIGN §8, `lfd-study`). The study file names
// the axes and the fixed options; each key is an lfd-experiment option without its dashes ("seed",
// "teacher-variability", "condition", ...) or a key of the config file as a dotted path ("timing",
// "precision.smoothing_sigma", "controller.kp", ...):
//
//   {"axes": {"seed": [1, 2, 3], "teacher-variability": [0.5, 1, 2]},
//    "fixed": {"condition": "spoken", "demos": 2, "test-cells": "2,3;3,3", "trials": 1},
//    "metric": "d_min", "replicate": "seed", "x": "teacher-variability"}
//
// It expands to runs (the cartesian product of the axes, each with the fixed options), whose ids come
// from their axis values only, so a study grown by another value keeps its finished runs. A run's
// result is stored in DIR/runs/<id>.json once it is finished (written atomically): a study stopped
// half-way and started again runs the missing ones only, however the runs were split (this machine's
// cores, or the shards of a Slurm job array). merge_study reads them into one result, the same
// whatever ran them: no timing and no paths in it.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lfd::sim {

struct StudyRun {
  std::string id;          // e.g. "seed-2_teacher-variability-0.5" (from the axis values, file-name safe)
  nlohmann::json options;  // every key of the run: the fixed ones and its axis values
};

struct Study {
  nlohmann::json document;         // the study file as given (validated)
  std::vector<std::string> axes;   // axis keys in the order of the file's object (sorted by name)
  std::string metric = "d_min";    // d_min, d_max or length (the summary's names)
  std::string replicate;           // the axis the tables average over ("seed" when it is an axis)
  std::string x;                   // the plot's x axis (the first numeric axis but the replicate)
  std::vector<StudyRun> runs;      // in expansion order
};

/// The keys a study may use, each with what it takes ("seed: a whole number 0..4294967295", ...).
[[nodiscard]] std::vector<std::string> study_keys();
/// Validate and expand a study document; lfd::Error naming what is wrong (an unknown key names the
/// known ones; a value lfd-experiment would refuse is refused here, before anything runs).
[[nodiscard]] Study parse_study(const nlohmann::json& document);
[[nodiscard]] Study load_study(const std::string& path);

/// Run one run of the study in this process (the experiment with threads worker threads; 1 keeps
/// the runs of a machine independent of each other). Returns what DIR/runs/<id>.json holds: the run's
/// id and options, the experiment's summary, sigma_max and calibration, and its timing (left out of the
/// merged result). `cancelled` is polled as the experiment's.
/// A config key's value is written to DIR/runs/<id>.config.json, the config the run reads.
[[nodiscard]] nlohmann::json run_study_run(const std::string& dir, const StudyRun& run, int threads,
                                           const std::function<bool()>& cancelled = nullptr);

/// The directory's files: DIR/study.json, DIR/runs/<id>.json, DIR/merged.json, DIR/plots/.
[[nodiscard]] std::string run_file(const std::string& dir, const StudyRun& run);
/// The run's stored result if it is finished with the same options (a file of a changed run is not).
[[nodiscard]] std::optional<nlohmann::json> finished_run(const std::string& dir, const StudyRun& run);
/// Store a finished run (atomically: a study killed while writing keeps the old file or none).
void store_run(const std::string& dir, const StudyRun& run, const nlohmann::json& result);
/// Write DIR/study.json (the document a merge and the shards read). Runs already in DIR are matched by
/// their options, so a changed study keeps those that still fit and runs the rest.
void store_study(const std::string& dir, const Study& study);

/// The runs of shard k of n (0 <= k < n): those whose index in the expansion is k modulo n.
[[nodiscard]] std::vector<const StudyRun*> shard(const Study& study, int k, int n);

/// The merged result of every run in dir (lfd::Error naming the runs not finished): the study, the
/// `runs` array (sorted by id: options and summary), `tables` (the metric's mean and standard
/// deviation over the replicate axis for each condition, N and combination of the other axes, with the
/// thesis's value where the test cells are the thesis's), and `plots` (file names under DIR/plots).
/// Writes DIR/merged.json and the plots.
nlohmann::json merge_study(const std::string& dir);
/// The tables of a merged result as text (what lfd-study prints).
[[nodiscard]] std::string format_study_tables(const nlohmann::json& merged);

}  // namespace lfd::sim
