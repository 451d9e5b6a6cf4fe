#include "lfd/server/simulator.hpp"

#include <fstream>
#include <iterator>

#include <cstdio>
#include <future>
#include <random>
#include <thread>

#include "lfd/error.hpp"
#include "lfd/server/ros_backend.hpp"
#include "lfd/sim/paper_scene.hpp"
#include "lfd/sim/sim_backend.hpp"
#include "lfd/sim/teacher.hpp"

namespace lfd::server {

using nlohmann::json;

namespace {

// ---- the embedded world ------------------------------------------------------------------------------

class EmbeddedSim final : public Simulator {
 public:
  explicit EmbeddedSim(sim::SimBackend& robot) : robot_(robot) {}

  std::optional<double> time() const override { return robot_.world().time(); }

  void before_tick() override {
    sim::World& w = robot_.world();
    if (teacher_) teacher_->apply(w, w.time() - teacher_start_);
    robot_.step();
  }
  void after_tick() override {
    if (!teacher_ || robot_.world().time() - teacher_start_ < teacher_->duration()) return;
    teacher_.reset();
    if (auto done = std::exchange(teacher_done_, nullptr)) done();
  }

  void clear_drawing() override {
    robot_.world().clear_drawing();
    ++epoch_;
  }
  long drawing_epoch() const override { return epoch_; }
  std::vector<sim::Stroke> strokes() override { return robot_.world().strokes(); }

  json scene() override { return sim::paper_scene(robot_.world()); }

  std::string place_blocks(ControlLoop& loop, const BlockMoves& moves) override {
    loop.run([&] {
      robot_.world().place_blocks(moves);  // all or nothing; a bad name or cell is an lfd::Error naming it
      robot_.refresh_perception();         // the next command sees the new scene
    });
    return "";
  }

  std::string set_target_block(ControlLoop& loop, const std::string& block) override {
    loop.run([&] { robot_.world().set_target_block(block); });  // an unknown block: lfd::Error naming the blocks
    return "";
  }

  TeacherOutcome demonstrate(ControlLoop& loop, const TeacherSteps& steps, std::chrono::seconds timeout) override {
    static std::mt19937 rng(1);
    return teach(loop, steps, timeout, [](sim::World& w) -> std::optional<sim::SimulatedTeacher> {
      const auto target = w.target_cell();
      if (!target) return std::nullopt;
      return sim::SimulatedTeacher(w, w.paper().cell_center((*target)[0], (*target)[1]), rng);
    }, "the target block is on the last row: no cell below it");
  }

  bool makes_calibration_motions() const override { return true; }
  TeacherOutcome calibration_motion(ControlLoop& loop, const TeacherSteps& steps, std::chrono::seconds timeout) override {
    static std::mt19937 rng(6007);
    return teach(loop, steps, timeout, [](sim::World& w) -> std::optional<sim::SimulatedTeacher> {
      return sim::SimulatedTeacher::random_motion(w, rng);
    }, "");
  }

 private:
  // The arm to the teacher's start pose (the world reset there, which clears the paper).
  void to_start_pose() {
    sim::World& w = robot_.world();
    if ((w.pencil_tip() - sim::teacher_start_tip(w)).norm() > 0.03) {
      w.reset(sim::posture_for_tip(w, sim::teacher_start_tip(w)));
      ++epoch_;
    }
  }

  // One motion of the teacher: ready, the start pose, begin and the teacher's first tick in one job
  // on the loop (nothing is recorded before the teacher moves), end when after_tick finds it done.
  template <class Make>
  TeacherOutcome teach(ControlLoop& loop, const TeacherSteps& steps, std::chrono::seconds timeout, Make make, const std::string& no_motion) {
    auto done = std::make_shared<std::promise<void>>();
    auto fut = done->get_future();
    const std::string refused = loop.run([&]() -> std::string {
      if (teacher_) return "the teacher is already moving the arm";
      if (std::string why = steps.ready(); !why.empty()) return why;
      to_start_pose();
      sim::World& w = robot_.world();
      std::optional<sim::SimulatedTeacher> t = make(w);
      if (!t) return no_motion;
      if (std::string why = steps.begin(); !why.empty()) return why;
      teacher_ = std::move(t);
      teacher_start_ = w.time();
      teacher_done_ = [end = steps.end, done] {
        end();
        done->set_value();
      };
      return "";
    });
    if (!refused.empty()) return {TeacherOutcome::refused, refused};
    if (fut.wait_for(timeout) != std::future_status::ready) return {TeacherOutcome::timed_out, "the teacher did not finish"};
    return {};
  }

  sim::SimBackend& robot_;
  long epoch_ = 0;  // loop thread
  std::optional<sim::SimulatedTeacher> teacher_;
  double teacher_start_ = 0;
  std::function<void()> teacher_done_;
};

// ---- lfd-sim-ros ---------------------------------------------------------------------------------------

class RosSim final : public Simulator {
 public:
  RosSim(RosBackend& robot, RosConfig cfg) : robot_(robot), cfg_(std::move(cfg)) {}

  void clear_drawing() override {
    since_ = RosBackend::ros_now();
    ++epoch_;
  }
  long drawing_epoch() const override { return epoch_; }

  std::vector<sim::Stroke> strokes() override {
    std::vector<sim::Stroke> out;
    const auto d = robot_.sim_drawing();
    if (!d || !d->contains("strokes")) return out;
    for (const auto& st : (*d)["strokes"]) {
      if (st.value("start", 0.0) < since_) continue;  // begun before the last clearing
      sim::Stroke k;
      for (const auto& p : st["points_cm"]) k.points.emplace_back(p[0].get<double>() / 100, p[1].get<double>() / 100);
      out.push_back(std::move(k));
    }
    return out;
  }

