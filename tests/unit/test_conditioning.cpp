// What a reproduction conditions on (skill.hpp, Covariance): the thesis's sample covariance of the
// weights, or the same with its correlations shrunk by Schafer & Strimmer's intensity (promp.hpp,
// shrinkage_intensity), issue 14.
#include "learn_fixture.hpp"
#include <cstdio>
#include <fstream>
#include <random>

#include "lfd/error.hpp"

using namespace lfd;
using namespace lfd::test;

TEST(Shrinkage, TheIntensityIsSchaferAndStrimmersOnAKnownSample) {
  // Two variables, three samples: standardised x1 = (1, 0, -1), x2 = (2, -1, -1) / sqrt(3). Their
  // products (2, 0, 1) / sqrt(3) have mean 1 / sqrt(3): r = 3/2 / sqrt(3) = 0.866, r^2 = 3/4;
  // Var(r) = 3 / 2^3 * ((1/sqrt(3))^2 + (1/sqrt(3))^2 + 0) = 1/4; lambda = (1/4) / (3/4) = 1/3.
  Eigen::MatrixXd W(2, 3);
  W << 1, 0, -1, 2, -1, -1;
  EXPECT_NEAR(shrinkage_intensity(W), 1.0 / 3.0, 1e-12);
  // A correlation does not depend on the variables' origins or units.
  Eigen::MatrixXd scaled = W;
  scaled.row(0) = 0.003 * scaled.row(0).array() + 0.7;
  scaled.row(1) = -250.0 * scaled.row(1).array() - 4.0;
  EXPECT_NEAR(shrinkage_intensity(scaled), 1.0 / 3.0, 1e-12);
  // A variable that does not vary has no correlation to shrink: it takes no part.
  Eigen::MatrixXd with_constant(3, 3);
  with_constant << W, Eigen::RowVector3d::Constant(0.5);
  EXPECT_NEAR(shrinkage_intensity(with_constant), 1.0 / 3.0, 1e-12);
  // Two samples: a correlation is +-1 and its variance cannot be estimated; the sample covariance.
  EXPECT_EQ(shrinkage_intensity(W.leftCols(2)), 0.0);
  EXPECT_EQ(shrinkage_intensity(W.topRows(1)), 0.0);

  // Many samples of truly correlated variables: little to shrink. Few samples of independent ones:
  // their correlations are noise, shrunk most of the way (0.64 here).
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd many(2, 400);
  for (int k = 0; k < 400; ++k) {
    const double x = g(rng);
    many.col(k) << x, x + 0.2 * g(rng);
  }
  EXPECT_LT(shrinkage_intensity(many), 0.01);
  Eigen::MatrixXd few(20, 4);
  for (int i = 0; i < 20; ++i)
    for (int k = 0; k < 4; ++k) few(i, k) = g(rng);
  EXPECT_GT(shrinkage_intensity(few), 0.5);
}

TEST(Shrinkage, TheConditioningCovarianceKeepsTheVariancesAndScalesTheCovariances) {
  ProMP p;
  p.dim = 1;
  p.num_basis = 3;
  p.mu = Eigen::Vector3d(0, 1, 2);
  p.sigma.resize(3, 3);
  p.sigma << 4, 2, 1, 2, 9, -3, 1, -3, 16;
  EXPECT_TRUE(conditioning_covariance(p).isApprox(p.sigma, 0.0));
  p.shrinkage = 0.25;
  Eigen::Matrix3d expected;
  expected << 4, 1.5, 0.75, 1.5, 9, -2.25, 0.75, -2.25, 16;
  EXPECT_LT((conditioning_covariance(p) - expected).cwiseAbs().maxCoeff(), 1e-15);
  // promp_condition conditions on it: with lambda = 1 the weights are independent, so observing the
  // first moves only the first (its basis row picks it alone).
  p.shrinkage = 1.0;
  const ProMP c = promp_condition(p, Eigen::Vector3d(1, 0, 0), Eigen::VectorXd::Constant(1, 2.0), 1e-12 * Eigen::MatrixXd::Identity(1, 1));
  EXPECT_NEAR(c.mu[0], 2.0, 1e-9);
  EXPECT_NEAR(c.mu[1], 1.0, 1e-12);
  EXPECT_NEAR(c.mu[2], 2.0, 1e-12);
  EXPECT_EQ(c.shrinkage, 0.0);
}

