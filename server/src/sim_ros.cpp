// lfd-sim-ros: the simulated PR2 (the ODE world of lfd_sim) as a ROS node that behaves like a PR2
// toward the ros backend (PR2_FACTS.md §2), with the names of server/ros/pr2.json:
//   publishes  /joint_states (100 Hz, every joint by name, torso_lift_joint included),
//              /base_odometry/odom (nav_msgs/Odometry, 100 Hz: the base's pose in "odom_combined" and its
//              velocity in base_footprint, as the PR2's Pr2Odometry controller),
//              /ar_pose_marker (AlvarMarkers in torso_lift_link, at the perception rate: the two blocks
//              and a third whose marker 3 no configured object carries, at (5,1), to be named),
//              the head camera's image and camera_info (bgr8, 640x480, at the perception rate, while
//              someone listens; also JPEG on <image>/compressed) and its optical frame on /tf_static (relative to torso_lift_link),
//              /lfd_sim/drawing (std_msgs/String, JSON: the pencil's strokes with their ROS start times
//              and the cell below the blue block: the simulator's ground truth for the metrics);
//   follows    <arm>_controller/command (JointTrajectory: stamp 0 = now, splined from the current
//              desired state through the points, empty = hold) while that controller runs;
//              <r|l>_gripper_controller/command (Pr2GripperCommand), /base_controller/command (Twist,
//              zeroed after base_timeout without a new one);
//   serves     pr2_controller_manager/{switch_controller, list_controllers, load_controller} with the
//              stiff arm controllers and the loose ones of mannequin mode (loose = the arm relaxed,
//              carried by its counterbalance, movable by hand);
//              /lfd_sim/place_block, /lfd_sim/teacher/prepare, /lfd_sim/teacher/demonstrate (the
//              simulated teacher moves the relaxed right arm to draw under the blue block);
//   prints     what it is told on /robotsound.
// The robot's URDF (the project's) is put on /robot_description. A ControlLoop (loop.hpp, the server's
// own) steps the world at 1 kHz in real time; ROS callbacks hand it jobs. SimRosNode below holds the
// node's state with one method per callback and per publication; main() only builds and runs it.
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <future>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include <ros/ros.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <trajectory_msgs/JointTrajectory.h>

#include <ar_track_alvar_msgs/AlvarMarkers.h>
#include <lfd_sim/PlaceBlock.h>
#include <pr2_controllers_msgs/Pr2GripperCommand.h>
#include <pr2_mechanism_msgs/ListControllers.h>
#include <pr2_mechanism_msgs/LoadController.h>
#include <pr2_mechanism_msgs/SwitchController.h>
#include <sound_play/SoundRequest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "lfd/cli.hpp"
#include "lfd/error.hpp"
#include "lfd/objects.hpp"
#include "lfd/server/loop.hpp"
#include "lfd/server/ros_config.hpp"
#include "lfd/sim/paper_scene.hpp"
#include "lfd/sim/sim_backend.hpp"
#include "lfd/sim/teacher.hpp"

using namespace lfd;
using lfd::server::ControlLoop;
using nlohmann::json;

namespace {

// One arm's joint trajectory as the PR2's JointTrajectoryActionController runs it: cubic Hermite
// segments from the desired state when the message came through each point; the last point held.
struct ArmTrajectory {
  struct Knot {
    double t;
    Eigen::VectorXd q, qd;
  };
  std::vector<Knot> knots;  // at least one

