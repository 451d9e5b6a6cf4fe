#include "lfd/server/ros_backend.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <mutex>

#include <ros/ros.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <trajectory_msgs/JointTrajectory.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <ar_track_alvar_msgs/AlvarMarkers.h>
#include <lfd_sim/PlaceBlock.h>
#include <pr2_controllers_msgs/Pr2GripperCommand.h>
#include <pr2_mechanism_msgs/LoadController.h>
#include <pr2_mechanism_msgs/SwitchController.h>
#include <sound_play/SoundRequest.h>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/objects.hpp"
#include "lfd/perception/markers.hpp"

namespace lfd::server {

using nlohmann::json;

namespace {

const char* arm_word(int arm) { return arm == 0 ? "right" : "left"; }

// ros::init once per process, without its SIGINT handler (the server takes the signals). Without
// ROS_MASTER_URI the ROS default is used.
void init_ros(const std::string& node) {
  static std::once_flag once;
  std::call_once(once, [&] {
    ros::M_string remap;
    if (!std::getenv("ROS_MASTER_URI")) remap["__master"] = "http://localhost:11311";
    ros::init(remap, node, ros::init_options::NoSigintHandler);
  });
}

std::string strip_slash(const std::string& s) { return !s.empty() && s[0] == '/' ? s.substr(1) : s; }

// A sensor_msgs/Image as a grey cv::Mat (copied); empty with the reason when its encoding is not one of ours.
cv::Mat grey_image(const sensor_msgs::Image& m, std::string& why) {
  int type = 0, code = -1;
  if (m.encoding == "mono8") type = CV_8UC1;
  else if (m.encoding == "bgr8") type = CV_8UC3, code = cv::COLOR_BGR2GRAY;
  else if (m.encoding == "rgb8") type = CV_8UC3, code = cv::COLOR_RGB2GRAY;
  else if (m.encoding == "bgra8") type = CV_8UC4, code = cv::COLOR_BGRA2GRAY;
  else if (m.encoding == "rgba8") type = CV_8UC4, code = cv::COLOR_RGBA2GRAY;
  else {
    why = "the camera image's encoding '" + m.encoding + "' is not one of mono8, bgr8, rgb8, bgra8, rgba8";
    return {};
  }
  const size_t row = static_cast<size_t>(m.width) * CV_ELEM_SIZE(type);
  if (m.height == 0 || m.step < row || m.data.size() < static_cast<size_t>(m.step) * m.height) {
    why = "a camera image of " + std::to_string(m.width) + "x" + std::to_string(m.height) + " with step " + std::to_string(m.step) + " holds only " +
          std::to_string(m.data.size()) + " bytes";
    return {};
  }
  const cv::Mat wrapped(static_cast<int>(m.height), static_cast<int>(m.width), type, const_cast<uint8_t*>(m.data.data()), m.step);
  cv::Mat grey;
  if (code < 0) grey = wrapped.clone();
  else cv::cvtColor(wrapped, grey, code);
  return grey;
}

// A sensor_msgs/CompressedImage (JPEG or PNG, as image_transport's compressed plugin publishes) as grey.
cv::Mat grey_image(const sensor_msgs::CompressedImage& m, std::string& why) {
  cv::Mat grey;
  if (!m.data.empty()) grey = cv::imdecode(cv::Mat(1, static_cast<int>(m.data.size()), CV_8UC1, const_cast<uint8_t*>(m.data.data())), cv::IMREAD_GRAYSCALE);
  if (grey.empty()) why = "a compressed camera image (format '" + m.format + "', " + std::to_string(m.data.size()) + " bytes) that is neither JPEG nor PNG";
  return grey;
}

Eigen::Isometry3d to_eigen(const geometry_msgs::Transform& t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z).normalized().toRotationMatrix();
  p.translation() = Eigen::Vector3d(t.translation.x, t.translation.y, t.translation.z);
  return p;
}

}  // namespace

