#include "fixture.hpp"
#include "lfd/controller.hpp"
#include "lfd/error.hpp"
#include "lfd/model_loop.hpp"
#include "lfd/synthetic.hpp"

using namespace lfd;
using lfd::test::pr2;

namespace {
struct ControllerFixture : ::testing::Test {
  const RobotModel& m = pr2();
  TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.position", "left_hand.position"});
  Eigen::VectorXd q0 = synthetic_start_posture();
  Eigen::Vector3d right0, left0;
  void SetUp() override {
    ModelData d(m);
    HandKinematics hk;
    hand_kinematics(m, d, Hand::right, q0, hk, false);
    right0 = hk.pose.translation();
    hand_kinematics(m, d, Hand::left, q0, hk, false);
    left0 = hk.pose.translation();
  }
  Eigen::Vector3d hand(const Eigen::VectorXd& q, Hand h) {
    ModelData d(m);
    HandKinematics hk;
    hand_kinematics(m, d, h, q, hk, false);
    return hk.pose.translation();
  }
  ControlTargets targets(const Eigen::Vector3d& r, const Eigen::Vector3d& l, double pr, double pl) {
    ControlTargets t;
    t.y.resize(6);
    t.y << r, l;
    t.yd.setZero(6);
    t.ydd.setZero(6);
    t.precision = Eigen::Vector2d(pr, pl);
    return t;
  }
};
}  // namespace

TEST_F(ControllerFixture, DrivesOneTaskSpaceToItsTargetAndIgnoresAZeroPrecisionOne) {
  const Eigen::Vector3d goal = right0 + Eigen::Vector3d(0.10, 0.06, -0.12);
  const Eigen::Vector3d decoy = left0 + Eigen::Vector3d(0.3, 0.2, -0.3);
  const ControlTargets tg = targets(goal, decoy, 100.0, 0.0);
  const ModelLoopResult r = run_model_loop(m, pool, {}, ControllerConfig{}, q0, 3.0, [&](double, ControlTargets& t) { t = tg; });
  const Eigen::VectorXd qf = r.q.bottomRows(1).transpose();
  EXPECT_LT((hand(qf, Hand::right) - goal).norm(), 1e-3);
  // The left hand had a target with precision 0: it stays where it was (held by the regulariser).
  EXPECT_LT((hand(qf, Hand::left) - left0).norm(), 5e-3);
  EXPECT_TRUE(r.limits_respected);
  // And with precision on the left hand, it goes there too.
  const ControlTargets both = targets(goal, left0 + Eigen::Vector3d(0.05, -0.05, -0.05), 100.0, 100.0);
  const ModelLoopResult r2 = run_model_loop(m, pool, {}, ControllerConfig{}, q0, 3.0, [&](double, ControlTargets& t) { t = both; });
  EXPECT_LT((hand(r2.q.bottomRows(1).transpose(), Hand::left) - both.y.tail<3>()).norm(), 1e-3);
}

TEST_F(ControllerFixture, NeverExceedsAJointLimitWhateverTheTargetAsks) {
  // Unreachable targets: straight out (elbow and wrist at their 0 limits) and far above and behind.
  for (const Eigen::Vector3d& goal : {Eigen::Vector3d(1.2, -0.188, 0.79), Eigen::Vector3d(-0.3, -0.9, 1.6)}) {
    ControllerConfig cfg;
    cfg.kp = 400;
    const ControlTargets tg = targets(goal, left0 + Eigen::Vector3d(0.6, 0.6, 0.6), 100.0, 100.0);
    const ModelLoopResult r = run_model_loop(m, pool, {}, cfg, q0, 3.0, [&](double, ControlTargets& t) { t = tg; });
    EXPECT_TRUE(r.limits_respected);
    for (int i = 0; i < RobotModel::kNq; ++i) {
      const JointLimits& L = m.limits()[i];
      if (L.continuous) continue;
      EXPECT_GE(r.q.col(i).minCoeff(), L.lower) << m.joint_names()[i];
      EXPECT_LE(r.q.col(i).maxCoeff(), L.upper) << m.joint_names()[i];
    }
    // Velocities (finite differences of the trajectory) within the URDF limits.
    const Eigen::MatrixXd v = (r.q.bottomRows(r.q.rows() - 1) - r.q.topRows(r.q.rows() - 1)) / cfg.dt;
    for (int i = 0; i < RobotModel::kNq; ++i) EXPECT_LE(v.col(i).cwiseAbs().maxCoeff(), m.limits()[i].velocity * (1 + 1e-4)) << "ratio-1 " << v.col(i).cwiseAbs().maxCoeff() / m.limits()[i].velocity - 1;
    // The elbow reached its bound region rather than stopping far away: the limit is what held it.
    if (goal.x() > 1.0) {
      EXPECT_GT(r.q.col(3).maxCoeff(), -0.05);
    }
  }
}