  // lfd-sim-ros reports its scene with its drawing; a real PR2 has no paper to report.
  json scene() override {
    const auto d = robot_.sim_drawing();
    json j = json::object();
    j["cells"] = d && d->contains("cells") ? (*d)["cells"] : json::object();
    if (d && d->contains("target_cm")) j["target_cm"] = (*d)["target_cm"];
    for (const char* k : {"geometry", "true_objects"})
      if (d && d->contains(k)) j[k] = (*d)[k];
    j["pencil_cm"] = d && d->contains("pencil_cm") ? (*d)["pencil_cm"] : json(nullptr);
    return j;
  }
  std::optional<std::string> no_scene(const json& cells) const override {
    if (!cells.empty()) return std::nullopt;
    return "no simulated scene: " + cfg_.sim_drawing + " is silent (is lfd-sim-ros running?)";
  }

  std::string place_blocks(ControlLoop&, const BlockMoves& moves) override {
    const double place_time = RosBackend::ros_now();
    for (const auto& [name, cell] : moves)
      if (const auto err = robot_.sim_place_block(name, cell[0], cell[1])) return *err;
    // The next command must see the new scene: wait for markers and a report made after the move.
    for (int i = 0; i < 40; ++i) {
      const auto d = robot_.sim_drawing();
      bool fresh = d && d->value("time", 0.0) > place_time + 0.25;
      for (auto it = moves.begin(); fresh && it != moves.end(); ++it)
        fresh = robot_.marker_time(it->first) > place_time && d->contains("cells") &&
                (*d)["cells"].value(it->first, json()) == json::array({it->second[0], it->second[1]});
      if (fresh) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return "";
  }

  // lfd-sim-ros's teacher: a service takes the arm to the start pose, another demonstrates (it answers
  // when the motion is done); the session records in between.
  TeacherOutcome demonstrate(ControlLoop& loop, const TeacherSteps& steps, std::chrono::seconds) override {
    if (std::string why = loop.run(steps.ready); !why.empty()) return {TeacherOutcome::refused, why};
    if (const auto err = robot_.sim_trigger(cfg_.sim_teacher_prepare, 2.0)) return {TeacherOutcome::refused, *err};
    if (std::string why = loop.run(steps.begin); !why.empty()) return {TeacherOutcome::refused, why};
    for (int i = 0; i < 60 && !robot_.state().arm_relaxed[0]; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::string message;
    const auto err = robot_.state().arm_relaxed[0] ? robot_.sim_trigger(cfg_.sim_teacher_demonstrate, 2.0, &message)
                                                   : std::optional<std::string>("the right arm was not relaxed (the controller switch did not happen)");
    loop.run(steps.end);
    if (err) return {TeacherOutcome::refused, *err};
    return {TeacherOutcome::done, message};
  }

 private:
  RosBackend& robot_;
  RosConfig cfg_;
  long epoch_ = 0;     // loop thread
  double since_ = 0;   // ROS time of the last clearing (strokes begun before are old)
};

// The robot model: for a ROS robot its own /robot_description unless told otherwise; the project's
// URDF when there is none (then said on stderr, and the robot must match it).
RobotModel load_model(const RobotOptions& o, const RosConfig& rc, std::string& urdf) {
  if (o.backend == "ros" && !o.project_urdf) {
    if (const auto text = RosBackend::robot_description(rc, o.ros_wait)) {
      urdf = *text;
      return RobotModel::from_urdf_string(urdf);
    }
    std::fprintf(stderr, "lfd-server: no %s from a ROS master within %.0f s: using the project's URDF %s (start with --project-urdf to "
                         "skip the wait); still connecting\n", rc.robot_description.c_str(), o.ros_wait, o.urdf_path.c_str());
  }
  std::ifstream in(o.urdf_path, std::ios::binary);  // read once: the model and GET /robot/urdf share the text
  if (!in) throw Error("cannot read URDF file '" + o.urdf_path + "'", "a readable URDF file");
  urdf.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return RobotModel::from_urdf_string(urdf);
}

}  // namespace

std::unique_ptr<Simulator> make_embedded_sim(sim::SimBackend& robot) { return std::make_unique<EmbeddedSim>(robot); }
std::unique_ptr<Simulator> make_ros_sim(RosBackend& robot, const RosConfig& cfg) { return std::make_unique<RosSim>(robot, cfg); }

Robot make_robot(const RobotOptions& o) {
  if (o.backend != "sim" && o.backend != "ros") throw Error("unknown backend '" + o.backend + "'", "sim or ros");
  Robot r;
  r.kind = o.backend;
  if (o.backend == "ros") {
    const RosConfig rc = load_ros_config(o.ros_config);
    r.model = std::make_unique<const RobotModel>(load_model(o, rc, r.urdf));
    auto ros = std::make_unique<RosBackend>(*r.model, rc);
    r.simulator = make_ros_sim(*ros, rc);
    r.backend = std::move(ros);
    r.loop_speed = 1.0;  // a real robot (or lfd-sim-ros) runs on the wall clock
    return r;
  }
  r.model = std::make_unique<const RobotModel>(load_model(o, RosConfig{}, r.urdf));
  sim::SimBackendOptions bo;
  bo.truth_poses = o.truth_poses;
  bo.async_perception = o.sim_speed > 0;  // in real time the camera must not stall the 1 kHz loop
  bo.world.third_block_marker = 3;         // a block no configured object names: the teacher can name it
  auto sim = std::make_unique<sim::SimBackend>(*r.model, bo);
  r.simulator = make_embedded_sim(*sim);
  r.backend = std::move(sim);
  r.loop_speed = o.sim_speed;
  return r;
}

}  // namespace lfd::server