  void hold(double now, const Eigen::VectorXd& q) { knots = {{now, q, Eigen::VectorXd::Zero(q.size())}}; }
  void desired(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) const {
    if (knots.size() == 1 || t >= knots.back().t) {
      q = knots.back().q;
      qd = Eigen::VectorXd::Zero(q.size());
      return;
    }
    if (t <= knots.front().t) {
      q = knots.front().q;
      qd = knots.front().qd;
      return;
    }
    size_t i = 1;
    while (knots[i].t < t) ++i;
    const Knot &a = knots[i - 1], &b = knots[i];
    const double h = b.t - a.t, s = (t - a.t) / h;
    const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s, h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
    q = h00 * a.q + h10 * h * a.qd + h01 * b.q + h11 * h * b.qd;
    const double d00 = (6 * s * s - 6 * s) / h, d10 = 3 * s * s - 4 * s + 1, d01 = (-6 * s * s + 6 * s) / h, d11 = 3 * s * s - 2 * s;
    qd = d00 * a.q + d10 * a.qd + d01 * b.q + d11 * b.qd;
  }
};


// What lfd-sim-ros reports of its scene on /lfd_sim/drawing: the paper's scene (sim::paper_scene, as the
// embedded world's) with the strokes of the last minute, each with the ROS wall time it began.
json drawing_report(const sim::World& world, const std::vector<double>& stroke_start, double wall) {
  json report = sim::paper_scene(world);
  report["strokes"] = json::array();
  const auto& strokes = world.strokes();
  for (size_t k = 0; k < strokes.size(); ++k) {
    if (wall - stroke_start[k] > 60) continue;
    json pts = json::array();
    for (const auto& p : strokes[k].points) pts.push_back({100 * p.x(), 100 * p.y()});
    report["strokes"].push_back({{"start", stroke_start[k]}, {"points_cm", pts}});
  }
  report["time"] = wall;
  return report;
}

template <class M>
boost::function<void(const typename M::ConstPtr&)> callback(std::function<void(const M&)> f) {
  return [f = std::move(f)](const typename M::ConstPtr& m) { f(*m); };
}

class SimRosNode {
 public:
  SimRosNode(const server::RosConfig& cfg, const RobotModel& model, const sim::SimBackendOptions& bo)
      : cfg_(cfg), model_(model), bo_(bo), robot_(model, bo), world_(robot_.world()), data_(model),
        loop_({1.0, 0}, [this] { tick(); }, [this](const std::string& what) {
                // Said the first five times and then every thousandth (at 1 kHz a lasting fault would flood the log).
                if (step_failures_++ < 5 || step_failures_ % 1000 == 0)
                  std::fprintf(stderr, "lfd-sim-ros: a step failed (%ld times): %s\n", step_failures_, what.c_str());
              },
              [this] { return world_.time(); }) {
    loaded_ = {cfg_.arm_controller[0], cfg_.arm_controller[1], cfg_.loose_controller[0], cfg_.loose_controller[1]};
    running_ = {cfg_.arm_controller[0], cfg_.arm_controller[1]};
    const Eigen::VectorXd q = world_.q();
    for (int a = 0; a < 2; ++a) {
      const int off = RobotModel::arm_offset(static_cast<Hand>(a));
      traj_[a].hold(0, q.segment(off, RobotModel::kArmDof));
      gripper_goal_[a] = q[RobotModel::gripper_index(static_cast<Hand>(a))];
    }
    subscribe();
    advertise_services();
    advertise_topics();
    camera_ = std::thread([this] { camera_loop(); });
  }
  ~SimRosNode() {
    loop_.stop();  // what the services queued still runs (they wait for it)
    {
      std::lock_guard<std::mutex> lock(cam_mu_);
      cam_stop_ = true;
      cam_cv_.notify_one();
    }
    camera_.join();
  }
  SimRosNode(const SimRosNode&) = delete;
  SimRosNode& operator=(const SimRosNode&) = delete;

  ControlLoop& loop() { return loop_; }

 private:
  // ---- ROS callbacks (the spinner's threads) ---------------------------------------------------------