TEST_F(ControllerFixture, TorquesStayWithinEffortLimits) {
  ControllerConfig cfg;
  cfg.kp = 1e5;
  cfg.kd = 600;
  Controller ctl(m, pool, cfg);
  const ControlTargets tg = targets(right0 + Eigen::Vector3d(0.3, 0.3, 0.3), left0 - Eigen::Vector3d(0.3, 0.3, 0.3), 100, 100);
  const ControlOutput& out = ctl.step(q0, Eigen::VectorXd::Zero(16), {}, tg);
  EXPECT_GT(out.limited, 0);
  for (int i = 0; i < RobotModel::kNq; ++i) EXPECT_LE(std::abs(out.tau[i]), m.limits()[i].effort + 1e-9);
}

TEST_F(ControllerFixture, HoldsStillWithNoTaskAndGravityCompensates) {
  Controller ctl(m, pool, {});
  const ControlTargets tg = targets(right0, left0, 0.0, 0.0);
  const ControlOutput& out = ctl.step(q0, Eigen::VectorXd::Zero(16), {}, tg);
  EXPECT_LT(out.qdd.norm(), 1e-9);
  // The counterbalance carries gravity: no motor torque is needed to hold still.
  EXPECT_LT(out.tau.norm(), 1e-9);
  // Without a counterbalance the controller commands exactly the gravity torques (where within effort).
  ControllerConfig bare;
  bare.counterbalance = 0.0;
  Controller ctl0(m, pool, bare);
  const ControlOutput& out0 = ctl0.step(q0, Eigen::VectorXd::Zero(16), {}, tg);
  for (int i = 0; i < RobotModel::kNq; ++i) EXPECT_LE(std::abs(out0.tau[i]), m.limits()[i].effort + 1e-9);
  EXPECT_NEAR(out0.tau[1], -30.0, 1e-6);  // shoulder lift: 33 Nm of gravity, the motor gives its 30
  EXPECT_GT(out0.limited, 0);
}

TEST_F(ControllerFixture, AccelerationBoundsBrakeBeforePositionLimits) {
  Controller ctl(m, pool, {});
  Eigen::VectorXd q = q0, qd = Eigen::VectorXd::Zero(16), lo, hi;
  q[3] = -0.011;  // elbow 1 mm before the 10 mm margin, moving toward its limit at 1 rad/s
  qd[3] = 1.0;
  ctl.acceleration_bounds(q, qd, lo, hi);
  // One millimetre left: the next velocity may be at most sqrt(2 a d) = 0.141 rad/s.
  EXPECT_NEAR(hi[3], (std::sqrt(2 * 10.0 * 0.001) - 1.0) / 0.001, 1e-9);
  // Braking beats the acceleration cap: the bound is exact, both sides.
  EXPECT_NEAR(lo[3], hi[3], 1e-12);
  // Far from the limits the cap and the velocity limits bound the acceleration.
  q[3] = -1.0;
  qd[3] = 3.29;
  ctl.acceleration_bounds(q, qd, lo, hi);
  EXPECT_NEAR(hi[3], (3.3 - 3.29) / 0.001, 1e-6);
  EXPECT_NEAR(lo[3], -ControllerConfig{}.max_accel, 1e-12);
  EXPECT_THROW((void)ctl.step(Eigen::VectorXd::Zero(3), qd, {}, targets(right0, left0, 0, 0)), Error);
}

