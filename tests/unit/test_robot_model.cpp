#include <fstream>
#include <regex>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "fixture.hpp"
#include "lfd/error.hpp"

using namespace lfd;
using lfd::test::pr2;

namespace {
std::string read(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
}  // namespace

TEST(RobotModel, LoadsProjectUrdfWithSixteenJoints) {
  const RobotModel& m = pr2();
  ASSERT_EQ(m.joint_names().size(), 16u);
  EXPECT_EQ(m.joint_names()[0], "r_shoulder_pan_joint");
  EXPECT_EQ(m.joint_names()[13], "l_wrist_roll_joint");
  EXPECT_EQ(m.joint_names()[14], "r_gripper_joint");
  EXPECT_EQ(m.base_frame(), "base_footprint");
  EXPECT_EQ(m.arm_chain(Hand::right).getNrOfJoints(), 7u);
  // Limits from PR2_FACTS.md §1.3.
  EXPECT_NEAR(m.limits()[0].lower, -2.2854, 1e-9);
  EXPECT_NEAR(m.limits()[0].upper, 0.7146, 1e-9);
  EXPECT_NEAR(m.limits()[7].lower, -0.7146, 1e-9);
  EXPECT_TRUE(m.limits()[4].continuous);
  EXPECT_NEAR(m.limits()[3].velocity, 3.3, 1e-9);
  EXPECT_NEAR(m.limits()[5].effort, 10, 1e-9);
  EXPECT_NEAR(m.limits()[14].upper, 0.09, 1e-9);
}

TEST(RobotModel, ToolFramesAtZeroMatchPr2Facts) {
  const RobotModel& m = pr2();
  ModelData d(m);
  HandKinematics hk;
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(RobotModel::kNq);
  hand_kinematics(m, d, Hand::right, q, hk);
  EXPECT_NEAR(hk.pose.translation().x(), 0.951, 1e-3);
  EXPECT_NEAR(hk.pose.translation().y(), -0.188, 1e-3);
  EXPECT_NEAR(hk.pose.translation().z(), 0.7907, 1e-3);
  EXPECT_TRUE(hk.pose.linear().isIdentity(1e-12));
  hand_kinematics(m, d, Hand::left, q, hk);
  EXPECT_NEAR(hk.pose.translation().x(), 0.951, 1e-3);
  EXPECT_NEAR(hk.pose.translation().y(), 0.188, 1e-3);
  EXPECT_NEAR(hk.pose.translation().z(), 0.7907, 1e-3);
  d.set_torso(0.2);
  hand_kinematics(m, d, Hand::right, q, hk);
  EXPECT_NEAR(hk.pose.translation().z(), 0.9907, 1e-3);
}

TEST(RobotModel, JacobianMatchesFiniteDifferences) {
  const RobotModel& m = pr2();
  ModelData d(m);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = lfd::test::random_q(rng);
    for (Hand h : {Hand::right, Hand::left}) {
      HandKinematics hk, hp, hm;
      hand_kinematics(m, d, h, q, hk);
      const double eps = 1e-6;
      for (int j = 0; j < 7; ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[RobotModel::arm_offset(h) + j] += eps;
        qm[RobotModel::arm_offset(h) + j] -= eps;
        hand_kinematics(m, d, h, qp, hp, false);
        hand_kinematics(m, d, h, qm, hm, false);
        const Eigen::Vector3d v = (hp.pose.translation() - hm.pose.translation()) / (2 * eps);
        const Eigen::Vector3d w = rotation_log(hp.pose.linear() * hm.pose.linear().transpose()) / (2 * eps);
        EXPECT_LT((v - hk.jacobian.col(j).head<3>()).norm(), 1e-6);
        EXPECT_LT((w - hk.jacobian.col(j).tail<3>()).norm(), 1e-6);
      }
    }
  }
}

