#pragma once
// The PR2 model used by the learning core and the controller: parsed from a URDF (urdfdom) into
// orocos-kdl chains from torso_lift_link to each gripper tool frame. FK, Jacobians, mass matrix and
// bias forces come from KDL; Eigen at the interface.
//
// Generalised coordinates q (dim RobotModel::kNq = 16), fixed order:
//   [0..6]   right arm: shoulder_pan, shoulder_lift, upper_arm_roll, elbow_flex, forearm_roll, wrist_flex, wrist_roll
//   [7..13]  left arm, same order
//   [14]     r_gripper_joint (gap, m)      [15] l_gripper_joint (gap, m)
// The torso height is a parameter of ModelData (the torso is not actuated by the controller).
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>

namespace urdf { class ModelInterface; }
namespace KDL {
class ChainFkSolverPos_recursive;
class ChainJntToJacSolver;
class ChainDynParam;
class ChainIdSolver_RNE;
}

namespace lfd {

enum class Hand { right = 0, left = 1 };
[[nodiscard]] const char* hand_name(Hand h);  // "right_hand" / "left_hand"
[[nodiscard]] char hand_prefix(Hand h);       // 'r' / 'l'

struct JointLimits {
  double lower = -1e300, upper = 1e300;  // continuous joints keep the infinite defaults
  double velocity = 0, effort = 0;
  double damping = 0;
  bool continuous = false;
};

class RobotModel {
 public:
  static constexpr int kArmDof = 7;
  static constexpr int kNq = 16;
  static constexpr int kGripperIndex[2] = {14, 15};
  static constexpr std::array<const char*, 7> kArmJointSuffixes = {
      "shoulder_pan_joint", "shoulder_lift_joint", "upper_arm_roll_joint", "elbow_flex_joint",
      "forearm_roll_joint", "wrist_flex_joint",    "wrist_roll_joint"};

  /// Parse a URDF document. Throws lfd::Error naming the missing joint/link or the XML problem.
  static RobotModel from_urdf_string(const std::string& xml);
  static RobotModel from_urdf_file(const std::string& path);

  [[nodiscard]] static int arm_offset(Hand h) { return h == Hand::right ? 0 : kArmDof; }
  [[nodiscard]] static int gripper_index(Hand h) { return kGripperIndex[static_cast<int>(h)]; }

  [[nodiscard]] const std::vector<std::string>& joint_names() const { return joint_names_; }
  [[nodiscard]] const std::vector<JointLimits>& limits() const { return limits_; }
  /// Index of a joint name in q, or -1.
  [[nodiscard]] int joint_index(const std::string& name) const;
  [[nodiscard]] const KDL::Chain& arm_chain(Hand h) const { return arm_chain_[static_cast<int>(h)]; }
  [[nodiscard]] const KDL::Chain& torso_chain() const { return torso_chain_; }
  [[nodiscard]] const KDL::Tree& tree() const { return tree_; }
  [[nodiscard]] const std::string& base_frame() const { return base_frame_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] std::shared_ptr<const urdf::ModelInterface> urdf() const { return urdf_; }
  /// Effective mass of each gripper gap joint (kg): the mass of the gap joint's child subtree.
  [[nodiscard]] double gripper_mass(Hand h) const { return gripper_mass_[static_cast<int>(h)]; }
  [[nodiscard]] Eigen::Vector3d gravity() const { return {0, 0, -9.81}; }

