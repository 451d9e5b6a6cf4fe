#include "fake_backend.hpp"
#include "learn_fixture.hpp"
#include "lfd/error.hpp"
#include "lfd/objects.hpp"
#include "lfd/session.hpp"

using namespace lfd;
using namespace lfd::test;

namespace {
struct SessionFixture : ::testing::Test {
  Config cfg = load_config();
  CommandGrammar grammar{cfg.objects};
  TaskSpacePool pool = TaskSpacePool::full(cfg.object_names());
  FakeBackend robot;
  TeachingSession session{pr2(), robot, pool, cfg.learn, cfg.controller, grammar};
  double now = 0;
  int demos_saved = 0, skills_saved = 0;
  void SetUp() override {
    robot.snapshot.q = synthetic_start_posture();
    robot.snapshot.objects = drawing_scene(0.72, -0.2);
    session.on_demonstration = [&](const Demonstration&) { ++demos_saved; };
    session.on_skill = [&](const Skill&) { ++skills_saved; };
  }
  Reply say(const std::string& text) { return session.command(text, now); }
  void run(double seconds) {
    for (double end = now + seconds; now < end - 1e-9; now += 0.001) session.tick(now);
  }
  // A person's demonstration: the fake robot's joints follow synthetic samples while recording.
  void demonstrate(unsigned seed) {
    ASSERT_TRUE(say("start demonstration").accepted);
    move(seed);
    ASSERT_TRUE(say("stop demonstration").accepted);
    robot.snapshot.q = synthetic_start_posture();
  }
  // The fake robot's joints follow a synthetic drawing motion, ticking the session.
  void move(unsigned seed) {
    std::mt19937 rng(seed);
    const Scene scene = robot.snapshot.objects;
    const auto samples = synthetic_drawing_samples(pr2(), scene, scene.at("blue_block").translation() + Eigen::Vector3d(-0.06, 0, 0), rng);
    const double t0 = now;
    for (const auto& s : samples) {
      while (now < t0 + s.t) {
        session.tick(now);
        now += 0.001;
      }
      robot.snapshot.q = s.q;
    }
  }
};
}  // namespace

TEST_F(SessionFixture, LearningModeRelaxesTheArmsAndSaysSo) {
  const Reply r = say("pay attention");
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.text, "You have my attention.");
  EXPECT_EQ(r.mode, Mode::learning);
  EXPECT_TRUE(robot.relaxed[0] && robot.relaxed[1]);
  EXPECT_EQ(robot.said.back(), "You have my attention.");
  EXPECT_FALSE(say("pay attention").accepted);  // already learning: a reason, not silence
  const Reply out = say("that's all");
  EXPECT_EQ(out.mode, Mode::idle);
  EXPECT_FALSE(robot.relaxed[0]);
}

// A robot that cannot relax its arms (a ROS robot not connected) does not pretend it did: no learning
// mode, both arms held, and the reason said; the same for the hand chosen for a correction.
TEST_F(SessionFixture, ArmsThatCannotBeRelaxedAreSaidAndChangeNothing) {
  robot.relax_refusal = "I am not connected to the robot (no ROS master)";
  const Reply r = say("pay attention");
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.mode, Mode::idle);
  EXPECT_EQ(r.text, "I cannot relax my arms: I am not connected to the robot (no ROS master).");
  EXPECT_FALSE(robot.relaxed[0] || robot.relaxed[1]);
  EXPECT_FALSE(say("start demonstration").accepted);  // not in learning mode
  robot.relax_refusal.clear();
  EXPECT_TRUE(say("pay attention").accepted);
  demonstrate(1);
  say("new demonstration");
  demonstrate(2);
  say("imitate");
  run(1.0);
  EXPECT_EQ(say("stop").mode, Mode::correcting);
  robot.relax_refusal = "the arm's controller would not switch";
  const Reply hand = say("the right hand");
  EXPECT_FALSE(hand.accepted);
  EXPECT_EQ(hand.text, "I cannot relax my right arm: the arm's controller would not switch.");
  EXPECT_FALSE(robot.relaxed[0]);
  EXPECT_FALSE(say("like this").accepted);  // no hand was chosen
  robot.relax_refusal.clear();
  EXPECT_TRUE(say("the right hand").accepted);
  EXPECT_TRUE(robot.relaxed[0]);
}

TEST_F(SessionFixture, DemonstrationsAreRecordedAt100HzAndNeedNewDemonstrationBetween) {
  EXPECT_FALSE(say("start demonstration").accepted);  // not in learning mode
  say("pay attention");
  demonstrate(1);
  ASSERT_EQ(session.demonstrations().size(), 1u);
  const Demonstration& d = session.demonstrations()[0];
  EXPECT_EQ(d.values.rows(), 1000);
  EXPECT_NEAR(static_cast<double>(d.samples.size()), d.duration * 100 + 1, 2.0);
  EXPECT_EQ(demos_saved, 1);
  const Reply again = say("start demonstration");
  EXPECT_FALSE(again.accepted);
  EXPECT_NE(again.text.find("new demonstration"), std::string::npos);
  EXPECT_TRUE(say("new demonstration").accepted);
  demonstrate(2);
  EXPECT_EQ(session.demonstrations().size(), 2u);
  EXPECT_FALSE(say("stop demonstration").accepted);  // not recording
}

