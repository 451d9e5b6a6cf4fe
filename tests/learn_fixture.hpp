#pragma once
// Synthetic drawing demonstrations for the learning tests.
#include "fixture.hpp"
#include "lfd/config.hpp"
#include "lfd/learn.hpp"
#include "lfd/synthetic.hpp"

namespace lfd::test {

/// What the learning tests start from: the project's config and the full task-space pool of the two blocks.
struct LearningTest : ::testing::Test {
  Config cfg = load_config();
  TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
};

inline Scene drawing_scene(double bx, double by) {
  return {{"blue_block", pose(bx, by, 0.60)}, {"green_block", pose(0.62, -0.05, 0.60)}};
}

inline std::vector<Demonstration> drawing_demos(const TaskSpacePool& pool, int n, unsigned seed = 7, int points = 1000,
                                                SyntheticOptions opt = {}) {
  static const double cells[10][2] = {{0.72, -0.20}, {0.66, -0.32}, {0.78, -0.26}, {0.70, -0.14}, {0.74, -0.38},
                                      {0.64, -0.22}, {0.80, -0.16}, {0.68, -0.28}, {0.76, -0.34}, {0.72, -0.10}};
  std::mt19937 rng(seed);
  std::vector<Demonstration> out;
  for (int k = 0; k < n; ++k) {
    const Scene s = drawing_scene(cells[k % 10][0], cells[k % 10][1]);
    const Eigen::Vector3d target = s.at("blue_block").translation() + Eigen::Vector3d(-0.06, 0, 0);
    out.push_back(make_demonstration("demo-" + std::to_string(k + 1), pr2(), pool,
                                     synthetic_drawing_samples(pr2(), s, target, rng, opt), points));
  }
  return out;
}

/// A demonstration given by its task-space values alone (no robot): n rows over `duration` s, the pool's
/// total_dim columns, zero but where fill(t, row) writes (row: a writable view of row t).
template <class Fill>
Demonstration values_demonstration(const std::string& id, const TaskSpacePool& pool, int n, double duration, Fill fill) {
  Demonstration d;
  d.id = id;
  d.duration = duration;
  d.task_spaces = pool.names();
  d.values = Eigen::MatrixXd::Zero(n, pool.total_dim());
  for (int t = 0; t < n; ++t) fill(t, d.values.row(t));
  return d;
}

}  // namespace lfd::test