  void subscribe() {
    for (int a = 0; a < 2; ++a) {
      subs_.push_back(nh_.subscribe<trajectory_msgs::JointTrajectory>(cfg_.arm_command(a), 10, callback<trajectory_msgs::JointTrajectory>([this, a](const auto& m) {
        on_arm_command(a, m);
      })));
      subs_.push_back(nh_.subscribe<pr2_controllers_msgs::Pr2GripperCommand>(cfg_.gripper_command[a], 10, callback<pr2_controllers_msgs::Pr2GripperCommand>([this, a](const auto& m) {
        std::lock_guard<std::mutex> lock(mu_);
        const auto& lim = model_.limits()[RobotModel::gripper_index(static_cast<Hand>(a))];
        gripper_goal_[a] = std::clamp(m.position, lim.lower, lim.upper);
      })));
    }
    subs_.push_back(nh_.subscribe<geometry_msgs::Twist>(cfg_.base_command, 10, callback<geometry_msgs::Twist>([this](const auto& m) {
      std::lock_guard<std::mutex> lock(mu_);
      robot_.command_base({m.linear.x, m.linear.y, m.angular.z}, cfg_.base_timeout);
    })));
    subs_.push_back(nh_.subscribe<sound_play::SoundRequest>(cfg_.sound, 10, callback<sound_play::SoundRequest>([](const auto& m) {
      if (m.sound == sound_play::SoundRequest::SAY) std::printf("lfd-sim-ros says: %s\n", m.arg.c_str());
      std::fflush(stdout);
    })));
  }

  // A JointTrajectory for an arm, as the PR2's JointTrajectoryActionController takes it (while its
  // controller runs): splined from the desired state now through the points; empty: hold.
  void on_arm_command(int a, const trajectory_msgs::JointTrajectory& m) {
    const int off = RobotModel::arm_offset(static_cast<Hand>(a));
    std::vector<int> col(RobotModel::kArmDof, -1);
    for (int i = 0; i < RobotModel::kArmDof; ++i)
      for (size_t k = 0; k < m.joint_names.size(); ++k)
        if (m.joint_names[k] == model_.joint_names()[off + i]) col[i] = static_cast<int>(k);
    const RobotSnapshot snap = robot_.state();  // the loop's thread owns the world
    std::lock_guard<std::mutex> lock(mu_);
    if (!running_.count(cfg_.arm_controller[a])) return;  // only the running controller listens
    const double now = snap.time;
    Eigen::VectorXd q, qd;
    traj_[a].desired(now, q, qd);
    if (m.points.empty()) {  // stop: hold where the arm is
      traj_[a].hold(now, snap.q.segment(off, RobotModel::kArmDof));
      return;
    }
    for (int i = 0; i < RobotModel::kArmDof; ++i)
      if (col[i] < 0) {
        ROS_ERROR("Unable to locate joint %s in the commanded trajectory.", model_.joint_names()[off + i].c_str());
        return;
      }
    ArmTrajectory t;
    t.knots.push_back({now, q, qd});
    for (const auto& p : m.points) {
      if (p.positions.size() != m.joint_names.size()) {
        ROS_ERROR("Trajectory point with %zu positions for %zu joints: ignored.", p.positions.size(), m.joint_names.size());
        return;
      }
      ArmTrajectory::Knot k{now + p.time_from_start.toSec(), Eigen::VectorXd(RobotModel::kArmDof), Eigen::VectorXd::Zero(RobotModel::kArmDof)};
      for (int i = 0; i < RobotModel::kArmDof; ++i) {
        k.q[i] = p.positions[col[i]];
        if (p.velocities.size() == m.joint_names.size()) k.qd[i] = p.velocities[col[i]];
      }
      if (k.t <= t.knots.back().t) k.t = t.knots.back().t + 1e-3;
      t.knots.push_back(std::move(k));
    }
    traj_[a] = std::move(t);
  }

  template <class Srv>
  void serve(const std::string& name, bool (SimRosNode::*f)(typename Srv::Request&, typename Srv::Response&)) {
    services_.push_back(nh_.advertiseService<typename Srv::Request, typename Srv::Response>(
        name, [this, f](typename Srv::Request& req, typename Srv::Response& res) { return (this->*f)(req, res); }));
  }