// Learning on another thread (the server's learn_runner): the command and the ticks never wait for
// it; its result becomes the skill in the tick after its job ran, with the labels the skill has then; a
// result overtaken by newer demonstrations is dropped; a reproduction that needs the skill runs the
// queued job itself. Every skill equals the one learned at once from the same demonstrations and labels.
TEST_F(SessionFixture, LearningOnAnotherThreadNeverHoldsATickAndFollowsTheLatestDemonstrations) {
  std::vector<std::function<void()>> queued;
  session.learn_runner = [&](std::function<void()> job) { queued.push_back(std::move(job)); };
  auto learned_at_once = [&] {
    Skill labels;
    labels.pool = pool;
    labels.importance = session.skill().importance;
    labels.corrections = session.skill().corrections;
    return learn_skill(pool, session.demonstrations(), cfg.learn, &labels);
  };
  auto expect_same = [&](const Skill& a, const Skill& b) {
    EXPECT_EQ(a.demonstrations, b.demonstrations);
    EXPECT_EQ(a.importance, b.importance);
    ASSERT_EQ(a.precision.rows(), b.precision.rows());
    EXPECT_EQ(a.precision, b.precision);  // the same arithmetic: bit for bit
  };
  say("pay attention");
  demonstrate(1);
  ASSERT_EQ(queued.size(), 1u);
  EXPECT_FALSE(session.skill().learned());  // the command returned before the learning
  ASSERT_EQ(session.background().size(), 1u);
  run(0.01);
  EXPECT_FALSE(session.skill().learned());
  EXPECT_EQ(skills_saved, 0);
  queued[0]();
  run(0.002);
  ASSERT_TRUE(session.skill().learned());
  EXPECT_TRUE(session.background().empty());
  EXPECT_EQ(skills_saved, 1);
  expect_same(session.skill(), learned_at_once());

  // Two demonstrations while the first of their learnings waits: only the latest counts.
  say("new demonstration");
  demonstrate(2);
  say("new demonstration");
  demonstrate(3);
  ASSERT_EQ(queued.size(), 3u);
  queued[1]();
  run(0.002);
  EXPECT_EQ(session.skill().demonstrations, std::vector<std::string>{"demo-1"});  // overtaken: dropped
  EXPECT_EQ(skills_saved, 1);
  // A label given while the learning runs applies to its result.
  EXPECT_TRUE(say("the blue block is very important").accepted);
  queued[2]();
  run(0.002);
  EXPECT_EQ(session.skill().demonstrations.size(), 3u);
  EXPECT_EQ(skills_saved, 3);  // the label (on the old skill), then the new skill
  bool blue_very_important = false;
  for (int i = 0; i < pool.size(); ++i)
    if (pool.spaces()[i].name.find("blue_block") != std::string::npos)
      blue_very_important = blue_very_important || session.skill().importance[i] == Importance::very_important;
  EXPECT_TRUE(blue_very_important);
  expect_same(session.skill(), learned_at_once());

  // "imitate" while the learning of a fourth demonstration is queued: the session learns it itself and
  // reproduces the skill of all four; the queued job then finds nothing to do.
  say("new demonstration");
  demonstrate(4);
  ASSERT_EQ(queued.size(), 4u);
  const Reply r = say("imitate");
  ASSERT_TRUE(r.accepted) << r.text;
  EXPECT_EQ(r.mode, Mode::reproducing);
  EXPECT_EQ(session.skill().demonstrations.size(), 4u);
  expect_same(session.skill(), learned_at_once());
  const int saved = skills_saved;
  queued[3]();
  run(0.01);
  EXPECT_EQ(skills_saved, saved);
  EXPECT_EQ(session.skill().demonstrations.size(), 4u);
}

// sigma_max computed on another thread: the motion's command returns at once, sigma_max applies in a
// tick (said), also to a skill whose learning finished before it, which then equals the skill learned
// at once with the calibrated sigma_max.
TEST_F(SessionFixture, CalibratingOnAnotherThreadAppliesSigmaMaxInATickAlsoToTheSkillLearnedMeanwhile) {
  std::vector<std::function<void()>> queued;
  session.learn_runner = [&](std::function<void()> job) { queued.push_back(std::move(job)); };
  const double configured = session.precision_config().of(TaskKind::position).sigma_max;
  say("pay attention");
  for (unsigned seed : {11u, 12u}) {
    ASSERT_TRUE(session.start_calibration(now).accepted);
    move(seed);
    const Reply r = session.stop_calibration(now);
    ASSERT_TRUE(r.accepted) << r.text;
    EXPECT_EQ(r.text, seed == 11 ? "I have recorded calibration motion 1. I need at least one more." : "I have recorded calibration motion 2.");
  }
  ASSERT_EQ(queued.size(), 1u);  // one motion calibrates nothing
  EXPECT_EQ(session.precision_config().of(TaskKind::position).sigma_max, configured);
  say("new demonstration");
  demonstrate(1);
  ASSERT_EQ(queued.size(), 2u);
  EXPECT_EQ(session.background().size(), 2u);
  queued[1]();  // the learning, before the calibration
  run(0.002);
  ASSERT_TRUE(session.skill().learned());
  EXPECT_EQ(session.skill().precision_config.of(TaskKind::position).sigma_max, configured);
  (void)session.take_events();
  queued[0]();
  run(0.002);
  EXPECT_TRUE(session.background().empty());
  LearnOptions calibrated = cfg.learn;
  const auto sm = calibrate_sigma_max(pool, session.calibration_motions(), cfg.learn, session.options().calibration_divisor);
  for (int k = 0; k < kNumTaskKinds; ++k) calibrated.precision.kinds[k].sigma_max = sm[k];
  EXPECT_EQ(session.precision_config().of(TaskKind::position).sigma_max, sm[static_cast<int>(TaskKind::position)]);
  EXPECT_NE(sm[static_cast<int>(TaskKind::position)], configured);
  const auto said = session.take_events();
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].rfind("Calibrated: positions now count as variable from ", 0), 0u) << said[0];
  const Skill direct = learn_skill(pool, session.demonstrations(), calibrated);
  EXPECT_EQ(session.skill().precision, direct.precision);
}

