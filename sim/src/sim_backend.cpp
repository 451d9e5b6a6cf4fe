#include "lfd/sim/sim_backend.hpp"

#include <cmath>

#include "lfd/error.hpp"
#include "lfd/sim/teacher.hpp"

namespace lfd::sim {

SimBackend::SimBackend(const RobotModel& model, const SimBackendOptions& opt)
    : model_(model), opt_(opt), world_(std::make_unique<World>(model, opt.world)), data_(std::make_unique<ModelData>(model)) {
  if (!opt_.detect)
    opt_.detect = [](const CameraView& v, const CameraOptions& c, unsigned seed) { return perceive_blocks(v, c, seed); };
  data_->set_torso(opt.world.torso);
  world_->reset(posture_for_tip(*world_, teacher_start_tip(*world_)));
  hold_q_ = world_->q();
  tau_cmd_ = Eigen::VectorXd::Zero(RobotModel::kNq);
  target_q_ = hold_q_;
  target_qd_ = Eigen::VectorXd::Zero(RobotModel::kNq);
  seen_ = opt.truth_poses ? world_->objects() : opt_.detect(camera_view(*world_), opt_.camera, 0);
  if (opt.async_perception && !opt.truth_poses)
    perceiver_ = std::thread([this] {
      for (;;) {
        std::pair<CameraView, unsigned> job;
        long gen = 0;
        {
          std::unique_lock<std::mutex> lock(pmu_);
          pcv_.wait(lock, [&] { return perceiver_stop_ || pending_.has_value(); });
          if (perceiver_stop_) return;
          job = std::move(*pending_);
          gen = pending_generation_;
        }
        Scene seen = opt_.detect(job.first, opt_.camera, job.second);
        std::lock_guard<std::mutex> lock(pmu_);
        if (gen == generation_) detected_ = std::move(seen);
        pending_.reset();  // free for the next view
      }
    });
  publish();
}

SimBackend::~SimBackend() {
  {
    std::lock_guard<std::mutex> lock(pmu_);
    perceiver_stop_ = true;
  }
  pcv_.notify_all();
  if (perceiver_.joinable()) perceiver_.join();
}

RobotSnapshot SimBackend::state() const {
  std::lock_guard<std::mutex> lock(mu_);
  return snapshot_;
}

void SimBackend::command_torques(const Eigen::VectorXd& tau) {
  if (tau.size() != RobotModel::kNq || !tau.allFinite()) throw Error("command_torques: 16 finite torques expected");
  std::lock_guard<std::mutex> lock(mu_);
  tau_cmd_ = tau;
  targets_ = false;
  for (auto& m : mode_)
    if (m == ArmMode::held) m = ArmMode::torque;
}

void SimBackend::command_joint_targets(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  if (q.size() != RobotModel::kNq || qd.size() != RobotModel::kNq || !q.allFinite() || !qd.allFinite())
    throw Error("command_joint_targets: 16 finite positions and velocities expected");
  std::lock_guard<std::mutex> lock(mu_);
  target_q_ = q;
  target_qd_ = qd;
  targets_ = true;
  for (auto& m : mode_)
    if (m == ArmMode::held) m = ArmMode::torque;
}

std::string SimBackend::relax_arm(Hand h) {
  std::lock_guard<std::mutex> lock(mu_);
  mode_[static_cast<int>(h)] = ArmMode::relaxed;
  snapshot_.arm_relaxed[static_cast<int>(h)] = true;
  return "";
}

void SimBackend::hold_arm(Hand h) {
  std::lock_guard<std::mutex> lock(mu_);
  mode_[static_cast<int>(h)] = ArmMode::held;
  hold_pending_[static_cast<int>(h)] = true;  // hold where the arm is at the next tick
  snapshot_.arm_relaxed[static_cast<int>(h)] = false;
}

void SimBackend::command_base(const BaseTwist& twist, double deadman) {
  if (!std::isfinite(twist.vx) || !std::isfinite(twist.vy) || !std::isfinite(twist.wz) || !(deadman > 0))
    throw Error("command_base: finite velocities and a positive dead-man timeout expected");
  std::lock_guard<std::mutex> lock(mu_);
  twist_ = twist;
  twist_until_ = world_->time() + deadman;
}

void SimBackend::say(const std::string& text) {
  std::lock_guard<std::mutex> lock(mu_);
  said_.push_back(text);
  if (said_.size() > 100) said_.pop_front();
}

std::deque<std::string> SimBackend::said() const {
  std::lock_guard<std::mutex> lock(mu_);
  return said_;
}

cv::Mat SimBackend::camera_image() const {
  std::lock_guard<std::mutex> lock(mu_);
  return render_head_camera(*world_, opt_.camera, static_cast<unsigned>(world_->time() * 1000));
}

void SimBackend::step() {
  const int n = RobotModel::kNq;
  const double dt = world_->options().dt;
  Eigen::VectorXd q = world_->q(), qd = world_->qd();
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  {
    std::lock_guard<std::mutex> lock(mu_);
    // The model's dynamics only when an arm is held or follows joint targets (not for motor torques
    // or a relaxed arm: most of a reproduction's ticks).
    Eigen::MatrixXd M;
    Eigen::VectorXd h, G;
    bool need = false;
    for (int a = 0; a < 2; ++a) need = need || mode_[a] == ArmMode::held || (mode_[a] == ArmMode::torque && targets_);
    if (need) {
      dynamics(model_, *data_, q, qd, M, h);
      gravity(model_, *data_, q, G);
    }
    const double w = 2 * M_PI * opt_.hold_frequency;
    for (Hand hand : {Hand::right, Hand::left}) {
      const int a = static_cast<int>(hand);
      std::vector<int> idx;
      for (int i = 0; i < RobotModel::kArmDof; ++i) idx.push_back(RobotModel::arm_offset(hand) + i);
      idx.push_back(RobotModel::gripper_index(hand));
      if (hold_pending_[a]) {
        for (int i : idx) hold_q_[i] = q[i];
        hold_pending_[a] = false;
      }
      if (mode_[a] == ArmMode::relaxed) continue;  // no motor torque: the counterbalance alone
      if (mode_[a] == ArmMode::torque && !targets_) {
        for (int i : idx) tau[i] = tau_cmd_[i];
        continue;
      }
      // Held, or following joint targets: computed torque on the model, tau = M acc + C qd + D qd
      // (gravity is carried by the counterbalance), critically damped at hold_frequency.
      const Eigen::VectorXd& goal = mode_[a] == ArmMode::held ? hold_q_ : target_q_;
      Eigen::VectorXd acc = Eigen::VectorXd::Zero(n);
      for (int i : idx) {
        const double vgoal = mode_[a] == ArmMode::held ? 0.0 : target_qd_[i];
        acc[i] = w * w * (goal[i] - q[i]) + 2 * w * (vgoal - qd[i]);
      }
      const Eigen::VectorXd t = M * acc;
      for (int i : idx) tau[i] = t[i] + h[i] - G[i] + model_.limits()[i].damping * qd[i];
    }
    for (int i = 0; i < n; ++i) tau[i] = std::clamp(tau[i], -model_.limits()[i].effort, model_.limits()[i].effort);
    if (world_->time() < twist_until_)
      world_->move_base(twist_.vx * dt, twist_.vy * dt, twist_.wz * dt);
    else
      twist_ = BaseTwist{};
  }
  world_->set_torques(tau);
  world_->step();
  publish();
}

void SimBackend::refresh_perception() {
  // At once and here, also with async perception: the next command must see the edited scene.
  seen_ = opt_.truth_poses ? world_->objects() : opt_.detect(camera_view(*world_), opt_.camera, static_cast<unsigned>(world_->time() * 1000));
  next_perception_ = world_->time() + opt_.perception_period;
  if (perceiver_.joinable()) {
    std::lock_guard<std::mutex> lock(pmu_);
    detected_.reset();  // an older view's result must not overwrite this one
    ++generation_;
  }
  publish();
}

void SimBackend::publish() {
  RobotSnapshot s;
  s.time = world_->time();
  s.joint_names = model_.joint_names();
  s.q = world_->q();
  s.qd = world_->qd();
  s.torso = world_->options().torso;
  if (world_->time() >= next_perception_) {
    const auto seed = static_cast<unsigned>(world_->time() * 1000);
    if (opt_.truth_poses) {
      seen_ = world_->objects();
    } else if (perceiver_.joinable()) {
      std::lock_guard<std::mutex> lock(pmu_);
      if (!pending_) {
        pending_.emplace(camera_view(*world_), seed);
        pending_generation_ = generation_;
        pcv_.notify_one();
      }
    } else {
      seen_ = opt_.detect(camera_view(*world_), opt_.camera, seed);
    }
    next_perception_ = world_->time() + opt_.perception_period;
  }
  if (perceiver_.joinable()) {
    std::lock_guard<std::mutex> lock(pmu_);
    if (detected_) {
      seen_ = std::move(*detected_);
      detected_.reset();
    }
  }
  s.objects = seen_;
  s.base_pose = world_->base_pose();
  std::lock_guard<std::mutex> lock(mu_);
  s.effort = tau_cmd_;
  s.arm_relaxed[0] = mode_[0] == ArmMode::relaxed;
  s.arm_relaxed[1] = mode_[1] == ArmMode::relaxed;
  s.healthy = true;
  snapshot_ = std::move(s);
}

}  // namespace lfd::sim