struct RosBackend::Node {
  ros::NodeHandle nh;
  ros::Subscriber joint_states, odometry, markers, drawing, image, camera_info;
  std::unique_ptr<tf2_ros::Buffer> tf;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener;
  ros::Publisher arm[2], gripper[2], base, sound;
  ros::AsyncSpinner spinner{2};
};

struct RosBackend::CameraInput {
  const std_msgs::Header& header;
  std::function<cv::Mat(std::string& why)> grey;  // decoded only when a detection is due; empty with the reason
  const tf2_ros::Buffer& tf;
};


double RosBackend::ros_now() { return ros::WallTime::now().toSec(); }

std::optional<std::string> RosBackend::robot_description(const RosConfig& cfg, double timeout, const std::string& node) {
  init_ros(node);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (!ros::master::check()) {
    if (std::chrono::steady_clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::string urdf;
  if (!ros::param::get(cfg.robot_description, urdf) || urdf.empty()) return std::nullopt;
  return urdf;
}

RosBackend::RosBackend(const RobotModel& model, RosConfig cfg, const std::string& node) : model_(model), cfg_(std::move(cfg)) {
  init_ros(node);
  const int n = RobotModel::kNq;
  snapshot_.joint_names = model_.joint_names();
  snapshot_.q = snapshot_.qd = snapshot_.effort = Eigen::VectorXd::Zero(n);
  target_q_ = target_qd_ = Eigen::VectorXd::Zero(n);
  snapshot_.healthy = false;
  connector_ = std::thread([this] { connect_loop(); });
  commander_ = std::thread([this] { command_loop(); });
  switcher_ = std::thread([this] { switch_loop(); });
}

RosBackend::~RosBackend() {
  running_ = false;
  cv_.notify_all();
  for (auto* t : {&connector_, &commander_, &switcher_})
    if (t->joinable()) t->join();
  if (node_) {
    // Leave the robot at rest: base zero, stiff arms held where they are.
    node_->base.publish(geometry_msgs::Twist());
    for (int a = 0; a < 2; ++a)
      if (arm_[a] != Arm::relaxed) {
        trajectory_msgs::JointTrajectory hold;
        node_->arm[a].publish(hold);
      }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // let them go out
    node_->spinner.stop();
    node_.reset();
  }
}

double RosBackend::clock() const {
  static const auto t0 = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void RosBackend::fault(const std::string& text) {
  faults_.push_back(text);  // under mu_
  std::fprintf(stderr, "lfd-server (ros): %s\n", text.c_str());
}

void RosBackend::fault_once(const std::string& key, const std::string& text) {
  if (counters_.contains(key)) return;  // under mu_
  counters_[key] = text;
  fault(text);
}

std::vector<std::string> RosBackend::take_faults() {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::string> out;
  out.swap(faults_);
  return out;
}

void RosBackend::connect_loop() {
  while (running_) {
    if (ros::master::check()) break;
    {
      std::unique_lock<std::mutex> lock(mu_);
      status_ = "no ROS master at " + ros::master::getURI() + " (retrying every second)";
      cv_.wait_for(lock, std::chrono::seconds(1), [this] { return !running_; });
    }
  }
  if (!running_) return;
  auto node = std::make_unique<Node>();
  ros::NodeHandle& nh = node->nh;
  node->joint_states = nh.subscribe<sensor_msgs::JointState>(
      cfg_.joint_states, 10, boost::function<void(const sensor_msgs::JointState::ConstPtr&)>([this](const sensor_msgs::JointState::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mu_);
        // A message with a position or velocity that is not a number (a failed encoder, a broken driver)
        // is dropped whole: the controller would command from it. The last good state stays, and its age
        // grows: if only such messages come, the robot is lost and no longer commanded, as when none come.
        for (size_t i = 0; i < m->name.size(); ++i) {
          const bool used = m->name[i] == "torso_lift_joint" || model_.joint_index(m->name[i]) >= 0;
          if (used && ((i < m->position.size() && !std::isfinite(m->position[i])) || (i < m->velocity.size() && !std::isfinite(m->velocity[i])))) {
            fault_once("nonfinite_joint_state", "The robot's joint states on " + cfg_.joint_states + " give " + m->name[i] +
                                                    " a position or velocity that is not a number: I ignore such messages.");
            return;
          }
        }
        for (size_t i = 0; i < m->name.size(); ++i) {
          if (m->name[i] == "torso_lift_joint" && i < m->position.size()) snapshot_.torso = m->position[i];
          const int k = model_.joint_index(m->name[i]);
          if (k < 0) continue;
          if (i < m->position.size()) snapshot_.q[k] = m->position[i];
          if (i < m->velocity.size()) snapshot_.qd[k] = m->velocity[i];
          if (i < m->effort.size() && std::isfinite(m->effort[i])) snapshot_.effort[k] = m->effort[i];
        }
        last_joint_state_ = clock();
      }));
  node->odometry = nh.subscribe<nav_msgs::Odometry>(
      cfg_.base_odometry, 10, boost::function<void(const nav_msgs::Odometry::ConstPtr&)>([this](const nav_msgs::Odometry::ConstPtr& m) {
        const auto& p = m->pose.pose;
        const Eigen::Quaterniond r(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
        if (!std::isfinite(p.position.x) || !std::isfinite(p.position.y) || !r.coeffs().allFinite() || !(r.norm() > 0.5)) return;  // not a pose
        const Eigen::Vector3d heading = r.normalized() * Eigen::Vector3d::UnitX();
        std::lock_guard<std::mutex> lock(mu_);
        snapshot_.base_pose = {p.position.x, p.position.y, std::atan2(heading.y(), heading.x())};
      }));
  if (cfg_.marker_source == "ar_track_alvar")
    node->markers = nh.subscribe<ar_track_alvar_msgs::AlvarMarkers>(
        cfg_.marker_topic, 10, boost::function<void(const ar_track_alvar_msgs::AlvarMarkers::ConstPtr&)>([this](const ar_track_alvar_msgs::AlvarMarkers::ConstPtr& m) {
          std::lock_guard<std::mutex> lock(mu_);
          const double now = clock();
          for (const auto& mk : m->markers) {
            // A marker no configured object carries is a new object, "marker_<id>", until the teacher names it.
            std::string name = marker_key(static_cast<int>(mk.id));
            for (const auto& [n, id] : cfg_.marker_ids)
              if (static_cast<uint32_t>(id) == mk.id) name = n;
            // ar_track_alvar fills the marker's header (not pose.header) with its output_frame.
            const std::string frame = strip_slash(!mk.header.frame_id.empty() ? mk.header.frame_id : m->header.frame_id);
            Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
            const auto& o = mk.pose.pose.orientation;
            p.linear() = Eigen::Quaterniond(o.w, o.x, o.y, o.z).normalized().toRotationMatrix();
            p.translation() = Eigen::Vector3d(mk.pose.pose.position.x, mk.pose.pose.position.y, mk.pose.pose.position.z);
            if (frame == "torso_lift_link") {
              ModelData d(model_);
              d.set_torso(snapshot_.torso);
              p = d.base_to_torso() * p;
            } else if (frame != model_.base_frame()) {
              fault_once("bad_frame", "Marker poses come in frame '" + frame + "': set ar_track_alvar's output_frame to " + model_.base_frame() +
                                          " or torso_lift_link.");
              continue;
            }
            markers_[name] = {now, p};
            marker_wall_[name] = ros_now();
          }
        }));
  if (cfg_.marker_source == "camera") {
    node->tf = std::make_unique<tf2_ros::Buffer>();
    node->tf_listener = std::make_unique<tf2_ros::TransformListener>(*node->tf, nh);
    node->camera_info = nh.subscribe<sensor_msgs::CameraInfo>(
        cfg_.camera_info, 1, boost::function<void(const sensor_msgs::CameraInfo::ConstPtr&)>([this](const sensor_msgs::CameraInfo::ConstPtr& m) {
          std::lock_guard<std::mutex> lock(mu_);
          camera_k_ = {m->K[0], m->K[4], m->K[2], m->K[5]};
        }));
    tf2_ros::Buffer* tf = node->tf.get();
    // A topic ending in /compressed carries sensor_msgs/CompressedImage (image_transport's naming).
    const std::string suffix = "/compressed";
    const std::string& topic = cfg_.camera_image;
    if (topic.size() > suffix.size() && topic.compare(topic.size() - suffix.size(), suffix.size(), suffix) == 0)
      node->image = nh.subscribe<sensor_msgs::CompressedImage>(
          topic, 1, boost::function<void(const sensor_msgs::CompressedImage::ConstPtr&)>([this, tf](const sensor_msgs::CompressedImage::ConstPtr& m) {
            camera_image(CameraInput{m->header, [&m](std::string& why) { return grey_image(*m, why); }, *tf});
          }));
    else
      node->image = nh.subscribe<sensor_msgs::Image>(
          topic, 1, boost::function<void(const sensor_msgs::Image::ConstPtr&)>([this, tf](const sensor_msgs::Image::ConstPtr& m) {
            camera_image(CameraInput{m->header, [&m](std::string& why) { return grey_image(*m, why); }, *tf});
          }));
  }
  node->drawing = nh.subscribe<std_msgs::String>(cfg_.sim_drawing, 2, boost::function<void(const std_msgs::String::ConstPtr&)>([this](const std_msgs::String::ConstPtr& m) {
    json j = parse_json_or_discarded(m->data);
    if (j.is_discarded()) return;
    std::lock_guard<std::mutex> lock(mu_);
    drawing_ = std::move(j);
  }));
  for (int a = 0; a < 2; ++a) {
    node->arm[a] = nh.advertise<trajectory_msgs::JointTrajectory>(cfg_.arm_command(a), 10);
    node->gripper[a] = nh.advertise<pr2_controllers_msgs::Pr2GripperCommand>(cfg_.gripper_command[a], 10);
  }
  node->base = nh.advertise<geometry_msgs::Twist>(cfg_.base_command, 10);
  node->sound = nh.advertise<sound_play::SoundRequest>(cfg_.sound, 10);
  node->spinner.start();
  std::lock_guard<std::mutex> lock(mu_);
  node_ = std::move(node);
  status_ = "no joint states on " + cfg_.joint_states + " yet";
  connected_ = true;
}

void RosBackend::camera_image(const CameraInput& in) {
  const std_msgs::Header& header = in.header;
  const tf2_ros::Buffer& tf = in.tf;
  const double now = clock();
  std::array<double, 4> k;
  double torso = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (now - last_detection_ < 1.0 / cfg_.camera_rate) return;
    last_detection_ = now;
    k = camera_k_;
    torso = snapshot_.torso;
  }
  auto once = [this](const std::string& what, const std::string& text) {
    std::lock_guard<std::mutex> lock(mu_);
    fault_once(what, text);
  };
  if (!(k[0] > 0 && k[1] > 0)) return once("no_camera_info", "The camera image comes without a calibration: nothing on " + cfg_.camera_info + " yet.");
  std::string why;
  const cv::Mat grey = in.grey(why);
  if (grey.empty()) return once("bad_image", "I cannot read the camera: " + why + ".");
  const std::string frame = strip_slash(header.frame_id);
  Eigen::Isometry3d torso_camera;
  try {
    // At the image's time if tf has it, else the latest (a head that holds still).
    const ros::Time at = tf.canTransform("torso_lift_link", frame, header.stamp) ? header.stamp : ros::Time(0);
    torso_camera = to_eigen(tf.lookupTransform("torso_lift_link", frame, at).transform);
  } catch (const tf2::TransformException& e) {
    return once("no_camera_tf", "I do not know where the camera is: no transform from '" + frame + "' to torso_lift_link (" + e.what() + ").");
  }
  ModelData d(model_);
  d.set_torso(torso);
  perception::CameraOptions opt;
  opt.width = grey.cols;
  opt.height = grey.rows;
  opt.fx = k[0];
  opt.fy = k[1];
  opt.cx = k[2];
  opt.cy = k[3];
  opt.tag_ids = cfg_.marker_ids;
  opt.tag_heights = cfg_.tag_heights;
  const Scene seen = perception::detect_blocks(grey, d.base_to_torso() * torso_camera, opt, cfg_.block_size, Eigen::Vector3d::UnitZ(), cfg_.table_height);
  std::lock_guard<std::mutex> lock(mu_);
  const double wall = ros_now();
  for (const auto& [name, pose] : seen) {
    markers_[name] = {now, pose};
    marker_wall_[name] = wall;
  }
}

RobotSnapshot RosBackend::state() const {
  std::lock_guard<std::mutex> lock(mu_);
  RobotSnapshot s = snapshot_;
  s.time = clock();
  for (const auto& [name, seen] : markers_)
    if (s.time - seen.first < 1.0) s.objects[name] = seen.second;  // seen within the last second
  for (int a = 0; a < 2; ++a) s.arm_relaxed[a] = arm_[a] == Arm::relaxed;
  const double age = last_joint_state_ < 0 ? -1 : s.time - last_joint_state_;
  s.healthy = connected_ && age >= 0 && age <= cfg_.stale_after;
  if (!s.healthy) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the robot's joint states on %s are %.2f s old", cfg_.joint_states.c_str(), age);
    s.status = !connected_ || age < 0 ? status_ : std::string(buf);
  }
  return s;
}

void RosBackend::command_torques(const Eigen::VectorXd&) {
  throw Error("the ros backend takes joint targets, not torques", "command_joint_targets");
}

void RosBackend::command_joint_targets(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  if (q.size() != RobotModel::kNq || qd.size() != RobotModel::kNq || !q.allFinite() || !qd.allFinite())
    throw Error("command_joint_targets: 16 finite positions and velocities expected");
  std::lock_guard<std::mutex> lock(mu_);
  target_q_ = q;
  target_qd_ = qd;
  target_time_ = clock();
  for (auto& a : arm_)
    if (a == Arm::held) a = Arm::streaming;
}

std::string RosBackend::relax_arm(Hand h) {
  const int a = static_cast<int>(h);
  std::lock_guard<std::mutex> lock(mu_);
  // Not connected: the switch would happen whenever the robot comes back, an arm going limp later
  // out of the blue. Refused now instead.
  if (!connected_) return "I am not connected to the robot (" + (status_.empty() ? std::string("no ROS master") : status_) + ")";
  if (arm_[a] == Arm::streaming) {
    arm_[a] = Arm::held;
    hold_now_[a] = true;
  }
  switches_.emplace_back(a, true);
  cv_.notify_all();
  return "";
}

void RosBackend::hold_arm(Hand h) {
  const int a = static_cast<int>(h);
  std::lock_guard<std::mutex> lock(mu_);
  const bool relax_pending = !switches_.empty() && switches_.back().first == a && switches_.back().second;
  if (arm_[a] == Arm::relaxed || relax_pending) {
    switches_.emplace_back(a, false);
    cv_.notify_all();
  } else {
    arm_[a] = Arm::held;
    hold_now_[a] = true;
  }
}

void RosBackend::command_base(const BaseTwist& twist, double deadman) {
  if (!std::isfinite(twist.vx) || !std::isfinite(twist.vy) || !std::isfinite(twist.wz) || !(deadman > 0))
    throw Error("command_base: finite velocities and a positive dead-man timeout expected");
  std::lock_guard<std::mutex> lock(mu_);
  const bool zero = twist.vx == 0 && twist.vy == 0 && twist.wz == 0;
  twist_ = twist;
  twist_until_ = zero ? -1 : clock() + deadman;
  if (zero && base_moving_ && node_) {
    node_->base.publish(geometry_msgs::Twist());  // a stop goes out now, not at the next cycle
    base_moving_ = false;
  }
}

void RosBackend::say(const std::string& text) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!node_) return;
  sound_play::SoundRequest r;
  r.sound = sound_play::SoundRequest::SAY;
  r.command = sound_play::SoundRequest::PLAY_ONCE;
  r.volume = 1.0f;  // an unset volume is silent
  r.arg = text;
  r.arg2 = cfg_.voice;
  node_->sound.publish(r);
}

