// The ros backend of a build without ROS1 (cmake found no roscpp, or -DLFD_ROS=OFF): the server builds
// and runs with the sim backend; asking for the ros backend is a clear error at start, naming the fix.
#include "lfd/error.hpp"
#include "lfd/server/ros_backend.hpp"

namespace lfd::server {

namespace {
[[noreturn]] void unavailable() {
  throw Error("this lfd-server was built without ROS1 (cmake found no roscpp): the ros backend is not available",
              "--backend sim, or install ROS1 (bash setup.sh) and build again");
}
}  // namespace

struct RosBackend::Node {};

RosBackend::RosBackend(const RobotModel& model, RosConfig cfg, const std::string&) : model_(model), cfg_(std::move(cfg)) { unavailable(); }
RosBackend::~RosBackend() = default;
RobotSnapshot RosBackend::state() const { unavailable(); }
void RosBackend::command_torques(const Eigen::VectorXd&) { unavailable(); }
void RosBackend::command_joint_targets(const Eigen::VectorXd&, const Eigen::VectorXd&) { unavailable(); }
std::string RosBackend::relax_arm(Hand) { unavailable(); }
void RosBackend::hold_arm(Hand) { unavailable(); }
void RosBackend::command_base(const BaseTwist&, double) { unavailable(); }
void RosBackend::say(const std::string&) { unavailable(); }
std::optional<std::string> RosBackend::robot_description(const RosConfig&, double, const std::string&) { unavailable(); }
std::vector<std::string> RosBackend::take_faults() { unavailable(); }
nlohmann::json RosBackend::counters() const { unavailable(); }
std::optional<std::string> RosBackend::sim_place_block(const std::string&, int, int) { unavailable(); }
std::optional<std::string> RosBackend::sim_trigger(const std::string&, double, std::string*) { unavailable(); }
std::optional<nlohmann::json> RosBackend::sim_drawing() const { unavailable(); }
double RosBackend::marker_time(const std::string&) const { unavailable(); }
double RosBackend::ros_now() { unavailable(); }

}  // namespace lfd::server