// The server stores off the control thread: a demonstration whose write failed later is undone, and the
// skill is then exactly the one learned without it.
TEST_F(SessionFixture, ADiscardedDemonstrationLeavesTheSkillOfTheOthers) {
  say("pay attention");
  demonstrate(1);
  const Skill one = session.skill();
  say("new demonstration");
  demonstrate(2);
  ASSERT_EQ(session.demonstrations().size(), 2u);
  const std::string second = session.demonstrations()[1].id;
  EXPECT_FALSE(session.discard_demonstration("demo-99", "no such"));
  const int skills_before = skills_saved;
  ASSERT_TRUE(session.discard_demonstration(second, "disk full"));
  ASSERT_EQ(session.demonstrations().size(), 1u);
  EXPECT_EQ(session.skill().demonstrations, one.demonstrations);
  for (int i = 0; i < pool.size(); ++i) EXPECT_TRUE(session.skill().precision.col(i).isApprox(one.precision.col(i), 1e-12)) << i;
  EXPECT_EQ(skills_saved, skills_before + 1);
  EXPECT_EQ(session.take_events().back(), "I could not store demonstration 2, so I did not keep it: disk full");
  // Its id is not given again; the last one discarded leaves no skill (its labels stay).
  say("new demonstration");
  demonstrate(3);
  EXPECT_EQ(session.demonstrations().back().id, "demo-3");
  ASSERT_TRUE(session.discard_demonstration("demo-3", "x"));
  ASSERT_TRUE(session.discard_demonstration("demo-1", "x"));
  EXPECT_TRUE(session.demonstrations().empty());
  EXPECT_FALSE(session.skill().learned());
}

// A demonstration left out stays in the list (and on disk, with its flag); the skill is the one of the
// others, exactly; taken in again, the skill of all of them again. Labels survive both.
TEST_F(SessionFixture, ADemonstrationLeftOutIsKeptAndTheSkillIsTheOthers) {
  std::vector<std::pair<std::string, bool>> stored;
  session.on_exclude_demonstration = [&](const Demonstration& d) { stored.emplace_back(d.id, d.excluded); };
  say("pay attention");
  demonstrate(1);
  const Skill one = session.skill();
  say("new demonstration");
  demonstrate(2);
  ASSERT_TRUE(say("the blue block is very important").accepted);
  const Skill both = session.skill();
  const Reply out = session.exclude_demonstration("demo-2", true);
  EXPECT_TRUE(out.accepted);
  EXPECT_EQ(out.text, "I leave demonstration 2 out.");
  EXPECT_EQ(stored, (std::vector<std::pair<std::string, bool>>{{"demo-2", true}}));
  ASSERT_EQ(session.demonstrations().size(), 2u);
  EXPECT_TRUE(session.demonstrations()[1].excluded);
  EXPECT_EQ(session.skill().demonstrations, one.demonstrations);
  const int blue = pool.index("right_hand.relative_position.blue_block");
  EXPECT_EQ(session.skill().importance[blue], Importance::very_important);
  EXPECT_EQ(session.exclude_demonstration("demo-2", true).text, "Demonstration 2 is left out already.");
  EXPECT_EQ(stored.size(), 1u);
  // Taken in again: the same skill as before it was left out.
  EXPECT_EQ(session.exclude_demonstration("demo-2", false).text, "I learn from demonstration 2 again.");
  EXPECT_EQ(session.skill().demonstrations, both.demonstrations);
  for (int i = 0; i < pool.size(); ++i) EXPECT_TRUE(session.skill().precision.col(i).isApprox(both.precision.col(i), 1e-12)) << i;
  // Every one left out: no skill, the demonstrations and the labels kept.
  session.exclude_demonstration("demo-1", true);
  session.exclude_demonstration("demo-2", true);
  EXPECT_FALSE(session.skill().learned());
  EXPECT_EQ(session.demonstrations().size(), 2u);
  EXPECT_EQ(session.skill().importance[blue], Importance::very_important);
  EXPECT_FALSE(say("imitate").accepted);
  // An unknown id, a store that refuses, a store that failed later: nothing changes, or it goes back.
  EXPECT_EQ(session.exclude_demonstration("demo-9", false).text, "I have no demonstration 'demo-9'.");
  session.on_exclude_demonstration = [](const Demonstration&) { throw Error("disk full"); };
  const Reply refused = session.exclude_demonstration("demo-1", false);
  EXPECT_FALSE(refused.accepted);
  EXPECT_EQ(refused.text, "I could not store that: disk full");
  EXPECT_TRUE(session.demonstrations()[0].excluded);
  session.on_exclude_demonstration = nullptr;
  ASSERT_TRUE(session.exclude_demonstration("demo-1", false).accepted);
  EXPECT_TRUE(session.skill().learned());
  EXPECT_TRUE(session.revert_exclusion("demo-1", true, "the write failed"));
  EXPECT_FALSE(session.skill().learned());
  EXPECT_EQ(session.take_events().back(), "I could not store that demonstration 1 is learned from, so it is as it was: the write failed");
  EXPECT_FALSE(session.revert_exclusion("demo-1", true, "again"));
  // While recording: not now.
  say("new demonstration");
  ASSERT_TRUE(say("start demonstration").accepted);
  EXPECT_EQ(session.exclude_demonstration("demo-1", false).text, "Not now: I am recording.");
}

