#include "lfd/task_space.hpp"

#include <sstream>

#include "lfd/error.hpp"

namespace lfd {

namespace {
constexpr const char* kKindNames[kNumTaskKinds] = {"position", "orientation", "gripper", "relative_position",
                                                   "alignment"};
constexpr int kKindDims[kNumTaskKinds] = {3, 4, 1, 3, 3};
bool needs_object(TaskKind k) { return k == TaskKind::relative_position || k == TaskKind::alignment; }

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}
}  // namespace

const char* kind_name(TaskKind k) { return kKindNames[static_cast<int>(k)]; }
int kind_dim(TaskKind k) { return kKindDims[static_cast<int>(k)]; }
std::optional<TaskKind> kind_from_name(const std::string& s) {
  for (int i = 0; i < kNumTaskKinds; ++i)
    if (s == kKindNames[i]) return static_cast<TaskKind>(i);
  return std::nullopt;
}

void TaskSpacePool::add(TaskKind k, Hand h, const std::string& object) {
  TaskSpace ts;
  ts.kind = k;
  ts.hand = h;
  ts.object = object;
  ts.dim = kind_dim(k);
  ts.offset = total_dim_;
  ts.name = std::string(hand_name(h)) + "." + kind_name(k) + (object.empty() ? "" : "." + object);
  total_dim_ += ts.dim;
  if (!object.empty() && std::find(objects_.begin(), objects_.end(), object) == objects_.end())
    objects_.push_back(object);
  spaces_.push_back(std::move(ts));
}

TaskSpacePool TaskSpacePool::full(const std::vector<std::string>& objects) {
  TaskSpacePool pool;
  for (Hand h : {Hand::right, Hand::left}) {
    pool.add(TaskKind::position, h, "");
    pool.add(TaskKind::orientation, h, "");
    pool.add(TaskKind::gripper, h, "");
    for (const auto& o : objects) {
      pool.add(TaskKind::relative_position, h, o);
      pool.add(TaskKind::alignment, h, o);
    }
  }
  return pool;
}

TaskSpacePool TaskSpacePool::from_names(const std::vector<std::string>& names) {
  const std::string accepted =
      "HAND.KIND or HAND.KIND.OBJECT with HAND right_hand|left_hand, KIND position|orientation|gripper "
      "(no object) or relative_position|alignment (with an object)";
  TaskSpacePool pool;
  for (const auto& n : names) {
    std::vector<std::string> parts;
    std::stringstream ss(n);
    for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
    if (parts.size() < 2 || parts.size() > 3) throw Error("task space name '" + n + "' is not HAND.KIND[.OBJECT]", accepted);
    Hand h;
    if (parts[0] == "right_hand") h = Hand::right;
    else if (parts[0] == "left_hand") h = Hand::left;
    else throw Error("task space '" + n + "': unknown hand '" + parts[0] + "'", accepted);
    auto k = kind_from_name(parts[1]);
    if (!k) throw Error("task space '" + n + "': unknown kind '" + parts[1] + "'", accepted);
    const std::string obj = parts.size() == 3 ? parts[2] : "";
    if (needs_object(*k) != !obj.empty())
      throw Error("task space '" + n + "': kind '" + parts[1] + (obj.empty() ? "' needs an object" : "' takes no object"), accepted);
    if (pool.index(n) >= 0) throw Error("task space '" + n + "' is listed twice", accepted);
    pool.add(*k, h, obj);
  }
  return pool;
}

std::vector<std::string> TaskSpacePool::names() const {
  std::vector<std::string> v;
  for (const auto& s : spaces_) v.push_back(s.name);
  return v;
}

int TaskSpacePool::index(const std::string& name) const {
  for (size_t i = 0; i < spaces_.size(); ++i)
    if (spaces_[i].name == name) return static_cast<int>(i);
  return -1;
}

void evaluate(const RobotModel& model, ModelData& data, const TaskSpacePool& pool, const Eigen::VectorXd& q,
              const Scene& scene, const Eigen::VectorXd* reference, PoolValues& out, bool with_jacobian) {
  const int D = pool.total_dim();
  out.y.resize(D);
  if (with_jacobian) out.J.setZero(D, RobotModel::kNq);
  out.available.assign(pool.size(), 1);
  bool need[2] = {false, false};
  for (const auto& ts : pool.spaces()) need[static_cast<int>(ts.hand)] = true;
  for (Hand h : {Hand::right, Hand::left})
    if (need[static_cast<int>(h)]) hand_kinematics(model, data, h, q, out.hands[static_cast<int>(h)], with_jacobian);

  for (int i = 0; i < pool.size(); ++i) {
    const TaskSpace& ts = pool.spaces()[i];
    const HandKinematics& hk = out.hands[static_cast<int>(ts.hand)];
    const int off = ts.offset;
    const int col = RobotModel::arm_offset(ts.hand);
    const Eigen::Vector3d p = hk.pose.translation();
    const Eigen::Matrix3d R = hk.pose.linear();
    const auto Jv = hk.jacobian.topRows<3>();
    const auto Jw = hk.jacobian.bottomRows<3>();
    const Eigen::Isometry3d* obj = nullptr;
    if (!ts.object.empty()) {
      auto it = scene.find(ts.object);
      if (it == scene.end()) {
        out.available[i] = 0;
        out.y.segment(off, ts.dim).setZero();
        continue;
      }
      obj = &it->second;
    }
    switch (ts.kind) {
      case TaskKind::position:
        out.y.segment<3>(off) = p;
        if (with_jacobian) out.J.block<3, 7>(off, col) = Jv;
        break;
      case TaskKind::orientation: {
        Eigen::Quaterniond quat(R);
        Eigen::Vector4d v(quat.w(), quat.x(), quat.y(), quat.z());
        double sign = 1.0;
        if (reference) sign = v.dot(reference->segment<4>(off)) < 0 ? -1.0 : 1.0;
        else if (v[0] < 0) sign = -1.0;
        v *= sign;
        out.y.segment<4>(off) = v;
        if (with_jacobian) {
          // qdot = 1/2 (omega as a pure quaternion) * q, omega in the base frame.
          Eigen::Matrix<double, 4, 3> G;
          const Eigen::Vector3d xyz = v.tail<3>();
          G.row(0) = -0.5 * xyz.transpose();
          G.bottomRows<3>() = 0.5 * (v[0] * Eigen::Matrix3d::Identity() - skew(xyz));
          out.J.block<4, 7>(off, col) = G * Jw;
        }
        break;
      }
      case TaskKind::gripper: {
        const int g = RobotModel::gripper_index(ts.hand);
        out.y[off] = q[g];
        if (with_jacobian) out.J(off, g) = 1.0;
        break;
      }
      case TaskKind::relative_position: {
        const Eigen::Matrix3d Ro = obj->linear();
        out.y.segment<3>(off) = Ro.transpose() * (p - obj->translation());
        if (with_jacobian) out.J.block<3, 7>(off, col) = Ro.transpose() * Jv;
        break;
      }
      case TaskKind::alignment: {
        const Eigen::Matrix3d Ro = obj->linear();
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d hkax = R.col(k), okax = Ro.col(k);
          out.y[off + k] = hkax.dot(okax);
          // d/dt (h . o) = (omega x h) . o = omega . (h x o)
          if (with_jacobian) out.J.block<1, 7>(off + k, col) = hkax.cross(okax).transpose() * Jw;
        }
        break;
      }
    }
  }
}

double task_distance(const TaskSpace& ts, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const double d = (a - b).norm();
  return ts.kind == TaskKind::orientation ? std::min(d, (a + b).norm()) : d;
}

}  // namespace lfd
