#include <gtest/gtest.h>

#include "fixture.hpp"
#include "lfd/config.hpp"
#include "lfd/session.hpp"
#include "lfd/sim/experiment.hpp"
#include "lfd/sim/sim_backend.hpp"
#include "lfd/sim/teacher.hpp"

using namespace lfd;
using namespace lfd::sim;
using lfd::test::pr2;

// The whole teaching session on the simulated PR2, as a person would run it: three demonstrations by
// the simulated teacher, the spoken selection of §6.1, the block on a cell not used in training,
// "imitate", and the drawing measured. Torque-controlled (the embedded sim) and position-controlled
// (as the PR2 over ROS: the session integrates the controller into joint targets the arms follow).
class SessionOnTheSimulatedRobot : public ::testing::TestWithParam<bool> {};

TEST_P(SessionOnTheSimulatedRobot, TeachSelectAndImitateOnANewCell) {
  const Config cfg = load_config();
  const CommandGrammar grammar(cfg.objects);
  const TaskSpacePool pool = TaskSpacePool::full(cfg.object_names());
  SimBackendOptions bo;
  bo.position_controlled = GetParam();
  SimBackend robot(pr2(), bo);
  EXPECT_EQ(robot.torque_controlled(), !GetParam());
  TeachingSession session(pr2(), robot, pool, cfg.learn, cfg.controller, grammar);
  World& w = robot.world();
  auto say = [&](const std::string& text) { return session.command(text, w.time()); };
  auto run = [&](double seconds) {
    for (const double end = w.time() + seconds; w.time() < end - 1e-9;) {
      robot.step();
      session.tick(w.time());
    }
  };
  EXPECT_EQ(say("pay attention").text, "You have my attention.");
  EXPECT_TRUE(robot.state().arm_relaxed[0]);
  const std::vector<std::array<int, 2>> cells = {{4, 1}, {2, 3}, {5, 3}};
  std::mt19937 rng(5);
  for (size_t k = 0; k < cells.size(); ++k) {
    w.place_block("blue_block", cells[k][0], cells[k][1]);
    w.reset(posture_for_tip(w, teacher_start_tip(w)));
    run(0.3);
    const auto target = w.target_cell().value();
    demonstrate_through_session(robot, session, w.paper().cell_center(target[0], target[1]), rng, k == 0);
  }
  ASSERT_EQ(session.demonstrations().size(), 3u);
  for (const char* s : {"the position of the right hand is unimportant", "the green block is unimportant",
                        "the blue block is very important"})
    ASSERT_TRUE(say(s).accepted) << s;
  // A cell not used in training; the arm back at the start, the paper clean.
  w.place_block("blue_block", 2, 2);
  w.reset(posture_for_tip(w, teacher_start_tip(w)));
  run(0.3);
  const Reply r = say("imitate");
  ASSERT_TRUE(r.accepted) << r.text;
  EXPECT_EQ(session.mode(), Mode::reproducing);
  run(session.plan()->duration + 1.0);
  EXPECT_EQ(session.mode(), Mode::learning);
  const DrawingMetrics m = drawing_metrics(w.strokes(), w.paper().cell_center_paper(2, 3));
  ASSERT_TRUE(m.drawn);
  std::printf("d_min %.2f cm (%s)\n", 100 * m.d_min, GetParam() ? "joint targets" : "torques");
  EXPECT_LE(m.d_min, 0.01) << "cm: " << m.d_min * 100;  // §6.2 / README: spoken selection within 1 cm
}

INSTANTIATE_TEST_SUITE_P(Control, SessionOnTheSimulatedRobot, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "JointTargets" : "Torques"; });

// A teaching session on the simulated PR2 with the default config (for the tests below).
class SimSession : public ::testing::Test {
 protected:
  const Config cfg = load_config();
  const CommandGrammar grammar{cfg.objects};
  const TaskSpacePool pool = TaskSpacePool::full(cfg.object_names());
  SimBackend robot{pr2(), {}};
  TeachingSession session{pr2(), robot, pool, cfg.learn, cfg.controller, grammar};
  World& w = robot.world();
};

