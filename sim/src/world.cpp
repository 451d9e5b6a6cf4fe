#include "lfd/sim/world.hpp"

#include "lfd/objects.hpp"

#include <chrono>
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif
#include <cmath>
#include <functional>
#include <mutex>

#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treeidsolver_recursive_newton_euler.hpp>
#include <ode/ode.h>
#include <urdf_model/model.h>

#include "lfd/error.hpp"

namespace lfd::sim {

namespace {

std::once_flag ode_once;

Eigen::Isometry3d to_eigen(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

Eigen::Isometry3d to_eigen(const KDL::Frame& f) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = f.M(r, c);
  T.translation() = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
  return T;
}

void to_ode(const Eigen::Matrix3d& R, dMatrix3 out) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[r * 4 + c] = R(r, c);
    out[r * 4 + 3] = 0;
  }
}

Eigen::Matrix3d from_ode(const dReal* R) {
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) M(r, c) = R[r * 4 + c];
  return M;
}

double wrap(double a) { return std::remainder(a, 2 * M_PI); }

// Robot geoms collide with scene geoms only (no self-collision): the space skips the other pairs before
// their bounding boxes are compared, instead of the callback refusing them afterwards. The pairs left,
// and their order, are the same.
void set_collision_class(dGeomID g, bool robot) {
  constexpr unsigned long kRobot = 1, kScene = 2;
  dGeomSetCategoryBits(g, robot ? kRobot : kScene);
  dGeomSetCollideBits(g, robot ? kScene : kRobot);
}

}  // namespace

Eigen::Matrix3d pencil_down() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, 0, -1);
  R.col(1) = Eigen::Vector3d(0, 1, 0);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  return R;
}

struct World::Impl {
  dWorldID world = nullptr;
  dSpaceID space = nullptr;        // the scene's geoms and robot_space
  dSpaceID robot_space = nullptr;  // the robot's geoms: collided with the scene's only
  dJointGroupID contacts = nullptr;
  dThreadingImplementationID threading = nullptr;  // per world: ODE's default one is shared
  dGeomID table = nullptr;
  std::map<std::string, dGeomID> blocks;
  struct Body {
    dBodyID id;
    Eigen::Isometry3d link_to_body;  // body (CoM) frame in the group's root link frame
  };
  std::vector<Body> bodies;
  std::vector<dGeomID> robot_geoms;
  dGeomID pencil = nullptr;
  dBodyID palm[2] = {nullptr, nullptr};
  Eigen::Isometry3d palm_to_tool[2];  // tool frame in the palm body's frame
  struct Joint {
    int qi;
    dJointID id;
    bool slider;
    double offset, raw_prev, unwrapped;
    [[nodiscard]] double rate() const { return slider ? dJointGetSliderPositionRate(id) : dJointGetHingeAngleRate(id); }
  };
  std::vector<Joint> joints;  // one per q index (kNq)
  std::vector<dJointFeedback> feedback;
  std::vector<std::pair<dJointID, Eigen::Vector3d>> pencil_contacts;  // joint, contact position
  Eigen::VectorXd tau, damping;
  Eigen::VectorXd applied;  // the motor torques of the last step
  Eigen::Vector3d hand_force[2], hand_torque[2];
  // Gravity torques of the whole tree (fingers and the pencil's gripper included): the counterbalance.
  KDL::Tree tree;  // a copy of the model's tree for this world's solvers (KDL joints cache poses)
  std::unique_ptr<KDL::TreeIdSolver_RNE> tree_id;
  std::vector<int> tree_index;  // q index -> tree joint number
  int torso_index = -1;
  KDL::JntArray tq, tzero, ttau;
  // Faster, where the URDF allows: per arm one chain from torso_lift_link to the gripper's finger
  // link that moves with the gap joint, which then carries every massive link of the arm.
  struct ArmGravity {
    KDL::Chain chain;     // (lfd::chain_gravity: what KDL's ChainDynParam::JntToGravity gives, faster)
    std::vector<int> qi;  // q index of each chain joint
    KDL::JntArray q, g;
  };
  std::vector<ArmGravity> arm_gravity;
};

