#pragma once
// The simulator beside the robot and the composition root that chooses it.
//
// What a simulator adds to a robot: the paper (what the pencil drew, the block cells, the target cell
// and the pencil's place), moving the blocks, and the simulated teacher who demonstrates and makes the
// calibration motions. Two exist:
//   EmbeddedSim  the ODE world in this process, stepped by the control loop (backend "sim");
//   RosSim       lfd-sim-ros over its ROS services and its drawing report (backend "ros"; a real PR2
//                offers none of them, and says so when asked).
// make_robot builds the robot model, the Backend and its Simulator from the options once; the App gets
// them injected and never asks which backend it runs.
#include <array>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/backend.hpp"
#include "lfd/robot_model.hpp"
#include "lfd/server/loop.hpp"
#include "lfd/server/ros_config.hpp"
#include "lfd/sim/world.hpp"

namespace lfd::sim {
class SimBackend;
}

namespace lfd::server {

/// Block names to [column, row], as PUT /sim/scene gives them.
using BlockMoves = std::vector<std::pair<std::string, std::array<int, 2>>>;

/// What the teacher does with the session, each step on the control loop's thread.
struct TeacherSteps {
  std::function<std::string()> ready;  // before anything moves: "" or why the robot cannot be taught now
  std::function<std::string()> begin;  // the arm at the teacher's start pose: start recording ("" or why not)
  std::function<void()> end;           // the teacher's motion is done: stop recording
};

/// How a teacher's motion went: done (end() ran), refused (why; end() did not run), or timed out
/// (the motion is still going; end() runs when it is done).
struct TeacherOutcome {
  enum Kind { done, refused, timed_out } kind = done;
  std::string why;
};

class Simulator {
 public:
  virtual ~Simulator() = default;
  /// The simulator's clock when the control loop paces by it (the embedded world's time, s); nullopt:
  /// the loop counts its own ticks (a robot over ROS runs on the wall clock).
  [[nodiscard]] virtual std::optional<double> time() const { return std::nullopt; }
  /// Loop thread, around each tick of the session: what moves by itself (the teacher's hand, the
  /// world's physics) moves before; a teacher whose motion is done ends after.
  virtual void before_tick() {}
  virtual void after_tick() {}
  /// Loop thread: a reproduction starts, so what was drawn before is old.
  virtual void clear_drawing() = 0;
  /// Loop thread: counts the clearings of the paper (by clear_drawing and by the simulator itself).
  [[nodiscard]] virtual long drawing_epoch() const = 0;
  /// Loop thread: the strokes drawn since the paper was last cleared (m on the paper).
  [[nodiscard]] virtual std::vector<sim::Stroke> strokes() = 0;
  /// Loop thread: {"cells": {block: [column, row]}, "target_cm": [x, y] (the cell below the blue
  /// block, sim::target_cell's rule; absent when there is none), "pencil_cm": [x, y] or null}.
  [[nodiscard]] virtual nlohmann::json scene() = 0;
  /// The scene's cells as GET /sim/scene gives them, or why there are none (lfd-sim-ros is silent).
  [[nodiscard]] virtual std::optional<std::string> no_scene(const nlohmann::json& cells) const {
    (void)cells;
    return std::nullopt;
  }
  /// Not on the loop thread: move blocks, all or none, and return when the robot perceives the new
  /// scene: "" or why not (a 409). lfd::Error for a bad name or cell (a 400).
  virtual std::string place_blocks(ControlLoop& loop, const BlockMoves& moves) = 0;
  /// The block the drawing task's target cell is below (sim::World::set_target_block): "" done, else
  /// why not (an unknown block is an lfd::Error naming the known ones).
  virtual std::string set_target_block(ControlLoop&, const std::string& block) {
    return block == "blue_block" ? "" : "this simulator's target is below the blue block only";
  }
  /// Not on the loop thread: the teacher takes the arm to the start pose, then begin(), its motion
  /// (a demonstration to the target cell), then end().
  virtual TeacherOutcome demonstrate(ControlLoop& loop, const TeacherSteps& steps, std::chrono::seconds timeout) = 0;
  /// Whether the teacher makes calibration motions (§6.1) here.
  [[nodiscard]] virtual bool makes_calibration_motions() const { return false; }
  /// Not on the loop thread: one calibration motion (a random one from the start pose) between
  /// begin() and end().
  virtual TeacherOutcome calibration_motion(ControlLoop& loop, const TeacherSteps& steps, std::chrono::seconds timeout) {
    (void)loop, (void)steps, (void)timeout;
    return {TeacherOutcome::refused, "this simulator makes no calibration motions"};
  }
};

class RosBackend;

/// The embedded world (the SimBackend's, stepped by the control loop) as the simulator.
std::unique_ptr<Simulator> make_embedded_sim(sim::SimBackend& robot);
/// lfd-sim-ros's services and drawing report through the ROS backend.
std::unique_ptr<Simulator> make_ros_sim(RosBackend& robot, const RosConfig& cfg);

// ---- the composition root ---------------------------------------------------------------------------

struct RobotOptions {
  std::string backend = "sim";  // "sim": the embedded ODE world; "ros": a PR2 (or lfd-sim-ros) over ROS1
  std::string ros_config = LFD_DEFAULT_ROS_CONFIG;  // ros: the topics and services
  bool project_urdf = false;    // ros: the project's URDF instead of the robot's /robot_description
  double ros_wait = 5.0;        // ros: s to wait for the master at start for /robot_description
  std::string urdf_path = LFD_DEFAULT_URDF;  // the project's URDF
  double sim_speed = 1.0;       // sim: simulated seconds per wall second; 0: as fast as possible (tests)
  bool truth_poses = false;     // sim: perceive the blocks' true poses (no camera)
};

/// The robot as the App runs it. The model is held by pointer: the backend keeps a reference to it.
struct Robot {
  std::string kind;  // the backend's name, "sim" or "ros" (GET /health, the state)
  std::unique_ptr<const RobotModel> model;
  std::string urdf;                      // the URDF text the model was built from (GET /robot/urdf)
  std::unique_ptr<Backend> backend;
  std::unique_ptr<Simulator> simulator;  // never null for the backends above
  double loop_speed = 1.0;               // the control loop's pace (ControlLoop::Options::speed)
};

/// Build the robot the options name (lfd::Error for an unknown backend; for ros, the robot's own URDF
/// from /robot_description unless project_urdf, waiting ros_wait s for the master).
Robot make_robot(const RobotOptions& o);

}  // namespace lfd::server
