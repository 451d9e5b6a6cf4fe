#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "learn_fixture.hpp"
#include "lfd/error.hpp"

using namespace lfd;
using namespace lfd::test;

namespace {
Skill learned_skill() {
  const Config cfg = load_config();
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  Skill s = learn_skill(pool, drawing_demos(pool, 3, 5, 300), cfg.learn);
  set_importance(s, {"right_hand", TaskKind::position}, Importance::unimportant);
  set_importance(s, {"blue_block", std::nullopt}, Importance::very_important);
  Correction c;
  c.t = 1.7;
  c.hand = Hand::right;
  c.desired = Eigen::VectorXd::LinSpaced(pool.total_dim(), 0.1, 0.9);
  c.stopped = c.desired.array() + 0.05;
  c.examples.push_back({c.desired, true});
  c.examples.push_back({c.desired.array() - 0.2, false});
  (void)add_correction(s, c);
  return s;
}
std::string expect_error(const nlohmann::json& j) {
  try {
    (void)skill_from_json(j);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for " << j.dump().substr(0, 80);
  return "";
}
}  // namespace

TEST(Skill, JsonRoundTripIsLossless) {
  const Skill s = learned_skill();
  const std::string text = skill_to_json(s).dump();
  const Skill r = skill_from_text(text);
  EXPECT_EQ(skill_to_json(r).dump(), text);
  EXPECT_EQ(r.pool.names(), s.pool.names());
  EXPECT_EQ(r.importance, s.importance);
  EXPECT_EQ(r.precision, s.precision);  // bit-exact
  ASSERT_EQ(r.promps.size(), s.promps.size());
  for (size_t i = 0; i < s.promps.size(); ++i) {
    EXPECT_EQ(r.promps[i].mu, s.promps[i].mu);
    EXPECT_EQ(r.promps[i].sigma, s.promps[i].sigma);
  }
  ASSERT_EQ(r.corrections.size(), 1u);
  EXPECT_EQ(r.corrections[0].verdict, s.corrections[0].verdict);
  EXPECT_EQ(r.corrections[0].examples[1].positive, false);
  EXPECT_EQ(r.demonstrations, s.demonstrations);
  EXPECT_EQ(r.duration, s.duration);
  // Recomputing the precision from the loaded parameters gives the stored one.
  Skill again = r;
  update_precision(again);
  EXPECT_LT((again.precision - s.precision).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Skill, UnlearnedSkillRoundTrips) {
  const Skill s = empty_skill(TaskSpacePool::full({"blue_block"}), load_config().learn);
  const Skill r = skill_from_json(skill_to_json(s));
  EXPECT_FALSE(r.learned());
  EXPECT_EQ(r.pool.size(), 10);
}

TEST(Skill, MalformedFilesAreRejectedNamingTheProblem) {
  const nlohmann::json good = skill_to_json(learned_skill());
  nlohmann::json j = good;
  j["format_version"] = 2;
  EXPECT_NE(expect_error(j).find("format_version 2"), std::string::npos);
  j = good;
  j.erase("format_version");
  EXPECT_NE(expect_error(j).find("format_version"), std::string::npos);
  j = good;
  j.erase("duration");
  EXPECT_NE(expect_error(j).find("'duration'"), std::string::npos);
  j = good;
  j["task_spaces"][2]["mu_w"].erase(0);
  EXPECT_NE(expect_error(j).find("right_hand.gripper"), std::string::npos);
  j = good;
  j["task_spaces"][4]["importance"] = "crucial";
  EXPECT_NE(expect_error(j).find("crucial"), std::string::npos);
  j = good;
  j["task_spaces"][0]["name"] = "right_foot.position";
  EXPECT_NE(expect_error(j).find("right_foot"), std::string::npos);
  j = good;
  j["task_spaces"][1]["precision"][10] = "high";
  EXPECT_NE(expect_error(j).find("precision"), std::string::npos);
  j = good;
  j["corrections"][0]["verdict"] = {"none"};
  EXPECT_NE(expect_error(j).find("verdict"), std::string::npos);
  EXPECT_NE(expect_error(nlohmann::json::array()).find("object"), std::string::npos);
  try {
    (void)skill_from_text("{\"format_version\": 1, ");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos);
  }
}

TEST(Skill, FileSaveIsAtomicAndLoadsBack) {
  const Skill s = learned_skill();
  const auto dir = std::filesystem::temp_directory_path() / ("lfd-skill-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "skill.json").string();
  save_skill_file(s, path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_EQ(skill_to_json(load_skill_file(path)).dump(), skill_to_json(s).dump());
  // A broken file on disk is reported, not crashed on.
  std::ofstream(path) << "{ not json";
  EXPECT_THROW((void)load_skill_file(path), Error);
  EXPECT_THROW((void)load_skill_file((dir / "missing.json").string()), Error);
  std::filesystem::remove_all(dir);
}