// The bounded problem's solution is its optimum: at states where the acceleration box, a position
// limit and the motors' effort limits bind, the output meets the Karush-Kuhn-Tucker conditions of
//   min 1/2 x^T A x - b^T x  s.t.  lo <= x <= hi,  -effort <= M x + h <= effort,
// A = w M + sum_i p_i J_i^T J_i and b = w M qdd_reg + sum_i p_i J_i^T a_i rebuilt here from the model's
// public parts (at rest, so J-dot qd = 0): feasible, and A x - b = -G^T lambda with lambda >= 0 on the
// constraints that hold with equality (least squares, its residual relative to |A x - b|).
TEST_F(ControllerFixture, TheBoundedSolutionMeetsTheKktConditions) {
  const int n = RobotModel::kNq;
  struct Case {
    const char* what;
    double kp;
    Eigen::Vector3d right, left;
    int elbow_at_limit;  // -1: no joint moved; else the joint put at its upper limit minus the margin
  };
  const std::vector<Case> cases = {
      {"the acceleration box", 400, right0 + Eigen::Vector3d(0.06, -0.04, 0.04), left0 + Eigen::Vector3d(-0.04, 0.06, -0.04), -1},
      {"the effort limits", 1e5, right0 + Eigen::Vector3d(0.3, 0.3, 0.3), left0 - Eigen::Vector3d(0.3, 0.3, 0.3), -1},
      {"the elbow's position limit", 800, right0 + Eigen::Vector3d(0.5, 0.0, 0.0), left0, 3},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    ControllerConfig cfg;
    cfg.kp = c.kp;
    Eigen::VectorXd q = q0;
    if (c.elbow_at_limit >= 0) q[c.elbow_at_limit] = m.limits()[c.elbow_at_limit].upper - cfg.limit_margin;
    const Eigen::VectorXd qd = Eigen::VectorXd::Zero(n);
    Controller ctl(m, pool, cfg);
    const ControlTargets tg = targets(c.right, c.left, 100, 60);
    const ControlOutput out = ctl.step(q, qd, {}, tg);
    const Eigen::VectorXd& x = out.qdd;
    ASSERT_GT(out.limited, 0) << "the case binds no bound";
    // The problem, rebuilt.
    ModelData d(m);
    Eigen::MatrixXd M;
    Eigen::VectorXd h, G;
    dynamics(m, d, q, qd, M, h);
    gravity(m, d, q, G);
    h -= cfg.counterbalance * G;  // qd = 0: no damping torque
    PoolValues v;
    evaluate(m, d, pool, q, {}, &tg.y, v, true);
    Eigen::MatrixXd A = cfg.regulariser * M;
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);  // qdd_reg = -joint_damping qd = 0
    for (int i = 0; i < pool.size(); ++i) {
      const TaskSpace& ts = pool.spaces()[i];
      const Eigen::MatrixXd J = v.J.middleRows(ts.offset, ts.dim);
      const Eigen::VectorXd a = cfg.kp * (tg.y.segment(ts.offset, ts.dim) - v.y.segment(ts.offset, ts.dim));
      A += tg.precision[i] * J.transpose() * J;
      b += tg.precision[i] * J.transpose() * a;
    }
    Eigen::VectorXd lo, hi;
    ctl.acceleration_bounds(q, qd, lo, hi);
    // Feasible, and which constraints are active (g_k^T x = r_k).
    const Eigen::VectorXd tau = M * x + h;
    std::vector<Eigen::VectorXd> rows;
    const double tol = 1e-7;
    for (int i = 0; i < n; ++i) {
      const double e = m.limits()[i].effort;
      EXPECT_GE(x[i], lo[i] - tol * (1 + std::abs(lo[i]))) << m.joint_names()[i];
      EXPECT_LE(x[i], hi[i] + tol * (1 + std::abs(hi[i]))) << m.joint_names()[i];
      EXPECT_LE(std::abs(tau[i]), e * (1 + 1e-9)) << m.joint_names()[i];
      EXPECT_NEAR(out.tau[i], tau[i], 1e-9 * (1 + e)) << "the torques are the ones that produce qdd";
      const Eigen::VectorXd unit = Eigen::VectorXd::Unit(n, i);
      if (std::abs(x[i] - lo[i]) <= tol * (1 + std::abs(lo[i]))) rows.push_back(-unit);
      if (std::abs(x[i] - hi[i]) <= tol * (1 + std::abs(hi[i]))) rows.push_back(unit);
      if (std::abs(tau[i] + e) <= tol * (1 + e)) rows.push_back(-M.row(i).transpose());
      if (std::abs(tau[i] - e) <= tol * (1 + e)) rows.push_back(M.row(i).transpose());
    }
    ASSERT_FALSE(rows.empty()) << "no constraint holds with equality";
    Eigen::MatrixXd Gt(n, static_cast<int>(rows.size()));
    for (size_t k = 0; k < rows.size(); ++k) Gt.col(static_cast<int>(k)) = rows[k];
    const Eigen::VectorXd grad = A * x - b;
    const Eigen::VectorXd lambda = Gt.completeOrthogonalDecomposition().solve(-grad);
    EXPECT_LT((Gt * lambda + grad).norm(), 1e-6 * (1 + grad.norm())) << "stationarity";
    EXPECT_GE(lambda.minCoeff(), -1e-6 * (1 + lambda.cwiseAbs().maxCoeff())) << "a multiplier of the wrong sign: the bound is not what held x";
    // And the unconstrained optimum is not feasible (else the bounds would not be active).
    const Eigen::VectorXd free = A.ldlt().solve(b);
    EXPECT_GT((free - x).norm(), 1e-3) << "the bounds changed the answer";
    std::printf("%s: %zu active constraints, |grad| %.3g, stationarity residual %.2g\n", c.what, rows.size(), grad.norm(), (Gt * lambda + grad).norm());
  }
}