Eigen::VectorXd arm_ik(const RobotModel& model, double torso, Hand h, const Eigen::Isometry3d& T, const Eigen::VectorXd& seed) {
  ModelData data(model);
  data.set_torso(torso);
  const Eigen::Isometry3d Tt = data.base_to_torso().inverse() * T;  // in torso_lift_link
  const KDL::Chain chain = model.arm_chain(h);  // a copy: KDL joints cache poses (see ModelData)
  KDL::ChainIkSolverPos_LMA ik(chain);
  KDL::Frame goal;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) goal.M(r, c) = Tt.linear()(r, c);
  goal.p = KDL::Vector(Tt.translation().x(), Tt.translation().y(), Tt.translation().z());
  const int off = RobotModel::arm_offset(h);
  // Levenberg-Marquardt knows no joint limits: restart from seeded random postures until a solution
  // inside the limits turns up (deterministic: the restarts use a fixed generator).
  std::mt19937 rng(12345);
  double best_dp = 1e9, best_dr = 1e9;
  for (int attempt = 0; attempt < 200; ++attempt) {
    KDL::JntArray q0(7), q(7);
    for (int i = 0; i < 7; ++i) {
      const JointLimits& L = model.limits()[off + i];
      const double lo = L.continuous ? -M_PI : L.lower, hi = L.continuous ? M_PI : L.upper;
      q0(i) = attempt == 0 ? seed[off + i] : std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    ik.CartToJnt(q0, goal, q);
    Eigen::VectorXd out = seed;
    bool inside = true;
    for (int i = 0; i < 7; ++i) {
      double v = q(i);
      const JointLimits& L = model.limits()[off + i];
      if (L.continuous) v = seed[off + i] + wrap(v - seed[off + i]);
      else if (v < L.lower || v > L.upper) inside = false;
      out[off + i] = v;
    }
    HandKinematics hk;
    hand_kinematics(model, data, h, out, hk, false);
    const double dp = (hk.pose.translation() - T.translation()).norm();
    const double dr = Eigen::AngleAxisd(hk.pose.linear().transpose() * T.linear()).angle();
    if (dp < 1e-4 && dr < 1e-3 && inside) return out;
    if (inside && dp + dr < best_dp + best_dr) {
      best_dp = dp;
      best_dr = dr;
    }
  }
  throw Error("IK found no posture within the joint limits (best " + std::to_string(best_dp * 1000) + " mm, " +
                  std::to_string(best_dr) + " rad)",
              "a tool pose the arm can reach");
}

