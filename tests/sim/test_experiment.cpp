#include <gtest/gtest.h>

#include "fixture.hpp"
#include "lfd/error.hpp"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lfd/sim/experiment.hpp"
#include "lfd/sim/plots.hpp"

using namespace lfd;
using namespace lfd::sim;
using lfd::test::pr2;

TEST(Experiment, SmallSpokenAndAutoRunAssertsTheirNumbers) {
  ExperimentOptions opt;
  opt.conditions = {Condition::automatic, Condition::spoken};
  opt.max_demos = 2;
  opt.test_cells = {{2, 2}};
  opt.trials = 1;
  const ExperimentResult r = run_experiment(pr2(), opt);
  ASSERT_EQ(r.trials.size(), 4u);
  for (const auto& t : r.trials) {
    ASSERT_TRUE(t.metrics.drawn) << condition_name(t.condition) << " N=" << t.n;
    EXPECT_GE(t.metrics.d_max, t.metrics.d_min);
    EXPECT_GE(t.metrics.length, 0.0);
    if (t.condition == Condition::spoken) {
      EXPECT_LE(t.metrics.d_min, 0.01) << "spoken N=" << t.n;  // the §6.2 target: <= 1 cm
      EXPECT_LE(t.metrics.length, 0.02) << "a point, not a line";
    }
  }
  // With one demonstration every task space is equally precise: the automatic selection alone cannot
  // tell the blue block from the rest and misses clearly (the thesis: 10.4 cm mean at N = 1).
  const TrialResult& auto1 = r.trials[0];
  ASSERT_EQ(auto1.condition, Condition::automatic);
  ASSERT_EQ(auto1.n, 1);
  EXPECT_GT(auto1.metrics.d_min, 0.02);
  const auto j = experiment_json(r, opt);
  EXPECT_EQ(j["trials"].size(), 4u);
  EXPECT_TRUE(j["summary"]["spoken"][0].contains("d_min_mean_cm"));
  EXPECT_NE(format_tables(r, opt).find("Condition spoken"), std::string::npos);
}

TEST(Experiment, ResultsDoNotDependOnTheThreadCount) {
  ExperimentOptions opt;
  opt.conditions = {Condition::spoken};
  opt.max_demos = 1;
  opt.test_cells = {{1, 1}, {3, 4}};
  opt.trials = 2;
  opt.threads = 1;
  const ExperimentResult a = run_experiment(pr2(), opt);
  opt.threads = 3;
  const ExperimentResult b = run_experiment(pr2(), opt);
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (size_t i = 0; i < a.trials.size(); ++i) {
    EXPECT_EQ(a.trials[i].cell, b.trials[i].cell);
    EXPECT_EQ(a.trials[i].metrics.points, b.trials[i].metrics.points);
    EXPECT_EQ(a.trials[i].metrics.d_min, b.trials[i].metrics.d_min);
    EXPECT_EQ(a.trials[i].metrics.length, b.trials[i].metrics.length);
  }
  // Trials differ (the arm starts a little elsewhere each time).
  EXPECT_NE(a.trials[0].metrics.d_min, a.trials[1].metrics.d_min);
}

TEST(Experiment, CellListsAreParsedOrRejected) {
  EXPECT_EQ(parse_cells("1,1;1,4;2,2"), (std::vector<Cell>{{1, 1}, {1, 4}, {2, 2}}));
  EXPECT_THROW((void)parse_cells("1;2"), Error);
  EXPECT_THROW((void)parse_cells("6,1"), Error);
  EXPECT_THROW((void)parse_cells("2,6"), Error);   // no row below it
  EXPECT_THROW((void)parse_cells("1,5"), Error);   // the target is the green block's cell
  EXPECT_THROW((void)parse_cells(""), Error);
  ExperimentOptions opt;
  opt.max_demos = 11;
  EXPECT_THROW((void)run_experiment(pr2(), opt), Error);
  for (const Cell& c : training_cells())
    for (const Cell& t : thesis_test_cells()) EXPECT_NE(c, t);
}

TEST(Experiment, CorrectionConditionAndPlotsAreProduced) {
  ExperimentOptions opt;
  opt.conditions = {Condition::correction};
  opt.max_demos = 3;
  opt.test_cells = {{2, 2}};
  opt.trials = 1;
  const ExperimentResult r = run_experiment(pr2(), opt);
  ASSERT_EQ(r.trials.size(), 2u);  // one and two corrections
  EXPECT_EQ(r.trials[0].corrections, 1);
  EXPECT_EQ(r.trials[1].corrections, 2);
  ASSERT_EQ(r.precision.size(), 3u);
  // Each correction changed the precision somewhere.
  EXPECT_GT((r.precision[1] - r.precision[0]).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT((r.precision[2] - r.precision[1]).cwiseAbs().maxCoeff(), 1.0);
  const std::string dir = ::testing::TempDir() + "lfd-plots";
  const auto files = write_plots(r, opt, dir);
  ASSERT_EQ(files.size(), 2u);  // drawings_correction.png, precision.png
  for (const auto& f : files) {
    const cv::Mat img = cv::imread(f);
    ASSERT_FALSE(img.empty()) << f;
    EXPECT_GT(img.cols, 150);
    // Not blank: some pixels are coloured.
    cv::Mat grey;
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    EXPECT_GT(cv::countNonZero(grey < 200), 500) << f;
  }
}