TEST_F(SessionFixture, ForgetEverythingNeedsYesWithinTenSeconds) {
  say("pay attention");
  demonstrate(1);
  say("forget everything");
  EXPECT_TRUE(say("no").accepted);
  EXPECT_EQ(session.demonstrations().size(), 1u);
  say("forget everything");
  run(10.5);  // no answer: the confirmation expires
  EXPECT_EQ(session.take_events(), (std::vector<std::string>{"I did not hear yes, so I keep everything."}));
  EXPECT_FALSE(say("yes").accepted);
  EXPECT_EQ(session.demonstrations().size(), 1u);
  say("forget everything");
  run(3.0);
  EXPECT_TRUE(say("yes").accepted);
  EXPECT_TRUE(session.demonstrations().empty());
  EXPECT_FALSE(session.skill().learned());
}

// A person answers by their own clock: a simulation that runs faster than real time does not shorten
// the ten seconds a question waits (the server passes the wall clock as person_clock).
TEST(Session, AQuestionWaitsOnThePersonsClockNotTheRobots) {
  const Config cfg = load_config();
  const CommandGrammar grammar{cfg.objects};
  FakeBackend robot;
  robot.snapshot.q = synthetic_start_posture();
  robot.snapshot.objects = drawing_scene(0.72, -0.2);
  double person = 0;
  SessionOptions so;
  so.person_clock = [&person] { return person; };
  TeachingSession session{pr2(), robot, TaskSpacePool::full(cfg.object_names()), cfg.learn, cfg.controller, grammar, so};
  double now = 0;
  session.command("forget everything", now);
  for (; now < 60.0; now += 0.001) session.tick(now);  // a minute of robot time in no time for the person
  ASSERT_TRUE(session.question());
  EXPECT_EQ(session.question()->text, "Do you really want me to forget everything?");
  EXPECT_TRUE(session.take_events().empty());
  person = 9.9;
  session.tick(now);
  EXPECT_TRUE(session.question());
  person = 10.1;  // ten of the person's seconds: it expires
  session.tick(now);
  EXPECT_FALSE(session.question());
  EXPECT_EQ(session.take_events(), (std::vector<std::string>{"I did not hear yes, so I keep everything."}));
  // "Did you say ...?" too.
  session.ask(grammar.parse("the blue block is unimportant"), now);
  for (const double end = now + 60.0; now < end; now += 0.001) session.tick(now);
  EXPECT_TRUE(session.question());
  person = 20.2;
  session.tick(now);
  EXPECT_FALSE(session.question());
}

// A command the recogniser was not sure of is asked about, not done: "yes" does it, "no", another
// command or ten seconds of silence drop it; "stop" is never held back by a question.
TEST_F(SessionFixture, ACommandAskedAboutIsDoneOnlyAfterYes) {
  say("pay attention");
  demonstrate(1);
  const auto blue_very = grammar.parse("the blue block is very important");
  const auto labels = session.skill().importance;
  Reply r = session.ask(blue_very, now);
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.text, "Did you say \"the blue block is very important\"?");
  ASSERT_TRUE(session.question());
  EXPECT_EQ(session.question()->text, "Did you say \"the blue block is very important\"?");
  EXPECT_EQ(session.skill().importance, labels) << "nothing changes before the answer";
  EXPECT_EQ(say("no").text, "Okay, I did nothing.");
  EXPECT_FALSE(session.question());
  EXPECT_EQ(session.skill().importance, labels);
  // "yes" does what was asked about.
  session.ask(blue_very, now);
  run(3.0);
  r = say("yes");
  EXPECT_TRUE(r.accepted) << r.text;
  EXPECT_NE(session.skill().importance, labels);
  const auto after_yes = session.skill().importance;
  // Another command drops the question and is done itself; "yes" then has nothing to confirm.
  session.ask(grammar.parse("the blue block is unimportant"), now);
  EXPECT_TRUE(say("new demonstration").accepted);
  EXPECT_FALSE(say("yes").accepted);
  EXPECT_EQ(session.skill().importance, after_yes);
  // Silence: the question expires and the robot says what it did not do.
  (void)session.take_events();
  session.ask(grammar.parse("the blue block is unimportant"), now);
  run(10.5);
  EXPECT_EQ(session.take_events(), (std::vector<std::string>{"I did not hear yes, so I did not do \"the blue block is unimportant\"."}));
  EXPECT_FALSE(say("yes").accepted);
  EXPECT_EQ(session.skill().importance, after_yes);
  // A question replaces a pending "forget everything?": its "yes" answers the question only.
  say("forget everything");
  session.ask(grammar.parse("the blue block is unimportant"), now);
  EXPECT_TRUE(say("yes").accepted);
  EXPECT_EQ(session.demonstrations().size(), 1u);
  // During a reproduction a question does not hold "stop" back.
  ASSERT_TRUE(say("imitate").accepted);
  run(0.5);
  session.ask(grammar.parse("the blue block is unimportant"), now);
  EXPECT_EQ(say("stop").text, "Stopped. Which hand?");
  EXPECT_EQ(session.mode(), Mode::correcting);
  EXPECT_EQ(session.question()->text, "Stopped. Which hand?") << "the question asked before the stop is gone";
}

