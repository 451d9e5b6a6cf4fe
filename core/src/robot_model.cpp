#include "lfd/robot_model.hpp"

#include <array>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <urdf_parser/urdf_parser.h>

#include "lfd/error.hpp"

namespace lfd {

const char* hand_name(Hand h) { return h == Hand::right ? "right_hand" : "left_hand"; }
char hand_prefix(Hand h) { return h == Hand::right ? 'r' : 'l'; }

namespace {

KDL::Frame to_kdl(const urdf::Pose& p) {
  return {KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
          KDL::Vector(p.position.x, p.position.y, p.position.z)};
}

KDL::Joint to_kdl(const urdf::Joint& j) {
  const KDL::Frame f = to_kdl(j.parent_to_joint_origin_transform);
  const KDL::Vector axis(j.axis.x, j.axis.y, j.axis.z);
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(j.name, f.p, f.M * axis, KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(j.name, f.p, f.M * axis, KDL::Joint::TransAxis);
    default:
      return KDL::Joint(j.name, KDL::Joint::None);
  }
}

// URDF gives the inertia about the CoM in the inertial frame; KDL wants it in the link frame about
// the CoM (the same convention as ROS's kdl_parser).
KDL::RigidBodyInertia to_kdl(const urdf::Inertial& i) {
  const KDL::Frame origin = to_kdl(i.origin);
  const KDL::RotationalInertia rot(i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz);
  const KDL::RigidBodyInertia rotated = origin.M * KDL::RigidBodyInertia(0, KDL::Vector::Zero(), rot);
  return KDL::RigidBodyInertia(i.mass, origin.p, rotated.getRotationalInertia());
}

void add_children(const urdf::LinkConstSharedPtr& link, const std::string& parent, KDL::Tree& tree) {
  for (const auto& child : link->child_links) {
    const auto& j = *child->parent_joint;
    const KDL::RigidBodyInertia inertia =
        child->inertial ? to_kdl(*child->inertial) : KDL::RigidBodyInertia::Zero();
    KDL::Segment seg(child->name, to_kdl(j), to_kdl(j.parent_to_joint_origin_transform), inertia);
    tree.addSegment(seg, parent);
    add_children(child, child->name, tree);
  }
}

double subtree_mass(const urdf::LinkConstSharedPtr& link) {
  double m = link->inertial ? link->inertial->mass : 0.0;
  for (const auto& c : link->child_links) m += subtree_mass(c);
  return m;
}

std::vector<std::string> movable_joints(const KDL::Chain& c) {
  std::vector<std::string> names;
  for (const auto& s : c.segments)
    if (s.getJoint().getType() != KDL::Joint::None) names.push_back(s.getJoint().getName());
  return names;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

RobotModel RobotModel::from_urdf_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read URDF file '" + path + "'", "a readable URDF file");
  std::stringstream ss;
  ss << in.rdbuf();
  return from_urdf_string(ss.str());
}

RobotModel RobotModel::from_urdf_string(const std::string& xml) {
  const std::string accepted =
      "a PR2 URDF with torso_lift_link, torso_lift_joint, {r,l}_gripper_tool_frame, {r,l}_gripper_joint "
      "and the seven arm joints {r,l}_shoulder_pan_joint ... {r,l}_wrist_roll_joint";
  urdf::ModelInterfaceSharedPtr u = urdf::parseURDF(xml);
  if (!u) throw Error("URDF could not be parsed (malformed XML or an invalid robot description)", accepted);
  if (!u->getRoot()) throw Error("URDF has no root link", accepted);

  RobotModel m;
  m.name_ = u->getName();
  m.urdf_ = u;
  KDL::Tree tree(u->getRoot()->name);
  add_children(u->getRoot(), u->getRoot()->name, tree);
  m.tree_ = tree;
  m.base_frame_ = u->getLink("base_footprint") ? "base_footprint" : u->getRoot()->name;

  if (!u->getLink("torso_lift_link")) throw Error("URDF lacks the link 'torso_lift_link'", accepted);
  if (!tree.getChain(m.base_frame_, "torso_lift_link", m.torso_chain_))
    throw Error("URDF has no chain from '" + m.base_frame_ + "' to 'torso_lift_link'", accepted);
  const auto torso_joints = movable_joints(m.torso_chain_);
  if (torso_joints != std::vector<std::string>{"torso_lift_joint"})
    throw Error("the chain " + m.base_frame_ + " -> torso_lift_link must move only torso_lift_joint, has [" +
                    join(torso_joints) + "]",
                accepted);

  for (Hand h : {Hand::right, Hand::left}) {
    const std::string p(1, hand_prefix(h));
    const std::string tool = p + "_gripper_tool_frame";
    if (!u->getLink(tool)) throw Error("URDF lacks the link '" + tool + "'", accepted);
    KDL::Chain& chain = m.arm_chain_[static_cast<int>(h)];
    if (!tree.getChain("torso_lift_link", tool, chain))
      throw Error("URDF has no chain from torso_lift_link to '" + tool + "'", accepted);
    std::vector<std::string> expected;
    for (const char* s : kArmJointSuffixes) expected.push_back(p + "_" + s);
    for (const auto& j : expected)
      if (!u->getJoint(j)) throw Error("URDF lacks the joint '" + j + "'", accepted);
    const auto got = movable_joints(chain);
    if (got != expected)
      throw Error("the chain torso_lift_link -> " + tool + " must move exactly [" + join(expected) + "], has [" +
                      join(got) + "]",
                  accepted);
  }
  for (Hand h : {Hand::right, Hand::left})
    for (const char* s : kArmJointSuffixes) m.joint_names_.push_back(std::string(1, hand_prefix(h)) + "_" + s);
  for (Hand h : {Hand::right, Hand::left}) {
    const std::string g = std::string(1, hand_prefix(h)) + "_gripper_joint";
    auto j = u->getJoint(g);
    if (!j) throw Error("URDF lacks the gripper gap joint '" + g + "'", accepted);
    if (j->type != urdf::Joint::PRISMATIC) throw Error("'" + g + "' must be prismatic (the gap in metres)", accepted);
    m.joint_names_.push_back(g);
    if (auto child = u->getLink(j->child_link_name)) m.gripper_mass_[static_cast<int>(h)] = std::max(0.05, subtree_mass(child));
  }
  for (const auto& n : m.joint_names_) {
    auto j = u->getJoint(n);
    JointLimits l;
    l.continuous = j->type == urdf::Joint::CONTINUOUS;
    if (j->limits) {
      if (!l.continuous) {
        l.lower = j->limits->lower;
        l.upper = j->limits->upper;
      }
      l.velocity = j->limits->velocity;
      l.effort = j->limits->effort;
    }
    if (l.velocity <= 0 || l.effort <= 0)
      throw Error("joint '" + n + "' needs positive velocity and effort limits", accepted);
    if (!l.continuous && !(l.lower < l.upper))
      throw Error("joint '" + n + "' has lower limit >= upper limit", accepted);
    if (j->dynamics) l.damping = j->dynamics->damping;
    m.limits_.push_back(l);
  }
  return m;
}

int RobotModel::joint_index(const std::string& name) const {
  for (size_t i = 0; i < joint_names_.size(); ++i)
    if (joint_names_[i] == name) return static_cast<int>(i);
  return -1;
}

// KDL::Joint caches its last pose in mutable members, so a chain must not be shared by threads: every
// ModelData owns copies of the chains its solvers work on, and the RobotModel stays read-only.
struct ModelData::Arm {
  Arm(const KDL::Chain& original, const KDL::Vector& gravity)
      : chain(original), g(gravity.x(), gravity.y(), gravity.z()), q(chain.getNrOfJoints()), qd(chain.getNrOfJoints()),
        tau(chain.getNrOfJoints()) {}
  KDL::Chain chain;   // hand_kinematics, chain_gravity and chain_dynamics compose its segments' frames
  Eigen::Vector3d g;  // gravity in the chain's base frame
  KDL::JntArray q, qd, tau;
};

ModelData::ModelData(const RobotModel& model) : model_(model), torso_chain_(model.torso_chain()) {
  set_torso(0.0);
  // The torso only translates, so gravity in the torso frame equals gravity in the base frame.
  const Eigen::Vector3d g = base_to_torso_.linear().transpose() * model.gravity();
  for (Hand h : {Hand::right, Hand::left})
    arm_[static_cast<int>(h)] = std::make_unique<Arm>(model.arm_chain(h), KDL::Vector(g.x(), g.y(), g.z()));
}

ModelData::~ModelData() = default;

void ModelData::set_torso(double z) {
  torso_ = z;
  KDL::ChainFkSolverPos_recursive fk(torso_chain_);
  KDL::JntArray q(1);
  q(0) = z;
  KDL::Frame f;
  fk.JntToCart(q, f);
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = f.M(r, c);
  base_to_torso_.linear() = R;
  base_to_torso_.translation() = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
}

namespace {
// One segment of a pass along a KDL chain: f (the chain's base to the segment's start) becomes the base to
// its tip, composed as KDL's FK solver composes it, and a moving joint's axis z and a point o on it, in
// the chain's base frame before the joint moves, are returned (j: the next joint's index in q, advanced).
struct JointLine {
  Eigen::Vector3d z, o;
  bool revolute;  // else prismatic
};
std::optional<JointLine> compose_segment(const KDL::Segment& seg, const KDL::JntArray& q, int& j, KDL::Frame& f) {
  const KDL::Joint& joint = seg.getJoint();
  if (joint.getType() == KDL::Joint::None) {
    f = f * seg.pose(0.0);
    return std::nullopt;
  }
  const KDL::Vector z = f.M * joint.JointAxis(), o = f * joint.JointOrigin();
  f = f * seg.pose(q(j++));
  // RotAxis, RotX, RotY, RotZ come first in KDL's order
  return JointLine{{z.x(), z.y(), z.z()}, {o.x(), o.y(), o.z()}, joint.getType() <= KDL::Joint::RotZ};
}
}  // namespace

void hand_kinematics(const RobotModel& model, ModelData& data, Hand h, const Eigen::VectorXd& q,
                     HandKinematics& out, bool with_jacobian) {
  (void)model;
  auto& arm = *data.arm_[static_cast<int>(h)];
  const int off = RobotModel::arm_offset(h);
  // One pass along the chain: the segments' frames composed as KDL's ChainFkSolverPos_recursive does
  // (the same pose, bit for bit), and with each moving joint's axis and a point on it in the chain's
  // base frame, before the joint moves, the geometric Jacobian at the tip: a revolute joint's column is
  // (z x (p_tip - o), z), a prismatic one's (z, 0). KDL's ChainJntToJacSolver composes the same frames
  // again and moves every earlier column's reference point at every segment (tested equal to 1e-12).
  for (int i = 0; i < RobotModel::kArmDof; ++i) arm.q(i) = q[off + i];
  KDL::Frame f = KDL::Frame::Identity();
  std::array<JointLine, RobotModel::kArmDof> line;
  int j = 0;
  for (unsigned s = 0; s < arm.chain.getNrOfSegments(); ++s) {
    const int k = j;
    if (const auto l = compose_segment(arm.chain.getSegment(s), arm.q, j, f)) line[k] = *l;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = f.M(r, c);
  T.translation() = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
  out.pose = data.base_to_torso_ * T;
  if (!with_jacobian) return;
  const Eigen::Vector3d tip = T.translation();
  const Eigen::Matrix3d& R = data.base_to_torso_.linear();
  for (int c = 0; c < j; ++c) {
    const Eigen::Vector3d z = R * line[c].z;
    if (line[c].revolute) {
      out.jacobian.block<3, 1>(0, c) = R * line[c].z.cross(tip - line[c].o);
      out.jacobian.block<3, 1>(3, c) = z;
    } else {
      out.jacobian.block<3, 1>(0, c) = z;
      out.jacobian.block<3, 1>(3, c).setZero();
    }
  }
}

void chain_gravity(const KDL::Chain& chain, const KDL::JntArray& q, const Eigen::Vector3d& g, KDL::JntArray& tau) {
  const unsigned n = chain.getNrOfSegments();
  constexpr unsigned kMax = 32;
  if (n > kMax || q.rows() != chain.getNrOfJoints() || tau.rows() != chain.getNrOfJoints())
    throw Error("chain_gravity: a chain of at most 32 segments, q and tau with one entry per joint");
  std::array<std::optional<JointLine>, kMax> line;  // none for a fixed segment
  std::array<int, kMax> joint;                       // the moving joint's index in q
  std::array<Eigen::Vector3d, kMax> com;
  std::array<double, kMax> mass;
  KDL::Frame f = KDL::Frame::Identity();
  int j = 0;
  for (unsigned s = 0; s < n; ++s) {
    const KDL::Segment& seg = chain.getSegment(s);
    joint[s] = j;
    line[s] = compose_segment(seg, q, j, f);
    const KDL::Vector c = f * seg.getInertia().getCOG();  // the inertia is in the segment's tip frame
    com[s] = {c.x(), c.y(), c.z()};
    mass[s] = seg.getInertia().getMass();
  }
  double M = 0;
  Eigen::Vector3d S = Eigen::Vector3d::Zero();  // sum of m c beyond the joint
  for (unsigned s = n; s-- > 0;) {
    M += mass[s];
    S += mass[s] * com[s];
    if (!line[s]) continue;
    const JointLine& l = *line[s];
    tau(joint[s]) = l.revolute ? l.z.dot((S - M * l.o).cross(-g)) : l.z.dot(-M * g);
  }
}

void gravity(const RobotModel& model, ModelData& data, const Eigen::VectorXd& q, Eigen::VectorXd& G) {
  (void)model;
  G.setZero(RobotModel::kNq);
  for (Hand hand : {Hand::right, Hand::left}) {
    auto& arm = *data.arm_[static_cast<int>(hand)];
    const int off = RobotModel::arm_offset(hand);
    for (int i = 0; i < RobotModel::kArmDof; ++i) arm.q(i) = q[off + i];
    chain_gravity(arm.chain, arm.q, arm.g, arm.tau);
    G.segment<7>(off) = arm.tau.data;
  }
}

namespace {
using Vec6 = Eigen::Matrix<double, 6, 1>;  // spatial vectors [angular; linear] in the chain's base frame, at its origin
using Mat6 = Eigen::Matrix<double, 6, 6>;
Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}
Vec6 motion_cross(const Vec6& v, const Vec6& m) {  // v x m (Featherstone's crm)
  Vec6 r;
  r.head<3>() = v.head<3>().cross(m.head<3>());
  r.tail<3>() = v.tail<3>().cross(m.head<3>()) + v.head<3>().cross(m.tail<3>());
  return r;
}
Vec6 force_cross(const Vec6& v, const Vec6& f) {  // v x* f (crf)
  Vec6 r;
  r.head<3>() = v.head<3>().cross(f.head<3>()) + v.tail<3>().cross(f.tail<3>());
  r.tail<3>() = v.head<3>().cross(f.tail<3>());
  return r;
}
}  // namespace

void chain_dynamics(const KDL::Chain& chain, const KDL::JntArray& q, const KDL::JntArray& qd, const Eigen::Vector3d& g,
                    Eigen::Ref<Eigen::MatrixXd> M, Eigen::Ref<Eigen::VectorXd> h) {
  const unsigned n = chain.getNrOfSegments(), dof = chain.getNrOfJoints();
  constexpr unsigned kMax = 32;
  if (n > kMax || q.rows() != dof || qd.rows() != dof || M.rows() != dof || M.cols() != dof || h.size() != dof)
    throw Error("chain_dynamics: a chain of at most 32 segments; q, qd, h with one entry per joint and M square of that size");
  std::array<Mat6, kMax> inertia;  // each segment's spatial inertia
  std::array<Vec6, kMax> axis, force;
  std::array<int, kMax> joint;
  // Out: frames, joint axes as spatial motions, velocities and (with the base accelerating at -g, which
  // carries gravity) accelerations for qdd = 0, and each body's force I a + v x* I v.
  KDL::Frame f = KDL::Frame::Identity();
  Vec6 v = Vec6::Zero(), a = Vec6::Zero();
  a.tail<3>() = -g;
  int j = 0;
  for (unsigned s = 0; s < n; ++s) {
    const KDL::Segment& seg = chain.getSegment(s);
    joint[s] = -1;
    const int k = j;
    if (const auto l = compose_segment(seg, q, j, f)) {
      Vec6 S;
      if (l->revolute) S << l->z, l->o.cross(l->z);  // a rotation about the axis through o
      else S << Eigen::Vector3d::Zero(), l->z;
      axis[s] = S;
      joint[s] = k;
      const Vec6 vj = S * qd(k);
      v += vj;
      a += motion_cross(v, vj);
    }
    const KDL::RigidBodyInertia& I = seg.getInertia();
    const double m = I.getMass();
    const KDL::Vector cl = I.getCOG(), cw = f * cl;
    Eigen::Matrix3d Io;  // about the tip frame's origin, in the tip frame
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Io(r, c) = I.getRotationalInertia().data[3 * r + c];
    const Eigen::Vector3d c_local(cl.x(), cl.y(), cl.z()), c(cw.x(), cw.y(), cw.z());
    const Eigen::Matrix3d Cl = cross_matrix(c_local), C = cross_matrix(c);
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c2 = 0; c2 < 3; ++c2) R(r, c2) = f.M(r, c2);
    const Eigen::Matrix3d Ic = R * (Io + m * Cl * Cl) * R.transpose();  // about the centre of mass, in the base frame
    Mat6& Iw = inertia[s];
    Iw.topLeftCorner<3, 3>() = Ic - m * C * C;
    Iw.topRightCorner<3, 3>() = m * C;
    Iw.bottomLeftCorner<3, 3>() = -m * C;
    Iw.bottomRightCorner<3, 3>() = m * Eigen::Matrix3d::Identity();
    force[s] = Iw * a + force_cross(v, Iw * v);
  }
  // Back: each joint carries the forces of everything beyond it (h), and the composite inertia beyond
  // it gives its column of M (M_ij = S_i^T Ic_j S_j for i before j).
  Vec6 carried = Vec6::Zero();
  Mat6 composite = Mat6::Zero();
  std::array<Vec6, kMax> F;  // Ic_j S_j per joint
  std::array<unsigned, kMax> seg_of;
  for (unsigned s = n; s-- > 0;) {
    carried += force[s];
    composite += inertia[s];
    if (joint[s] < 0) continue;
    h[joint[s]] = axis[s].dot(carried);
    F[joint[s]] = composite * axis[s];
    seg_of[joint[s]] = s;
  }
  for (unsigned jj = 0; jj < dof; ++jj)
    for (unsigned ii = 0; ii <= jj; ++ii) M(ii, jj) = M(jj, ii) = axis[seg_of[ii]].dot(F[jj]);
}

void dynamics(const RobotModel& model, ModelData& data, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
              Eigen::MatrixXd& M, Eigen::VectorXd& h) {
  M.setZero(RobotModel::kNq, RobotModel::kNq);
  h.setZero(RobotModel::kNq);
  for (Hand hand : {Hand::right, Hand::left}) {
    auto& arm = *data.arm_[static_cast<int>(hand)];
    const int off = RobotModel::arm_offset(hand);
    for (int i = 0; i < RobotModel::kArmDof; ++i) {
      arm.q(i) = q[off + i];
      arm.qd(i) = qd[off + i];
    }
    chain_dynamics(arm.chain, arm.q, arm.qd, arm.g, M.block<7, 7>(off, off), h.segment<7>(off));
    const int g = RobotModel::gripper_index(hand);
    M(g, g) = model.gripper_mass(hand);
  }
}

}  // namespace lfd