World::World(const RobotModel& model, const WorldOptions& opt) : model_(model), opt_(opt), impl_(std::make_unique<Impl>()) {
  std::call_once(ode_once, [] { dInitODE2(0); });
  dAllocateODEDataForThread(dAllocateMaskAll);
  auto& m = *impl_;
  m.world = dWorldCreate();
  m.threading = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(m.world, dThreadingImplementationGetFunctions(m.threading), m.threading);
  dWorldSetGravity(m.world, 0, 0, -9.81);
  dWorldSetERP(m.world, 0.2);
  dWorldSetCFM(m.world, 1e-9);
  dWorldSetQuickStepNumIterations(m.world, 40);
  // Two spaces: the robot's geoms in a hash space of their own, inside a simple one with the scene's few
  // geoms; a step collides each scene geom with the robot's space (dSpaceCollide2) and never looks at the
  // robot's own pairs.
  m.space = dSimpleSpaceCreate(nullptr);
  m.robot_space = dHashSpaceCreate(m.space);
  set_collision_class(reinterpret_cast<dGeomID>(m.robot_space), true);
  m.contacts = dJointGroupCreate(0);
  m.tree = model.tree();
  const KDL::Tree& tree = m.tree;
  m.tree_id = std::make_unique<KDL::TreeIdSolver_RNE>(tree, KDL::Vector(0, 0, -9.81));
  m.tree_index.assign(RobotModel::kNq, -1);
  for (const auto& [name, el] : tree.getSegments()) {
    const auto& jt = GetTreeElementSegment(el).getJoint();
    if (jt.getType() == KDL::Joint::None) continue;
    const int qi = model.joint_index(jt.getName());
    if (qi >= 0) m.tree_index[qi] = static_cast<int>(GetTreeElementQNr(el));
    if (jt.getName() == "torso_lift_joint") m.torso_index = static_cast<int>(GetTreeElementQNr(el));
  }
  m.tq = m.tzero = m.ttau = KDL::JntArray(tree.getNrOfJoints());
  {
    // The chain form holds when the arm's massive links all lie on the chain to the gap joint's link.
    auto urdf = model.urdf();
    double arm_mass[2] = {0, 0}, chain_mass[2] = {0, 0};
    std::vector<Impl::ArmGravity> arms;
    for (Hand h : {Hand::right, Hand::left}) {
      const std::string p(1, hand_prefix(h));
      auto gap = urdf->getJoint(p + "_gripper_joint");
      Impl::ArmGravity a;
      if (!gap || !tree.getChain("torso_lift_link", gap->child_link_name, a.chain)) break;
      for (const auto& seg : a.chain.segments) {
        if (seg.getJoint().getType() != KDL::Joint::None) a.qi.push_back(model.joint_index(seg.getJoint().getName()));
        chain_mass[static_cast<int>(h)] += seg.getInertia().getMass();
      }
      std::function<void(const urdf::LinkConstSharedPtr&)> sum = [&](const urdf::LinkConstSharedPtr& l) {
        if (l->inertial) arm_mass[static_cast<int>(h)] += l->inertial->mass;
        for (const auto& c : l->child_links) sum(c);
      };
      sum(urdf->getLink(p + "_shoulder_pan_link"));
      a.q = a.g = KDL::JntArray(a.chain.getNrOfJoints());
      arms.push_back(std::move(a));
    }
    bool exact = arms.size() == 2;
    for (int h = 0; h < 2 && exact; ++h) {
      exact = std::abs(arm_mass[h] - chain_mass[h]) < 1e-9;
      for (int qi : arms[h].qi) exact = exact && qi >= 0;
    }
    if (exact) m.arm_gravity = std::move(arms);
  }
  m.tau = Eigen::VectorXd::Zero(RobotModel::kNq);
  m.applied = m.tau;
  m.damping.resize(RobotModel::kNq);
  for (int i = 0; i < RobotModel::kNq; ++i) m.damping[i] = model.limits()[i].damping;
  for (int h = 0; h < 2; ++h) m.hand_force[h] = m.hand_torque[h] = Eigen::Vector3d::Zero();
  m.feedback.resize(64);

  m.table = dCreateBox(m.space, TableBox::kSize[0], TableBox::kSize[1], TableBox::kSize[2]);  // clear of the shoulders; the paper is 0.30 x 0.25
  set_collision_class(m.table, false);
  std::vector<std::pair<std::string, std::array<int, 2>>> start = {{"green_block", {1, 6}}, {"blue_block", {2, 3}}};
  if (opt.third_block_marker >= 0) start.push_back({marker_key(opt.third_block_marker), {5, 1}});
  for (const auto& [b, cell] : start) {  // created in this order (the space's collision order)
    m.blocks[b] = dCreateBox(m.space, opt.block_size, opt.block_size, opt.block_size);
    set_collision_class(m.blocks[b], false);
    blocks_[b] = cell;
  }
  update_scene_geoms();
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(RobotModel::kNq);
  build_robot(q0);
}

World::~World() {
  auto& m = *impl_;
  destroy_robot();
  dJointGroupDestroy(m.contacts);
  dSpaceDestroy(m.space);
  dWorldSetStepThreadingImplementation(m.world, nullptr, nullptr);
  dWorldDestroy(m.world);
  dThreadingFreeImplementation(m.threading);
}

void World::update_scene_geoms() {
  auto& m = *impl_;
  // The scene is fixed in the room; the robot's base pose in the room places it in the base frame.
  const Eigen::Isometry3d room_to_base =
      (Eigen::Translation3d(base_.x(), base_.y(), 0) * Eigen::AngleAxisd(base_.z(), Eigen::Vector3d::UnitZ())).inverse();
  Eigen::Isometry3d paper_room = Eigen::Isometry3d::Identity();
  paper_room.linear() = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  paper_room.translation() = Eigen::Vector3d(0.70, 0.02, 0.55);
  paper_.pose = room_to_base * paper_room;
  dMatrix3 R;
  // Table: its top is the paper plane, centred under the paper.
  const Eigen::Vector3d table_c = paper_.pose * TableBox::center_paper();
  to_ode(paper_.pose.linear(), R);
  dGeomSetPosition(m.table, table_c.x(), table_c.y(), table_c.z());
  dGeomSetRotation(m.table, R);
  for (auto& [name, g] : m.blocks) {
    const Eigen::Vector3d c = block_pose(name).translation();
    dGeomSetPosition(g, c.x(), c.y(), c.z());
    dGeomSetRotation(g, R);
  }
}