// What the robot waits to hear, with answers that are sentences of the grammar (a dashboard makes a
// button of each): none, "forget everything?", "Did you say ...?", and a correction's two questions.
TEST_F(SessionFixture, TheQuestionAwaitingAnAnswerHasAnswersOfTheGrammar) {
  EXPECT_FALSE(session.question());
  say("pay attention");
  demonstrate(1);
  say("forget everything");
  ASSERT_TRUE(session.question());
  EXPECT_EQ(session.question()->text, "Do you really want me to forget everything?");
  EXPECT_EQ(session.question()->answers, (std::vector<std::string>{"yes", "no"}));
  say("no");
  EXPECT_FALSE(session.question());
  session.ask(grammar.parse("the blue block is unimportant"), now);
  EXPECT_EQ(session.question()->text, "Did you say \"the blue block is unimportant\"?");
  say("no");
  ASSERT_TRUE(say("imitate").accepted);
  run(0.5);
  EXPECT_FALSE(session.question()) << "a reproduction asks nothing";
  say("stop");
  std::optional<Question> q = session.question();
  ASSERT_TRUE(q);
  EXPECT_EQ(q->text, "Stopped. Which hand?");
  for (const auto& a : q->answers) EXPECT_NO_THROW((void)grammar.parse(a)) << a;
  EXPECT_TRUE(say(q->answers[0]).accepted);  // the right hand
  q = session.question();
  ASSERT_TRUE(q);
  EXPECT_EQ(q->text, "Move my right hand, then say how it is.");
  for (const auto& a : q->answers) EXPECT_NO_THROW((void)grammar.parse(a)) << a;
  EXPECT_TRUE(say("continue").accepted);
  EXPECT_FALSE(session.question());
}

TEST_F(SessionFixture, ImitateReproducesWithTorquesAndReturnsToLearning) {
  say("pay attention");
  EXPECT_FALSE(say("imitate").accepted);  // nothing learned yet
  demonstrate(1);
  say("new demonstration");
  demonstrate(2);
  EXPECT_TRUE(say("the blue block is very important").accepted);
  const Reply r = say("show me what you've learned");
  ASSERT_TRUE(r.accepted);
  EXPECT_EQ(r.mode, Mode::reproducing);
  EXPECT_GE(skills_saved, 1);
  EXPECT_EQ(session.skill().importance[pool.index("right_hand.relative_position.blue_block")], Importance::very_important);
  const size_t before = robot.torques.size();
  run(1.0);
  EXPECT_GE(robot.torques.size() - before, 999u);  // one command per tick
  run(session.plan()->duration);
  EXPECT_EQ(session.mode(), Mode::learning);
  EXPECT_EQ(session.take_events().back(), "That is what I have learned.");
  EXPECT_TRUE(robot.relaxed[0]);
}

TEST_F(SessionFixture, StopChooseHandLikeThisContinueAddsACorrection) {
  say("pay attention");
  demonstrate(1);
  say("new demonstration");
  demonstrate(2);
  say("imitate");
  run(2.0);
  EXPECT_FALSE(say("like this").accepted);  // not stopped
  const Reply stop = say("stop");
  EXPECT_EQ(stop.mode, Mode::correcting);
  EXPECT_FALSE(say("like this").accepted);  // no hand chosen yet
  EXPECT_TRUE(say("the right hand").accepted);
  EXPECT_TRUE(robot.relaxed[0]);
  robot.snapshot.q[3] += 0.2;  // the teacher moves the elbow
  EXPECT_TRUE(say("like this").accepted);
  EXPECT_TRUE(say("not like that").accepted);
  const Reply c = say("continue");
  EXPECT_TRUE(c.accepted);
  EXPECT_EQ(c.mode, Mode::reproducing);
  ASSERT_EQ(session.skill().corrections.size(), 1u);
  EXPECT_EQ(session.skill().corrections[0].examples.size(), 2u);
  EXPECT_NEAR(session.skill().corrections[0].t, 2.0, 0.01);
}

