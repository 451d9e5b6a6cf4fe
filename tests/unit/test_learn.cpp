#include "learn_fixture.hpp"
#include "lfd/error.hpp"
#include "lfd/model_loop.hpp"

using namespace lfd;
using namespace lfd::test;

namespace {
struct LearnFixture : LearningTest {
  int idx(const std::string& n) const { return pool.index(n); }
  // Eq. 4.1 for a task space whose demonstrations all agree: only the weight prior is left, so
  // sigma_t = prior_std |phi_t| and p_t = p_max (1 - sigma_t / sigma_max).
  Eigen::VectorXd prior_only_precision(const Skill& s, TaskKind k) const {
    const Eigen::MatrixXd Phi = basis_matrix(s.basis, Eigen::VectorXd::LinSpaced(s.n_points, 0.0, 1.0));
    const KindParams& kp = s.precision_config.of(k);
    return (kp.p_max * (1.0 - kp.prior_std * Phi.rowwise().norm().array() / kp.sigma_max)).matrix();
  }
};
}  // namespace

TEST_F(LearnFixture, LearnsOneProMPPerTaskSpaceWithPrecisionOverTime) {
  const auto demos = drawing_demos(pool, 4);
  const Skill s = learn_skill(pool, demos, cfg.learn);
  ASSERT_EQ(s.promps.size(), size_t(pool.size()));
  EXPECT_EQ(s.precision.rows(), 1000);
  EXPECT_EQ(s.precision.cols(), pool.size());
  double mean = 0;
  for (const auto& d : demos) mean += d.duration / demos.size();
  EXPECT_NEAR(s.duration, mean, 1e-12);
  EXPECT_EQ(s.demonstrations, (std::vector<std::string>{"demo-1", "demo-2", "demo-3", "demo-4"}));
  EXPECT_GE(s.precision.minCoeff(), 0.0);
  EXPECT_LE(s.precision.maxCoeff(), 100.0);
  // The block moved between demonstrations: the hand's absolute position varies near the drawing,
  // the position relative to the target block varies less.
  const Eigen::MatrixXd sd = task_std(s);
  const int t_low = 500;  // about the drawing moment
  EXPECT_LT(sd(t_low, idx("right_hand.relative_position.blue_block")), sd(t_low, idx("right_hand.position")));
  EXPECT_LT(sd(t_low, idx("right_hand.relative_position.blue_block")), sd(t_low, idx("right_hand.relative_position.green_block")));
  // The left arm never moved: only the prior's spread, exactly eq. 4.1 with sigma = prior_std |phi|.
  EXPECT_LT((s.precision.col(idx("left_hand.position")) - prior_only_precision(s, TaskKind::position)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(LearnFixture, SingleDemonstrationGivesTheSameHighPrecisionEverywhere) {
  const Skill s = learn_skill(pool, drawing_demos(pool, 1), cfg.learn);
  // One demonstration has no spread: every task space gets p_max less the prior's share, exactly.
  for (const TaskSpace& ts : pool.spaces())
    EXPECT_LT((s.precision.col(idx(ts.name)) - prior_only_precision(s, ts.kind)).cwiseAbs().maxCoeff(), 1e-6) << ts.name;
  EXPECT_GT(s.precision.minCoeff(), 85.0);
}

TEST_F(LearnFixture, DtwAlignmentReducesTheSpreadOfDemonstrationsWithDifferentTiming) {
  SyntheticOptions opt;
  opt.path_jitter = 0.0;
  opt.timing_jitter = 0.3;
  // The same block position every time: only the timing differs.
  std::mt19937 rng(3);
  std::vector<Demonstration> demos;
  for (int k = 0; k < 5; ++k) {
    const Scene sc = drawing_scene(0.72, -0.2);
    demos.push_back(make_demonstration("d" + std::to_string(k), pr2(), pool,
                                       synthetic_drawing_samples(pr2(), sc, {0.66, -0.2, 0.6}, rng, opt), 1000));
  }
  LearnOptions with = cfg.learn, without = cfg.learn;
  without.align = false;
  const double a = task_std(learn_skill(pool, demos, with)).col(idx("right_hand.position")).mean();
  const double b = task_std(learn_skill(pool, demos, without)).col(idx("right_hand.position")).mean();
  EXPECT_LT(a, 0.35 * b) << "aligned " << a << " unaligned " << b;
}

TEST_F(LearnFixture, ImportanceLabelsSetPrecisionAndSurviveRelearning) {
  const auto demos = drawing_demos(pool, 3);
  Skill s = learn_skill(pool, demos, cfg.learn);
  const auto changed = set_importance(s, {"right_hand", TaskKind::position}, Importance::unimportant);
  EXPECT_EQ(changed, (std::vector<std::string>{"right_hand.position"}));
  set_importance(s, {"blue_block", std::nullopt}, Importance::very_important);
  set_importance(s, {"green_block", std::nullopt}, Importance::important);
  EXPECT_EQ(s.precision.col(idx("right_hand.position")).maxCoeff(), 0.0);
  EXPECT_GE(s.precision.col(idx("right_hand.relative_position.blue_block")).minCoeff(), 75.0 - 1e-9);
  EXPECT_GE(s.precision.col(idx("left_hand.alignment.green_block")).minCoeff(), 50.0 - 1e-9);
  const Skill again = learn_skill(pool, drawing_demos(pool, 4), cfg.learn, &s);
  EXPECT_EQ(again.importance, s.importance);
  EXPECT_EQ(again.precision.col(idx("right_hand.position")).maxCoeff(), 0.0);
}

TEST_F(LearnFixture, EachCorrectionCaseMovesThePrecisionTheRightWay) {
  const auto demos = drawing_demos(pool, 5);
  const Skill base = learn_skill(pool, demos, cfg.learn);
  const int tc = 400;
  const double t_cor = base.times()[tc];
  const Eigen::MatrixXd Phi = basis_matrix(base.basis, Eigen::VectorXd::Constant(1, double(tc) / 999));
  Eigen::VectorXd desired(pool.total_dim());
  for (const TaskSpace& ts : pool.spaces()) desired.segment(ts.offset, ts.dim) = promp_mean(base.promps[pool.index(ts.name)], Phi).row(0).transpose();
  const int i = idx("right_hand.position");
  auto run = [&](double d_stop, double d_pos) {
    Skill s = base;
    s.precision_config.of(TaskKind::position).sigma_max = 10.0;  // p close to p_max: decreases show clearly
    update_precision(s);
    const double before = s.precision(tc, i);
    Correction c;
    c.t = t_cor;
    c.desired = desired;
    c.stopped = desired;
    c.stopped.segment<3>(pool.spaces()[i].offset) += Eigen::Vector3d(d_stop, 0, 0);
    Eigen::VectorXd pos = desired;
    pos.segment<3>(pool.spaces()[i].offset) += Eigen::Vector3d(0, d_pos, 0);
    c.examples.push_back({pos, true});
    const auto verdict = add_correction(s, c);
    return std::make_tuple(verdict[i], before, s.precision(tc, i), s.precision(0, i));
  };
  {
    auto [v, before, after, far] = run(0.002, 0.002);  // no violation
    EXPECT_EQ(v, Violation::none);
    EXPECT_DOUBLE_EQ(after, before);
  }
  {
    auto [v, before, after, far] = run(0.002, 0.05);  // the correction violates it
    EXPECT_EQ(v, Violation::corrected);
    EXPECT_LT(after, before - 50);
  }
  {
    auto [v, before, after, far] = run(0.05, 0.002);  // the reproduction violated it
    EXPECT_EQ(v, Violation::demonstration);
    EXPECT_GE(after, before);
    EXPECT_DOUBLE_EQ(after, 100.0);  // +p_max, clamped
  }
  {
    auto [v, before, after, far] = run(0.05, 0.05);  // both
    EXPECT_EQ(v, Violation::both);
    EXPECT_LT(after, before - 50);
  }
  // An increase shows where the precision is below p_max.
  Skill s = base;
  s.precision_config.of(TaskKind::position).sigma_max = 0.05;
  update_precision(s);
  Correction c;
  c.t = t_cor;
  c.desired = desired;
  c.stopped = desired;
  c.stopped.segment<3>(pool.spaces()[i].offset) += Eigen::Vector3d(0.05, 0, 0);
  c.examples.push_back({desired, true});
  const double before = s.precision(tc, i);
  ASSERT_LT(before, 99.0);
  (void)add_correction(s, c);
  EXPECT_GT(s.precision(tc, i), before);
  Skill unlearned = empty_skill(pool, cfg.learn);
  EXPECT_THROW((void)add_correction(unlearned, c), Error);
}

TEST_F(LearnFixture, ReproductionStartsAtTheCurrentStateAndFollowsTheSkill) {
  const auto demos = drawing_demos(pool, 3);
  const Skill s = learn_skill(pool, demos, cfg.learn);
  ModelData data(pr2());
  PoolValues pv;
  Eigen::VectorXd q0 = synthetic_start_posture();
  q0[0] += 0.05;  // not exactly where the demonstrations started
  Scene scene = drawing_scene(0.70, -0.24);
  scene.erase("green_block");
  evaluate(pr2(), data, pool, q0, scene, nullptr, pv, false);
  const ReproductionPlan plan = plan_reproduction(s, pv.y, pv.available);
  for (const TaskSpace& ts : pool.spaces()) {
    if (!pv.available[pool.index(ts.name)]) {
      EXPECT_EQ(plan.precision.col(pool.index(ts.name)).maxCoeff(), 0.0) << ts.name;
      continue;
    }
    EXPECT_LE((plan.y.row(0).segment(ts.offset, ts.dim).transpose() - pv.y.segment(ts.offset, ts.dim)).norm(), 1e-6) << ts.name;
  }
  // Velocities are the time derivative of the positions.
  const double dt = plan.duration / 999;
  const Eigen::MatrixXd fd = (plan.y.middleRows(2, 996) - plan.y.middleRows(0, 996)) / (2 * dt);
  EXPECT_LT((fd - plan.yd.middleRows(1, 996)).cwiseAbs().maxCoeff(), 2e-3);
  ControlTargets tg;
  targets_at(plan, plan.duration * 0.5, tg);
  EXPECT_LT((tg.y - 0.5 * (plan.y.row(499) + plan.y.row(500)).transpose()).norm(), 1e-9);
  targets_at(plan, plan.duration + 3.0, tg);
  EXPECT_EQ(tg.y, plan.y.row(999).transpose());
  EXPECT_EQ(tg.yd.norm(), 0.0);
}

TEST_F(LearnFixture, BadInputIsRejected) {
  EXPECT_THROW((void)learn_skill(pool, {}, cfg.learn), Error);
  const TaskSpacePool other = TaskSpacePool::from_names({"right_hand.position"});
  const auto demos = drawing_demos(other, 1, 1, 100);
  EXPECT_THROW((void)learn_skill(pool, demos, cfg.learn), Error);
  const Skill s = empty_skill(pool, cfg.learn);
  EXPECT_THROW((void)plan_reproduction(s, Eigen::VectorXd::Zero(pool.total_dim()), std::vector<char>(pool.size(), 1)), Error);
}

// The planned path of a hand: its position-like task spaces' plans in the base frame, weighted by their
// precision row by row (exact values on a hand-made plan).
TEST(PlannedPath, IsThePrecisionWeightedMeanOfTheHandsPositionPlans) {
  Skill skill;
  skill.pool = TaskSpacePool::full({"blue_block"});
  const auto& spaces = skill.pool.spaces();
  const int pos = skill.pool.index("right_hand.position"), rel = skill.pool.index("right_hand.relative_position.blue_block"),
            orient = skill.pool.index("right_hand.orientation"), lrel = skill.pool.index("left_hand.relative_position.blue_block");
  ASSERT_GE(pos, 0);
  ASSERT_GE(rel, 0);
  ReproductionPlan plan;
  plan.times = Eigen::Vector3d(0.0, 0.5, 1.0);
  plan.y = Eigen::MatrixXd::Constant(3, skill.pool.total_dim(), 7.0);  // what is not a position is never read
  plan.precision = Eigen::MatrixXd::Zero(3, skill.pool.size());
  const Eigen::Vector3d p0(0.5, -0.2, 0.8), p1(0.6, -0.1, 0.7), q1(0.02, 0.0, 0.1);
  plan.y.row(0).segment<3>(spaces[pos].offset) = p0;
  plan.precision(0, pos) = 2;
  plan.precision(0, orient) = 100;  // not a position: no weight in the path
  plan.y.row(1).segment<3>(spaces[pos].offset) = p1;
  plan.y.row(1).segment<3>(spaces[rel].offset) = q1;
  plan.y.row(1).segment<3>(spaces[lrel].offset) = q1;
  plan.precision(1, pos) = 1;
  plan.precision(1, rel) = 3;
  plan.precision(1, lrel) = 0.5;
  // row 2: no precision anywhere: left out
  Eigen::Isometry3d block = Eigen::Isometry3d::Identity();
  block.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  block.translation() = Eigen::Vector3d(0.7, -0.3, 0.75);
  const auto paths = planned_hand_paths(skill.pool, plan, {{"blue_block", block}});
  const PlannedPath& right = paths[static_cast<int>(Hand::right)];
  ASSERT_EQ(right.points.size(), 2u);
  EXPECT_EQ(right.times, (std::vector<double>{0.0, 0.5}));
  EXPECT_LT((right.points[0] - p0).norm(), 1e-15);
  const Eigen::Vector3d in_base = block * q1;  // (0.7, -0.28, 0.85)
  EXPECT_LT((in_base - Eigen::Vector3d(0.7, -0.28, 0.85)).norm(), 1e-12);
  EXPECT_LT((right.points[1] - (p1 + 3 * in_base) / 4).norm(), 1e-15);
  const PlannedPath& left = paths[static_cast<int>(Hand::left)];
  ASSERT_EQ(left.points.size(), 1u) << "the left hand only where its relative position has precision";
  EXPECT_EQ(left.times[0], 0.5);
  EXPECT_LT((left.points[0] - in_base).norm(), 1e-15);
  // An object not in the scene: its relative position cannot be placed, the hand's own plan remains.
  const auto unseen = planned_hand_paths(skill.pool, plan, {});
  EXPECT_LT((unseen[0].points[1] - p1).norm(), 1e-15);
  EXPECT_TRUE(unseen[1].points.empty());
}

// Derivative alignment (DtwFeatures::derivatives): the same drawing motion towards two targets 12 cm
// apart (the start the same, the block moved with the target), the second on a known time warp
// w(t) = t + 0.08 sin(pi t). Matching the values weighs the 12 cm offset of every absolute and relative
// position against the timing and misses the warp; matching their rates of change recovers it.
TEST_F(LearnFixture, DerivativeAlignmentRecoversTheWarpOfTheSameMotionTowardsAnotherTarget) {
  const int n = 1000;
  const int hand = pool.spaces()[idx("right_hand.position")].offset, rel = pool.spaces()[idx("right_hand.relative_position.blue_block")].offset;
  const Eigen::Vector3d start(0.45, -0.35, 0.90);
  auto smooth = [](double u) { u = std::clamp(u, 0.0, 1.0); return u * u * (3 - 2 * u); };
  // Phase u in [0, 1]: approach above the target (to 0.4), down 5 cm (to 0.5), rest (to 0.6), up (to 0.7),
  // back to the start (to 1).
  auto path = [&](double u, const Eigen::Vector3d& target) -> Eigen::Vector3d {
    const Eigen::Vector3d above = target + Eigen::Vector3d(0, 0, 0.05);
    if (u < 0.4) return start + (above - start) * smooth(u / 0.4);
    if (u < 0.5) return above + (target - above) * smooth((u - 0.4) / 0.1);
    if (u < 0.6) return target;
    if (u < 0.7) return target + (above - target) * smooth((u - 0.6) / 0.1);
    return above + (start - above) * smooth((u - 0.7) / 0.3);
  };
  auto demo = [&](const std::string& id, const Eigen::Vector3d& target, auto warp) {
    const Eigen::Vector3d block = target + Eigen::Vector3d(0.06, 0, -0.08);  // the block beside its cell
    return values_demonstration(id, pool, n, 6.0, [&](int t, auto row) {
      const Eigen::Vector3d p = path(warp(t / (n - 1.0)), target);
      for (int d = 0; d < 3; ++d) {
        row[hand + d] = p[d];
        row[rel + d] = p[d] - block[d];
      }
    });
  };
  auto w = [](double t) { return t + 0.08 * std::sin(M_PI * t); };
  const std::vector<Demonstration> demos = {demo("a", Eigen::Vector3d(0.70, -0.20, 0.65), [](double t) { return t; }),
                                            demo("b", Eigen::Vector3d(0.78, -0.29, 0.65), w)};
  // The true warp: reference row i (its phase t_i) is demonstration b's row j with w(t_j) = t_i.
  auto expected = [&](int i) {
    double lo = 0, hi = 1;
    for (int k = 0; k < 60; ++k) (w(0.5 * (lo + hi)) < i / (n - 1.0) ? lo : hi) = 0.5 * (lo + hi);
    return 0.5 * (lo + hi) * (n - 1);
  };
  // The mean error over the rows, and the largest at the press's four events (u = 0.4, 0.5, 0.6, 0.7:
  // above the target, on the paper, lifting, above it again); within the rest on the paper and at the
  // still start and end any matching is as good as another.
  struct Errors { double mean = 0, events = 0; };
  auto errors = [&](DtwFeatures f) {
    DtwOptions o = cfg.learn.dtw;
    o.features = f;
    std::vector<Eigen::VectorXd> warps;
    (void)align_demonstrations(pool, demos, o, &warps);
    Errors e;
    for (int i = 0; i < n; ++i) e.mean += std::abs(warps[1][i] - expected(i)) / n;
    for (double u : {0.4, 0.5, 0.6, 0.7}) {
      const int i = static_cast<int>(std::lround(u * (n - 1)));
      e.events = std::max(e.events, std::abs(warps[1][i] - expected(i)));
    }
    std::printf("%s: mean warp error %.1f rows of 1000, at the press's events at most %.1f\n", dtw_features_name(f), e.mean, e.events);
    return e;
  };
  const Errors values = errors(DtwFeatures::values), derivatives = errors(DtwFeatures::derivatives);
  // Measured: values 23.3 mean, 43.6 at the events; derivatives 8.5 and 2.0.
  EXPECT_LT(derivatives.events, 5.0);
  EXPECT_GT(values.events, 25.0);
  EXPECT_LT(derivatives.mean, 10.0);
  EXPECT_GT(values.mean, 2 * derivatives.mean);
  EXPECT_EQ(dtw_features_from_name("derivatives"), DtwFeatures::derivatives);
  EXPECT_THROW((void)dtw_features_from_name("slopes"), Error);
}