Eigen::Isometry3d World::block_pose(const std::string& name) const {
  const auto cell = block_cell(name);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = paper_.pose.linear();
  T.translation() = paper_.cell_center(cell[0], cell[1]) + Eigen::Vector3d(0, 0, opt_.block_size / 2);
  return T;
}

void World::place_block(const std::string& name, int col, int row) { place_blocks({{name, {col, row}}}); }

std::vector<std::string> World::blocks() const {
  std::vector<std::string> v;
  for (const auto& [name, _] : blocks_) v.push_back(name);
  return v;
}

namespace {
std::string block_list(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? (i + 1 == names.size() ? " or " : ", ") : "") + names[i];
  return s;
}
}  // namespace

void World::set_target_block(const std::string& name) {
  if (!blocks_.count(name)) throw Error("unknown block '" + name + "'", block_list(blocks()));
  target_block_ = name;
}

void World::place_blocks(const std::vector<std::pair<std::string, std::array<int, 2>>>& moves) {
  // All or nothing: the whole new arrangement is checked before any block moves.
  std::map<std::string, std::array<int, 2>> next = blocks_;
  for (const auto& [name, cell] : moves) {
    if (!blocks_.count(name)) throw Error("unknown block '" + name + "'", block_list(blocks()));
    if (!paper_.valid(cell[0], cell[1]))
      throw Error("cell (" + std::to_string(cell[0]) + "," + std::to_string(cell[1]) + ") is not on the paper",
                  "columns 1.." + std::to_string(paper_.cols) + " and rows 1.." + std::to_string(paper_.rows));
    next[name] = cell;
  }
  for (const auto& [name, cell] : next)
    for (const auto& [other, c] : next)
      if (other < name && c == cell)
        throw Error("cell (" + std::to_string(cell[0]) + "," + std::to_string(cell[1]) + ") would hold both " + other + " and " + name, "a free cell");
  blocks_ = std::move(next);
  update_scene_geoms();
}

std::array<int, 2> World::block_cell(const std::string& name) const {
  auto it = blocks_.find(name);
  if (it == blocks_.end()) throw Error("unknown block '" + name + "'", block_list(blocks()));
  return it->second;
}

void World::move_base(double dx, double dy, double dyaw) {
  // (dx, dy) in the robot's own frame.
  const double c = std::cos(base_.z()), s = std::sin(base_.z());
  base_ += Eigen::Vector3d(c * dx - s * dy, s * dx + c * dy, dyaw);
  update_scene_geoms();
}

void World::destroy_robot() {
  auto& m = *impl_;
  for (auto& j : m.joints)
    if (j.id) dJointDestroy(j.id);
  for (auto g : m.robot_geoms) dGeomDestroy(g);
  for (auto& b : m.bodies) dBodyDestroy(b.id);
  m.joints.clear();
  m.robot_geoms.clear();
  m.bodies.clear();
  m.pencil = nullptr;
  m.palm[0] = m.palm[1] = nullptr;
}

void World::reset(const Eigen::VectorXd& q) {
  if (q.size() != RobotModel::kNq) throw Error("reset: q must have 16 entries");
  destroy_robot();
  build_robot(q);
  clear_drawing();
}

