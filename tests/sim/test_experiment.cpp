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

// The defaults: the human-like teacher and sigma_max calibrated as §6.1 does. On a few cells with N <= 2
// the automatic selection is at least twice as far from the target as the spoken one (the thesis:
// 10.44 / 8.27 cm against 0.71 / 0.90 cm), and the spoken one meets §6.2's 1 cm.
TEST(Experiment, SmallRunAutomaticIsTwiceWorseThanSpokenOnTheHumanTeacher) {
  ExperimentOptions opt;
  opt.conditions = {Condition::automatic, Condition::spoken, Condition::automatic_plus};
  opt.max_demos = 2;
  opt.test_cells = {{1, 1}, {2, 2}, {3, 4}};
  opt.trials = 1;
  const ExperimentResult r = run_experiment(pr2(), opt);
  ASSERT_EQ(r.trials.size(), 18u);
  // auto+ (issue 14's inverse-variance rule): with one demonstration nothing tells the frames apart (it
  // is the thesis's rule then: Selection.InverseVarianceWeighs... checks the precision) and it misses as
  // auto does; with two the blue block's frame wins.
  for (const auto& t : r.trials)
    if (t.condition == Condition::automatic_plus) {
      std::printf("auto+ N=%d (%d,%d): %.2f cm\n", t.n, t.cell[0], t.cell[1], 100 * t.metrics.d_min);
      if (t.n == 1) EXPECT_GT(t.metrics.d_min, 0.03);
      else EXPECT_LT(t.metrics.d_min, 0.015);
    }
  EXPECT_TRUE(r.calibrated);
  EXPECT_GT(r.sigma_max[static_cast<int>(TaskKind::position)], 0.02) << "calibrated, not the config's 2 cm";
  ASSERT_EQ(r.training.size(), 2u);
  for (const auto& m : r.training) EXPECT_TRUE(m.drawn) << "the teacher drew its point";
  double sum[2] = {0, 0};
  for (const auto& t : r.trials) {
    if (t.condition == Condition::automatic_plus) continue;
    ASSERT_TRUE(t.metrics.drawn) << condition_name(t.condition) << " N=" << t.n;
    EXPECT_GE(t.metrics.d_max, t.metrics.d_min);
    EXPECT_GE(t.metrics.length, 0.0);
    sum[t.condition == Condition::spoken] += t.metrics.d_min;
    if (t.condition == Condition::spoken) {
      EXPECT_LE(t.metrics.length, 0.02) << "a point, not a line";
    }
  }
  const double automatic = sum[0] / 6, spoken = sum[1] / 6;
  std::printf("mean d_min: auto %.2f cm, spoken %.2f cm\n", 100 * automatic, 100 * spoken);
  EXPECT_LE(spoken, 0.01) << "§6.2: spoken selection within 1 cm";
  EXPECT_GE(automatic, 2 * spoken);
  // With one demonstration every task space is equally precise: the automatic selection alone cannot
  // tell the blue block from the rest and misses clearly (the thesis: 10.4 cm mean at N = 1).
  for (const auto& t : r.trials)
    if (t.condition == Condition::automatic && t.n == 1) {
      EXPECT_GT(t.metrics.d_min, 0.03) << t.cell[0] << "," << t.cell[1];
    }
  const auto j = experiment_json(r, opt);
  EXPECT_EQ(j["trials"].size(), 18u);
  EXPECT_TRUE(j["summary"].contains("auto+"));
  EXPECT_TRUE(j["summary"]["spoken"][0].contains("d_min_mean_cm"));
  EXPECT_EQ(j["options"]["teacher"], "human");
  EXPECT_TRUE(j["sigma_max"].contains("relative_position"));
  // The thesis's values per cell beside this run's (Appendix A): (1,1) at N = 1, automatic: 15.05 cm.
  bool found = false;
  for (const auto& e : j["per_cell"])
    if (e["condition"] == "auto" && e["n"] == 1 && e["cell"] == nlohmann::json{1, 1}) {
      EXPECT_DOUBLE_EQ(e["d_min_thesis_cm"].get<double>(), 15.05);
      found = true;
    }
  EXPECT_TRUE(found);
  const std::string tables = format_tables(r, opt);
  EXPECT_NE(tables.find("Condition spoken"), std::string::npos);
  EXPECT_NE(tables.find("thesis"), std::string::npos);
  EXPECT_NE(tables.find("sigma_max calibrated"), std::string::npos);
  // auto+ is printed beside the thesis's automatic values and this run's faithful auto, per cell.
  const std::string plus = tables.substr(tables.find("Condition auto+"));
  const size_t cell = plus.find("(1,1)"), thesis = plus.find("   thesis", cell), faithful = plus.find("   auto ", cell);
  ASSERT_NE(cell, std::string::npos);
  EXPECT_NE(thesis, std::string::npos);
  EXPECT_NE(plus.find("15.05", thesis), std::string::npos) << "the thesis's automatic (1,1) at N = 1";
  EXPECT_NE(faithful, std::string::npos);
  for (const auto& e : j["per_cell"])
    if (e["condition"] == "auto+" && e["n"] == 1 && e["cell"] == nlohmann::json{1, 1}) {
      EXPECT_DOUBLE_EQ(e["d_min_thesis_cm"].get<double>(), 15.05);
    }
}

