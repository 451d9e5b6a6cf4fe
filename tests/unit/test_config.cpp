#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include <unistd.h>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/dtw.hpp"
#include "lfd/error.hpp"
#include "lfd/precision.hpp"
#include "lfd/skill.hpp"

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

// A config that extends another gives only what differs (core/config/lfd-plus.json: the improvements
// beyond the thesis on top of lfd.json); chains, a bad "extends" and cycles are said.
TEST(Config, AConfigExtendsAnotherWithOnlyWhatDiffers) {
  const Config thesis = load_config();
  const Config plus = load_config(std::filesystem::path(LFD_DEFAULT_CONFIG).parent_path() / "lfd-plus.json");
  EXPECT_EQ(plus.learn.timing, Timing::phase);
  EXPECT_EQ(plus.learn.covariance, Covariance::shrinkage);
  EXPECT_EQ(plus.learn.dtw.features, DtwFeatures::derivatives);
  EXPECT_EQ(plus.learn.precision.selection, SelectionRule::inverse_variance);
  EXPECT_EQ(plus.learn.precision.correction_window, CorrectionWindow::adaptive);
  EXPECT_EQ(thesis.learn.timing, Timing::reference);  // the thesis's file is unchanged
  EXPECT_EQ(thesis.learn.covariance, Covariance::sample);
  // Everything else is lfd.json's, nested sections merged key by key.
  EXPECT_EQ(plus.objects, thesis.objects);
  EXPECT_EQ(plus.n_points, thesis.n_points);
  EXPECT_DOUBLE_EQ(plus.learn.precision.smoothing_sigma, thesis.learn.precision.smoothing_sigma);
  for (int k = 0; k < kNumTaskKinds; ++k) {
    EXPECT_DOUBLE_EQ(plus.learn.precision.kinds[k].sigma_max, thesis.learn.precision.kinds[k].sigma_max);
    EXPECT_DOUBLE_EQ(plus.learn.precision.kinds[k].p_max, thesis.learn.precision.kinds[k].p_max);
  }
  EXPECT_EQ(plus.learn.dtw.max_points, thesis.learn.dtw.max_points);
  EXPECT_DOUBLE_EQ(plus.controller.kp, thesis.controller.kp);

  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / ("lfd-config-extends-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "sub");
  auto write = [&](const std::filesystem::path& p, const std::string& text) { std::ofstream(dir / p) << text; };
  // Relative to the extending file's folder, two deep; null removes a key (RFC 7386).
  write("base.json", R"({"precision": {"smoothing_sigma": 4.0, "kinds": {}}, "n_points": 300, "timing": "phase"})");
  write("sub/mid.json", R"({"extends": "../base.json", "n_points": 400})");
  write("sub/top.json", R"({"extends": "mid.json", "precision": {"smoothing_sigma": 1.5}, "timing": null})");
  const nlohmann::json doc = read_config_json((dir / "sub/top.json").string());
  EXPECT_FALSE(doc.contains("extends"));
  EXPECT_EQ(doc["n_points"], 400);
  EXPECT_EQ(doc["precision"]["smoothing_sigma"], 1.5);
  EXPECT_TRUE(doc["precision"].contains("kinds"));
  EXPECT_FALSE(doc.contains("timing"));
  auto error_of = [&](const std::string& name) -> std::string {
    try {
      (void)read_config_json((dir / name).string());
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  write("number.json", R"({"extends": 3})");
  EXPECT_NE(error_of("number.json").find("'extends' must be a file name"), std::string::npos);
  write("missing.json", R"({"extends": "nowhere.json"})");
  EXPECT_NE(error_of("missing.json").find("nowhere.json"), std::string::npos);
  write("a.json", R"({"extends": "b.json"})");
  write("b.json", R"({"extends": "a.json"})");
  EXPECT_NE(error_of("a.json").find("more than 8"), std::string::npos);
  write("bad.json", R"({"extends": )");
  EXPECT_NE(error_of("bad.json").find("malformed JSON"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Every name a config or a skill file spells (lfd/names.hpp): each value read back from its own name, an
// unknown one refused with what would be accepted.
TEST(Config, EveryEnumIsReadBackFromItsNameAndAnUnknownOneSaysWhatIsAccepted) {
  for (auto r : {SelectionRule::thesis, SelectionRule::inverse_variance, SelectionRule::leave_one_out}) EXPECT_EQ(selection_from_name(selection_name(r)), r);
  for (auto w : {CorrectionWindow::fixed, CorrectionWindow::adaptive}) EXPECT_EQ(correction_window_from_name(correction_window_name(w)), w);
  for (auto c : {Covariance::sample, Covariance::shrinkage}) EXPECT_EQ(covariance_from_name(covariance_name(c)), c);
  for (auto t : {Timing::reference, Timing::phase}) EXPECT_EQ(timing_from_name(timing_name(t)), t);
  for (auto f : {DtwFeatures::values, DtwFeatures::derivatives}) EXPECT_EQ(dtw_features_from_name(dtw_features_name(f)), f);
  for (auto i : {Importance::none, Importance::important, Importance::very_important, Importance::unimportant})
    EXPECT_EQ(importance_from_name(importance_name(i)), i);
  for (auto r : {Risk::halts, Risk::confirms, Risk::moves, Risk::teaches, Risk::harmless}) EXPECT_EQ(risk_from_name(risk_name(r)), r);
  EXPECT_FALSE(importance_from_name("very important").has_value());  // the file's spelling is very_important
  EXPECT_FALSE(risk_from_name("").has_value());
  const std::vector<std::pair<std::function<void()>, std::pair<std::string, std::string>>> refused = {
      {[] { (void)selection_from_name("best"); }, {"unknown selection rule 'best'", "thesis (§4.2, the default), inverse_variance or leave_one_out"}},
      {[] { (void)correction_window_from_name("wide"); }, {"unknown correction window 'wide'", "fixed (eq. 4.3, the default) or adaptive"}},
      {[] { (void)covariance_from_name("Sample"); }, {"unknown covariance 'Sample'", "sample or shrinkage"}},
      {[] { (void)timing_from_name(""); }, {"unknown timing ''", "reference or phase"}},
      {[] { (void)dtw_features_from_name("both"); }, {"unknown dtw features 'both'", "values or derivatives"}},
  };
  for (const auto& [call, says] : refused) {
    try {
      call();
      ADD_FAILURE() << "accepted: " << says.first;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), says.first);
      EXPECT_EQ(e.accepted(), says.second);
    }
  }
}
