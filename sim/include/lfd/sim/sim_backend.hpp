#pragma once
// The sim backend: lfd::Backend over the in-process ODE world. The owner's control loop calls step()
// at 1 kHz (one thread owns the world); every other method may be called from any thread.
//   relaxed arm: no motor torque, the spring counterbalance carries it (kinesthetic teaching);
//   held arm:    a joint-space hold at the pose where it was held (computed-torque PD on the model);
//   torques:     the controller's motor torques, for arms neither relaxed nor held;
//   base:        a twist that moves the robot relative to the table, zeroed after the dead-man timeout.
#include <condition_variable>
#include <deque>
#include <functional>
#include <optional>
#include <thread>
#include <memory>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>

#include "lfd/backend.hpp"
#include "lfd/sim/camera.hpp"
#include "lfd/sim/world.hpp"

namespace lfd::sim {

struct SimBackendOptions {
  WorldOptions world;
  CameraOptions camera;
  bool truth_poses = false;   // object poses from the simulator instead of the camera
  double perception_period = 0.2;  // s between camera detections
  // true: render and detect on a perception thread (about 17 ms) while the world steps on, as a real
  // camera pipeline does; the poses arrive when detection is done. false: in step(), so results depend
  // only on simulated time (experiments, tests at full speed).
  bool async_perception = false;
  // How a camera view becomes a scene; empty: perceive_blocks(view, camera, seed). Another detector
  // (a recorded scene, a slower model, a test's gate) runs in the same place, on the same thread.
  std::function<Scene(const CameraView&, const CameraOptions&, unsigned seed)> detect;
  double hold_frequency = 6.0;     // Hz, the held arms' joint stiffness (critically damped)
  // true: behave as a position-controlled robot (the PR2 over ROS): torque_controlled() is false, so
  // the session sends joint targets, which the arms follow with the hold stiffness.
  bool position_controlled = false;
};

class SimBackend final : public Backend {
 public:
  SimBackend(const RobotModel& model, const SimBackendOptions& opt = {});
  ~SimBackend() override;

  // Backend
  [[nodiscard]] RobotSnapshot state() const override;
  void command_torques(const Eigen::VectorXd& tau) override;
  void command_joint_targets(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) override;
  [[nodiscard]] std::string relax_arm(Hand h) override;
  void hold_arm(Hand h) override;
  void command_base(const BaseTwist& twist, double deadman) override;
  void say(const std::string& text) override;
  [[nodiscard]] bool torque_controlled() const override { return !opt_.position_controlled; }

  /// One physics tick (call from the one thread that owns the world).
  void step();
  /// The head camera's current image (BGR, 640x480).
  [[nodiscard]] cv::Mat camera_image() const;
  /// Sim-only: the world, for the scene editor and the simulated teacher (owner thread only).
  [[nodiscard]] World& world() { return *world_; }
  /// Look at the scene now (after the scene was edited) instead of at the next perception period.
  void refresh_perception();
  /// Texts said so far (the sim has no speaker; the server speaks them).
  [[nodiscard]] std::deque<std::string> said() const;

 private:
  void publish();
  const RobotModel& model_;
  SimBackendOptions opt_;
  std::unique_ptr<World> world_;
  std::unique_ptr<ModelData> data_;
  mutable std::mutex mu_;
  RobotSnapshot snapshot_;
  enum class ArmMode { torque, relaxed, held };
  ArmMode mode_[2] = {ArmMode::held, ArmMode::held};
  bool hold_pending_[2] = {true, true};
  Eigen::VectorXd hold_q_, tau_cmd_, target_q_, target_qd_;
  bool targets_ = false;
  BaseTwist twist_;
  double twist_until_ = -1;
  double next_perception_ = 0;
  Scene seen_;
  // The perception thread (async_perception): one view in, one scene out.
  std::thread perceiver_;
  std::mutex pmu_;
  std::condition_variable pcv_;
  std::optional<std::pair<CameraView, unsigned>> pending_;
  std::optional<Scene> detected_;
  long generation_ = 0;        // views older than a refresh_perception() are discarded
  long pending_generation_ = 0;
  bool perceiver_stop_ = false;
  std::deque<std::string> said_;
};

}  // namespace lfd::sim
