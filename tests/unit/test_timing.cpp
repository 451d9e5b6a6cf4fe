// Timing of a reproduction (skill.hpp, Timing): the thesis's reference timing and the phase timing of
// issue 14 (the demonstrations' mean timing from the DTW paths, stretched where the plan has further
// to go than the demonstrations had).
#include "learn_fixture.hpp"
#include <fstream>

#include "lfd/error.hpp"

using namespace lfd;
using namespace lfd::test;

namespace {

struct TimingFixture : LearningTest {
  int hand = pool.index("right_hand.position");
  int rel = pool.index("right_hand.relative_position.blue_block");

  // The right hand moves 10 cm along x from the origin (absolute and relative to the blue block alike):
  // x = 0.1 * smoothstep(u), u = progress(t / duration) (progress maps [0, 1] onto [0, 1]).
  template <class Progress>
  Demonstration moving(const std::string& id, double duration, Progress progress, double end = 0.1) const {
    const int n = 1000;
    const int o = pool.spaces()[hand].offset, orel = pool.spaces()[rel].offset;
    return values_demonstration(id, pool, n, duration, [&](int t, auto row) {
      const double u = progress(t / (n - 1.0));
      row[o] = row[orel] = end * u * u * (3 - 2 * u);
    });
  }
  // Only the hand's absolute position counts (the other task spaces keep no precision).
  Skill only_hand(Skill s) const {
    for (int i = 0; i < pool.size(); ++i)
      if (i != hand) s.importance[i] = Importance::unimportant;
    update_precision(s);
    return s;
  }
  // Largest |dx/dt| of the hand's x over the plan's rows.
  double peak_speed(const ReproductionPlan& p) const { return p.yd.col(pool.spaces()[hand].offset).cwiseAbs().maxCoeff(); }
  // Where the skill's mean starts (every task space).
  static Eigen::VectorXd start_of(const Skill& s) {
    Eigen::VectorXd y(s.pool.total_dim());
    for (int i = 0; i < s.pool.size(); ++i) {
      const TaskSpace& ts = s.pool.spaces()[i];
      y.segment(ts.offset, ts.dim) = trajectory_band(s, i).mean.row(0).transpose();
    }
    return y;
  }
};

}  // namespace

TEST(Timing, PhaseRateIsTheMeanOfTheDemonstrationsTimesOnTheReferencePhase) {
  // Demonstration A (4 s) is the reference; B (6 s) is at its own z^2 when A is at z. The mean time
  // (4 z + 6 z^2) / 2 has the rate 2 + 6 z s per unit phase and integrates to the mean duration, 5 s.
  const int n = 1001;
  const Eigen::VectorXd z = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  const Eigen::VectorXd a = z * (n - 1.0), b = z.array().square().matrix() * (n - 1.0);
  const Eigen::VectorXd rate = phase_rate_from_warps({a, b}, {4.0, 6.0});
  ASSERT_EQ(rate.size(), n);
  for (int i = 100; i <= 900; ++i) EXPECT_NEAR(rate[i], 2 + 6 * z[i], 0.01 * (2 + 6 * z[i])) << "z = " << z[i];
  EXPECT_NEAR((rate.sum() - 0.5 * (rate[0] + rate[n - 1])) / (n - 1), 5.0, 1e-9);
  // One demonstration: its own duration, evenly.
  const Eigen::VectorXd one = phase_rate_from_warps({a}, {4.0});
  EXPECT_NEAR(one.minCoeff(), 4.0, 1e-9);
  EXPECT_NEAR(one.maxCoeff(), 4.0, 1e-9);
  // A pause of the warp (B standing while A moves) never gives a rate below a fifth of the mean.
  Eigen::VectorXd paused = a;
  for (int i = 300; i < 700; ++i) paused[i] = 300;
  for (int i = 700; i < n; ++i) paused[i] = 300 + (i - 700) * (n - 1 - 300.0) / (n - 1 - 700.0);
  const Eigen::VectorXd p = phase_rate_from_warps({paused}, {5.0});
  EXPECT_GE(p.minCoeff(), 0.2 * 5.0 * (1 - 1e-6));
  EXPECT_NEAR((p.sum() - 0.5 * (p[0] + p[n - 1])) / (n - 1), 5.0, 1e-9);
  EXPECT_THROW((void)phase_rate_from_warps({a, b}, {4.0}), Error);
}