void RosBackend::command_loop() {
  using clk = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clk::duration>(std::chrono::duration<double>(1.0 / cfg_.command_rate));
  auto next = clk::now();
  long cycle = 0;
  while (running_) {
    next += period;
    std::this_thread::sleep_until(next);
    if (clk::now() - next > 10 * period) next = clk::now();  // fell far behind: re-sync
    ++cycle;
    std::lock_guard<std::mutex> lock(mu_);
    if (!node_) continue;
    const double now = clock();
    const bool fresh = last_joint_state_ >= 0 && now - last_joint_state_ <= cfg_.stale_after;
    if (!fresh && last_joint_state_ >= 0 && !lost_reported_) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "I lost the robot: no joint states on %s for %.1f s. I stopped commanding it.", cfg_.joint_states.c_str(),
                    now - last_joint_state_);
      fault(buf);
      lost_reported_ = true;
    } else if (fresh && lost_reported_) {
      fault("The robot is back.");
      lost_reported_ = false;
    }
    for (int a = 0; a < 2; ++a) {
      // Targets stop coming (the reproduction ended or the loop stalled) or the robot is lost: hold.
      if (arm_[a] == Arm::streaming && (!fresh || now - target_time_ > 0.1)) {
        arm_[a] = Arm::held;
        hold_now_[a] = true;
      }
      trajectory_msgs::JointTrajectory tr;
      const int off = RobotModel::arm_offset(static_cast<Hand>(a));
      for (int i = 0; i < RobotModel::kArmDof; ++i) tr.joint_names.push_back(model_.joint_names()[off + i]);
      if (arm_[a] == Arm::streaming) {
        trajectory_msgs::JointTrajectoryPoint p;
        const double h = cfg_.command_horizon;
        for (int i = 0; i < RobotModel::kArmDof; ++i) {
          p.positions.push_back(target_q_[off + i] + h * target_qd_[off + i]);
          p.velocities.push_back(target_qd_[off + i]);
        }
        p.time_from_start = ros::Duration(h);
        tr.points.push_back(std::move(p));
        node_->arm[a].publish(tr);
        if (cycle % std::max(1L, std::lround(cfg_.command_rate / 10)) == 0) {
          pr2_controllers_msgs::Pr2GripperCommand g;
          g.position = target_q_[RobotModel::gripper_index(static_cast<Hand>(a))];
          g.max_effort = -1.0;  // no clamp (pr2_teleop's default)
          node_->gripper[a].publish(g);
        }
      } else if (hold_now_[a] && fresh && arm_[a] == Arm::held) {
        node_->arm[a].publish(tr);  // empty: the controller holds where the arm is
        hold_now_[a] = false;
      }
    }
    if (fresh && now < twist_until_) {
      if (now >= next_twist_) {
        geometry_msgs::Twist t;
        t.linear.x = twist_.vx;
        t.linear.y = twist_.vy;
        t.angular.z = twist_.wz;
        node_->base.publish(t);
        next_twist_ = now + 1.0 / cfg_.base_resend_rate;
        base_moving_ = true;
      }
    } else if (base_moving_) {
      node_->base.publish(geometry_msgs::Twist());  // dead-man timeout or lost robot: zero
      base_moving_ = false;
    }
  }
}

