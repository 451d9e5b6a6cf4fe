#pragma once
// Task spaces of thesis §5.4.1 (DESIGN §3): for each hand position (3), orientation (unit quaternion
// w,x,y,z, 4), gripper gap (1), and per scene object relative_position (3, the tool frame's position
// in the object frame) and alignment (3, dot products of the gripper's and the object's x, y, z axes).
// Each map gives its value y = phi(q, scene) and its Jacobian dy/dq (rows of the pool, kNq columns).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lfd/robot_model.hpp"

namespace lfd {

enum class TaskKind { position = 0, orientation = 1, gripper = 2, relative_position = 3, alignment = 4 };
inline constexpr int kNumTaskKinds = 5;
[[nodiscard]] const char* kind_name(TaskKind k);
[[nodiscard]] std::optional<TaskKind> kind_from_name(const std::string& s);
[[nodiscard]] int kind_dim(TaskKind k);

struct TaskSpace {
  std::string name;    // "right_hand.position", "left_hand.alignment.blue_block", ...
  TaskKind kind{};
  Hand hand{};
  std::string object;  // empty for hand-only kinds
  int dim = 0;
  int offset = 0;      // first row of this task space in the pool's stacked vector
};

/// Object poses in the robot's base frame, by object name.
using Scene = std::map<std::string, Eigen::Isometry3d>;

class TaskSpacePool {
 public:
  TaskSpacePool() = default;
  /// The full pool of §5.4.1 for both hands and the given objects.
  static TaskSpacePool full(const std::vector<std::string>& objects);
  /// A pool from task-space names; throws lfd::Error naming the first name it cannot read.
  static TaskSpacePool from_names(const std::vector<std::string>& names);

  [[nodiscard]] const std::vector<TaskSpace>& spaces() const { return spaces_; }
  [[nodiscard]] int size() const { return static_cast<int>(spaces_.size()); }
  [[nodiscard]] int total_dim() const { return total_dim_; }
  [[nodiscard]] const std::vector<std::string>& objects() const { return objects_; }
  [[nodiscard]] std::vector<std::string> names() const;
  /// Index of the task space with this name, or -1.
  [[nodiscard]] int index(const std::string& name) const;

 private:
  void add(TaskKind k, Hand h, const std::string& object);
  std::vector<TaskSpace> spaces_;
  std::vector<std::string> objects_;
  int total_dim_ = 0;
};

/// Values and Jacobians of every task space of a pool.
struct PoolValues {
  Eigen::VectorXd y;                 // (pool.total_dim())
  Eigen::MatrixXd J;                 // (pool.total_dim() x kNq), filled when requested
  std::vector<char> available;       // per task space: 0 when its object is not in the scene
  HandKinematics hands[2];
};

/// Evaluate all task maps at q (dim kNq) in scene.
/// \param reference when given (dim total_dim), each quaternion takes the sign closest to its segment of
///        reference (sign continuity); otherwise the sign with w >= 0.
void evaluate(const RobotModel& model, ModelData& data, const TaskSpacePool& pool, const Eigen::VectorXd& q,
              const Scene& scene, const Eigen::VectorXd* reference, PoolValues& out, bool with_jacobian);

/// Distance between two values of one task space (sign-invariant for quaternions).
[[nodiscard]] double task_distance(const TaskSpace& ts, const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace lfd