  void advertise_services() {
    serve<pr2_mechanism_msgs::SwitchController>(cfg_.switch_controller, &SimRosNode::on_switch);
    serve<pr2_mechanism_msgs::ListControllers>(cfg_.list_controllers, &SimRosNode::on_list);
    const std::string manager = cfg_.switch_controller.substr(0, cfg_.switch_controller.rfind('/'));
    serve<pr2_mechanism_msgs::LoadController>(manager + "/load_controller", &SimRosNode::on_load);
    serve<lfd_sim::PlaceBlock>(cfg_.sim_place_block, &SimRosNode::on_place_block);
    serve<std_srvs::Trigger>(cfg_.sim_teacher_prepare, &SimRosNode::on_prepare);
    serve<std_srvs::Trigger>(cfg_.sim_teacher_demonstrate, &SimRosNode::on_demonstrate);
  }

  // The controller manager: the stiff arm controllers and the loose ones of mannequin mode, one per arm.
  bool on_switch(pr2_mechanism_msgs::SwitchController::Request& req, pr2_mechanism_msgs::SwitchController::Response& res) {
    const RobotSnapshot snap = robot_.state();
    std::lock_guard<std::mutex> lock(mu_);
    res.ok = false;
    std::set<std::string> next = running_;
    for (const auto& c : req.stop_controllers) {
      if (!running_.count(c) && req.strictness == req.STRICT) return true;
      next.erase(c);
    }
    for (const auto& c : req.start_controllers) {
      if (!loaded_.count(c) && req.strictness == req.STRICT) return true;
      if (loaded_.count(c)) next.insert(c);
    }
    for (int a = 0; a < 2; ++a)  // one controller per arm's joints
      if (next.count(cfg_.arm_controller[a]) && next.count(cfg_.loose_controller[a])) return true;
    for (int a = 0; a < 2; ++a) {
      const Hand h = static_cast<Hand>(a);
      if (next.count(cfg_.loose_controller[a]) && !running_.count(cfg_.loose_controller[a])) (void)robot_.relax_arm(h);  // the simulator always can
      if (next.count(cfg_.arm_controller[a]) && !running_.count(cfg_.arm_controller[a])) {
        robot_.hold_arm(h);
        traj_[a].hold(snap.time, snap.q.segment(RobotModel::arm_offset(h), RobotModel::kArmDof));
      }
      if (!next.count(cfg_.loose_controller[a]) && !next.count(cfg_.arm_controller[a])) (void)robot_.relax_arm(h);  // no controller: limp
    }
    running_ = next;
    res.ok = true;
    return true;
  }
  bool on_list(pr2_mechanism_msgs::ListControllers::Request&, pr2_mechanism_msgs::ListControllers::Response& res) {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& c : loaded_) {
      res.controllers.push_back(c);
      res.state.push_back(running_.count(c) ? "running" : "stopped");
    }
    return true;
  }
  bool on_load(pr2_mechanism_msgs::LoadController::Request& req, pr2_mechanism_msgs::LoadController::Response& res) {
    std::lock_guard<std::mutex> lock(mu_);
    res.ok = req.name == cfg_.arm_controller[0] || req.name == cfg_.arm_controller[1] || req.name == cfg_.loose_controller[0] ||
             req.name == cfg_.loose_controller[1];
    if (res.ok) loaded_.insert(req.name);
    return true;
  }

  bool on_place_block(lfd_sim::PlaceBlock::Request& req, lfd_sim::PlaceBlock::Response& res) {
    loop_.run([&] {
      try {
        world_.place_block(req.name, req.column, req.row);
        robot_.refresh_perception();
        res.ok = true;
      } catch (const std::exception& e) {
        res.ok = false;
        res.message = e.what();
      }
    });
    return true;
  }