void RosBackend::switch_loop() {
  while (running_) {
    std::pair<int, bool> req;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return !running_ || (!switches_.empty() && node_); });
      if (!running_) return;
      req = switches_.front();
      switches_.pop_front();
      if ((arm_[req.first] == Arm::relaxed) == req.second) continue;  // already so
    }
    const int a = req.first;  // not a structured binding: C++17 lambdas cannot capture those (clang)
    const bool relax = req.second;
    const std::string stiff = cfg_.arm_controller[a], loose = cfg_.loose_controller[a];
    auto call_switch = [&](std::string& why) {
      pr2_mechanism_msgs::SwitchController s;
      s.request.start_controllers = {relax ? loose : stiff};
      s.request.stop_controllers = {relax ? stiff : loose};
      s.request.strictness = pr2_mechanism_msgs::SwitchController::Request::STRICT;
      if (!ros::service::waitForService(cfg_.switch_controller, 1000)) {
        why = cfg_.switch_controller + " is not offered";
        return false;
      }
      if (!ros::service::call(cfg_.switch_controller, s)) {
        why = "the call to " + cfg_.switch_controller + " failed";
        return false;
      }
      if (!s.response.ok) why = cfg_.switch_controller + " refused to start " + s.request.start_controllers[0];
      return static_cast<bool>(s.response.ok);
    };
    std::string why;
    bool ok = call_switch(why);
    if (!ok && relax && why.find("refused") != std::string::npos) {
      // The loose controller may not be loaded yet (pr2_mannequin_mode loads it): load, then retry.
      pr2_mechanism_msgs::LoadController l;
      l.request.name = loose;
      const std::string load = cfg_.switch_controller.substr(0, cfg_.switch_controller.rfind('/')) + "/load_controller";
      if (ros::service::call(load, l) && l.response.ok) ok = call_switch(why);
    }
    std::lock_guard<std::mutex> lock(mu_);
    if (ok) {
      arm_[a] = relax ? Arm::relaxed : Arm::held;
      hold_now_[a] = !relax;
    } else {
      fault(std::string("I could not ") + (relax ? "relax" : "stiffen") + " my " + arm_word(a) + " arm: " + why + "." +
            (relax ? " It stays held." : ""));
      if (!relax) hold_now_[a] = false;
    }
  }
}

