// The ros backend's names and rates from a JSON file (server/ros/pr2.json): no ROS needed to read it.
#include <fstream>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/server/ros_config.hpp"

namespace lfd::server {

using nlohmann::json;

RosConfig load_ros_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read the ROS config " + path, "a JSON file like server/ros/pr2.json");
  const json j = parse_json_or_discarded(in);
  if (j.is_discarded() || !j.is_object()) throw Error("the ROS config " + path + " is not a JSON object");
  RosConfig c;
  auto str = [&](const json& o, const char* key, std::string& out) {
    if (!o.contains(key)) return;
    if (!o[key].is_string()) throw Error("ROS config " + path + ": '" + key + "' must be a string");
    out = o[key].get<std::string>();
  };
  auto num = [&](const json& o, const char* key, double& out) {
    if (!o.contains(key)) return;
    if (!o[key].is_number() || !(o[key].get<double>() > 0)) throw Error("ROS config " + path + ": '" + key + "' must be a positive number");
    out = o[key].get<double>();
  };
  auto pair = [&](const char* key, std::string (&out)[2]) {
    if (!j.contains(key)) return;
    if (!j[key].is_object()) throw Error("ROS config " + path + ": '" + key + "' must be {\"right\": ..., \"left\": ...}");
    str(j[key], "right", out[0]);
    str(j[key], "left", out[1]);
  };
  str(j, "robot_description", c.robot_description);
  str(j, "joint_states", c.joint_states);
  pair("arm_controllers", c.arm_controller);
  pair("loose_controllers", c.loose_controller);
  pair("gripper_commands", c.gripper_command);
  str(j, "switch_controller", c.switch_controller);
  str(j, "list_controllers", c.list_controllers);
  str(j, "base_command", c.base_command);
  num(j, "base_timeout", c.base_timeout);
  num(j, "base_resend_rate", c.base_resend_rate);
  str(j, "base_odometry", c.base_odometry);
  if (j.contains("markers")) {
    const json& m = j["markers"];
    str(m, "source", c.marker_source);
    if (c.marker_source != "ar_track_alvar" && c.marker_source != "camera" && c.marker_source != "none")
      throw Error("ROS config " + path + ": markers.source '" + c.marker_source + "' is not known", "ar_track_alvar, camera or none");
    str(m, "topic", c.marker_topic);
    str(m, "image", c.camera_image);
    str(m, "camera_info", c.camera_info);
    num(m, "rate", c.camera_rate);
    num(m, "table_height", c.table_height);
    num(m, "block_size", c.block_size);
    // {"name": value, ...}, each value checked (integer ids, numbers in metres).
    auto named = [&](const char* key, auto& out, bool integer, const char* unit) {
      if (!m.contains(key)) return;
      if (!m[key].is_object()) throw Error("ROS config " + path + ": markers." + key + " must be {\"name\": " + unit + ", ...}");
      out.clear();
      for (auto it = m[key].begin(); it != m[key].end(); ++it) {
        if (!(integer ? it.value().is_number_integer() : it.value().is_number()))
          throw Error("ROS config " + path + ": markers." + key + "." + it.key() + " must be " + unit);
        out[it.key()] = it.value().template get<typename std::decay_t<decltype(out)>::mapped_type>();
      }
    };
    named("tag_heights", c.tag_heights, false, "a number (m)");
    named("ids", c.marker_ids, true, "an integer");
  }
  str(j, "sound", c.sound);
  str(j, "voice", c.voice);
  num(j, "command_rate", c.command_rate);
  num(j, "command_horizon", c.command_horizon);
  num(j, "stale_after", c.stale_after);
  if (j.contains("sim")) {
    const json& s = j["sim"];
    str(s, "place_block", c.sim_place_block);
    str(s, "teacher_prepare", c.sim_teacher_prepare);
    str(s, "teacher_demonstrate", c.sim_teacher_demonstrate);
    str(s, "drawing", c.sim_drawing);
  }
  return c;
}

}  // namespace lfd::server