  // The arm to the teacher's start pose (beside the paper, pencil up), held there.
  bool on_prepare(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    loop_.run([&] {
      if (teacher_) {
        res.success = false;
        res.message = "the teacher is demonstrating";
        return;
      }
      if ((world_.pencil_tip() - sim::teacher_start_tip(world_)).norm() > 0.03) world_.reset(sim::posture_for_tip(world_, sim::teacher_start_tip(world_)));
      std::lock_guard<std::mutex> lock(mu_);
      for (int a = 0; a < 2; ++a) traj_[a].hold(world_.time(), world_.q().segment(RobotModel::arm_offset(static_cast<Hand>(a)), RobotModel::kArmDof));
      res.success = true;
      res.message = "the right arm is at the start pose";
    });
    return true;
  }

  // The simulated teacher moves the relaxed right arm to draw under the blue block; answers when done.
  bool on_demonstrate(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    auto done = std::make_shared<std::promise<std::string>>();
    auto fut = done->get_future();
    const std::string refused = loop_.run([&]() -> std::string {
      std::lock_guard<std::mutex> lock(mu_);
      const auto target = world_.target_cell();
      if (teacher_) return "the teacher is already demonstrating";
      if (running_.count(cfg_.arm_controller[0])) return "the right arm is held by " + cfg_.arm_controller[0] + ": relax it first (" + cfg_.loose_controller[0] + ")";
      if (!target) return "the blue block is on the last row: no cell below it";
      teacher_.emplace(world_, world_.paper().cell_center((*target)[0], (*target)[1]), rng_);
      teacher_start_ = world_.time();
      teacher_done_ = done;
      return "";
    });
    res.success = refused.empty();
    res.message = refused.empty() ? fut.get() : refused;
    return true;
  }

  // ---- the loop's thread --------------------------------------------------------------------------

