#include <gtest/gtest.h>

#include "lfd/config.hpp"
#include "lfd/error.hpp"

using namespace lfd;

TEST(Config, DefaultFileLoads) {
  const Config c = load_config();
  EXPECT_EQ(c.object_names(), (std::vector<std::string>{"blue_block", "green_block"}));
  EXPECT_EQ(c.objects.at("blue_block").front(), "the blue block");
  EXPECT_EQ(c.n_points, 1000);
  EXPECT_DOUBLE_EQ(c.learn.precision.smoothing_sigma, 2.5);
  EXPECT_DOUBLE_EQ(c.learn.precision.of(TaskKind::position).p_max, 100.0);
  EXPECT_GT(c.learn.precision.of(TaskKind::alignment).sigma_max, 0.0);
  EXPECT_DOUBLE_EQ(c.controller.dt, 0.001);
}

TEST(Config, BadConfigsAreRejectedWithTheField) {
  nlohmann::json j = nlohmann::json::parse(R"({"n_points": 1000})");
  try {
    (void)config_from_json(j);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("precision"), std::string::npos);
  }
  const Config good = load_config();
  nlohmann::json p = precision_config_to_json(good.learn.precision);
  p["kinds"]["gripper"]["sigma_max"] = -1;
  EXPECT_THROW((void)config_from_json({{"precision", p}}), Error);
  p = precision_config_to_json(good.learn.precision);
  p["kinds"].erase("alignment");
  try {
    (void)config_from_json({{"precision", p}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("alignment"), std::string::npos);
  }
  EXPECT_THROW((void)config_from_json({{"precision", precision_config_to_json(good.learn.precision)}, {"controller", {{"dt", "fast"}}}}), Error);
  EXPECT_THROW((void)load_config("/nonexistent.json"), Error);
}