// spoken+ (issue 14's phase timing): the same spoken selection and the same paths, timed by the
// demonstrations' mean timing and their speed along the planned path. On the far cells where the
// reference timing drives a joint to its velocity limit (N = 4: 101-102 %), the phase timing keeps
// every joint below it (83-96 %), and the peak joint speeds of N = 2..4 are lower (by 10 % here).
TEST(Experiment, PhaseTimingKeepsTheJointsBelowTheirVelocityLimits) {
  ExperimentOptions opt;
  opt.conditions = {Condition::spoken, Condition::spoken_plus};
  opt.covariance_plus = Covariance::sample;  // the timing's effect alone
  opt.dtw_features_plus = DtwFeatures::values;
  opt.max_demos = 4;
  opt.test_cells = {{2, 5}, {3, 4}};
  opt.trials = 1;
  const ExperimentResult r = run_experiment(pr2(), opt);
  ASSERT_EQ(r.trials.size(), 16u);
  double sum[2] = {0, 0}, peak[2] = {0, 0};
  for (const auto& t : r.trials) {
    ASSERT_GE(t.peak_speed, 0.0) << "measured";
    const int k = t.condition == Condition::spoken_plus;
    std::printf("%s N=%d (%d,%d): peak joint speed %.0f %% of its limit, d_min %.2f cm, l %.2f cm\n", condition_name(t.condition), t.n,
                t.cell[0], t.cell[1], 100 * t.peak_speed, 100 * t.metrics.d_min, 100 * t.metrics.length);
    if (t.n >= 2) sum[k] += t.peak_speed;
    peak[k] = std::max(peak[k], t.peak_speed);
  }
  EXPECT_GE(peak[0], 1.0) << "the reference timing reaches a velocity limit";
  EXPECT_LT(peak[1], 1.0) << "the phase timing stays below every one";
  EXPECT_LT(sum[1], 0.95 * sum[0]);
  const auto j = experiment_json(r, opt);
  EXPECT_TRUE(j["summary"]["spoken+"][3].contains("peak_speed_mean_pct"));
  const std::string tables = format_tables(r, opt);
  const std::string plus = tables.substr(tables.find("Condition spoken+"));
  EXPECT_NE(plus.find("   spoken "), std::string::npos) << "printed beside the faithful spoken condition";
  EXPECT_NE(plus.find("peak_speed"), std::string::npos);
}