TEST_F(SessionFixture, TeleoperationWithStopAndASineStep) {
  const Reply m = say("move forward");
  EXPECT_EQ(m.mode, Mode::teleoperation);
  run(0.5);
  ASSERT_FALSE(robot.twists.empty());
  EXPECT_NEAR(robot.twists.back().vx, 0.3, 1e-12);  // full speed
  say("stop");
  EXPECT_EQ(robot.twists.back().vx, 0.0);
  EXPECT_EQ(session.mode(), Mode::idle);
  say("half speed");
  say("move a step left");
  const double t0 = now;
  double peak = 0;
  while (now < t0 + 2.5) {
    session.tick(now);
    peak = std::max(peak, robot.twists.back().vy);
    if (std::abs(now - (t0 + 0.1)) < 5e-4) {
      EXPECT_LT(robot.twists.back().vy, 0.02);  // a smooth start
    }
    now += 0.001;
  }
  EXPECT_NEAR(peak, 0.15, 1e-3);
  EXPECT_EQ(robot.twists.back().vy, 0.0);
  EXPECT_EQ(session.mode(), Mode::idle);
  say("pay attention");
  EXPECT_FALSE(say("turn left").accepted);  // not while learning
}

TEST_F(SessionFixture, UnknownTextThrowsWithSuggestions) {
  EXPECT_THROW((void)say("start the demonstration"), Error);
  EXPECT_FALSE(say("stop").accepted);  // nothing moving: says so
}

TEST_F(SessionFixture, ADictatedStopRefersToTheMomentItWasBegun) {
  say("pay attention");
  demonstrate(1);
  say("new demonstration");
  demonstrate(2);
  say("imitate");
  // The arm moves during the reproduction (the fake robot's elbow, 0.1 rad/s).
  const Eigen::VectorXd q0 = robot.snapshot.q;
  const double t0 = now;
  for (double end = now + 2.0; now < end - 1e-9; now += 0.001) {
    robot.snapshot.q[3] = q0[3] + 0.1 * (now - t0);
    session.tick(now);
  }
  // "stop" was begun 0.5 s ago; the recogniser reports it now.
  const Reply stop = session.apply(grammar.parse("stop"), now, now - 0.5);
  EXPECT_EQ(stop.mode, Mode::correcting);
  EXPECT_NEAR(*session.reproduction_time(now), 1.5, 0.011);
  say("the right hand");
  say("like this");
  say("continue");
  ASSERT_EQ(session.skill().corrections.size(), 1u);
  const Correction& c = session.skill().corrections[0];
  EXPECT_NEAR(c.t, 1.5, 0.011);
  // The stopped state is the arm's at that moment, not now.
  Eigen::VectorXd q_then = q0;
  q_then[3] = q0[3] + 0.1 * 1.5;
  ModelData data(pr2());
  PoolValues pv;
  evaluate(pr2(), data, pool, q_then, robot.snapshot.objects, &c.desired, pv, false);
  EXPECT_LT((c.stopped - pv.y).cwiseAbs().maxCoeff(), 2e-3);
  // "continue" resumed from the moment of the stop.
  EXPECT_NEAR(*session.reproduction_time(now), 1.5, 0.011);
}

// Objects named at run time: the owner's hook names the one unnamed marker in view (here a catalog,
// a renaming of the fake robot's scene, the grammar and the pool, as the server's NamedObjects does).
namespace {
struct NamingFixture : SessionFixture {
  ObjectCatalog catalog{cfg.objects};
  int namings = 0;
  void SetUp() override {
    SessionFixture::SetUp();
    Eigen::Isometry3d cup = robot.snapshot.objects.at("blue_block");
    cup.translation() += Eigen::Vector3d(0.1, -0.1, 0);
    robot.snapshot.objects["marker_3"] = cup;
    session.on_name_object = [this](const std::string& marker, const Command& c) -> std::string {
      try {
        catalog.name(*marker_of_key(marker), c.object_name);
      } catch (const Error& e) {
        return e.what();
      }
      ++namings;
      robot.snapshot.objects = catalog.rename(robot.snapshot.objects);  // the owner's backend renames from now on
      session.set_grammar(std::make_shared<const CommandGrammar>(catalog.objects()));
      session.set_pool(TaskSpacePool::full(catalog.names()));
      return "";
    };
  }
  int index(const std::string& name) const { return session.pool().index(name); }
};
}  // namespace

TEST_F(NamingFixture, AnObjectNamedBeforeAnyDemonstrationIsInTheNextSkillAtOnce) {
  ASSERT_TRUE(say("the blue block is very important").accepted);  // said before the naming: kept
  EXPECT_THROW(say("the red cup is unimportant"), Error);          // not a sentence yet
  const long version = session.pool_version();
  const Reply r = say("the new object is the red cup");
  EXPECT_TRUE(r.accepted) << r.text;
  EXPECT_EQ(r.text, "The new object is the red cup.");
  EXPECT_EQ(namings, 1);
  EXPECT_GT(session.pool_version(), version);
  EXPECT_FALSE(session.next_pool().has_value());
  ASSERT_GE(index("right_hand.relative_position.red_cup"), 0);
  ASSERT_GE(index("left_hand.alignment.red_cup"), 0);
  EXPECT_EQ(session.pool().size(), pool.size() + 4);  // relative position and alignment, both hands
  EXPECT_EQ(session.skill().importance[index("right_hand.relative_position.blue_block")], Importance::very_important);
  EXPECT_EQ(session.skill().importance[index("right_hand.relative_position.red_cup")], Importance::none);
  EXPECT_TRUE(say("the red cup is unimportant").accepted);
  EXPECT_EQ(session.skill().importance[index("right_hand.relative_position.red_cup")], Importance::unimportant);
  // The demonstrations from here on have its task spaces.
  ASSERT_TRUE(say("pay attention").accepted);
  demonstrate(1);
  ASSERT_EQ(session.demonstrations().size(), 1u);
  EXPECT_EQ(session.demonstrations()[0].task_spaces, session.pool().names());
  EXPECT_TRUE(session.skill().learned());
  // Nothing left to name.
  const Reply again = say("the new object is the white box");
  EXPECT_FALSE(again.accepted);
  EXPECT_EQ(again.text, "I do not see a new object: every marker I see belongs to an object I know.");
  EXPECT_EQ(namings, 1);
}