std::optional<std::string> RosBackend::sim_place_block(const std::string& name, int column, int row) {
  if (!connected_) return "not connected to a ROS master";
  lfd_sim::PlaceBlock s;
  s.request.name = name;
  s.request.column = column;
  s.request.row = row;
  if (!ros::service::waitForService(cfg_.sim_place_block, 2000)) return cfg_.sim_place_block + " is not offered (is lfd-sim-ros running?)";
  if (!ros::service::call(cfg_.sim_place_block, s)) return "the call to " + cfg_.sim_place_block + " failed";
  if (!s.response.ok) return s.response.message;
  return std::nullopt;
}

std::optional<std::string> RosBackend::sim_trigger(const std::string& service, double timeout, std::string* message) {
  if (!connected_) return "not connected to a ROS master";
  if (!ros::service::waitForService(service, static_cast<int>(timeout * 1000))) return service + " is not offered (is lfd-sim-ros running?)";
  std_srvs::Trigger t;
  if (!ros::service::call(service, t)) return "the call to " + service + " failed";
  if (message) *message = t.response.message;
  if (!t.response.success) return t.response.message;
  return std::nullopt;
}

std::optional<json> RosBackend::sim_drawing() const {
  std::lock_guard<std::mutex> lock(mu_);
  return drawing_;
}

double RosBackend::marker_time(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = marker_wall_.find(name);
  return it == marker_wall_.end() ? 0 : it->second;
}

json RosBackend::counters() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counters_;
}

}  // namespace lfd::server