 private:
  std::string name_, base_frame_;
  std::shared_ptr<urdf::ModelInterface> urdf_;
  KDL::Tree tree_;
  KDL::Chain arm_chain_[2];
  KDL::Chain torso_chain_;  // base frame -> torso_lift_link (one prismatic joint)
  std::vector<std::string> joint_names_;
  std::vector<JointLimits> limits_;
  double gripper_mass_[2] = {0.1, 0.1};
};

/// Pose and geometric Jacobian of one hand's tool frame in the base frame.
struct HandKinematics {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 7> jacobian = Eigen::Matrix<double, 6, 7>::Zero();  // rows: v (3), omega (3)
};

/// Preallocated KDL solvers and buffers for one thread (the model stays const). A RobotModel may be
/// shared by threads; anything that runs KDL solvers must work on its own copies of the chains or tree
/// (KDL::Joint caches its last pose in mutable members), as ModelData does.
class ModelData {
 public:
  explicit ModelData(const RobotModel& model);
  ~ModelData();
  ModelData(const ModelData&) = delete;
  ModelData& operator=(const ModelData&) = delete;

  /// Torso lift in metres (0 .. 0.33); moves both tool frames.
  void set_torso(double z);
  [[nodiscard]] double torso() const { return torso_; }
  [[nodiscard]] const Eigen::Isometry3d& base_to_torso() const { return base_to_torso_; }

 private:
  friend void hand_kinematics(const RobotModel&, ModelData&, Hand, const Eigen::VectorXd&,
                              HandKinematics&, bool);
  friend void gravity(const RobotModel&, ModelData&, const Eigen::VectorXd&, Eigen::VectorXd&);
  friend void dynamics(const RobotModel&, ModelData&, const Eigen::VectorXd&, const Eigen::VectorXd&,
                       Eigen::MatrixXd&, Eigen::VectorXd&);
  const RobotModel& model_;
  KDL::Chain torso_chain_;  // a private copy: KDL joints cache poses, chains must not be shared by threads
  double torso_ = 0;
  Eigen::Isometry3d base_to_torso_ = Eigen::Isometry3d::Identity();
  struct Arm;
  std::unique_ptr<Arm> arm_[2];
};

/// FK (and the 6x7 Jacobian when with_jacobian) of hand h for q (dim kNq).
void hand_kinematics(const RobotModel& model, ModelData& data, Hand h, const Eigen::VectorXd& q,
                     HandKinematics& out, bool with_jacobian = true);

/// Gravity torques G(q) (kNq; zero for the grippers).
void gravity(const RobotModel& model, ModelData& data, const Eigen::VectorXd& q, Eigen::VectorXd& G);

/// The torques that hold a KDL chain still against gravity g (in the chain's base frame), one per
/// moving joint: what KDL's ChainDynParam::JntToGravity gives (tested equal to 1e-12), by one pass out
/// (each segment's frame and centre of mass, each joint's axis and a point on it) and one back (the mass
/// and first moment of everything beyond each joint): a revolute joint holds z . ((S - M o) x -g), a
/// prismatic one z . (-M g). (KDL's joints cache their last pose: a chain is one thread's.)
void chain_gravity(const KDL::Chain& chain, const KDL::JntArray& q, const Eigen::Vector3d& g, KDL::JntArray& tau);

/// A KDL chain's joint-space dynamics: M(q) (CRBA) and h(q, qd) = C(q, qd) qd + G(q) (RNE with the base
/// accelerating at -g), as spatial vectors in the chain's base frame from one pass along the chain and one
/// back: what KDL's ChainDynParam::JntToMass and ChainIdSolver_RNE give (tested equal to 1e-10).
void chain_dynamics(const KDL::Chain& chain, const KDL::JntArray& q, const KDL::JntArray& qd, const Eigen::Vector3d& g,
                    Eigen::Ref<Eigen::MatrixXd> M, Eigen::Ref<Eigen::VectorXd> h);

/// Joint-space dynamics M(q) qdd + h(q, qd) = tau, with h = C(q,qd) qd + G(q).
/// \param[out] M (kNq x kNq), block diagonal: the two arms (KDL) and the gripper gap masses.
/// \param[out] h (kNq): Coriolis, centrifugal and gravity torques; joint damping is not included.
void dynamics(const RobotModel& model, ModelData& data, const Eigen::VectorXd& q,
              const Eigen::VectorXd& qd, Eigen::MatrixXd& M, Eigen::VectorXd& h);

}  // namespace lfd
