// The speakers' store without sockets and without sphinxtrain (a stand-in adaptation): recordings kept
// per prompt, one adaptation at a time, the active speaker across a restart, an unusable choice kept
// aside, and every mistake a clear error.
#include <atomic>
#include <filesystem>
#include <fstream>
#include <future>
#include <thread>

#include <unistd.h>

#include <gtest/gtest.h>

#include "lfd/error.hpp"
#include "lfd/server/speakers.hpp"

using namespace lfd;
using namespace lfd::server;
namespace fs = std::filesystem;

namespace {
Audio tone(double seconds, double amplitude = 8000) {
  Audio a;
  a.samples.resize(static_cast<size_t>(seconds * a.rate));
  for (size_t i = 0; i < a.samples.size(); ++i) a.samples[i] = static_cast<int16_t>(amplitude * std::sin(0.1 * static_cast<double>(i)));
  return a;
}
struct Dir {
  fs::path p = fs::temp_directory_path() / ("lfd-speakers-" + std::to_string(::getpid()) + "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Dir() { fs::remove_all(p); }
  ~Dir() { fs::remove_all(p); }
};
// A stand-in adaptation: writes the transform's file and says what it was given.
SpeakerStore::Adapt fake(std::vector<std::string>* texts = nullptr) {
  return [texts](const std::vector<EnrolmentUtterance>& u, const std::string& dir) {
    if (texts)
      for (const auto& e : u) texts->push_back(e.text);
    std::ofstream(fs::path(dir) / "mllr_matrix") << "1\n";
    return Adaptation{(fs::path(dir) / "mllr_matrix").string(), static_cast<int>(u.size()), 1.0 * static_cast<double>(u.size())};
  };
}
const std::vector<std::string> kPrompts = {"pay attention", "stop", "imitate", "yes", "no", "turn left"};
}  // namespace

TEST(Speakers, RecordingsArePerPromptAndTheAdaptationGetsTheirSentences) {
  Dir d;
  std::vector<std::string> texts;
  SpeakerStore s(d.p, kPrompts, fake(&texts));
  s.record("ann", 3, tone(1));
  s.record("ann", 1, tone(1));
  s.record("ann", 1, tone(2));  // a second take replaces the first
  EXPECT_EQ(s.list()["speakers"][0]["recorded"], nlohmann::json({1, 3}));
  EXPECT_THROW(s.adapt("ann", 3), Error);  // too few
  s.record("ann", 0, tone(1));
  const Adaptation a = s.adapt("ann", 3);
  EXPECT_EQ(a.utterances, 3);
  EXPECT_EQ(texts, (std::vector<std::string>{"pay attention", "stop", "yes"}));
  EXPECT_EQ(s.active(), "ann");
  EXPECT_EQ(s.active_mllr(), (d.p / "ann" / "mllr_matrix").string());
  EXPECT_EQ(s.list()["speakers"][0]["utterances"], 3);
  // The same directory under other prompts (a grammar with other objects): the takes read for the old
  // sentences do not count for the new ones at the same numbers.
  SpeakerStore other(d.p, {"pay attention", "forget everything", "imitate", "no"}, fake());
  EXPECT_EQ(other.list()["speakers"][0]["recorded"], nlohmann::json::array({0}));
}

TEST(Speakers, MistakesAreClearErrors) {
  Dir d;
  SpeakerStore s(d.p, kPrompts, fake());
  auto why = [](auto f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(why([&] { s.record("Ann", 0, tone(1)); }).find("not a speaker's name"), std::string::npos);
  EXPECT_NE(why([&] { s.record("../x", 0, tone(1)); }).find("not a speaker's name"), std::string::npos);
  EXPECT_NE(why([&] { s.record(std::string(33, 'a'), 0, tone(1)); }).find("not a speaker's name"), std::string::npos);
  EXPECT_NE(why([&] { s.record("ann", 6, tone(1)); }).find("no prompt 6"), std::string::npos);
  EXPECT_NE(why([&] { s.record("ann", 0, tone(0.1)); }).find("s long"), std::string::npos);
  EXPECT_NE(why([&] { s.record("ann", 0, tone(20)); }).find("s long"), std::string::npos);
  EXPECT_NE(why([&] { s.record("ann", 0, tone(1, 20)); }).find("silent"), std::string::npos);
  EXPECT_NE(why([&] { s.choose("ann"); }).find("not adapted"), std::string::npos);
  EXPECT_FALSE(s.remove("bob")) << "no speaker of that name: nothing to forget";
  EXPECT_TRUE(s.list()["speakers"].empty()) << "nothing was kept of the refused recordings";
}

TEST(Speakers, OneAdaptationAtATime) {
  Dir d;
  std::promise<void> entered, release;
  auto gate = release.get_future().share();
  std::atomic<int> calls{0};
  SpeakerStore s(d.p, kPrompts, [&](const std::vector<EnrolmentUtterance>& u, const std::string& dir) {
    if (calls++ == 0) {  // the first waits until the test lets it go
      entered.set_value();
      gate.wait();
    }
    return fake()(u, dir);
  });
  s.record("ann", 0, tone(1));
  s.record("bob", 0, tone(1));
  auto first = std::async(std::launch::async, [&] { return s.adapt("ann", 1); });
  entered.get_future().wait();
  EXPECT_TRUE(s.busy());
  EXPECT_THROW(s.adapt("bob", 1), SpeakerBusy);   // the server's 409
  EXPECT_THROW(s.remove("bob"), SpeakerBusy);
  release.set_value();
  EXPECT_EQ(first.get().utterances, 1);
  EXPECT_FALSE(s.busy());
  EXPECT_EQ(s.adapt("bob", 1).utterances, 1);
  EXPECT_EQ(s.active(), "bob");
}

TEST(Speakers, TheChoiceIsKeptAcrossARestartAndAnUnusableOneIsKeptAside) {
  Dir d;
  {
    SpeakerStore s(d.p, kPrompts, fake());
    s.record("ann", 0, tone(1));
    s.adapt("ann", 1);
  }
  {
    SpeakerStore s(d.p, kPrompts, fake());
    EXPECT_EQ(s.active(), "ann");
    s.choose("");
    EXPECT_EQ(s.active_mllr(), "");
    s.choose("ann");
    s.remove("ann");
    EXPECT_EQ(s.active(), "") << "a removed speaker is not used";
  }
  std::ofstream(d.p / "active") << "ghost\n";  // names a speaker that is not there
  SpeakerStore s(d.p, kPrompts, fake());
  EXPECT_EQ(s.active(), "");
  EXPECT_TRUE(fs::exists(d.p / "active.rejected"));
  EXPECT_TRUE(fs::exists(d.p / "active.rejected.why"));
}
