#pragma once
// The simulated drawing scene (ODE, double precision, 1 kHz): the PR2's arms built from the project's
// URDF (one body per group of links joined by fixed joints, hinges and sliders for the movable joints,
// URDF damping and the arms' spring counterbalance), a table with a sheet of graph paper, a green and a
// blue block, and a pencil held in the right gripper that leaves a drawn polyline where it presses on
// the paper. One thread owns a World; others read copies of its state.
//
// Frames: the robot's base_footprint is the world origin (x forward, y left, z up); driving the base
// moves the table, paper and blocks instead (their pose relative to the robot is what matters).
#include <array>
#include <optional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lfd/robot_model.hpp"
#include "lfd/task_space.hpp"

namespace lfd::sim {

/// The sheet of graph paper: 6 rows x 5 columns, addressed as in the thesis (column from the left,
/// row from the top). Seen from the robot: row 1 is the far edge, column 1 the left edge (+y).
struct Paper {
  int cols = 5, rows = 6;
  double cell = 0.05;  // m
  /// Paper frame in the base frame: origin at the far-left corner on the table top, x down the rows
  /// (toward the robot), y along the columns (to the robot's right), z up.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  /// Centre of a cell (1-based) in paper coordinates (m) and in the base frame.
  [[nodiscard]] Eigen::Vector2d cell_center_paper(int col, int row) const {
    return {(row - 0.5) * cell, (col - 0.5) * cell};
  }
  [[nodiscard]] Eigen::Vector3d cell_center(int col, int row) const {
    const Eigen::Vector2d p = cell_center_paper(col, row);
    return pose * Eigen::Vector3d(p.x(), p.y(), 0.0);
  }
  [[nodiscard]] bool valid(int col, int row) const { return col >= 1 && col <= cols && row >= 1 && row <= rows; }
  /// Base-frame point to paper coordinates (x, y in the paper plane).
  [[nodiscard]] Eigen::Vector2d to_paper(const Eigen::Vector3d& p) const { return (pose.inverse() * p).head<2>(); }
};

/// The table: a box whose top is the paper plane, centred under the paper (paper coordinates).
struct TableBox {
  static constexpr double kSize[3] = {0.6, 0.8, 0.05};  // m along the paper's x, y, z
  /// Its centre in paper coordinates.
  [[nodiscard]] static Eigen::Vector3d center_paper() { return {0.15, 0.125, -kSize[2] / 2}; }
};

struct WorldOptions {
  double dt = 0.001;           // s
  double torso = 0.0;          // m, fixed torso lift (low: the head camera is nearer the paper)
  double pencil_length = 0.10; // m beyond the tool frame along its x axis (tip)
  double pencil_radius = 0.004;
  double press_threshold = 0.3;  // N normal force for the pencil to mark the paper
  // The pencil held in the gripper's padded fingers gives way like a spring-damper along its contacts
  // (N/m, N s/m; 0 stiffness: as rigid as any other contact).
  double pencil_stiffness = 3000.0;
  double pencil_damping = 30.0;
  double block_size = 0.04;    // m, cubes
  bool quick_step = false;     // dWorldQuickStep instead of dWorldStep
  // >= 0: a third block carrying this marker, which no configured object names: the camera sees it as
  // "marker_<id>" (lfd::marker_key, also its name here) until the teacher names it. At (5, 1), the far right corner, away from the hand's paths.
  int third_block_marker = -1;
};

struct Stroke {
  std::vector<Eigen::Vector2d> points;  // m, paper coordinates
};

/// The drawing task's target (thesis §6): the cell below the blue block, one row nearer the robot;
/// none when the blue block is on the last row. The one place of this rule.
[[nodiscard]] inline std::optional<std::array<int, 2>> target_cell(const Paper& paper, const std::array<int, 2>& blue) {
  const std::array<int, 2> t{blue[0], blue[1] + 1};
  if (!paper.valid(t[0], t[1])) return std::nullopt;
  return t;
}

class World {
 public:
  World(const RobotModel& model, const WorldOptions& opt = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  [[nodiscard]] const RobotModel& model() const { return model_; }
  [[nodiscard]] const WorldOptions& options() const { return opt_; }
  [[nodiscard]] const Paper& paper() const { return paper_; }

  /// Put every joint at q (kNq) with zero velocity (bodies rebuilt in that pose).
  void reset(const Eigen::VectorXd& q);
  /// The blocks: "blue_block", "green_block" and the third block's marker_key, if it has one.
  [[nodiscard]] std::vector<std::string> blocks() const;
  /// Place a block (one of blocks()) on a cell; throws lfd::Error for a bad name or cell.
  void place_block(const std::string& name, int col, int row);
  /// Place several blocks at once, all or nothing (blocks may swap cells); throws lfd::Error naming the
  /// first bad name, cell or collision, and then nothing has moved.
  void place_blocks(const std::vector<std::pair<std::string, std::array<int, 2>>>& moves);
  [[nodiscard]] std::array<int, 2> block_cell(const std::string& name) const;
  /// Where a block really is (base frame): on its cell, sitting on the paper, aligned with it.
  [[nodiscard]] Eigen::Isometry3d block_pose(const std::string& name) const;
  /// The block the drawing task's target is below (thesis §6: the blue block); throws lfd::Error for a
  /// name not in blocks().
  void set_target_block(const std::string& name);
  [[nodiscard]] const std::string& target_block() const { return target_block_; }
  /// target_cell() of the target block where it is now.
  [[nodiscard]] std::optional<std::array<int, 2>> target_cell() const { return sim::target_cell(paper_, block_cell(target_block_)); }

  /// Joint torques (kNq) applied during the next step (the counterbalance is added by the world).
  void set_torques(const Eigen::VectorXd& tau);
  /// The motor torques (kNq) the last step applied (without the counterbalance and joint damping).
  [[nodiscard]] Eigen::VectorXd applied_torques() const;
  /// A force (N) and torque (Nm) on a hand's tool frame for the next step (the teacher's hand).
  void set_hand_wrench(Hand h, const Eigen::Vector3d& force, const Eigen::Vector3d& torque);
  void step();

  [[nodiscard]] double time() const { return time_; }
  [[nodiscard]] Eigen::VectorXd q() const;
  [[nodiscard]] Eigen::VectorXd qd() const;
  /// True object poses in the base frame.
  [[nodiscard]] Scene objects() const;
  /// Pose of the tool frame from the simulated bodies (not from the model).
  [[nodiscard]] Eigen::Isometry3d tool_pose(Hand h) const;
  [[nodiscard]] Eigen::Vector3d pencil_tip() const;
  /// Linear velocity of the tool frame's origin and angular velocity of the hand, base frame.
  void tool_velocity(Hand h, Eigen::Vector3d& v, Eigen::Vector3d& w) const;
  /// Base pose in the room (x, y, yaw); moving the base moves the scene relative to the robot.
  void move_base(double dx, double dy, double dyaw);
  [[nodiscard]] Eigen::Vector3d base_pose() const { return base_; }
  /// Seconds of wall time spent in ODE's step and collision (for the real-time factor).
  [[nodiscard]] double physics_seconds() const { return physics_seconds_; }

  [[nodiscard]] const std::vector<Stroke>& strokes() const { return strokes_; }
  void clear_drawing() { strokes_.clear(); pressing_ = false; }
  [[nodiscard]] double pencil_force() const { return pencil_force_; }

 private:
  struct Impl;
  void update_scene_geoms();
  void build_robot(const Eigen::VectorXd& q);
  void destroy_robot();
  const RobotModel& model_;
  WorldOptions opt_;
  Paper paper_;
  std::unique_ptr<Impl> impl_;
  double time_ = 0;
  Eigen::Vector3d base_{0, 0, 0};
  std::vector<Stroke> strokes_;
  bool pressing_ = false;
  double pencil_force_ = 0;
  double physics_seconds_ = 0;
  std::map<std::string, std::array<int, 2>> blocks_;
  std::string target_block_ = "blue_block";
};

/// Drawing metrics of §6.2 in metres: nearest and furthest drawn point to the target (paper
/// coordinates) and the largest distance between two drawn points. `drawn` is false when nothing was
/// drawn (the distances are then meaningless and must be reported as "nothing drawn").
struct DrawingMetrics {
  bool drawn = false;
  double d_min = 0, d_max = 0, length = 0;
  int points = 0;
};
[[nodiscard]] DrawingMetrics drawing_metrics(const std::vector<Stroke>& strokes, const Eigen::Vector2d& target);

/// Rotation of a tool frame holding the pencil straight down: x down, y left, z forward.
[[nodiscard]] Eigen::Matrix3d pencil_down();

/// Full-pose IK of one arm (KDL Levenberg-Marquardt) for the tool frame at T (base frame).
/// Throws lfd::Error when it does not converge within 1 mm / 0.01 rad.
[[nodiscard]] Eigen::VectorXd arm_ik(const RobotModel& model, double torso, Hand h, const Eigen::Isometry3d& T,
                                     const Eigen::VectorXd& seed);

}  // namespace lfd::sim
