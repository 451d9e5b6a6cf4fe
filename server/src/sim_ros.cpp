// lfd-sim-ros: the simulated PR2 (the ODE world of lfd_sim) as a ROS node that behaves like a PR2
// toward the ros backend (PR2_FACTS.md §2), with the names of server/ros/pr2.json:
//   publishes  /joint_states (100 Hz, every joint by name, torso_lift_joint included),
//              /base_odometry/odom (nav_msgs/Odometry, 100 Hz: the base's pose in "odom_combined" and its
//              velocity in base_footprint, as the PR2's Pr2Odometry controller),
//              /ar_pose_marker (AlvarMarkers in torso_lift_link, at the perception rate),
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
// The robot's URDF (the project's) is put on /robot_description. One thread steps the world at 1 kHz
// in real time; ROS callbacks hand it jobs.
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
#include "lfd/server/loop.hpp"
#include "lfd/server/ros_config.hpp"
#include "lfd/sim/sim_backend.hpp"
#include "lfd/sim/teacher.hpp"

using namespace lfd;
using lfd::server::JobQueue;
using lfd::server::Pacer;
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

std::atomic<bool> g_stop{false};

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
    ros::NodeHandle nh;
    ros::param::set(cfg.robot_description, urdf.str());

    sim::SimBackendOptions bo;
    bo.truth_poses = truth;
    bo.async_perception = true;  // real time: the camera must not stall the 1 kHz physics
    bo.position_controlled = true;
    sim::SimBackend robot(model, bo);
    sim::World& world = robot.world();
    ModelData data(model);

    // Shared between the ROS callbacks and the physics thread.
    std::mutex mu;
    JobQueue jobs;  // run on the physics thread
    jobs.open();
    std::set<std::string> loaded = {cfg.arm_controller[0], cfg.arm_controller[1], cfg.loose_controller[0], cfg.loose_controller[1]};
    std::set<std::string> running = {cfg.arm_controller[0], cfg.arm_controller[1]};
    ArmTrajectory traj[2];
    Eigen::VectorXd gripper_goal(2);
    {
      const Eigen::VectorXd q = world.q();
      for (int a = 0; a < 2; ++a) {
        const int off = RobotModel::arm_offset(static_cast<Hand>(a));
        traj[a].hold(0, q.segment(off, RobotModel::kArmDof));
        gripper_goal[a] = q[RobotModel::gripper_index(static_cast<Hand>(a))];
      }
    }
    std::optional<sim::SimulatedTeacher> teacher;
    double teacher_start = 0;
    std::promise<std::string>* teacher_done = nullptr;
    std::vector<double> stroke_start;  // ROS time each stroke began
    std::mt19937 rng(1);

    auto run_on_physics = [&](std::function<void()> f) {
      auto p = std::make_shared<std::promise<void>>();
      auto fut = p->get_future();
      if (!jobs.post([f = std::move(f), p] {
            f();
            p->set_value();
          }))
        return false;  // the physics thread has stopped
      fut.wait();
      return true;
    };

    std::vector<ros::Subscriber> subs;
    for (int a = 0; a < 2; ++a) {
      subs.push_back(nh.subscribe<trajectory_msgs::JointTrajectory>(
          cfg.arm_command(a), 10, boost::function<void(const trajectory_msgs::JointTrajectory::ConstPtr&)>([&, a](const trajectory_msgs::JointTrajectory::ConstPtr& m) {
            const int off = RobotModel::arm_offset(static_cast<Hand>(a));
            std::vector<int> col(RobotModel::kArmDof, -1);
            for (int i = 0; i < RobotModel::kArmDof; ++i)
              for (size_t k = 0; k < m->joint_names.size(); ++k)
                if (m->joint_names[k] == model.joint_names()[off + i]) col[i] = static_cast<int>(k);
            const RobotSnapshot snap = robot.state();  // the physics thread owns the world
            std::lock_guard<std::mutex> lock(mu);
            if (!running.count(cfg.arm_controller[a])) return;  // only the running controller listens
            const double now = snap.time;
            Eigen::VectorXd q, qd;
            traj[a].desired(now, q, qd);
            if (m->points.empty()) {  // stop: hold where the arm is
              traj[a].hold(now, snap.q.segment(off, RobotModel::kArmDof));
              return;
            }
            for (int i = 0; i < RobotModel::kArmDof; ++i)
              if (col[i] < 0) {
                ROS_ERROR("Unable to locate joint %s in the commanded trajectory.", model.joint_names()[off + i].c_str());
                return;
              }
            ArmTrajectory t;
            t.knots.push_back({now, q, qd});
            for (const auto& p : m->points) {
              if (p.positions.size() != m->joint_names.size()) {
                ROS_ERROR("Trajectory point with %zu positions for %zu joints: ignored.", p.positions.size(), m->joint_names.size());
                return;
              }
              ArmTrajectory::Knot k{now + p.time_from_start.toSec(), Eigen::VectorXd(RobotModel::kArmDof), Eigen::VectorXd::Zero(RobotModel::kArmDof)};
              for (int i = 0; i < RobotModel::kArmDof; ++i) {
                k.q[i] = p.positions[col[i]];
                if (p.velocities.size() == m->joint_names.size()) k.qd[i] = p.velocities[col[i]];
              }
              if (k.t <= t.knots.back().t) k.t = t.knots.back().t + 1e-3;
              t.knots.push_back(std::move(k));
            }
            traj[a] = std::move(t);
          })));
      subs.push_back(nh.subscribe<pr2_controllers_msgs::Pr2GripperCommand>(
          cfg.gripper_command[a], 10, boost::function<void(const pr2_controllers_msgs::Pr2GripperCommand::ConstPtr&)>([&, a](const pr2_controllers_msgs::Pr2GripperCommand::ConstPtr& m) {
            std::lock_guard<std::mutex> lock(mu);
            const auto& lim = model.limits()[RobotModel::gripper_index(static_cast<Hand>(a))];
            gripper_goal[a] = std::clamp(m->position, lim.lower, lim.upper);
          })));
    }
    subs.push_back(nh.subscribe<geometry_msgs::Twist>(cfg.base_command, 10, boost::function<void(const geometry_msgs::Twist::ConstPtr&)>([&](const geometry_msgs::Twist::ConstPtr& m) {
      std::lock_guard<std::mutex> lock(mu);
      robot.command_base({m->linear.x, m->linear.y, m->angular.z}, cfg.base_timeout);
    })));
    subs.push_back(nh.subscribe<sound_play::SoundRequest>(cfg.sound, 10, boost::function<void(const sound_play::SoundRequest::ConstPtr&)>([](const sound_play::SoundRequest::ConstPtr& m) {
      if (m->sound == sound_play::SoundRequest::SAY) std::printf("lfd-sim-ros says: %s\n", m->arg.c_str());
      std::fflush(stdout);
    })));

    const std::string manager = cfg.switch_controller.substr(0, cfg.switch_controller.rfind('/'));
    std::vector<ros::ServiceServer> services;
    services.push_back(nh.advertiseService<pr2_mechanism_msgs::SwitchController::Request, pr2_mechanism_msgs::SwitchController::Response>(
        cfg.switch_controller, [&](pr2_mechanism_msgs::SwitchController::Request& req, pr2_mechanism_msgs::SwitchController::Response& res) {
          const RobotSnapshot snap = robot.state();
          std::lock_guard<std::mutex> lock(mu);
          res.ok = false;
          std::set<std::string> next = running;
          for (const auto& c : req.stop_controllers) {
            if (!running.count(c) && req.strictness == req.STRICT) return true;
            next.erase(c);
          }
          for (const auto& c : req.start_controllers) {
            if (!loaded.count(c) && req.strictness == req.STRICT) return true;
            if (loaded.count(c)) next.insert(c);
          }
          for (int a = 0; a < 2; ++a)  // one controller per arm's joints
            if (next.count(cfg.arm_controller[a]) && next.count(cfg.loose_controller[a])) return true;
          for (int a = 0; a < 2; ++a) {
            const Hand h = static_cast<Hand>(a);
            if (next.count(cfg.loose_controller[a]) && !running.count(cfg.loose_controller[a])) (void)robot.relax_arm(h);  // the simulator always can
            if (next.count(cfg.arm_controller[a]) && !running.count(cfg.arm_controller[a])) {
              robot.hold_arm(h);
              traj[a].hold(snap.time, snap.q.segment(RobotModel::arm_offset(h), RobotModel::kArmDof));
            }
            if (!next.count(cfg.loose_controller[a]) && !next.count(cfg.arm_controller[a])) (void)robot.relax_arm(h);  // no controller: limp
          }
          running = next;
          res.ok = true;
          return true;
        }));
    services.push_back(nh.advertiseService<pr2_mechanism_msgs::ListControllers::Request, pr2_mechanism_msgs::ListControllers::Response>(
        cfg.list_controllers, [&](pr2_mechanism_msgs::ListControllers::Request&, pr2_mechanism_msgs::ListControllers::Response& res) {
          std::lock_guard<std::mutex> lock(mu);
          for (const auto& c : loaded) {
            res.controllers.push_back(c);
            res.state.push_back(running.count(c) ? "running" : "stopped");
          }
          return true;
        }));
    services.push_back(nh.advertiseService<pr2_mechanism_msgs::LoadController::Request, pr2_mechanism_msgs::LoadController::Response>(
        manager + "/load_controller", [&](pr2_mechanism_msgs::LoadController::Request& req, pr2_mechanism_msgs::LoadController::Response& res) {
          std::lock_guard<std::mutex> lock(mu);
          res.ok = req.name == cfg.arm_controller[0] || req.name == cfg.arm_controller[1] || req.name == cfg.loose_controller[0] ||
                   req.name == cfg.loose_controller[1];
          if (res.ok) loaded.insert(req.name);
          return true;
        }));
    services.push_back(nh.advertiseService<lfd_sim::PlaceBlock::Request, lfd_sim::PlaceBlock::Response>(
        cfg.sim_place_block, [&](lfd_sim::PlaceBlock::Request& req, lfd_sim::PlaceBlock::Response& res) {
          run_on_physics([&] {
            try {
              world.place_block(req.name, req.column, req.row);
              robot.refresh_perception();
              res.ok = true;
            } catch (const std::exception& e) {
              res.ok = false;
              res.message = e.what();
            }
          });
          return true;
        }));
    services.push_back(nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
        cfg.sim_teacher_prepare, [&](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          run_on_physics([&] {
            if (teacher) {
              res.success = false;
              res.message = "the teacher is demonstrating";
              return;
            }
            // The arm to the teacher's start pose (beside the paper, pencil up), held there.
            if ((world.pencil_tip() - sim::teacher_start_tip(world)).norm() > 0.03) world.reset(sim::posture_for_tip(world, sim::teacher_start_tip(world)));
            std::lock_guard<std::mutex> lock(mu);
            for (int a = 0; a < 2; ++a) traj[a].hold(world.time(), world.q().segment(RobotModel::arm_offset(static_cast<Hand>(a)), RobotModel::kArmDof));
            res.success = true;
            res.message = "the right arm is at the start pose";
          });
          return true;
        }));
    services.push_back(nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
        cfg.sim_teacher_demonstrate, [&](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          std::promise<std::string> done;
          auto fut = done.get_future();
          std::string refused;
          run_on_physics([&] {
            std::lock_guard<std::mutex> lock(mu);
            const auto target = world.target_cell();
            if (teacher) refused = "the teacher is already demonstrating";
            else if (running.count(cfg.arm_controller[0])) refused = "the right arm is held by " + cfg.arm_controller[0] + ": relax it first (" + cfg.loose_controller[0] + ")";
            else if (!target) refused = "the blue block is on the last row: no cell below it";
            if (!refused.empty()) return;
            teacher.emplace(world, world.paper().cell_center((*target)[0], (*target)[1]), rng);
            teacher_start = world.time();
            teacher_done = &done;
          });
          if (!refused.empty()) {
            res.success = false;
            res.message = refused;
            return true;
          }
          res.message = fut.get();
          res.success = true;
          return true;
        }));

    ros::Publisher joint_pub = nh.advertise<sensor_msgs::JointState>(cfg.joint_states, 10);
    ros::Publisher odom_pub = nh.advertise<nav_msgs::Odometry>(cfg.base_odometry, 10);
    Eigen::Vector3d last_base(0, 0, 0);  // x, y, yaw at the last odometry message
    double last_base_time = -1;
    ros::Publisher marker_pub = nh.advertise<ar_track_alvar_msgs::AlvarMarkers>(cfg.marker_topic, 10);
    ros::Publisher drawing_pub = nh.advertise<std_msgs::String>(cfg.sim_drawing, 2, true);
    // The head camera: its frame on /tf_static (the head holds still), its images rendered on a thread
    // of their own from a view the physics thread takes (rendering takes about 10 ms).
    const std::string camera_frame = "head_mount_kinect_rgb_optical_frame";
    tf2_ros::StaticTransformBroadcaster static_tf;
    {
      data.set_torso(world.options().torso);
      const Eigen::Isometry3d T = data.base_to_torso().inverse() * sim::camera_pose(model, world.options().torso, bo.camera);
      const Eigen::Quaterniond r(T.linear());
      geometry_msgs::TransformStamped t;
      t.header.stamp = ros::Time::now();
      t.header.frame_id = "torso_lift_link";
      t.child_frame_id = camera_frame;
      t.transform.translation.x = T.translation().x();
      t.transform.translation.y = T.translation().y();
      t.transform.translation.z = T.translation().z();
      t.transform.rotation.w = r.w();
      t.transform.rotation.x = r.x();
      t.transform.rotation.y = r.y();
      t.transform.rotation.z = r.z();
      static_tf.sendTransform(t);
    }
    ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>(cfg.camera_image, 1);
    // And JPEG-compressed, as image_transport's compressed plugin publishes it beside the raw image.
    ros::Publisher compressed_pub = nh.advertise<sensor_msgs::CompressedImage>(cfg.camera_image + "/compressed", 1);
    ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>(cfg.camera_info, 1);
    std::mutex cam_mu;
    std::condition_variable cam_cv;
    std::optional<sim::CameraView> cam_view;
    bool cam_stop = false;
    std::thread camera([&] {
      unsigned seed = 1;
      for (;;) {
        sim::CameraView v;
        {
          std::unique_lock<std::mutex> lock(cam_mu);
          cam_cv.wait(lock, [&] { return cam_stop || cam_view; });
          if (cam_stop) return;
          v = *cam_view;
          cam_view.reset();
        }
        const cv::Mat img = sim::render_head_camera(v, bo.camera, seed++);
        sensor_msgs::Image m;
        m.header.stamp = ros::Time::now();
        m.header.frame_id = camera_frame;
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
        info.K = {bo.camera.fx, 0, bo.camera.cx, 0, bo.camera.fy, bo.camera.cy, 0, 0, 1};
        info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        info.P = {bo.camera.fx, 0, bo.camera.cx, 0, 0, bo.camera.fy, bo.camera.cy, 0, 0, 0, 1, 0};
        info_pub.publish(info);
        if (image_pub.getNumSubscribers() > 0) image_pub.publish(m);
        if (compressed_pub.getNumSubscribers() > 0) {
          sensor_msgs::CompressedImage c;
          c.header = m.header;
          c.format = "bgr8; jpeg compressed bgr8";
          cv::imencode(".jpg", img, c.data, {cv::IMWRITE_JPEG_QUALITY, 90});
          compressed_pub.publish(c);
        }
      }
    });
    ros::AsyncSpinner spinner(4);
    spinner.start();
    std::fprintf(stderr, "lfd-sim-ros: the simulated PR2 is up (master %s)\n", ros::master::getURI().c_str());

    Pacer pacer(1.0);  // real time
    pacer.start(world.time());
    double next_joint_state = 0, next_marker = 0, next_drawing = 0;
    const int n = RobotModel::kNq;
    while (ros::ok() && !g_stop) {
      for (auto& j : jobs.take()) j();
      {
        std::lock_guard<std::mutex> lock(mu);
        const double now = world.time();
        Eigen::VectorXd q = world.q(), tq = q, tqd = Eigen::VectorXd::Zero(n);
        for (int a = 0; a < 2; ++a) {
          const Hand h = static_cast<Hand>(a);
          const int off = RobotModel::arm_offset(h);
          Eigen::VectorXd aq, aqd;
          traj[a].desired(now, aq, aqd);
          tq.segment(off, RobotModel::kArmDof) = aq;
          tqd.segment(off, RobotModel::kArmDof) = aqd;
          tq[RobotModel::gripper_index(h)] = gripper_goal[a];
        }
        robot.command_joint_targets(tq, tqd);  // relaxed arms ignore them
        if (teacher) teacher->apply(world, now - teacher_start);
      }
      robot.step();
      const double now = world.time();
      if (teacher && now - teacher_start >= teacher->duration()) {
        char msg[64];
        std::snprintf(msg, sizeof msg, "demonstrated for %.2f s", teacher->duration());
        teacher.reset();
        teacher_done->set_value(msg);
        teacher_done = nullptr;
      }
      const RobotSnapshot s = robot.state();
      if (now >= next_joint_state) {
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
        joint_pub.publish(js);
        // Odometry: the pose in the odometry frame, the velocity (differenced) in the base frame.
        nav_msgs::Odometry od;
        od.header.stamp = js.header.stamp;
        od.header.frame_id = "odom_combined";
        od.child_frame_id = "base_footprint";
        const Eigen::Vector3d& b = s.base_pose;
        od.pose.pose.position.x = b.x();
        od.pose.pose.position.y = b.y();
        od.pose.pose.orientation.w = std::cos(b.z() / 2);
        od.pose.pose.orientation.z = std::sin(b.z() / 2);
        if (last_base_time >= 0 && now > last_base_time) {
          const double h = now - last_base_time;
          const Eigen::Vector2d v = Eigen::Rotation2Dd(-b.z()) * Eigen::Vector2d(b.x() - last_base.x(), b.y() - last_base.y()) / h;
          od.twist.twist.linear.x = v.x();
          od.twist.twist.linear.y = v.y();
          od.twist.twist.angular.z = std::remainder(b.z() - last_base.z(), 2 * M_PI) / h;
        }
        odom_pub.publish(od);
        last_base = b;
        last_base_time = now;
        next_joint_state = now + 0.01 - 1e-9;
      }
      if (now >= next_marker) {
        // ar_track_alvar on the PR2: output_frame torso_lift_link, the marker's own header filled.
        data.set_torso(s.torso);
        ar_track_alvar_msgs::AlvarMarkers ms;
        ms.header.stamp = ros::Time::now();
        ms.header.frame_id = "torso_lift_link";
        for (const auto& [name, pose] : s.objects) {
          const auto id = cfg.marker_ids.find(name);
          if (id == cfg.marker_ids.end()) continue;
          const Eigen::Isometry3d p = data.base_to_torso().inverse() * pose;
          ar_track_alvar_msgs::AlvarMarker m;
          m.header = ms.header;
          m.id = static_cast<uint32_t>(id->second);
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
        marker_pub.publish(ms);
        if (image_pub.getNumSubscribers() > 0 || compressed_pub.getNumSubscribers() > 0) {
          std::lock_guard<std::mutex> lock(cam_mu);
          cam_view = sim::camera_view(world);
          cam_cv.notify_one();
        }
        next_marker = now + bo.perception_period - 1e-9;
      }
      // Strokes: stamped with the ROS time they began; those of the last minute are reported.
      const auto& strokes = world.strokes();
      if (strokes.size() < stroke_start.size()) stroke_start.clear();
      while (stroke_start.size() < strokes.size()) stroke_start.push_back(ros::WallTime::now().toSec());
      if (now >= next_drawing) {
        json report = {{"strokes", json::array()}};
        const double wall = ros::WallTime::now().toSec();
        for (size_t k = 0; k < strokes.size(); ++k) {
          if (wall - stroke_start[k] > 60) continue;
          json pts = json::array();
          for (const auto& p : strokes[k].points) pts.push_back({100 * p.x(), 100 * p.y()});
          report["strokes"].push_back({{"start", stroke_start[k]}, {"points_cm", pts}});
        }
        for (const char* b : {"blue_block", "green_block"}) {
          const auto c = world.block_cell(b);
          report["cells"][b] = {c[0], c[1]};
        }
        const Eigen::Vector2d tip = world.paper().to_paper(world.pencil_tip());
        report["pencil_cm"] = {100 * tip.x(), 100 * tip.y()};
        report["time"] = wall;
        if (const auto target = world.target_cell()) {
          const Eigen::Vector2d t = world.paper().cell_center_paper((*target)[0], (*target)[1]);
          report["target_cm"] = {100 * t.x(), 100 * t.y()};
        }
        std_msgs::String msg;
        msg.data = report.dump();
        drawing_pub.publish(msg);
        next_drawing = now + 0.2 - 1e-9;
      }
      // Real time: sleep to the wall time of this step (after a stall, carry on from now).
      std::this_thread::sleep_until(pacer.due(now));
    }
    jobs.close();  // what the services queued still runs (they wait for it); later calls are refused
    for (auto& j : jobs.take()) j();
    {
      std::lock_guard<std::mutex> lock(cam_mu);
      cam_stop = true;
      cam_cv.notify_one();
    }
    camera.join();
    spinner.stop();
    return 0;
  } catch (const std::exception& e) {
    const auto* le = dynamic_cast<const Error*>(&e);
    std::fprintf(stderr, "lfd-sim-ros: %s%s%s\n", e.what(), le && !le->accepted().empty() ? "; expected: " : "", le ? le->accepted().c_str() : "");
    return 2;
  }
}