void World::build_robot(const Eigen::VectorXd& q) {
  auto& m = *impl_;
  const KDL::Tree& tree = m.tree;
  // Link poses at q (torso fixed at its option value), from the model's KDL tree.
  KDL::JntArray jq(tree.getNrOfJoints());
  for (const auto& [name, el] : tree.getSegments()) {
    const auto& seg = GetTreeElementSegment(el);
    if (seg.getJoint().getType() == KDL::Joint::None) continue;
    const int qi = model_.joint_index(seg.getJoint().getName());
    const unsigned nr = GetTreeElementQNr(el);
    if (qi >= 0) jq(nr) = q[qi];
    else if (seg.getJoint().getName() == "torso_lift_joint") jq(nr) = opt_.torso;
  }
  KDL::TreeFkSolverPos_recursive fk(tree);
  auto link_pose = [&](const std::string& link) {
    KDL::Frame f;
    if (fk.JntToCart(jq, f, link) < 0) throw Error("sim: no pose for link '" + link + "'");
    return to_eigen(f);
  };
  auto urdf = model_.urdf();
  m.joints.assign(RobotModel::kNq, Impl::Joint{-1, nullptr, false, 0, 0, 0});

  // One body per group of links joined by fixed joints, starting at a link reached by a movable joint;
  // that joint connects it to the parent body (0: the fixed torso).
  std::function<void(const urdf::LinkConstSharedPtr&, dBodyID)> build = [&](const urdf::LinkConstSharedPtr& root, dBodyID parent) {
    std::vector<urdf::LinkConstSharedPtr> group = {root}, movable_children;
    for (size_t k = 0; k < group.size(); ++k)
      for (const auto& c : group[k]->child_links)
        (c->parent_joint->type == urdf::Joint::FIXED ? group : movable_children).push_back(c);
    const Eigen::Isometry3d T_root = link_pose(root->name);
    dMass total;
    dMassSetZero(&total);
    for (const auto& l : group) {
      if (!l->inertial || l->inertial->mass <= 0) continue;
      const auto& in = *l->inertial;
      const Eigen::Isometry3d T = T_root.inverse() * link_pose(l->name) * to_eigen(in.origin);
      dMass mm;
      dMassSetParameters(&mm, in.mass, 0, 0, 0, in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz);
      dMatrix3 R;
      to_ode(T.linear(), R);
      dMassRotate(&mm, R);
      dMassTranslate(&mm, T.translation().x(), T.translation().y(), T.translation().z());
      dMassAdd(&total, &mm);
    }
    if (total.mass <= 0) dMassSetSphereTotal(&total, 0.01, 0.01);
    const Eigen::Vector3d c(total.c[0], total.c[1], total.c[2]);
    dMassTranslate(&total, -c.x(), -c.y(), -c.z());
    dBodyID body = dBodyCreate(m.world);
    dBodySetMass(body, &total);
    const Eigen::Vector3d pc = T_root * c;
    dBodySetPosition(body, pc.x(), pc.y(), pc.z());
    dMatrix3 R;
    to_ode(T_root.linear(), R);
    dBodySetRotation(body, R);
    Eigen::Isometry3d link_to_body = Eigen::Isometry3d::Identity();
    link_to_body.translation() = c;
    m.bodies.push_back({body, link_to_body});
    const Eigen::Isometry3d T_body = T_root * link_to_body;
    auto attach = [&](dGeomID g, const Eigen::Isometry3d& T_geom) {
      dGeomSetBody(g, body);
      set_collision_class(g, true);
      const Eigen::Isometry3d off = T_body.inverse() * T_geom;
      dGeomSetOffsetPosition(g, off.translation().x(), off.translation().y(), off.translation().z());
      dMatrix3 Ro;
      to_ode(off.linear(), Ro);
      dGeomSetOffsetRotation(g, Ro);
      m.robot_geoms.push_back(g);
    };
    for (const auto& l : group) {
      for (const auto& col : l->collision_array) {
        if (!col || !col->geometry) continue;
        const Eigen::Isometry3d T = link_pose(l->name) * to_eigen(col->origin);
        dGeomID g = nullptr;
        switch (col->geometry->type) {
          case urdf::Geometry::BOX: {
            auto b = std::static_pointer_cast<urdf::Box>(col->geometry);
            g = dCreateBox(m.robot_space, b->dim.x, b->dim.y, b->dim.z);
            break;
          }
          case urdf::Geometry::CYLINDER: {
            auto cy = std::static_pointer_cast<urdf::Cylinder>(col->geometry);
            g = dCreateCylinder(m.robot_space, cy->radius, cy->length);
            break;
          }
          case urdf::Geometry::SPHERE: {
            auto sp = std::static_pointer_cast<urdf::Sphere>(col->geometry);
            g = dCreateSphere(m.robot_space, sp->radius);
            break;
          }
          default:
            break;  // meshes of a real robot_description are not simulated
        }
        if (g) attach(g, T);
      }
      for (Hand h : {Hand::right, Hand::left}) {
        if (l->name != std::string(1, hand_prefix(h)) + "_gripper_tool_frame") continue;
        const Eigen::Isometry3d T_tool = link_pose(l->name);
        m.palm[static_cast<int>(h)] = body;
        m.palm_to_tool[static_cast<int>(h)] = T_body.inverse() * T_tool;
        if (h == Hand::right) {
          // The pencil: a capsule along the tool x axis, its far end the tip at pencil_length.
          const double L = opt_.pencil_length + 0.03, r = opt_.pencil_radius;
          Eigen::Isometry3d Tp = T_tool;
          Tp.translation() += T_tool.linear().col(0) * (opt_.pencil_length - L / 2);
          Tp.linear() = T_tool.linear() * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
          m.pencil = dCreateCapsule(m.robot_space, r, L - 2 * r);
          attach(m.pencil, Tp);
        }
      }
    }
    // The joint to the parent, at the root link's joint origin.
    if (root->parent_joint && root->parent_joint->type != urdf::Joint::FIXED) {
      const urdf::Joint& uj = *root->parent_joint;
      const int qi = model_.joint_index(uj.name);
      const Eigen::Vector3d axis = T_root.linear() * Eigen::Vector3d(uj.axis.x, uj.axis.y, uj.axis.z);
      const Eigen::Vector3d anchor = T_root.translation();
      Impl::Joint J{qi, nullptr, uj.type == urdf::Joint::PRISMATIC, qi >= 0 ? q[qi] : 0.0, 0.0, 0.0};
      if (J.slider) {
        J.id = dJointCreateSlider(m.world, nullptr);
        dJointAttach(J.id, body, parent);
        dJointSetSliderAxis(J.id, axis.x(), axis.y(), axis.z());
      } else {
        J.id = dJointCreateHinge(m.world, nullptr);
        dJointAttach(J.id, body, parent);
        dJointSetHingeAnchor(J.id, anchor.x(), anchor.y(), anchor.z());
        dJointSetHingeAxis(J.id, axis.x(), axis.y(), axis.z());
      }
      J.unwrapped = J.offset;
      // URDF position limits as ODE joint stops (relative to the pose the joint was built in). A hinge
      // stop must lie within +-pi of it; a wider range is left to the controller's limits.
      if (qi >= 0 && !model_.limits()[qi].continuous) {
        const double lo = model_.limits()[qi].lower - J.offset, hi = model_.limits()[qi].upper - J.offset;
        if (J.slider) {
          dJointSetSliderParam(J.id, dParamLoStop, lo);
          dJointSetSliderParam(J.id, dParamHiStop, hi);
        } else if (lo >= -M_PI && hi <= M_PI) {
          dJointSetHingeParam(J.id, dParamLoStop, lo);
          dJointSetHingeParam(J.id, dParamHiStop, hi);
        }
      }
      if (qi >= 0) m.joints[qi] = J;
      else m.joints.push_back(J);  // a movable joint the controller does not know: left passive
    }
    for (const auto& child : movable_children) build(child, body);
  };
  for (Hand h : {Hand::right, Hand::left}) {
    auto link = urdf->getLink(std::string(1, hand_prefix(h)) + "_shoulder_pan_link");
    if (!link) throw Error("sim: the URDF lacks the shoulder pan links");
    build(link, nullptr);
  }
  for (int i = 0; i < RobotModel::kNq; ++i)
    if (!m.joints[i].id) throw Error("sim: joint '" + model_.joint_names()[i] + "' was not built");
  if (!m.pencil) throw Error("sim: no right gripper tool frame for the pencil");
}