TEST_F(NamingFixture, ASkillTaughtBeforeANamingKeepsItsTaskSpacesUntilItIsForgotten) {
  ASSERT_TRUE(say("pay attention").accepted);
  demonstrate(1);
  say("new demonstration");
  demonstrate(2);
  ASSERT_TRUE(session.skill().learned());
  const Eigen::MatrixXd precision = session.skill().precision;
  const std::vector<std::string> before = session.pool().names();
  const Reply r = say("the new object is the red cup");
  EXPECT_TRUE(r.accepted) << r.text;
  EXPECT_EQ(r.text, "The new object is the red cup. The skill I have keeps its task spaces: say \"forget everything\" to teach one with the red cup.");
  EXPECT_EQ(session.pool().names(), before);  // the skill is unchanged, bit for bit
  EXPECT_EQ(session.skill().precision, precision);
  ASSERT_TRUE(session.next_pool().has_value());
  EXPECT_GE(session.next_pool()->index("right_hand.relative_position.red_cup"), 0);
  const Reply sel = say("the red cup is very important");  // the grammar knows it; this skill does not
  EXPECT_FALSE(sel.accepted);
  EXPECT_EQ(sel.text, "The skill I have was taught before I knew that object: say \"forget everything\" to teach one with it.");
  // A demonstration added to this skill is recorded with its task spaces.
  say("new demonstration");
  demonstrate(3);
  ASSERT_EQ(session.demonstrations().size(), 3u);
  EXPECT_EQ(session.demonstrations()[2].task_spaces, before);
  // Forgotten: the next skill has the red cup.
  ASSERT_TRUE(say("forget everything").accepted);
  ASSERT_TRUE(say("yes").accepted);
  EXPECT_FALSE(session.next_pool().has_value());
  EXPECT_GE(index("right_hand.relative_position.red_cup"), 0);
  EXPECT_TRUE(say("the red cup is very important").accepted);
}

TEST_F(NamingFixture, OnlyOneNewObjectAtATimeAndNeverWhileMoving) {
  Eigen::Isometry3d box = robot.snapshot.objects.at("green_block");
  box.translation() += Eigen::Vector3d(0.05, 0, 0);
  robot.snapshot.objects["marker_12"] = box;
  const Reply two = say("the new object is the red cup");
  EXPECT_FALSE(two.accepted);
  EXPECT_EQ(two.text, "I see 2 new objects (markers 3 and 12): show me one at a time.");
  robot.snapshot.objects.erase("marker_12");
  // A name in use is the owner's refusal, said as such; nothing is named.
  const Reply taken = say("the new object is the red cup");
  ASSERT_TRUE(taken.accepted);
  robot.snapshot.objects["marker_12"] = box;
  const Reply dup = say("the new object is the red cup");
  EXPECT_FALSE(dup.accepted);
  EXPECT_EQ(dup.text, "I could not name it: the red cup is another object already");
  EXPECT_EQ(namings, 1);
  // Recording: not now.
  ASSERT_TRUE(say("pay attention").accepted);
  ASSERT_TRUE(say("start demonstration").accepted);
  const Reply busy = say("the new object is the white box");
  EXPECT_FALSE(busy.accepted);
  EXPECT_EQ(busy.text, "Not now: I am recording.");
  EXPECT_EQ(namings, 1);
}

TEST_F(SessionFixture, WithoutAnOwnerThatNamesObjectsNamingIsRefused) {
  robot.snapshot.objects["marker_12"] = robot.snapshot.objects.at("green_block");
  const Reply r = say("the new object is the white box");
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.text, "I cannot learn the names of new objects here.");
}

TEST_F(NamingFixture, ARestoredSkillFromBeforeANamingKeepsItsPoolAndTheNextOneHasTheObject) {
  ASSERT_TRUE(say("pay attention").accepted);
  demonstrate(1);
  ASSERT_TRUE(session.skill().learned());
  // Another start: the catalog has the red cup, the stored skill was learned without it.
  catalog.name(3, "the red cup");
  const TaskSpacePool now_pool = TaskSpacePool::full(catalog.names());
  const CommandGrammar g2(catalog.objects());
  TeachingSession restarted{pr2(), robot, now_pool, cfg.learn, cfg.controller, g2};
  restarted.restore(session.skill(), session.demonstrations(), 2);
  EXPECT_EQ(restarted.pool().names(), pool.names());
  ASSERT_TRUE(restarted.next_pool().has_value());
  EXPECT_EQ(restarted.next_pool()->names(), now_pool.names());
  EXPECT_TRUE(restarted.skill().learned());
}