  void tick() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      const double now = world_.time();
      Eigen::VectorXd q = world_.q(), tq = q, tqd = Eigen::VectorXd::Zero(RobotModel::kNq);
      for (int a = 0; a < 2; ++a) {
        const Hand h = static_cast<Hand>(a);
        const int off = RobotModel::arm_offset(h);
        Eigen::VectorXd aq, aqd;
        traj_[a].desired(now, aq, aqd);
        tq.segment(off, RobotModel::kArmDof) = aq;
        tqd.segment(off, RobotModel::kArmDof) = aqd;
        tq[RobotModel::gripper_index(h)] = gripper_goal_[a];
      }
      robot_.command_joint_targets(tq, tqd);  // relaxed arms ignore them
      if (teacher_) teacher_->apply(world_, now - teacher_start_);
    }
    robot_.step();
    const double now = world_.time();
    if (teacher_ && now - teacher_start_ >= teacher_->duration()) {
      char msg[64];
      std::snprintf(msg, sizeof msg, "demonstrated for %.2f s", teacher_->duration());
      teacher_.reset();
      std::exchange(teacher_done_, nullptr)->set_value(msg);
    }
    const RobotSnapshot s = robot_.state();
    if (now >= next_joint_state_) {
      publish_joint_states(s, now);
      next_joint_state_ = now + 0.01 - 1e-9;
    }
    if (now >= next_marker_) {
      publish_markers(s);
      next_marker_ = now + bo_.perception_period - 1e-9;
    }
    // Strokes: stamped with the ROS time they began.
    const auto& strokes = world_.strokes();
    if (strokes.size() < stroke_start_.size()) stroke_start_.clear();
    while (stroke_start_.size() < strokes.size()) stroke_start_.push_back(ros::WallTime::now().toSec());
    if (now >= next_drawing_) {
      std_msgs::String msg;
      msg.data = drawing_report(world_, stroke_start_, ros::WallTime::now().toSec()).dump();
      drawing_pub_.publish(msg);
      next_drawing_ = now + 0.2 - 1e-9;
    }
  }

  void advertise_topics() {
    joint_pub_ = nh_.advertise<sensor_msgs::JointState>(cfg_.joint_states, 10);
    odom_pub_ = nh_.advertise<nav_msgs::Odometry>(cfg_.base_odometry, 10);
    marker_pub_ = nh_.advertise<ar_track_alvar_msgs::AlvarMarkers>(cfg_.marker_topic, 10);
    drawing_pub_ = nh_.advertise<std_msgs::String>(cfg_.sim_drawing, 2, true);
    image_pub_ = nh_.advertise<sensor_msgs::Image>(cfg_.camera_image, 1);
    // And JPEG-compressed, as image_transport's compressed plugin publishes it beside the raw image.
    compressed_pub_ = nh_.advertise<sensor_msgs::CompressedImage>(cfg_.camera_image + "/compressed", 1);
    info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>(cfg_.camera_info, 1);
    // The head camera's optical frame on /tf_static (the head holds still).
    data_.set_torso(world_.options().torso);
    const Eigen::Isometry3d T = data_.base_to_torso().inverse() * sim::camera_pose(model_, world_.options().torso, bo_.camera);
    const Eigen::Quaterniond r(T.linear());
    geometry_msgs::TransformStamped t;
    t.header.stamp = ros::Time::now();
    t.header.frame_id = "torso_lift_link";
    t.child_frame_id = kCameraFrame;
    t.transform.translation.x = T.translation().x();
    t.transform.translation.y = T.translation().y();
    t.transform.translation.z = T.translation().z();
    t.transform.rotation.w = r.w();
    t.transform.rotation.x = r.x();
    t.transform.rotation.y = r.y();
    t.transform.rotation.z = r.z();
    static_tf_.sendTransform(t);
  }

  // Every joint by name (torso_lift_joint included); odometry: the pose in the odometry frame, the
  // velocity (differenced) in the base frame.
  void publish_joint_states(const RobotSnapshot& s, double now) {
    const int n = RobotModel::kNq;
    sensor_msgs::JointState js;
    js.header.stamp = ros::Time::now();
    for (int i = 0; i < n; ++i) {
      js.name.push_back(s.joint_names[i]);
      js.position.push_back(s.q[i]);
      js.velocity.push_back(s.qd[i]);
      js.effort.push_back(s.effort.size() == n ? s.effort[i] : 0.0);
    }
    js.name.push_back("torso_lift_joint");
    js.position.push_back(s.torso);
    js.velocity.push_back(0);
    js.effort.push_back(0);
    joint_pub_.publish(js);
    nav_msgs::Odometry od;
    od.header.stamp = js.header.stamp;
    od.header.frame_id = "odom_combined";
    od.child_frame_id = "base_footprint";
    const Eigen::Vector3d& b = s.base_pose;
    od.pose.pose.position.x = b.x();
    od.pose.pose.position.y = b.y();
    od.pose.pose.orientation.w = std::cos(b.z() / 2);
    od.pose.pose.orientation.z = std::sin(b.z() / 2);
    if (last_base_time_ >= 0 && now > last_base_time_) {
      const double h = now - last_base_time_;
      const Eigen::Vector2d v = Eigen::Rotation2Dd(-b.z()) * Eigen::Vector2d(b.x() - last_base_.x(), b.y() - last_base_.y()) / h;
      od.twist.twist.linear.x = v.x();
      od.twist.twist.linear.y = v.y();
      od.twist.twist.angular.z = std::remainder(b.z() - last_base_.z(), 2 * M_PI) / h;
    }
    odom_pub_.publish(od);
    last_base_ = b;
    last_base_time_ = now;
  }

  // ar_track_alvar on the PR2: output_frame torso_lift_link, the marker's own header filled; and a
  // view for the camera thread while someone listens to the images.
  void publish_markers(const RobotSnapshot& s) {
    data_.set_torso(s.torso);
    ar_track_alvar_msgs::AlvarMarkers ms;
    ms.header.stamp = ros::Time::now();
    ms.header.frame_id = "torso_lift_link";
    for (const auto& [name, pose] : s.objects) {
      // A configured block's marker id, or the third block's (its name is its marker's key, marker_<id>).
      const auto id = cfg_.marker_ids.find(name);
      const std::optional<int> marker = id != cfg_.marker_ids.end() ? std::optional<int>(id->second) : marker_of_key(name);
      if (!marker) continue;
      const Eigen::Isometry3d p = data_.base_to_torso().inverse() * pose;
      ar_track_alvar_msgs::AlvarMarker m;
      m.header = ms.header;
      m.id = static_cast<uint32_t>(*marker);
      const Eigen::Quaterniond r(p.linear());
      m.pose.pose.position.x = p.translation().x();
      m.pose.pose.position.y = p.translation().y();
      m.pose.pose.position.z = p.translation().z();
      m.pose.pose.orientation.w = r.w();
      m.pose.pose.orientation.x = r.x();
      m.pose.pose.orientation.y = r.y();
      m.pose.pose.orientation.z = r.z();
      ms.markers.push_back(m);
    }
    marker_pub_.publish(ms);
    if (image_pub_.getNumSubscribers() > 0 || compressed_pub_.getNumSubscribers() > 0) {
      std::lock_guard<std::mutex> lock(cam_mu_);
      cam_view_ = sim::camera_view(world_);
      cam_cv_.notify_one();
    }
  }

  // ---- the camera's thread: images rendered from the loop's views (about 10 ms each) ------------------

  void camera_loop() {
    unsigned seed = 1;
    for (;;) {
      sim::CameraView v;
      {
        std::unique_lock<std::mutex> lock(cam_mu_);
        cam_cv_.wait(lock, [&] { return cam_stop_ || cam_view_; });
        if (cam_stop_) return;
        v = *cam_view_;
        cam_view_.reset();
      }
      const cv::Mat img = sim::render_head_camera(v, bo_.camera, seed++);
      sensor_msgs::Image m;
      m.header.stamp = ros::Time::now();
      m.header.frame_id = kCameraFrame;
      m.height = static_cast<uint32_t>(img.rows);
      m.width = static_cast<uint32_t>(img.cols);
      m.encoding = "bgr8";
      m.step = static_cast<uint32_t>(img.cols * 3);
      m.data.resize(static_cast<size_t>(m.step) * m.height);
      for (int r = 0; r < img.rows; ++r) std::memcpy(m.data.data() + static_cast<size_t>(r) * m.step, img.ptr(r), m.step);
      sensor_msgs::CameraInfo info;
      info.header = m.header;
      info.height = m.height;
      info.width = m.width;
      info.distortion_model = "plumb_bob";
      info.D = {0, 0, 0, 0, 0};
      info.K = {bo_.camera.fx, 0, bo_.camera.cx, 0, bo_.camera.fy, bo_.camera.cy, 0, 0, 1};
      info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      info.P = {bo_.camera.fx, 0, bo_.camera.cx, 0, 0, bo_.camera.fy, bo_.camera.cy, 0, 0, 0, 1, 0};
      info_pub_.publish(info);
      if (image_pub_.getNumSubscribers() > 0) image_pub_.publish(m);
      if (compressed_pub_.getNumSubscribers() > 0) {
        sensor_msgs::CompressedImage c;
        c.header = m.header;
        c.format = "bgr8; jpeg compressed bgr8";
        cv::imencode(".jpg", img, c.data, {cv::IMWRITE_JPEG_QUALITY, 90});
        compressed_pub_.publish(c);
      }
    }
  }

  static constexpr const char* kCameraFrame = "head_mount_kinect_rgb_optical_frame";

  const server::RosConfig cfg_;
  const RobotModel& model_;
  const sim::SimBackendOptions bo_;
  sim::SimBackend robot_;
  sim::World& world_;  // the loop's thread
  ModelData data_;     // the loop's thread
  ros::NodeHandle nh_;

  // Shared between the ROS callbacks and the loop's thread.
  std::mutex mu_;
  std::set<std::string> loaded_, running_;  // controllers
  ArmTrajectory traj_[2];
  double gripper_goal_[2] = {0, 0};

  // The loop's thread.
  std::optional<sim::SimulatedTeacher> teacher_;
  double teacher_start_ = 0;
  std::shared_ptr<std::promise<std::string>> teacher_done_;
  std::mt19937 rng_{1};
  std::vector<double> stroke_start_;  // ROS wall time each stroke began
  double next_joint_state_ = 0, next_marker_ = 0, next_drawing_ = 0;
  Eigen::Vector3d last_base_{0, 0, 0};  // x, y, yaw at the last odometry message
  double last_base_time_ = -1;

  std::vector<ros::Subscriber> subs_;
  std::vector<ros::ServiceServer> services_;
  ros::Publisher joint_pub_, odom_pub_, marker_pub_, drawing_pub_, image_pub_, compressed_pub_, info_pub_;
  tf2_ros::StaticTransformBroadcaster static_tf_;

  std::mutex cam_mu_;
  std::condition_variable cam_cv_;
  std::optional<sim::CameraView> cam_view_;
  bool cam_stop_ = false;
  std::thread camera_;

  long step_failures_ = 0;  // the loop's thread
  ControlLoop loop_;  // last: built when everything it ticks is
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "lfd_sim_ros");  // ROS remappings are taken from argv here
  std::string config_path = LFD_DEFAULT_ROS_CONFIG, urdf_path = LFD_DEFAULT_URDF;
  bool truth = false;
  Options cli("lfd-sim-ros", "[options]: the simulated PR2 as a ROS1 robot (ROS_MASTER_URI from the environment)");
  cli.text("--ros-config", &config_path, "FILE", "topic and controller names (default server/ros/pr2.json)")
      .text("--urdf", &urdf_path, "FILE", "the robot (default: the project's PR2)")
      .flag("--truth-poses", &truth, "markers from the world's true poses, not from the camera");
  try {
    if (const auto code = cli.run(argc, argv)) return *code;
    const server::RosConfig cfg = server::load_ros_config(config_path);
    bool said_waiting = false;
    while (!ros::master::check()) {
      if (!said_waiting) std::fprintf(stderr, "lfd-sim-ros: waiting for the ROS master at %s\n", ros::master::getURI().c_str());
      said_waiting = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      if (!ros::ok()) return 0;
    }
    std::ifstream in(urdf_path);
    if (!in) throw Error("cannot read the URDF " + urdf_path);
    std::stringstream urdf;
    urdf << in.rdbuf();
    const RobotModel model = RobotModel::from_urdf_string(urdf.str());
    ros::param::set(cfg.robot_description, urdf.str());

    sim::SimBackendOptions bo;
    bo.truth_poses = truth;
    bo.async_perception = true;  // real time: the camera must not stall the 1 kHz physics
    bo.position_controlled = true;
    bo.world.third_block_marker = 3;  // as the embedded world: a block no configured object names (the teacher can name it)
    SimRosNode node(cfg, model, bo);
    ros::AsyncSpinner spinner(4);
    spinner.start();
    node.loop().start();
    std::fprintf(stderr, "lfd-sim-ros: the simulated PR2 is up (master %s)\n", ros::master::getURI().c_str());
    ros::waitForShutdown();  // SIGINT, or rosnode kill
    node.loop().stop();
    spinner.stop();
    return 0;
  } catch (const std::exception& e) {
    const auto* le = dynamic_cast<const Error*>(&e);
    std::fprintf(stderr, "lfd-sim-ros: %s%s%s\n", e.what(), le && !le->accepted().empty() ? "; expected: " : "", le ? le->accepted().c_str() : "");
    return 2;
  }
}