Eigen::VectorXd World::q() const {
  Eigen::VectorXd out(RobotModel::kNq);
  for (int i = 0; i < RobotModel::kNq; ++i) out[i] = impl_->joints[i].unwrapped;
  return out;
}

Eigen::VectorXd World::qd() const {
  Eigen::VectorXd out(RobotModel::kNq);
  for (int i = 0; i < RobotModel::kNq; ++i) {
    const auto& j = impl_->joints[i];
    out[i] = j.rate();
  }
  return out;
}

void World::set_torques(const Eigen::VectorXd& tau) {
  if (tau.size() != RobotModel::kNq || !tau.allFinite()) throw Error("set_torques: 16 finite torques expected");
  impl_->tau = tau;
}

Eigen::VectorXd World::applied_torques() const { return impl_->applied; }

void World::set_hand_wrench(Hand h, const Eigen::Vector3d& f, const Eigen::Vector3d& t) {
  impl_->hand_force[static_cast<int>(h)] = f;
  impl_->hand_torque[static_cast<int>(h)] = t;
}

Eigen::Isometry3d World::tool_pose(Hand h) const {
  dBodyID b = impl_->palm[static_cast<int>(h)];
  const dReal* p = dBodyGetPosition(b);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = from_ode(dBodyGetRotation(b));
  T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return T * impl_->palm_to_tool[static_cast<int>(h)];
}