// §6.1's calibration through the session on the simulated PR2: six random motions of the relaxed arm
// by the simulated teacher; every kind's sigma_max becomes the highest standard deviation / 5, the
// skill learned afterwards uses it, and restoring the stored motions gives the same values.
TEST_F(SimSession, CalibrationSixRandomMotionsSetSigmaMaxForEveryLaterLearn) {
  EXPECT_FALSE(session.start_calibration(w.time()).accepted) << "only in learning mode";
  ASSERT_TRUE(session.command("pay attention", w.time()).accepted);
  std::vector<std::vector<Demonstration>> stored;
  session.on_calibration = [&](const std::vector<Demonstration>& m) { stored.push_back(m); };
  calibrate_through_session(robot, session, 3, 6);
  ASSERT_TRUE(session.calibrated());
  ASSERT_EQ(session.calibration_motions().size(), 6u);
  ASSERT_EQ(stored.size(), 6u);
  EXPECT_TRUE(session.demonstrations().empty()) << "calibration motions are not demonstrations";
  const double sm = session.precision_config().of(TaskKind::position).sigma_max;
  std::printf("calibrated sigma_max: position %.2f cm\n", 100 * sm);
  // A person's random motions over the arm's reach spread by tens of centimetres: / 5 gives centimetres.
  EXPECT_GT(sm, 0.02);
  EXPECT_LT(sm, 0.15);
  EXPECT_NE(sm, cfg.learn.precision.of(TaskKind::position).sigma_max);
  // The same as the core rule on the same motions.
  LearnOptions direct = cfg.learn;
  const auto expect = calibrate_sigma_max(pool, session.calibration_motions(), direct, 5.0);
  for (int k = 0; k < kNumTaskKinds; ++k) EXPECT_DOUBLE_EQ(session.precision_config().kinds[k].sigma_max, expect[k]);
  // A demonstration learned now uses it.
  w.place_block("blue_block", 4, 1);
  w.reset(posture_for_tip(w, teacher_start_tip(w)));
  for (int i = 0; i < 300; ++i) robot.step();
  std::mt19937 rng(4);
  demonstrate_through_session(robot, session, w.paper().cell_center(4, 2), rng, true);
  EXPECT_DOUBLE_EQ(session.skill().precision_config.of(TaskKind::position).sigma_max, sm);
  // "forget everything" keeps the calibration; a restored session recomputes it from the motions.
  ASSERT_TRUE(session.command("forget everything", w.time()).accepted);
  ASSERT_TRUE(session.command("yes", w.time()).accepted);
  EXPECT_TRUE(session.calibrated());
  SimBackend robot2(pr2(), {});
  TeachingSession restored(pr2(), robot2, pool, cfg.learn, cfg.controller, grammar);
  restored.restore_calibration(stored.back());
  EXPECT_DOUBLE_EQ(restored.precision_config().of(TaskKind::position).sigma_max, sm);
  restored.reset_calibration();
  EXPECT_DOUBLE_EQ(restored.precision_config().of(TaskKind::position).sigma_max, cfg.learn.precision.of(TaskKind::position).sigma_max);
}

// A correction as §6.1 gives it: stopped, "the right hand", the teacher moves the relaxed arm. While
// it does, the right arm gets no motor torque at all (the counterbalance alone carries it), the left
// one is held; "continue" gives the arm back to the controller.
TEST_F(SimSession, CorrectionTheRelaxedArmCarriesNoControllerTorque) {
  auto say = [&](const std::string& text) { return session.command(text, w.time()); };
  auto step = [&] {
    robot.step();
    session.tick(w.time());
  };
  ASSERT_TRUE(say("pay attention").accepted);
  w.place_block("blue_block", 4, 1);
  w.reset(posture_for_tip(w, teacher_start_tip(w)));
  for (int i = 0; i < 300; ++i) step();
  std::mt19937 rng(8);
  demonstrate_through_session(robot, session, w.paper().cell_center(4, 2), rng, true);
  ASSERT_TRUE(say("that's all").accepted);
  w.reset(posture_for_tip(w, teacher_start_tip(w)));
  ASSERT_TRUE(say("imitate").accepted);
  while (*session.reproduction_time(w.time()) < 2.0) step();
  auto arm_torque = [&](Hand h) {
    const Eigen::VectorXd tau = w.applied_torques();
    return tau.segment<RobotModel::kArmDof>(RobotModel::arm_offset(h)).norm();
  };
  EXPECT_GT(arm_torque(Hand::right), 0.1) << "the controller drives the arm";
  ASSERT_EQ(say("stop").text, "Stopped. Which hand?");
  ASSERT_TRUE(say("the right hand").accepted);
  const SimulatedTeacher teacher = SimulatedTeacher::move_tip(w, w.pencil_tip() + Eigen::Vector3d(0.03, 0, 0), 1.0);
  double most = 0;
  for (const double t0 = w.time(); w.time() - t0 < 1.5;) {
    teacher.apply(w, w.time() - t0);
    step();
    most = std::max(most, arm_torque(Hand::right));
    EXPECT_GT(arm_torque(Hand::left), 0.0) << "the left arm is held";
  }
  EXPECT_EQ(most, 0.0) << "no motor torque on the relaxed right arm";
  ASSERT_TRUE(say("like this").accepted);
  ASSERT_TRUE(say("continue").accepted);
  step();
  step();
  EXPECT_GT(arm_torque(Hand::right), 0.0) << "the controller has the arm again";
}
