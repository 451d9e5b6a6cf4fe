#include "fixture.hpp"
#include "lfd/error.hpp"

using namespace lfd;
using lfd::test::pr2;

TEST(TaskSpacePool, FullPoolNamesAndDimensions) {
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  ASSERT_EQ(pool.size(), 14);
  EXPECT_EQ(pool.total_dim(), 2 * (3 + 4 + 1 + 2 * (3 + 3)));
  EXPECT_EQ(pool.spaces()[0].name, "right_hand.position");
  EXPECT_EQ(pool.spaces()[1].name, "right_hand.orientation");
  EXPECT_EQ(pool.spaces()[2].name, "right_hand.gripper");
  EXPECT_EQ(pool.spaces()[3].name, "right_hand.relative_position.blue_block");
  EXPECT_EQ(pool.spaces()[4].name, "right_hand.alignment.blue_block");
  EXPECT_EQ(pool.index("left_hand.alignment.green_block"), 13);
  EXPECT_EQ(pool.objects(), (std::vector<std::string>{"blue_block", "green_block"}));
  const TaskSpacePool again = TaskSpacePool::from_names(pool.names());
  EXPECT_EQ(again.names(), pool.names());
  EXPECT_EQ(again.total_dim(), pool.total_dim());
}

TEST(TaskSpacePool, BadNamesAreRejectedWithTheReason) {
  EXPECT_THROW((void)TaskSpacePool::from_names({"right_hand"}), Error);
  EXPECT_THROW((void)TaskSpacePool::from_names({"middle_hand.position"}), Error);
  EXPECT_THROW((void)TaskSpacePool::from_names({"right_hand.velocity"}), Error);
  EXPECT_THROW((void)TaskSpacePool::from_names({"right_hand.position.blue_block"}), Error);
  EXPECT_THROW((void)TaskSpacePool::from_names({"right_hand.alignment"}), Error);
  EXPECT_THROW((void)TaskSpacePool::from_names({"right_hand.position", "right_hand.position"}), Error);
  try {
    (void)TaskSpacePool::from_names({"right_hand.alignment"});
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs an object"), std::string::npos);
    EXPECT_NE(e.accepted().find("relative_position"), std::string::npos);
  }
}

TEST(TaskSpace, ValuesAtZeroPose) {
  const RobotModel& m = pr2();
  ModelData d(m);
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block"});
  const Scene scene = {{"blue_block", lfd::test::pose(0.70, -0.20, 0.60)}};
  PoolValues pv;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(16);
  q[14] = 0.04;
  evaluate(m, d, pool, q, scene, nullptr, pv, false);
  const auto& s = pool.spaces();
  EXPECT_NEAR((pv.y.segment<3>(s[0].offset) - Eigen::Vector3d(0.951, -0.188, 0.790675)).norm(), 0, 1e-6);
  EXPECT_NEAR((pv.y.segment<4>(s[1].offset) - Eigen::Vector4d(1, 0, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(pv.y[s[2].offset], 0.04, 1e-15);
  EXPECT_NEAR((pv.y.segment<3>(s[3].offset) - Eigen::Vector3d(0.251, 0.012, 0.190675)).norm(), 0, 1e-6);
  EXPECT_NEAR((pv.y.segment<3>(s[4].offset) - Eigen::Vector3d(1, 1, 1)).norm(), 0, 1e-12);
}

// Every task map's Jacobian against central finite differences, <= 1e-6.
TEST(TaskSpace, EveryJacobianMatchesCentralDifferences) {
  const RobotModel& m = pr2();
  ModelData d(m);
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  const Scene scene = lfd::test::two_blocks();
  std::mt19937 rng(11);
  for (int trial = 0; trial < 8; ++trial) {
    const Eigen::VectorXd q = lfd::test::random_q(rng);
    PoolValues pv, pp, pm;
    evaluate(m, d, pool, q, scene, nullptr, pv, true);
    const double eps = 1e-6;
    for (int j = 0; j < RobotModel::kNq; ++j) {
      Eigen::VectorXd qp = q, qm = q;
      qp[j] += eps;
      qm[j] -= eps;
      evaluate(m, d, pool, qp, scene, &pv.y, pp, false);
      evaluate(m, d, pool, qm, scene, &pv.y, pm, false);
      const Eigen::VectorXd fd = (pp.y - pm.y) / (2 * eps);
      for (const TaskSpace& ts : pool.spaces()) {
        const double err = (fd.segment(ts.offset, ts.dim) - pv.J.col(j).segment(ts.offset, ts.dim)).cwiseAbs().maxCoeff();
        EXPECT_LE(err, 1e-6) << ts.name << " joint " << j << " trial " << trial;
      }
    }
  }
}

TEST(TaskSpace, QuaternionSignFollowsTheReference) {
  const RobotModel& m = pr2();
  ModelData d(m);
  const TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.orientation"});
  PoolValues pv, flipped;
  std::mt19937 rng(2);
  const Eigen::VectorXd q = lfd::test::random_q(rng);
  evaluate(m, d, pool, q, {}, nullptr, pv, true);
  EXPECT_GE(pv.y[0], 0.0);
  EXPECT_NEAR(pv.y.norm(), 1.0, 1e-12);
  const Eigen::VectorXd ref = -pv.y;
  evaluate(m, d, pool, q, {}, &ref, flipped, true);
  EXPECT_TRUE(flipped.y.isApprox(-pv.y, 1e-12));
  EXPECT_TRUE(flipped.J.isApprox(-pv.J, 1e-12));
  const TaskSpace& ts = pool.spaces()[0];
  EXPECT_NEAR(task_distance(ts, pv.y, flipped.y), 0.0, 1e-12);
}

TEST(TaskSpace, MissingObjectMarksItsTaskSpacesUnavailable) {
  const RobotModel& m = pr2();
  ModelData d(m);
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  Scene scene = lfd::test::two_blocks();
  scene.erase("green_block");
  PoolValues pv;
  evaluate(m, d, pool, Eigen::VectorXd::Zero(16), scene, nullptr, pv, true);
  for (int i = 0; i < pool.size(); ++i) {
    const bool green = pool.spaces()[i].object == "green_block";
    EXPECT_EQ(pv.available[i], green ? 0 : 1) << pool.spaces()[i].name;
    if (green) {
      EXPECT_TRUE(pv.J.middleRows(pool.spaces()[i].offset, pool.spaces()[i].dim).isZero());
    }
  }
}