// hand_kinematics composes the chain once and builds the Jacobian from the joints' axes: the same pose
// as KDL's FK solver bit for bit, the same Jacobian as KDL's ChainJntToJacSolver to 1e-12, for both
// arms at random postures and with the torso raised.
TEST(RobotModel, HandKinematicsAreKdlsSolversInOnePass) {
  const RobotModel& m = pr2();
  ModelData d(m);
  d.set_torso(0.15);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = lfd::test::random_q(rng);
    for (Hand h : {Hand::right, Hand::left}) {
      KDL::Chain chain = m.arm_chain(h);
      KDL::ChainFkSolverPos_recursive fk(chain);
      KDL::ChainJntToJacSolver jac(chain);
      KDL::JntArray qa(7);
      for (int j = 0; j < 7; ++j) qa(j) = q[RobotModel::arm_offset(h) + j];
      KDL::Frame f;
      KDL::Jacobian J(7);
      fk.JntToCart(qa, f);
      jac.JntToJac(qa, J);
      HandKinematics hk;
      hand_kinematics(m, d, h, q, hk);
      const Eigen::Isometry3d T = d.base_to_torso().inverse() * hk.pose;
      const Eigen::Matrix3d R = d.base_to_torso().linear();
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(T.translation()[r], f.p(r), 1e-15);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(T.linear()(r, c), f.M(r, c), 1e-15);
      }
      const Eigen::Matrix<double, 6, 7> kdl = J.data;
      EXPECT_LT((R.transpose() * hk.jacobian.topRows<3>() - kdl.topRows<3>()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((R.transpose() * hk.jacobian.bottomRows<3>() - kdl.bottomRows<3>()).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

// The chains the model's own dynamics use (the arms to their tool frames) and those of the world's
// counterbalance (to the finger links, the prismatic gap joint included).
std::vector<KDL::Chain> dynamics_chains(const RobotModel& m) {
  std::vector<KDL::Chain> chains = {m.arm_chain(Hand::right), m.arm_chain(Hand::left)};
  for (const char* finger : {"r_gripper_l_finger_tip_link", "l_gripper_l_finger_tip_link"}) {
    KDL::Chain c;
    if (!m.tree().getChain("torso_lift_link", finger, c)) throw lfd::Error(std::string("no chain to ") + finger);
    chains.push_back(c);
  }
  return chains;
}

// chain_gravity is KDL's JntToGravity, faster: the arms' chains and the world's chains to the finger
// links (the gap joint, prismatic, included), at random postures, to 1e-12 relative.
TEST(RobotModel, ChainGravityIsKdlsJntToGravity) {
  const RobotModel& m = pr2();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  const std::vector<KDL::Chain> chains = dynamics_chains(m);
  for (const auto& chain : chains) {
    const unsigned n = chain.getNrOfJoints();
    KDL::ChainDynParam dyn(chain, KDL::Vector(0.3, -0.2, -9.81));
    for (int trial = 0; trial < 20; ++trial) {
      KDL::JntArray q(n), kdl(n), ours(n);
      for (unsigned j = 0; j < n; ++j) q(j) = u(rng) * (j == 7 ? 0.01 : 1.0);
      dyn.JntToGravity(q, kdl);
      chain_gravity(chain, q, Eigen::Vector3d(0.3, -0.2, -9.81), ours);
      EXPECT_LT((ours.data - kdl.data).cwiseAbs().maxCoeff(), 1e-12 * (1 + kdl.data.cwiseAbs().maxCoeff())) << "chain of " << n << " joints";
    }
  }
  KDL::JntArray wrong(3), tau(7);
  EXPECT_THROW(chain_gravity(m.arm_chain(Hand::right), wrong, Eigen::Vector3d(0, 0, -9.81), tau), lfd::Error);
}

// chain_dynamics is KDL's JntToMass and RNE (qdd = 0) in one pass out and one back: the arms' chains and
// the chains to the finger links, random postures and velocities, a tilted gravity, to 1e-10 relative.
TEST(RobotModel, ChainDynamicsIsKdlsMassMatrixAndRne) {
  const RobotModel& m = pr2();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  const std::vector<KDL::Chain> chains = dynamics_chains(m);
  const KDL::Vector g(0.4, 0.1, -9.81);
  for (const auto& chain : chains) {
    const unsigned n = chain.getNrOfJoints();
    KDL::ChainDynParam dyn(chain, g);
    KDL::ChainIdSolver_RNE rne(chain, g);
    for (int trial = 0; trial < 20; ++trial) {
      KDL::JntArray q(n), qd(n), zero(n), tau(n);
      for (unsigned j = 0; j < n; ++j) {
        q(j) = u(rng) * (j == 7 ? 0.01 : 1.0);
        qd(j) = u(rng);
      }
      KDL::JntSpaceInertiaMatrix mass(n);
      dyn.JntToMass(q, mass);
      KDL::Wrenches none(chain.getNrOfSegments(), KDL::Wrench::Zero());
      ASSERT_GE(rne.CartToJnt(q, qd, zero, none, tau), 0);
      Eigen::MatrixXd M(n, n);
      Eigen::VectorXd h(n);
      chain_dynamics(chain, q, qd, Eigen::Vector3d(g.x(), g.y(), g.z()), M, h);
      EXPECT_LT((M - mass.data).cwiseAbs().maxCoeff(), 1e-10 * (1 + mass.data.cwiseAbs().maxCoeff())) << n << " joints";
      EXPECT_LT((h - tau.data).cwiseAbs().maxCoeff(), 1e-10 * (1 + tau.data.cwiseAbs().maxCoeff())) << n << " joints";
    }
  }
}

TEST(RobotModel, MassMatrixAndBiasAgreeWithInverseDynamicsTwoWays) {
  const RobotModel& m = pr2();
  ModelData d(m);
  std::mt19937 rng(5);
  const Eigen::VectorXd q = lfd::test::random_q(rng);
  Eigen::MatrixXd M;
  Eigen::VectorXd h0, hv;
  dynamics(m, d, q, Eigen::VectorXd::Zero(16), M, h0);
  EXPECT_TRUE(M.isApprox(M.transpose(), 1e-12));
  EXPECT_GT(M.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff(), 0.0);
  // Gravity from the RNE (h at qd = 0) equals KDL's ChainDynParam gravity.
  KDL::ChainDynParam dyn(m.arm_chain(Hand::right), KDL::Vector(0, 0, -9.81));
  KDL::JntArray kq(7), g(7), cor(7), kqd(7);
  for (int i = 0; i < 7; ++i) kq(i) = q[i];
  dyn.JntToGravity(kq, g);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(h0[i], g(i), 1e-9);
  // Gravity is the gradient of the potential energy: the shoulder pan axis is vertical, so no gravity torque.
  EXPECT_NEAR(h0[0], 0.0, 1e-9);
  EXPECT_NEAR(h0[7], 0.0, 1e-9);
  // Velocity terms: h(q, qd) - h(q, 0) equals KDL's Coriolis vector.
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(16);
  for (int i = 0; i < 7; ++i) qd[i] = kqd(i) = 0.3 * (i + 1) - 1.0;
  dynamics(m, d, q, qd, M, hv);
  dyn.JntToCoriolis(kq, kqd, cor);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(hv[i] - h0[i], cor(i), 1e-9);
  // Kinetic energy 1/2 qd^T M qd is positive; the gripper masses sit on the diagonal.
  EXPECT_GT(qd.dot(M * qd), 0.0);
  EXPECT_NEAR(M(14, 14), m.gripper_mass(Hand::right), 1e-12);
}

TEST(RobotModel, RealRobotDescriptionStyleLoads) {
  // The real PR2 gripper: passive finger joints (mimic) and the gap joint under the right finger tip,
  // plus links the project's URDF does not have; the tool chain is unchanged.
  std::string xml = read(LFD_DEFAULT_URDF);
  for (const char* p : {"r", "l"}) {
    const std::string s(p);
    const std::string gap_old = "<joint name=\"" + s + "_gripper_joint\" type=\"prismatic\">";
    const auto pos = xml.find(gap_old);
    ASSERT_NE(pos, std::string::npos);
    const auto end = xml.find("</joint>", pos) + 8;
    const std::string real =
        "<link name=\"" + s + "_gripper_r_finger_link\"><inertial><mass value=\"0.17389\"/><origin xyz=\"0.03576 -0.01736 -0.00095\"/>"
        "<inertia ixx=\"7.7e-05\" ixy=\"0\" ixz=\"0\" iyy=\"0.000197\" iyz=\"0\" izz=\"0.000181\"/></inertial></link>"
        "<joint name=\"" + s + "_gripper_r_finger_joint\" type=\"revolute\"><parent link=\"" + s + "_gripper_palm_link\"/>"
        "<child link=\"" + s + "_gripper_r_finger_link\"/><origin xyz=\"0.07691 -0.01 0\"/><axis xyz=\"0 0 -1\"/>"
        "<limit lower=\"0\" upper=\"0.548\" effort=\"1000\" velocity=\"0.5\"/><mimic joint=\"" + s + "_gripper_l_finger_joint\"/></joint>"
        "<link name=\"" + s + "_gripper_l_finger_link\"/>"
        "<joint name=\"" + s + "_gripper_l_finger_joint\" type=\"revolute\"><parent link=\"" + s + "_gripper_palm_link\"/>"
        "<child link=\"" + s + "_gripper_l_finger_link\"/><origin xyz=\"0.07691 0.01 0\"/><axis xyz=\"0 0 1\"/>"
        "<limit lower=\"0\" upper=\"0.548\" effort=\"1000\" velocity=\"0.5\"/></joint>"
        "<link name=\"" + s + "_gripper_r_finger_tip_link\"/>"
        "<joint name=\"" + s + "_gripper_r_finger_tip_joint\" type=\"revolute\"><parent link=\"" + s + "_gripper_r_finger_link\"/>"
        "<child link=\"" + s + "_gripper_r_finger_tip_link\"/><origin xyz=\"0.09137 -0.00495 0\"/><axis xyz=\"0 0 1\"/>"
        "<limit lower=\"0\" upper=\"0.548\" effort=\"1000\" velocity=\"0.5\"/><mimic joint=\"" + s + "_gripper_l_finger_joint\"/></joint>"
        "<joint name=\"" + s + "_gripper_joint\" type=\"prismatic\"><parent link=\"" + s + "_gripper_r_finger_tip_link\"/>"
        "<child link=\"" + s + "_gripper_l_finger_tip_link\"/><origin xyz=\"0 0 0\"/><axis xyz=\"0 1 0\"/>"
        "<limit lower=\"0\" upper=\"0.09\" effort=\"1000\" velocity=\"0.2\"/></joint>";
    xml.replace(pos, end - pos, real);
  }
  xml.replace(xml.find("</robot>"), 8, "<link name=\"base_laser_link\"/><joint name=\"base_laser_joint\" type=\"fixed\">"
              "<parent link=\"base_link\"/><child link=\"base_laser_link\"/><origin xyz=\"0.275 0 0.252\"/></joint></robot>");
  const RobotModel m = RobotModel::from_urdf_string(xml);
  ModelData d(m);
  HandKinematics hk;
  hand_kinematics(m, d, Hand::right, Eigen::VectorXd::Zero(16), hk);
  EXPECT_NEAR(hk.pose.translation().x(), 0.951, 1e-3);
  EXPECT_EQ(m.joint_index("l_gripper_joint"), 15);
}

TEST(RobotModel, UrdfWithoutPr2JointsGetsClearError) {
  std::string xml = read(LFD_DEFAULT_URDF);
  xml = std::regex_replace(xml, std::regex("r_elbow_flex_joint"), "r_elbow_joint_renamed");
  try {
    (void)RobotModel::from_urdf_string(xml);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("r_elbow_flex_joint"), std::string::npos) << e.what();
    EXPECT_NE(e.accepted().find("torso_lift_joint"), std::string::npos);
  }
  try {
    (void)RobotModel::from_urdf_string("<robot name=\"x\"><link name=\"a\"/></robot>");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("torso_lift_link"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)RobotModel::from_urdf_string("<robot name="), Error);
  EXPECT_THROW((void)RobotModel::from_urdf_file("/nonexistent/pr2.urdf"), Error);
}
