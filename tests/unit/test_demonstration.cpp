#include "fixture.hpp"
#include "lfd/demonstration.hpp"
#include "lfd/error.hpp"
#include "lfd/synthetic.hpp"

using namespace lfd;
using lfd::test::pr2;

namespace {
std::vector<Sample> samples(int n, double rate = 100.0) {
  std::vector<Sample> v;
  const Eigen::VectorXd q0 = synthetic_start_posture();
  for (int k = 0; k < n; ++k) {
    Sample s;
    s.t = k / rate;
    s.q = q0;
    s.q[0] += 0.3 * s.t;  // shoulder pan sweeps at 0.3 rad/s
    s.q[14] = 0.01 + 0.002 * s.t;
    s.objects = lfd::test::two_blocks();
    v.push_back(s);
  }
  return v;
}
}  // namespace

TEST(Demonstration, ResamplesEveryTaskSpaceToNPoints) {
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  const Demonstration d = make_demonstration("d1", pr2(), pool, samples(501), 1000);
  EXPECT_EQ(d.values.rows(), 1000);
  EXPECT_EQ(d.values.cols(), pool.total_dim());
  EXPECT_NEAR(d.duration, 5.0, 1e-12);
  EXPECT_EQ(d.samples.size(), 501u);
  // The gripper is linear in time: resampled values are exact.
  const int g = pool.spaces()[pool.index("right_hand.gripper")].offset;
  for (int i = 0; i < 1000; i += 111) EXPECT_NEAR(d.values(i, g), 0.01 + 0.002 * 5.0 * i / 999.0, 1e-12);
  // First and last rows are the first and last samples' task values.
  ModelData data(pr2());
  PoolValues pv;
  evaluate(pr2(), data, pool, d.samples.back().q, d.samples.back().objects, nullptr, pv, false);
  EXPECT_LT((d.values.bottomRows(1).transpose() - pv.y).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Demonstration, MissingObjectSightingsAreFilledAndNeverSeenIsAnError) {
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  auto s = samples(50);
  for (int k = 10; k < 40; ++k) s[k].objects.erase("blue_block");
  const Demonstration d = make_demonstration("d2", pr2(), pool, s, 100);
  EXPECT_EQ(d.samples[20].objects.count("blue_block"), 1u);
  for (auto& x : s) x.objects.erase("green_block");
  try {
    (void)make_demonstration("d3", pr2(), pool, s, 100);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("green_block"), std::string::npos);
  }
}

TEST(Demonstration, BadSamplesAreRejected) {
  const TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.position"});
  EXPECT_THROW((void)make_demonstration("x", pr2(), pool, samples(1), 100), Error);
  auto s = samples(10);
  s[5].t = s[4].t;
  EXPECT_THROW((void)make_demonstration("x", pr2(), pool, s, 100), Error);
  s = samples(10);
  s[3].q.resize(7);
  EXPECT_THROW((void)make_demonstration("x", pr2(), pool, s, 100), Error);
}

TEST(Demonstration, JsonRoundTripIsLossless) {
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  const Demonstration d = make_demonstration("demo-7", pr2(), pool, samples(120), 200);
  const Demonstration e = demonstration_from_json(nlohmann::json::parse(to_json(d).dump()));
  EXPECT_EQ(e.id, "demo-7");
  EXPECT_EQ(e.task_spaces, d.task_spaces);
  EXPECT_EQ(e.values, d.values);
  ASSERT_EQ(e.samples.size(), d.samples.size());
  EXPECT_EQ(e.samples[7].q, d.samples[7].q);
  EXPECT_TRUE(e.samples[7].objects.at("blue_block").isApprox(d.samples[7].objects.at("blue_block"), 1e-15));
  EXPECT_EQ(to_json(e).dump(), to_json(d).dump());
  nlohmann::json broken = to_json(d);
  broken["samples"][3]["q"] = {1, 2};
  try {
    (void)demonstration_from_json(broken);
    FAIL();
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("samples[3].q"), std::string::npos) << err.what();
  }
  broken = to_json(d);
  broken.erase("values");
  EXPECT_THROW((void)demonstration_from_json(broken), Error);
}