// Issue 14: four human demonstrations whose three start offsets span the 3D space of starts (seed 2's
// first four training cells) fit any start exactly; the sample covariance's conditioning extrapolates
// their few millimetres of imprecision to the test cells' starts and draws centimetres off (the thesis
// rule and every selection alike: auto+ at N = 4 with seed 2 4.67 cm over the six cells). With the shrunk
// covariance auto+ keeps every cell within 1 cm, where the thesis's automatic condition misses by
// centimetres; with two demonstrations there is nothing to shrink.
TEST(Experiment, AShrunkCovarianceKeepsFourHumanDemonstrationsWithinACentimetre) {
  ExperimentOptions opt;
  opt.max_demos = 4;
  opt.seed = 2;
  opt.test_cells = {{1, 1}, {2, 5}, {3, 4}};
  opt.trials = 1;
  opt.conditions = {Condition::automatic, Condition::automatic_plus};  // the same jobs (and start postures) in both runs
  opt.dtw_features_plus = DtwFeatures::values;  // the covariance's effect alone
  opt.covariance_plus = Covariance::sample;
  const ExperimentResult sample = run_experiment(pr2(), opt);
  opt.covariance_plus = Covariance::shrinkage;
  const ExperimentResult shrunk = run_experiment(pr2(), opt);
  ASSERT_EQ(sample.trials.size(), 24u);
  ASSERT_EQ(shrunk.trials.size(), 24u);
  double sample_sum = 0, thesis_sum = 0;
  for (size_t k = 0; k < 12; ++k) {
    const TrialResult &t = shrunk.trials[k], &a = sample.trials[k + 12], &b = shrunk.trials[k + 12];
    ASSERT_EQ(t.condition, Condition::automatic);
    ASSERT_EQ(b.condition, Condition::automatic_plus);
    EXPECT_EQ(t.metrics.d_min, sample.trials[k].metrics.d_min) << "the thesis's condition does not use the option";
    ASSERT_EQ(a.n, b.n);
    ASSERT_EQ(t.n, b.n);
    std::printf("N=%d (%d,%d): thesis rule d_min %.2f cm; auto+ with the sample covariance %.2f cm, shrunk %.2f cm (l %.2f cm)\n", a.n,
                a.cell[0], a.cell[1], 100 * t.metrics.d_min, 100 * a.metrics.d_min, 100 * b.metrics.d_min, 100 * b.metrics.length);
    if (a.n <= 2) {
      EXPECT_EQ(a.metrics.d_min, b.metrics.d_min) << "nothing to shrink with two demonstrations";
    }
    if (a.n != 4) continue;
    sample_sum += a.metrics.d_min;
    thesis_sum += t.metrics.d_min;
    EXPECT_TRUE(b.metrics.drawn);
    EXPECT_LE(b.metrics.d_min, 0.01);
    EXPECT_LE(b.metrics.length, 0.01);
  }
  EXPECT_GE(sample_sum / 3, 0.03) << "the sample covariance's extrapolation";
  EXPECT_GE(thesis_sum / 3, 0.03) << "the thesis's automatic condition";
  EXPECT_EQ(experiment_json(shrunk, opt)["options"]["covariance_plus"], "shrinkage");
}

// Issue 14: seed 5's seventh demonstration (cell (5,5)) presses later in its motion than the others; the
// values' alignment, which weighs each demonstration's offset from the reference in every position
// against the timing, leaves the presses unaligned, the skill's mean never comes down to the paper and
// on the cells to the left the pencil draws nothing. Aligned by the rates of change, the presses
// coincide and every reproduction draws within 1 cm.
TEST(Experiment, DerivativeAlignmentBringsThePencilDownWhereTheValuesAlignmentDoesNot) {
  ExperimentOptions opt;
  opt.conditions = {Condition::automatic_plus};
  opt.max_demos = 7;
  opt.seed = 5;
  opt.test_cells = {{1, 4}, {3, 4}};
  opt.trials = 1;
  opt.dtw_features_plus = DtwFeatures::values;
  const ExperimentResult values = run_experiment(pr2(), opt);
  opt.dtw_features_plus = DtwFeatures::derivatives;
  const ExperimentResult rates = run_experiment(pr2(), opt);
  ASSERT_EQ(values.trials.size(), 14u);
  int undrawn = 0;
  for (size_t k = 0; k < values.trials.size(); ++k) {
    const TrialResult &a = values.trials[k], &b = rates.trials[k];
    std::printf("N=%d (%d,%d): values' alignment %s, derivatives' %s\n", a.n, a.cell[0], a.cell[1],
                a.metrics.drawn ? (std::to_string(100 * a.metrics.d_min).substr(0, 4) + " cm").c_str() : "nothing drawn",
                b.metrics.drawn ? (std::to_string(100 * b.metrics.d_min).substr(0, 4) + " cm").c_str() : "nothing drawn");
    if (a.n < 7) continue;
    undrawn += !a.metrics.drawn;
    EXPECT_TRUE(b.metrics.drawn);
    EXPECT_LE(b.metrics.d_min, 0.01);
  }
  EXPECT_EQ(undrawn, 2) << "the values' alignment draws nothing on either cell at N = 7";
  EXPECT_EQ(experiment_json(rates, opt)["options"]["dtw_features_plus"], "derivatives");
}

