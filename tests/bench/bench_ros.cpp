// lfd-bench-ros: the ros backend's figures on a real ROS stack on loopback (roscore, lfd-sim-ros,
// lfd-server --backend ros), as JSON on stdout:
//   command_to_motion_ms: "imitate" sent over REST -> the first trajectory point on
//                         /r_arm_controller/command (the REST reply time alongside);
//   arm_command_interval_ms: the intervals between streamed arm commands during reproductions
//                         (their jitter: the spread around 1 / command_rate).
//   build/lfd-bench-ros [--reproductions 5] [--quick]
#include <cmath>
#include <mutex>

#include <trajectory_msgs/JointTrajectory.h>

#include "lfd/cli.hpp"
#include "lfd/error.hpp"
#include "bench/stats.hpp"
#include "ros/ros_stack.hpp"

using namespace lfd::test;

int main(int argc, char** argv) {
  int reproductions = 5;
  lfd::Options cli("lfd-bench-ros", "[options]: command -> first trajectory point, arm command jitter over ROS1 (JSON on stdout)");
  cli.integer("--reproductions", &reproductions, 1, 1000, "reproductions measured (default 5)")
      .action("--quick", [&] { reproductions = 1; }, "a smoke run: one reproduction");
  if (const auto code = cli.run(argc, argv)) return *code;
  try {
    RosStack stack;
    ros::AsyncSpinner spinner(2);
    spinner.start();
    std::mutex mu;
    std::vector<std::pair<double, bool>> arm;  // (steady s, has points)
    auto now = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
    ros::NodeHandle nh;
    ros::Subscriber sub = nh.subscribe<trajectory_msgs::JointTrajectory>(
        "/r_arm_controller/command", 1000, boost::function<void(const trajectory_msgs::JointTrajectory::ConstPtr&)>([&](const auto& m) {
          std::lock_guard<std::mutex> lock(mu);
          arm.emplace_back(now(), !m->points.empty());
        }));
    wait_for([&] { return sub.getNumPublishers() > 0; }, 5);
    // One demonstration is enough to reproduce.
    auto need = [](const Result& r, const char* what) {
      if (r.status != 200) throw std::runtime_error(std::string(what) + ": " + r.body);
    };
    need(stack.say("pay attention"), "pay attention");
    need(stack.post("/api/v1/sim/teacher/demonstrate", "{}"), "demonstration");
    need(stack.say("that's all"), "that's all");
    std::vector<double> to_motion, reply, intervals;
    for (int k = 0; k < reproductions; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      size_t first;
      {
        std::lock_guard<std::mutex> lock(mu);
        first = arm.size();
      }
      const double t0 = now();
      const Result r = stack.say("imitate");
      const double t1 = now();
      need(r, "imitate");
      if (!wait_for([&] { return stack.mode() != "reproducing"; }, 60)) throw std::runtime_error("the reproduction did not end");
      std::lock_guard<std::mutex> lock(mu);
      double prev = -1;
      bool seen = false;
      for (size_t i = first; i < arm.size(); ++i) {
        if (!arm[i].second) continue;
        if (!seen) to_motion.push_back(1000 * (arm[i].first - t0));
        seen = true;
        if (prev >= 0) intervals.push_back(1000 * (arm[i].first - prev));
        prev = arm[i].first;
      }
      reply.push_back(1000 * (t1 - t0));
    }
    double mean = 0, var = 0;
    for (double v : intervals) mean += v / std::max<size_t>(1, intervals.size());
    for (double v : intervals) var += (v - mean) * (v - mean) / std::max<size_t>(1, intervals.size());
    const nlohmann::json out = {{"reproductions", reproductions},
                                {"command_to_motion_ms", percentiles(to_motion, "ms")},
                                {"imitate_reply_ms", percentiles(reply, "ms")},
                                {"arm_command_interval_ms", percentiles(intervals, "ms")},
                                {"arm_command_interval_mean_ms", mean},
                                {"arm_command_interval_std_ms", std::sqrt(var)}};
    std::printf("%s\n", out.dump(2).c_str());
    spinner.stop();
    return to_motion.size() == static_cast<size_t>(reproductions) ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfd-bench-ros: %s\n", e.what());
    return 1;
  }
}
