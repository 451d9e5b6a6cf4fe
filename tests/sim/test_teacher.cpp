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

TEST(Teacher, DemonstrationsHitTheTargetWithinThreeMillimetres) {
  World w(pr2());
  std::mt19937 rng(21);
  for (auto [col, row] : std::vector<std::pair<int, int>>{{2, 4}, {4, 2}, {5, 6}}) {
    const Eigen::Vector3d target = w.paper().cell_center(col, row);
    w.reset(posture_for_tip(w, teacher_start_tip(w)));
    const SimulatedTeacher teacher(w, target, rng);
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
