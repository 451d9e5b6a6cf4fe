// The study file, its runs and their merge (sim/include/lfd/sim/study.hpp). The real experiment runs once
// (a config key reaches it); the merge is checked on run files of known summaries, exactly.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <set>

#include "lfd/error.hpp"
#include "lfd/sim/study.hpp"

using namespace lfd;
using namespace lfd::sim;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

json tiny() {
  return json::parse(R"({"axes": {"seed": [1, 2, 3], "teacher-variability": [0.5, 1]},
                         "fixed": {"condition": "spoken", "demos": 2, "test-cells": "2,2", "trials": 1}})");
}

std::string error_of(const json& doc) {
  try {
    (void)parse_study(doc);
  } catch (const Error& e) {
    return std::string(e.what()) + " | " + e.accepted();
  }
  return "";
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("lfd-study-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
                                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempDir() { fs::remove_all(path); }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

TEST(Study, ExpandsTheAxesIntoRunsWithIdsFromTheirValues) {
  const Study s = parse_study(tiny());
  ASSERT_EQ(s.runs.size(), 6u);
  EXPECT_EQ(s.axes, (std::vector<std::string>{"seed", "teacher-variability"}));
  EXPECT_EQ(s.runs[0].id, "seed-1_teacher-variability-0.5");
  EXPECT_EQ(s.runs[1].id, "seed-1_teacher-variability-1");
  EXPECT_EQ(s.runs[5].id, "seed-3_teacher-variability-1");
  EXPECT_EQ(s.runs[3].options, json::parse(R"({"condition": "spoken", "demos": 2, "test-cells": "2,2", "trials": 1,
                                               "seed": 2, "teacher-variability": 1})"));
  // The defaults: averaged over the seeds, plotted against the other numeric axis.
  EXPECT_EQ(s.replicate, "seed");
  EXPECT_EQ(s.x, "teacher-variability");
  EXPECT_EQ(s.metric, "d_min");
  // A run's id depends on its own values only: a study grown by a seed keeps the others' ids.
  json grown = tiny();
  grown["axes"]["seed"].push_back(4);
  const Study g = parse_study(grown);
  ASSERT_EQ(g.runs.size(), 8u);
  std::set<std::string> ids;
  for (const auto& r : g.runs) ids.insert(r.id);
  for (const auto& r : s.runs) EXPECT_TRUE(ids.count(r.id)) << r.id;
  // No axes: one run.
  const Study one = parse_study(json::parse(R"({"fixed": {"condition": "auto", "demos": 1}})"));
  ASSERT_EQ(one.runs.size(), 1u);
  EXPECT_EQ(one.runs[0].id, "run");
}

TEST(Study, RefusesWhatTheExperimentWouldRefuseBeforeAnythingRuns) {
  json d = tiny();
  d["fixed"]["colour"] = "blue";
  const std::string unknown = error_of(d);
  EXPECT_NE(unknown.find("unknown key 'colour'"), std::string::npos) << unknown;
  for (const char* k : {"seed", "teacher-variability", "condition", "selection", "truth-poses", "precision.smoothing_sigma", "timing", "controller.kp"})
    EXPECT_NE(unknown.find(k), std::string::npos) << "the known keys name " << k << ": " << unknown;
  EXPECT_EQ(unknown.find("threads"), std::string::npos) << "how a run is run is not a study key";
  // Each a change of the tiny study, and what its error must say.
  const std::vector<std::pair<std::function<void(json&)>, std::string>> refused = {
      {[](json& j) { j["fixed"]["demos"] = 11; }, "--demos takes a whole number 1..10"},
      {[](json& j) { j["axes"]["condition"] = {"spoken", "sideways"}; j["fixed"].erase("condition"); }, "sideways"},
      {[](json& j) { j["fixed"]["precision.smoothing_sigma"] = "wide"; }, "config key 'precision.smoothing_sigma' takes a number"},
      {[](json& j) { j["fixed"]["timing"] = "sometimes"; }, "sometimes"},
      {[](json& j) { j["fixed"]["seed"] = 4; }, "'seed' is both an axis and fixed"},
      {[](json& j) { j["axes"]["seed"] = json::array(); }, "non-empty list"},
      {[](json& j) { j["axes"]["seed"] = {1, 1}; }, "has 1 twice"},
      {[](json& j) { j["fixed"].erase("condition"); }, "no 'condition'"},
      {[](json& j) { j["fixed"]["truth-poses"] = "yes"; }, "'truth-poses' is a switch"},
      {[](json& j) { j["metric"] = "beauty"; }, "unknown metric 'beauty'"},
      {[](json& j) { j["axis"] = json::object(); }, "unknown field 'axis'"},
  };
  for (const auto& [change, says] : refused) {
    d = tiny();
    change(d);
    const std::string why = error_of(d);
    EXPECT_NE(why.find(says), std::string::npos) << "expected \"" << says << "\", got: " << why;
  }
}

TEST(Study, ShardsTakeEveryRunExactlyOnce) {
  const Study s = parse_study(tiny());
  for (int n : {1, 4, 6, 9}) {
    std::multiset<std::string> seen;
    for (int k = 0; k < n; ++k)
      for (const StudyRun* r : shard(s, k, n)) seen.insert(r->id);
    EXPECT_EQ(seen.size(), s.runs.size()) << n;
    for (const auto& r : s.runs) EXPECT_EQ(seen.count(r.id), 1u) << r.id;
  }
  EXPECT_THROW((void)shard(s, 4, 4), Error);
}

// Run files of known summaries: the tables are their mean and sample standard deviation over the seeds.
TEST(Study, MergeAveragesOverTheReplicateAndNamesWhatIsNotFinished) {
  TempDir dir;
  const Study s = parse_study(tiny());
  store_study(dir.path.string(), s);
  auto result = [](const StudyRun& r, double dmin) {
    json e = {{"n", 2}, {"corrections", 0}, {"d_min_mean_cm", dmin}, {"d_min_sigma_cm", 0.0}, {"d_min_thesis_mean_cm", 0.9}};
    return json{{"id", r.id}, {"options", r.options}, {"summary", {{"spoken", {e}}}}, {"sigma_max", {{"position", 0.02}}},
                {"calibrated", true}, {"timing", {{"wall_s", 1.5}}}};
  };
  // d_min = seed + variability: per variability the mean over seeds 1..3 is 2 + v, the sigma 1.
  for (const auto& r : s.runs) {
    if (r.id == "seed-3_teacher-variability-1") continue;
    store_run(dir.path.string(), r, result(r, r.options["seed"].get<double>() + r.options["teacher-variability"].get<double>()));
  }
  try {
    (void)merge_study(dir.path.string());
    ADD_FAILURE() << "merged without a run";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1 of 6 runs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("seed-3_teacher-variability-1"), std::string::npos) << e.what();
  }
  // A file of other options is not that run's result.
  StudyRun changed = s.runs[5];
  changed.options["trials"] = 3;
  store_run(dir.path.string(), changed, result(changed, 99));
  EXPECT_FALSE(finished_run(dir.path.string(), s.runs[5]));
  EXPECT_THROW((void)merge_study(dir.path.string()), Error);
  store_run(dir.path.string(), s.runs[5], result(s.runs[5], 4.0));
  ASSERT_TRUE(finished_run(dir.path.string(), s.runs[5]));
  const json m = merge_study(dir.path.string());
  ASSERT_EQ(m["runs"].size(), 6u);
  EXPECT_EQ(m["runs"][0]["id"], "seed-1_teacher-variability-0.5");
  EXPECT_FALSE(m["runs"][0].contains("timing")) << "the merged result is the same however long the runs took";
  ASSERT_EQ(m["tables"].size(), 2u);
  for (const auto& row : m["tables"]) {
    const double v = row["axes"]["teacher-variability"].get<double>();
    EXPECT_EQ(row["condition"], "spoken");
    EXPECT_EQ(row["n"], 2);
    EXPECT_EQ(row["runs"], 3);
    EXPECT_NEAR(row["mean_cm"].get<double>(), 2 + v, 1e-12);
    EXPECT_NEAR(row["sigma_cm"].get<double>(), 1.0, 1e-12);
    EXPECT_EQ(row["thesis_mean_cm"], 0.9);
  }
  EXPECT_EQ(m["plots"], json::array({"plots/d_min.png"}));
  EXPECT_TRUE(fs::file_size(dir.path / "plots" / "d_min.png") > 1000);
  std::ifstream in(dir.path / "merged.json");
  EXPECT_EQ(json::parse(in), m);
  const std::string text = format_study_tables(m);
  EXPECT_NE(text.find("teacher-variability=0.5"), std::string::npos) << text;
  EXPECT_NE(text.find("2.50 +-  1.00 (3 runs)"), std::string::npos) << text;
}

// Real runs: a config key is written to the run's config, and the experiment reads it (two ProMP bases
// give two results; the default's equals a run without the key).
TEST(Study, AConfigKeyReachesTheRunsExperiment) {
  TempDir dir;
  const Study s = parse_study(json::parse(R"({"axes": {"basis.num_basis": [5, 20]},
      "fixed": {"condition": "spoken", "demos": 1, "test-cells": "2,2", "trials": 1, "sigma-max": "config"}})"));
  ASSERT_EQ(s.runs[0].id, "basis.num-basis-5");
  const json five = run_study_run(dir.path.string(), s.runs[0], 1), twenty = run_study_run(dir.path.string(), s.runs[1], 1);
  std::ifstream in(dir.path / "runs" / "basis.num-basis-5.config.json");
  ASSERT_TRUE(in) << "the run's config";
  EXPECT_EQ(json::parse(in)["basis"]["num_basis"], 5);
  EXPECT_EQ(five["options"], s.runs[0].options);
  ASSERT_TRUE(twenty["summary"]["spoken"][0].contains("d_min_mean_cm")) << twenty.dump();
  EXPECT_NE(five["summary"], twenty["summary"]) << "the basis reached the experiment";
  StudyRun plain{"plain", json::parse(R"({"condition": "spoken", "demos": 1, "test-cells": "2,2", "trials": 1, "sigma-max": "config"})")};
  EXPECT_EQ(run_study_run(dir.path.string(), plain, 1)["summary"], twenty["summary"]) << "20 is the config's own";
}