namespace {

// Four demonstrations of "go from where you are to the goal, stay there" in the hand's position
// relative to the blue block: the start offsets span the 3D space of starts (as the experiment's first
// four training cells do), the goal is the same but for each demonstration's own few millimetres of
// imprecision, independent of where it started. Four starts in 3D fit any linear map from start to
// goal exactly, so the sample covariance's conditioning "explains" the imprecision by the start and
// extrapolates it to a start outside the four.
struct ConditioningFixture : LearningTest {
  int rel = pool.index("right_hand.relative_position.blue_block");
  Eigen::Vector3d goal{0.05, 0.0, 0.08};
  std::vector<Eigen::Vector3d> starts{{0.110, 0.236, 0.169}, {0.056, 0.353, 0.194}, {0.028, 0.199, 0.230}, {0.107, 0.275, 0.177}};

  std::vector<Demonstration> demos(unsigned seed) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> miss(0, 0.003);
    std::vector<Demonstration> out;
    const int n = 1000, o = pool.spaces()[rel].offset;
    for (size_t k = 0; k < starts.size(); ++k) {
      const Eigen::Vector3d end = goal + Eigen::Vector3d(miss(rng), miss(rng), miss(rng));
      std::string name = "d";  // not "d" + std::to_string(k), which GCC 12 falsely warns about (-Wrestrict)
      name += std::to_string(k);
      out.push_back(values_demonstration(name, pool, n, 6.0, [&](int t, auto row) {
        const double u = std::min(1.0, t / (0.5 * (n - 1)));
        const Eigen::Vector3d y = starts[k] + (end - starts[k]) * (u * u * (3 - 2 * u));
        for (int d = 0; d < 3; ++d) row[o + d] = y[d];
      }));
    }
    return out;
  }
  // The plan's relative position at its first and last rows from a start of the hand at `start`.
  std::pair<Eigen::Vector3d, Eigen::Vector3d> plan_ends(const Skill& s, const Eigen::Vector3d& start) const {
    Eigen::VectorXd y0 = Eigen::VectorXd::Zero(pool.total_dim());
    const int o = pool.spaces()[rel].offset;
    y0.segment(o, 3) = start;
    const ReproductionPlan p = plan_reproduction(s, y0, std::vector<char>(pool.size(), 1));
    return {p.y.row(0).segment(o, 3).transpose(), p.y.row(p.y.rows() - 1).segment(o, 3).transpose()};
  }
};

}  // namespace

TEST_F(ConditioningFixture, ShrinkageKeepsFourDemonstrationsFromExtrapolatingTheirImprecision) {
  LearnOptions sample_opt = cfg.learn, shrunk_opt = cfg.learn;
  ASSERT_EQ(sample_opt.covariance, Covariance::sample);  // the thesis, the config's default
  shrunk_opt.covariance = Covariance::shrinkage;
  // Starts outside the four demonstrated ones (the experiment's test cells relative to the block).
  const std::vector<Eigen::Vector3d> tests{{-0.075, 0.325, 0.20}, {0.125, 0.375, 0.20}, {-0.025, 0.275, 0.20}};
  double worst_sample = 0, worst_shrunk = 0;
  for (unsigned seed : {1u, 2u, 3u}) {
    const std::vector<Demonstration> d = demos(seed);
    const Skill sample = learn_skill(pool, d, sample_opt), shrunk = learn_skill(pool, d, shrunk_opt);
    EXPECT_EQ(sample.promps[rel].shrinkage, 0.0);
    EXPECT_GT(shrunk.promps[rel].shrinkage, 0.0);
    EXPECT_LE(shrunk.promps[rel].shrinkage, 1.0);
    // The precision (and with it the selection) is the sample covariance's in both.
    EXPECT_LT((sample.precision - shrunk.precision).cwiseAbs().maxCoeff(), 1e-12);
    // The demonstrated goal: the four ends' mean, and how far they spread about it.
    Eigen::Vector3d mean_end = Eigen::Vector3d::Zero();
    for (const auto& demo : d) mean_end += demo.values.row(demo.values.rows() - 1).segment(pool.spaces()[rel].offset, 3).transpose() / 4.0;
    double spread = 0;
    for (const auto& demo : d)
      spread = std::max(spread, (demo.values.row(demo.values.rows() - 1).segment(pool.spaces()[rel].offset, 3).transpose() - mean_end).norm());
    for (const auto& start : tests) {
      const auto [s0, s1] = plan_ends(sample, start);
      const auto [h0, h1] = plan_ends(shrunk, start);
      // Both plans start where the hand is.
      EXPECT_LT((s0 - start).norm(), 1e-4);
      EXPECT_LT((h0 - start).norm(), 1e-4);
      worst_sample = std::max(worst_sample, (s1 - mean_end).norm() / spread);
      worst_shrunk = std::max(worst_shrunk, (h1 - mean_end).norm() / spread);
    }
  }
  // The sample covariance sends the hand to 11 times the demonstrations' own largest miss from the goal;
  // the shrunk one to 1.3 times it (the worst of the nine plans).
  std::printf("worst end error / the demonstrations' largest miss: sample %.2f, shrunk %.2f\n", worst_sample, worst_shrunk);
  EXPECT_GT(worst_sample, 8.0);
  EXPECT_LT(worst_shrunk, 1.5);
}