TEST_F(NamingFixture, CalibrationMotionsFromBeforeANamingStillCalibrate) {
  ASSERT_TRUE(say("pay attention").accepted);
  for (unsigned k = 0; k < 2; ++k) {
    ASSERT_TRUE(session.start_calibration(now).accepted);
    move(10 + k);
    ASSERT_TRUE(session.stop_calibration(now).accepted);
  }
  ASSERT_TRUE(session.calibrated());
  const auto sigma = [&] { return session.precision_config().of(TaskKind::position).sigma_max; };
  const double calibrated = sigma();
  ASSERT_TRUE(say("the new object is the red cup").accepted);
  ASSERT_GE(index("right_hand.relative_position.red_cup"), 0);  // no demonstration yet: at once
  EXPECT_EQ(sigma(), calibrated);
  // A third motion joins the first two (their pool), and the calibration follows all three.
  ASSERT_TRUE(session.start_calibration(now).accepted);
  move(12);
  const Reply third = session.stop_calibration(now);
  ASSERT_TRUE(third.accepted) << third.text;
  ASSERT_EQ(session.calibration_motions().size(), 3u);
  EXPECT_EQ(session.calibration_motions()[2].task_spaces, session.calibration_motions()[0].task_spaces);
  EXPECT_NE(session.calibration_motions()[0].task_spaces, session.pool().names());
  // At another start with the red cup in the pool, they are restored as they are.
  const CommandGrammar g2(catalog.objects());
  TeachingSession restarted{pr2(), robot, session.pool(), cfg.learn, cfg.controller, g2};
  restarted.restore_calibration(session.calibration_motions());
  EXPECT_TRUE(restarted.calibrated());
  EXPECT_EQ(restarted.precision_config().of(TaskKind::position).sigma_max, sigma());
}

// A stored skill taken up: the current one forgotten, its demonstrations under new ids, the skill as it
// was (labels, precision); refused, nothing changed, when it does not fit its demonstrations.
TEST_F(SessionFixture, AStoredSkillIsLoadedInPlaceOfTheCurrentOne) {
  int forgets = 0;
  std::vector<std::string> stored;
  session.on_forget = [&] { ++forgets; };
  session.on_demonstration = [&](const Demonstration& d) { stored.push_back(d.id); };
  say("pay attention");
  demonstrate(1);
  say("new demonstration");
  demonstrate(2);
  ASSERT_TRUE(say("the blue block is very important").accepted);
  const Skill kept = session.skill();
  const std::vector<Demonstration> demos = session.demonstrations();
  // Refusals first: nothing changes.
  std::vector<Demonstration> wrong = demos;
  wrong[1].task_spaces.pop_back();
  EXPECT_EQ(session.load_skill(kept, wrong).text, "I cannot load that skill: demonstration 'demo-2' has other task spaces than it.");
  EXPECT_EQ(session.load_skill(kept, {demos[0]}).text, "I cannot load that skill: it was not learned from its demonstrations.");
  EXPECT_EQ(session.load_skill(empty_skill(pool, cfg.learn), {}).text, "I cannot load that skill: it has not been learned.");
  EXPECT_EQ(forgets, 0);
  EXPECT_EQ(session.demonstrations().size(), 2u);
  stored.clear();
  const Reply r = session.load_skill(kept, demos);
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.text, "I have loaded the skill and its 2 demonstrations.");
  EXPECT_EQ(forgets, 1);
  EXPECT_EQ(stored, (std::vector<std::string>{"demo-3", "demo-4"}));  // ids are never reused
  EXPECT_EQ(session.skill().demonstrations, stored);
  EXPECT_EQ(session.skill().precision, kept.precision);
  EXPECT_EQ(session.skill().importance, kept.importance);
  // Without demonstrations: reproduced as it is.
  EXPECT_EQ(session.load_skill(kept, {}).text, "I have loaded the skill.");
  EXPECT_TRUE(session.demonstrations().empty());
  EXPECT_TRUE(session.skill().learned());
  EXPECT_TRUE(session.skill().demonstrations.empty());
  // A skill of another pool: the session takes it up until "forget everything".
  const TaskSpacePool small = TaskSpacePool::full({"blue_block"});
  Skill other = kept;
  other.pool = small;
  other.importance.assign(small.size(), Importance::none);
  other.promps.resize(small.size());
  other.precision = Eigen::MatrixXd::Zero(kept.n_points, small.size());
  other.demonstrations.clear();
  ASSERT_TRUE(session.load_skill(other, {}).accepted);
  EXPECT_EQ(session.pool().names(), small.names());
  ASSERT_TRUE(session.next_pool().has_value());
  EXPECT_EQ(session.next_pool()->names(), pool.names());
  ASSERT_TRUE(say("forget everything").accepted);
  ASSERT_TRUE(say("yes").accepted);
  EXPECT_EQ(session.pool().names(), pool.names());
  // Not while recording.
  ASSERT_TRUE(say("start demonstration").accepted);
  EXPECT_EQ(session.load_skill(kept, demos).text, "Not now: I am recording.");
}