TEST_F(TimingFixture, ReferenceTimingIsTheThesisEvenTiming) {
  const std::vector<Demonstration> demos = {moving("a", 4.0, [](double u) { return u; }),
                                            moving("b", 6.0, [](double u) { return u * u; })};
  const Skill s = learn_skill(pool, demos, cfg.learn);
  ASSERT_EQ(s.timing, Timing::reference);
  const ReproductionPlan p = plan_reproduction(s, start_of(s), std::vector<char>(pool.size(), 1));
  EXPECT_TRUE(p.uniform);
  EXPECT_DOUBLE_EQ(p.duration, 5.0);
  EXPECT_EQ(p.times, s.times());
  EXPECT_DOUBLE_EQ(skill_time_at(p, 1.25), 1.25);
  EXPECT_DOUBLE_EQ(reproduction_time_at(p, 1.25), 1.25);
}

TEST_F(TimingFixture, PhaseTimingPlaysTheMeanTimingAlongTheSamePath) {
  // A is the reference and moves evenly in its time; B starts slowly. With the reference timing the
  // skill moves as A does, over the mean duration; with the phase timing at the mean of both: later.
  const std::vector<Demonstration> demos = {moving("a", 4.0, [](double u) { return u; }),
                                            moving("b", 6.0, [](double u) { return u * u; })};
  LearnOptions lo = cfg.learn;
  const Skill ref = only_hand(learn_skill(pool, demos, lo));
  lo.timing = Timing::phase;
  const Skill ph = only_hand(learn_skill(pool, demos, lo));
  const std::vector<char> all(pool.size(), 1);
  const ReproductionPlan pr = plan_reproduction(ref, start_of(ref), all), pp = plan_reproduction(ph, start_of(ph), all);
  EXPECT_FALSE(pp.uniform);
  // The same path, row for row (the pencil comes down as often as with the reference timing).
  EXPECT_LT((pr.y - pp.y).cwiseAbs().maxCoeff(), 1e-12);
  // Starting where the skill starts, the plan's path is the skill's own: its timing is the mean timing.
  EXPECT_NEAR(pp.duration, 5.0, 0.05);
  const int o = pool.spaces()[hand].offset;
  auto time_at_half_way = [&](const ReproductionPlan& p) {
    int i = 0;
    while (p.y(i, o) < 0.05) ++i;
    return p.times[i];
  };
  // Half way (x = 5 cm): A at 2 s, B at 6 * sqrt(0.5) = 4.24 s; the mean 3.1 s; the reference timing: 2.5 s.
  EXPECT_NEAR(time_at_half_way(pr), 2.5, 0.1);
  EXPECT_NEAR(time_at_half_way(pp), 0.5 * (2.0 + 6.0 * std::sqrt(0.5)), 0.15);
  // yd and ydd are the derivatives in the plan's own time (finite differences over its uneven rows).
  for (int i = 50; i < 950; i += 10) {
    const double h = pp.times[i + 1] - pp.times[i - 1];
    EXPECT_NEAR((pp.y(i + 1, o) - pp.y(i - 1, o)) / h, pp.yd(i, o), 2e-3 * peak_speed(pp) + 1e-6) << "row " << i;
    EXPECT_NEAR((pp.yd(i + 1, o) - pp.yd(i - 1, o)) / h, pp.ydd(i, o), 0.02 * pp.ydd.col(o).cwiseAbs().maxCoeff() + 1e-6) << "row " << i;
  }
  // Reproduction and skill times map onto each other.
  for (double t : {0.0, 0.7, 2.5, 4.9}) EXPECT_NEAR(reproduction_time_at(pp, skill_time_at(pp, t)), t, 1e-9);
  ControlTargets tg;
  targets_at(pp, pp.times[400], tg);
  EXPECT_LT((tg.y - pp.y.row(400).transpose()).norm(), 1e-12);
  EXPECT_LT((tg.yd - pp.yd.row(400).transpose()).norm(), 1e-12);
}