TEST_F(ConditioningFixture, ManyDemonstrationsNeedLittleShrinkage) {
  // Forty demonstrations whose path depends on the start (the approach is the start's): the
  // correlations are real and well estimated, lambda is small and the plan is the sample
  // covariance's to half a millimetre.
  starts.clear();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (int k = 0; k < 40; ++k) starts.push_back(Eigen::Vector3d(0.07 + u(rng), 0.27 + u(rng), 0.2 + u(rng)));
  LearnOptions lo = cfg.learn;
  const std::vector<Demonstration> d = demos(9);
  const Skill sample = learn_skill(pool, d, lo);
  lo.covariance = Covariance::shrinkage;
  const Skill shrunk = learn_skill(pool, d, lo);
  // Here lambda is 0.18 and the plans' ends are 0.15 mm apart.
  EXPECT_LT(shrunk.promps[rel].shrinkage, 0.25);
  const Eigen::Vector3d start(0.09, 0.25, 0.21);
  EXPECT_LT((plan_ends(sample, start).second - plan_ends(shrunk, start).second).norm(), 0.5e-3);
}

TEST_F(ConditioningFixture, TheShrinkageIsStoredWithTheSkillAndTheConfigChoosesIt) {
  LearnOptions lo = cfg.learn;
  lo.covariance = Covariance::shrinkage;
  const Skill s = learn_skill(pool, demos(1), lo);
  const Skill back = skill_from_json(skill_to_json(s));
  for (int i = 0; i < pool.size(); ++i) EXPECT_EQ(back.promps[i].shrinkage, s.promps[i].shrinkage);
  const Eigen::Vector3d start(-0.075, 0.325, 0.20);
  EXPECT_LT((plan_ends(back, start).second - plan_ends(s, start).second).norm(), 1e-12);
  // Files without it (the sample covariance) and out-of-range values.
  nlohmann::json old = skill_to_json(s);
  for (auto& ts : old["task_spaces"]) ts.erase("shrinkage");
  for (const ProMP& p : skill_from_json(old).promps) EXPECT_EQ(p.shrinkage, 0.0);
  nlohmann::json bad = skill_to_json(s);
  bad["task_spaces"][rel]["shrinkage"] = 1.5;
  try {
    (void)skill_from_json(bad);
    ADD_FAILURE() << "a shrinkage of 1.5 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shrinkage"), std::string::npos);
  }
  // The config's "covariance" (core/config/lfd.json leaves it out: the thesis's sample covariance).
  std::ifstream in(LFD_DEFAULT_CONFIG);
  nlohmann::json cj = nlohmann::json::parse(in);
  EXPECT_EQ(config_from_json(cj).learn.covariance, Covariance::sample);
  cj["covariance"] = "shrinkage";
  EXPECT_EQ(config_from_json(cj).learn.covariance, Covariance::shrinkage);
  cj["covariance"] = "ledoit";
  try {
    (void)config_from_json(cj);
    ADD_FAILURE() << "an unknown covariance was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ledoit"), std::string::npos);
    EXPECT_NE(std::string(e.accepted()).find("sample or shrinkage"), std::string::npos);
  }
}
