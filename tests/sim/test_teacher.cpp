#include <gtest/gtest.h>

#include "fixture.hpp"
#include "lfd/sim/teacher.hpp"

using namespace lfd;
using namespace lfd::sim;
using lfd::test::pr2;

TEST(Teacher, EveryCellIsReachableWithThePencilUpright) {
  World w(pr2());
  for (int col = 1; col <= 5; ++col)
    for (int row = 1; row <= 6; ++row) {
      const Eigen::Vector3d c = w.paper().cell_center(col, row);
      EXPECT_NO_THROW((void)posture_for_tip(w, c + Eigen::Vector3d(0, 0, 0.01))) << col << "," << row;
      EXPECT_NO_THROW((void)posture_for_tip(w, c + Eigen::Vector3d(0, 0, 0.09))) << col << "," << row;
    }
}

TEST(Teacher, PreciseTeacherHitsTheTargetWithinThreeMillimetres) {
  World w(pr2());
  std::mt19937 rng(21);
  for (auto [col, row] : std::vector<std::pair<int, int>>{{2, 4}, {4, 2}, {5, 6}}) {
    const Eigen::Vector3d target = w.paper().cell_center(col, row);
    w.reset(posture_for_tip(w, teacher_start_tip(w)));
    const SimulatedTeacher teacher(w, target, rng, precise_teacher());
    double t = 0;
    while (t < teacher.duration()) {
      teacher.apply(w, t);
      w.step();
      t += w.options().dt;
    }
    const DrawingMetrics m = drawing_metrics(w.strokes(), w.paper().cell_center_paper(col, row));
    ASSERT_TRUE(m.drawn) << col << "," << row;
    EXPECT_LT(m.d_min, 0.003) << col << "," << row;
    EXPECT_LT(m.length, 0.01) << col << "," << row;  // a point, not a line
    // Back at the start, pencil up.
    EXPECT_LT((w.pencil_tip() - teacher_start_tip(w)).norm(), 0.02);
  }
}

TEST(Teacher, TimingAndPathVaryWithTheSeed) {
  World w(pr2());
  std::mt19937 a(1), b(2);
  const Eigen::Vector3d target = w.paper().cell_center(3, 3);
  const SimulatedTeacher ta(w, target, a), tb(w, target, b);
  EXPECT_NE(ta.duration(), tb.duration());
  EXPECT_NEAR(ta.duration() / tb.duration(), 1.0, 0.45);
  EXPECT_GT((ta.tip_at(1.9) - tb.tip_at(1.9)).norm(), 1e-4);
}

// The human teacher's documented statistics (teacher.hpp, human_teacher()), measured over many
// demonstrations on one cell: where the pencil marks the paper scatters around the target by the aim
// spread (4 mm per axis, unbiased), every demonstration draws a point (not a line), the start pose
// scatters by 1.5 cm per axis, and the durations vary. The precise teacher hits within 3 mm.
TEST(Teacher, HumanTeacherHasTheDocumentedSpread) {
  World w(pr2());
  const TeacherOptions human = human_teacher();
  EXPECT_DOUBLE_EQ(human.aim_sd, 0.004);
  EXPECT_DOUBLE_EQ(human.start_sd, 0.015);
  EXPECT_DOUBLE_EQ(human_teacher(2.0).aim_sd, 0.008);
  EXPECT_DOUBLE_EQ(human_teacher(0.0).via_sd, 0.0);
  const int col = 3, row = 4, n = 24;
  const Eigen::Vector3d target = w.paper().cell_center(col, row);
  const Eigen::Vector2d goal = w.paper().cell_center_paper(col, row);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero(), sum2 = Eigen::Vector2d::Zero();
  std::vector<double> durations;
  Eigen::Vector3d s_sum = Eigen::Vector3d::Zero(), s_sum2 = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    std::mt19937 rng(1000 + k);
    const Eigen::Vector3d start = teacher_start_tip(w, rng, human);
    const Eigen::Vector3d ds = start - teacher_start_tip(w);
    s_sum += ds;
    s_sum2 += ds.cwiseProduct(ds);
    w.reset(posture_for_tip(w, start));
    w.clear_drawing();
    const SimulatedTeacher teacher(w, target, rng, human);
    durations.push_back(teacher.duration());
    for (double t = 0; t < teacher.duration(); t += w.options().dt) {
      teacher.apply(w, t);
      w.step();
    }
    const DrawingMetrics m = drawing_metrics(w.strokes(), goal);
    ASSERT_TRUE(m.drawn) << "demonstration " << k;
    EXPECT_LT(m.length, 0.01) << "demonstration " << k << ": a point, not a line";
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    int points = 0;
    for (const auto& s : w.strokes())
      for (const auto& p : s.points) {
        mean += p;
        ++points;
      }
    const Eigen::Vector2d e = mean / points - goal;
    sum += e;
    sum2 += e.cwiseProduct(e);
    EXPECT_LT((w.pencil_tip() - teacher.tip_at(teacher.duration())).norm(), 0.01) << "back where it returns to, pencil up";
    EXPECT_LT((w.pencil_tip() - teacher_start_tip(w)).norm(), 0.08) << "near the start pose";
  }
  for (int a = 0; a < 2; ++a) {
    const double mean = sum[a] / n, sd = std::sqrt(sum2[a] / n - mean * mean);
    std::printf("axis %d: mean %.2f mm, sd %.2f mm\n", a, 1000 * mean, 1000 * sd);
    EXPECT_NEAR(sd, 0.004, 0.0015) << "the aim spread per paper axis";
    EXPECT_LT(std::abs(mean), 3 * 0.004 / std::sqrt(double(n)) + 0.001) << "no bias";
  }
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::sqrt(s_sum2[a] / n), 0.015, 0.006) << "the start spread, axis " << a;
  const auto [lo, hi] = std::minmax_element(durations.begin(), durations.end());
  EXPECT_GT(*hi - *lo, 1.0) << "the speed varies";
}
