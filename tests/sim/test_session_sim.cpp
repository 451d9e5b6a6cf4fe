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
  EXPECT_LE(m.d_min, 0.015) << "cm: " << m.d_min * 100;
}

INSTANTIATE_TEST_SUITE_P(Control, SessionOnTheSimulatedRobot, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "JointTargets" : "Torques"; });