TEST_F(TimingFixture, PhaseTimingKeepsTheDemonstratedSpeedWhenThePathIsLonger) {
  // Every demonstration goes 10 cm; the reproduction starts 4 cm behind, so its plan must cover more
  // way than any demonstration did early on. The reference timing covers it in the same time (faster
  // than demonstrated); the phase timing stretches that stretch of the phase and keeps to the
  // demonstrations' speed.
  const std::vector<Demonstration> demos = {moving("a", 5.0, [](double u) { return u; }),
                                            moving("b", 5.5, [](double u) { return u; })};
  LearnOptions lo = cfg.learn;
  const Skill ref = only_hand(learn_skill(pool, demos, lo));
  lo.timing = Timing::phase;
  const Skill ph = only_hand(learn_skill(pool, demos, lo));
  const std::vector<char> all(pool.size(), 1);
  Eigen::VectorXd y0 = start_of(ref);
  y0[pool.spaces()[hand].offset] -= 0.04;
  const ReproductionPlan pr = plan_reproduction(ref, y0, all), pp = plan_reproduction(ph, y0, all);
  // The demonstrations' own peak speed: 0.1 m * 1.5 / 5.25 s (a smoothstep's peak slope is 1.5).
  const double demonstrated = 0.1 * 1.5 / 5.25;
  EXPECT_GT(peak_speed(pr), 1.5 * demonstrated);
  EXPECT_LT(peak_speed(pp), 1.15 * demonstrated);
  EXPECT_GT(pp.duration, pr.duration);
  EXPECT_LT((pr.y - pp.y).cwiseAbs().maxCoeff(), 1e-12);
  // A hand the demonstrations kept still, with its precision, starting 2 mm off: its millimetres do
  // not stretch the time (its speed is measured against the skill's, not against its own zero).
  Skill still = ph;
  const int left = pool.index("left_hand.position");
  still.importance[left] = Importance::none;
  update_precision(still);
  ASSERT_GT(still.precision.col(left).minCoeff(), 50.0);
  Eigen::VectorXd y1 = y0;
  y1[pool.spaces()[left].offset] += 0.002;
  const ReproductionPlan ps = plan_reproduction(still, y1, all);
  EXPECT_NEAR(ps.duration, pp.duration, 0.1 * pp.duration);
}

TEST_F(TimingFixture, TheTimingIsStoredWithTheSkillAndOldSkillsLoadAsTheReference) {
  const std::vector<Demonstration> demos = {moving("a", 4.0, [](double u) { return u; }),
                                            moving("b", 6.0, [](double u) { return u * u; })};
  LearnOptions lo = cfg.learn;
  lo.timing = Timing::phase;
  const Skill s = learn_skill(pool, demos, lo);
  const Skill back = skill_from_json(skill_to_json(s));
  EXPECT_EQ(back.timing, Timing::phase);
  ASSERT_EQ(back.phase_rate.size(), s.phase_rate.size());
  EXPECT_LT((back.phase_rate - s.phase_rate).cwiseAbs().maxCoeff(), 1e-12);
  nlohmann::json old = skill_to_json(s);
  old.erase("timing");
  const Skill legacy = skill_from_json(old);
  EXPECT_EQ(legacy.timing, Timing::reference);
  EXPECT_NEAR(legacy.phase_rate.minCoeff(), s.duration, 1e-12);
  nlohmann::json bad = skill_to_json(s);
  bad["timing"]["rule"] = "fast";
  try {
    (void)skill_from_json(bad);
    ADD_FAILURE() << "an unknown timing was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fast"), std::string::npos);
    EXPECT_NE(std::string(e.accepted()).find("reference or phase"), std::string::npos);
  }
  bad["timing"] = {{"rule", "phase"}, {"phase_rate", std::vector<double>(3, 1.0)}};
  EXPECT_THROW((void)skill_from_json(bad), Error);
  // The config's "timing" (core/config/lfd.json leaves it out: the thesis's reference timing).
  std::ifstream in(LFD_DEFAULT_CONFIG);
  nlohmann::json cj = nlohmann::json::parse(in);
  cj["timing"] = "phase";
  EXPECT_EQ(config_from_json(cj).learn.timing, Timing::phase);
  cj["timing"] = "fast";
  EXPECT_THROW((void)config_from_json(cj), Error);
  EXPECT_EQ(load_config().learn.timing, Timing::reference);
}