TEST(Experiment, UnknownTeacherIsAClearError) {
  ExperimentOptions opt;
  opt.teacher = "robotic";
  try {
    (void)teacher_options(opt);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.accepted()).find("precise"), std::string::npos);
  }
  opt.teacher = "human";
  opt.teacher_variability = -1;
  EXPECT_THROW((void)teacher_options(opt), Error);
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
  // One seed repeats exactly; another gives other human-teacher demonstrations.
  ASSERT_EQ(a.training.size(), 1u);
  ASSERT_EQ(b.training.size(), 1u);
  EXPECT_EQ(a.training[0].d_min, b.training[0].d_min);
  opt.seed = 2;
  opt.test_cells = {{1, 1}};
  opt.trials = 1;
  const ExperimentResult c = run_experiment(pr2(), opt);
  EXPECT_NE(c.training[0].d_min, a.training[0].d_min);
  EXPECT_NE(c.sigma_max[0], a.sigma_max[0]) << "the calibration's random motions follow the seed too";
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
  opt.conditions = {Condition::correction, Condition::correction_plus};
  opt.covariance_plus = Covariance::sample;  // the window's effect alone
  opt.max_demos = 3;
  opt.test_cells = {{2, 2}};
  opt.trials = 1;
  const ExperimentResult r = run_experiment(pr2(), opt);
  ASSERT_EQ(r.trials.size(), 4u);  // one and two corrections, with each window
  EXPECT_EQ(r.trials[0].corrections, 1);
  EXPECT_EQ(r.trials[1].corrections, 2);
  ASSERT_EQ(r.precision.size(), 5u);  // before, one and two corrections (fixed), one and two (adaptive)
  // Each correction changed the precision somewhere.
  EXPECT_GT((r.precision[1] - r.precision[0]).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT((r.precision[2] - r.precision[1]).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT((r.precision[3] - r.precision[0]).cwiseAbs().maxCoeff(), 1.0);
  // correction+ (issue 14): the adaptive window changes the precision over less of the skill than
  // eq. 4.3's Gaussian of 2.5 s, which reaches every time step of a 5-6 s skill.
  auto rows_changed = [&](const Eigen::MatrixXd& after, int col) {
    int n = 0;
    for (Eigen::Index t = 0; t < after.rows(); ++t) n += std::abs(after(t, col) - r.precision[0](t, col)) > 1.0;
    return n;
  };
  // Here (N = 3) the lowered frames (the absolute position, the green block's) spread most at the
  // drawing, where the correction is, so their adaptive window is the whole skill as well; the gripper's
  // is not.
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  int fixed = 0, adaptive = 0;
  for (int i = 0; i < pool.size(); ++i) {
    const int f = rows_changed(r.precision[1], i), a = rows_changed(r.precision[3], i);
    std::printf("%s: %d (fixed) / %d (adaptive) time steps changed\n", pool.spaces()[i].name.c_str(), f, a);
    EXPECT_LE(a, f) << pool.spaces()[i].name;
    fixed += f;
    adaptive += a;
  }
  EXPECT_LT(adaptive, fixed);
  const std::string dir = ::testing::TempDir() + "lfd-plots";
  const auto files = write_plots(r, opt, dir);
  ASSERT_EQ(files.size(), 3u);  // drawings_correction.png, drawings_correction+.png, precision.png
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