void World::tool_velocity(Hand h, Eigen::Vector3d& v, Eigen::Vector3d& w) const {
  dBodyID b = impl_->palm[static_cast<int>(h)];
  const Eigen::Vector3d p = tool_pose(h).translation();
  dVector3 pv;
  dBodyGetPointVel(b, p.x(), p.y(), p.z(), pv);
  v = Eigen::Vector3d(pv[0], pv[1], pv[2]);
  const dReal* av = dBodyGetAngularVel(b);
  w = Eigen::Vector3d(av[0], av[1], av[2]);
}

Eigen::Vector3d World::pencil_tip() const {
  const Eigen::Isometry3d T = tool_pose(Hand::right);
  return T.translation() + T.linear().col(0) * (opt_.pencil_length + opt_.pencil_radius * 0);
}

Scene World::objects() const {
  Scene s;
  for (const auto& [name, g] : impl_->blocks) {
    const dReal* p = dGeomGetPosition(g);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = from_ode(dGeomGetRotation(g));
    T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    s[name] = T;
  }
  return s;
}

void World::step() {
  auto& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
#if defined(__SSE2__)
  // Flush denormals to zero: a resting arm's velocities decay into denormal numbers, which made each
  // step several times slower after a few seconds of idling (the server's sim idles most of the time).
  _mm_setcsr(_mm_getcsr() | 0x8040);
#endif
  dAllocateODEDataForThread(dAllocateMaskAll);
  // Joint torques: the command, the URDF damping and the arms' spring counterbalance.
  // (fixed-size: no allocation per step; the values are q()'s and qd()'s)
  Eigen::Matrix<double, RobotModel::kNq, 1> qv, qdv, counter = Eigen::Matrix<double, RobotModel::kNq, 1>::Zero();
  for (int i = 0; i < RobotModel::kNq; ++i) {
    const auto& j = m.joints[i];
    qv[i] = j.unwrapped;
    qdv[i] = j.rate();
  }
  if (!m.arm_gravity.empty()) {
    for (auto& a : m.arm_gravity) {
      for (size_t k = 0; k < a.qi.size(); ++k) a.q(k) = qv[a.qi[k]];
      chain_gravity(a.chain, a.q, Eigen::Vector3d(0, 0, -9.81), a.g);
      for (size_t k = 0; k < a.qi.size(); ++k) counter[a.qi[k]] = a.g(k);
    }
  } else {
    for (int i = 0; i < RobotModel::kNq; ++i) m.tq(m.tree_index[i]) = qv[i];
    if (m.torso_index >= 0) m.tq(m.torso_index) = opt_.torso;
    m.tree_id->CartToJnt(m.tq, m.tzero, m.tzero, KDL::WrenchMap(), m.ttau);
    for (int i = 0; i < RobotModel::kNq; ++i) counter[i] = m.ttau(m.tree_index[i]);
  }
  for (int i = 0; i < RobotModel::kNq; ++i) {
    const auto& j = m.joints[i];
    const double t = m.tau[i] - m.damping[i] * qdv[i] + counter[i];
    if (j.slider) dJointAddSliderForce(j.id, t);
    else dJointAddHingeTorque(j.id, t);
  }
  for (int h = 0; h < 2; ++h) {
    if (m.hand_force[h].isZero() && m.hand_torque[h].isZero()) continue;
    const Eigen::Vector3d p = tool_pose(static_cast<Hand>(h)).translation();
    dBodyAddForceAtPos(m.palm[h], m.hand_force[h].x(), m.hand_force[h].y(), m.hand_force[h].z(), p.x(), p.y(), p.z());
    dBodyAddTorque(m.palm[h], m.hand_torque[h].x(), m.hand_torque[h].y(), m.hand_torque[h].z());
  }
  // Contacts: robot against table and blocks (no self-collision).
  m.pencil_contacts.clear();
  size_t fb = 0;
  struct Ctx {
    World::Impl* m;
    size_t* fb;
    dNearCallback* near;
    const WorldOptions* opt;
  } ctx{&m, &fb, nullptr, &opt_};
  ctx.near = [](void* data, dGeomID a, dGeomID b) {
    auto& c = *static_cast<Ctx*>(data);
    if (dGeomIsSpace(a) || dGeomIsSpace(b)) {  // the robot's space against a scene geom: its geoms against it
      dSpaceCollide2(a, b, data, c.near);
      return;
    }
    dBodyID ba = dGeomGetBody(a), bb = dGeomGetBody(b);
    if ((ba != nullptr) == (bb != nullptr)) return;  // robot-robot or scene-scene
    dContact contact[4];
    const int n = dCollide(a, b, 4, &contact[0].geom, sizeof(dContact));
    const bool pencil = a == c.m->pencil || b == c.m->pencil;
    for (int i = 0; i < n; ++i) {
      contact[i].surface.mode = dContactSoftCFM | dContactSoftERP | dContactApprox1;
      contact[i].surface.mu = pencil ? 0.25 : 0.6;
      contact[i].surface.soft_cfm = 1e-5;
      contact[i].surface.soft_erp = 0.2;
      if (pencil && c.opt->pencil_stiffness > 0) {  // ODE's spring-damper form, shared by the n contacts
        const double k = c.opt->pencil_stiffness / n, d = c.opt->pencil_damping / n, h = c.opt->dt;
        contact[i].surface.soft_erp = h * k / (h * k + d);
        contact[i].surface.soft_cfm = 1.0 / (h * k + d);
      }
      dJointID j = dJointCreateContact(c.m->world, c.m->contacts, &contact[i]);
      dJointAttach(j, ba, bb);
      if (pencil && *c.fb < c.m->feedback.size()) {
        dJointSetFeedback(j, &c.m->feedback[(*c.fb)++]);
        c.m->pencil_contacts.emplace_back(j, Eigen::Vector3d(contact[i].geom.pos[0], contact[i].geom.pos[1], contact[i].geom.pos[2]));
      }
    }
  };
  dSpaceCollide(m.space, &ctx, ctx.near);
  if (opt_.quick_step) dWorldQuickStep(m.world, opt_.dt);
  else dWorldStep(m.world, opt_.dt);
  // Pencil marks: the normal force on the paper from the contact feedback.
  double force = 0;
  Eigen::Vector3d where = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < m.pencil_contacts.size(); ++k) {
    const dJointFeedback& f = m.feedback[k];
    const dBodyID pb = dGeomGetBody(m.pencil);
    const dReal* F = dJointGetBody(m.pencil_contacts[k].first, 0) == pb ? f.f1 : f.f2;
    const double fz = std::abs(F[2]);
    force += fz;
    where += fz * m.pencil_contacts[k].second;
  }
  dJointGroupEmpty(m.contacts);
  pencil_force_ = force;
  if (force > opt_.press_threshold) {
    const Eigen::Vector2d pt = paper_.to_paper(where / force);
    const bool on_paper = pt.x() >= 0 && pt.y() >= 0 && pt.x() <= paper_.rows * paper_.cell && pt.y() <= paper_.cols * paper_.cell;
    if (on_paper) {
      if (!pressing_) strokes_.emplace_back();
      auto& pts = strokes_.back().points;
      if (pts.empty() || (pts.back() - pt).norm() > 2e-4) pts.push_back(pt);
      pressing_ = true;
    } else {
      pressing_ = false;
    }
  } else {
    pressing_ = false;
  }
  // Joint readings, unwrapped.
  for (auto& j : m.joints) {
    if (j.slider) {
      j.unwrapped = j.offset + dJointGetSliderPosition(j.id);
      continue;
    }
    const double raw = dJointGetHingeAngle(j.id);
    j.unwrapped += wrap(raw - j.raw_prev);
    j.raw_prev = raw;
  }
  m.applied.swap(m.tau);
  m.tau.setZero();
  for (int h = 0; h < 2; ++h) m.hand_force[h] = m.hand_torque[h] = Eigen::Vector3d::Zero();
  time_ += opt_.dt;
  physics_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

DrawingMetrics drawing_metrics(const std::vector<Stroke>& strokes, const Eigen::Vector2d& target) {
  DrawingMetrics m;
  std::vector<Eigen::Vector2d> pts;
  for (const auto& s : strokes) pts.insert(pts.end(), s.points.begin(), s.points.end());
  m.points = static_cast<int>(pts.size());
  if (pts.empty()) return m;
  m.drawn = true;
  m.d_min = 1e300;
  for (const auto& p : pts) {
    const double d = (p - target).norm();
    m.d_min = std::min(m.d_min, d);
    m.d_max = std::max(m.d_max, d);
  }
  for (size_t i = 0; i < pts.size(); ++i)
    for (size_t j = i + 1; j < pts.size(); ++j) m.length = std::max(m.length, (pts[i] - pts[j]).norm());
  return m;
}

}  // namespace lfd::sim
