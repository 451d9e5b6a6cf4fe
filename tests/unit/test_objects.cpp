#include "lfd/objects.hpp"

#include <gtest/gtest.h>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/error.hpp"

using namespace lfd;
using nlohmann::json;

namespace {
std::map<std::string, std::vector<std::string>> configured() { return load_config().objects; }
Eigen::Isometry3d at(double x) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().x() = x;
  return T;
}
}  // namespace

TEST(Objects, AMarkerKeyIsOneKeyPerId) {
  EXPECT_EQ(marker_key(3), "marker_3");
  EXPECT_EQ(marker_of_key("marker_3"), 3);
  EXPECT_EQ(marker_of_key("marker_0"), 0);
  EXPECT_EQ(marker_of_key("marker_999"), 999);
  for (const char* not_one : {"marker_", "marker_07", "marker_x", "marker_1000", "blue_block", "Marker_3", "marker_3 "})
    EXPECT_FALSE(marker_of_key(not_one).has_value()) << not_one;
}

TEST(Objects, ANamedMarkerIsInTheSceneUnderItsName) {
  ObjectCatalog c(configured());
  const Scene seen = {{"blue_block", at(1)}, {"green_block", at(2)}, {"marker_10", at(3)}, {"marker_3", at(4)}};
  EXPECT_EQ(ObjectCatalog::unnamed(seen), (std::vector<std::string>{"marker_3", "marker_10"}));  // by id, not by text
  const NamedObject o = c.name(3, "the red cup");
  EXPECT_EQ(o.name, "red_cup");
  EXPECT_EQ(o.spoken, (std::vector<std::string>{"the red cup", "the red cup's"}));
  EXPECT_EQ(o.marker, 3);
  const Scene renamed = c.rename(seen);
  ASSERT_EQ(renamed.count("red_cup"), 1u);
  EXPECT_EQ(renamed.at("red_cup").translation().x(), 4);
  EXPECT_EQ(renamed.count("marker_3"), 0u);
  EXPECT_EQ(renamed.at("blue_block").translation().x(), 1);
  EXPECT_EQ(ObjectCatalog::unnamed(renamed), (std::vector<std::string>{"marker_10"}));
  EXPECT_EQ(c.key_of("red_cup"), "marker_3");
  EXPECT_EQ(c.name_of("marker_3"), "red_cup");
  EXPECT_EQ(c.name_of("marker_10"), "marker_10");
  EXPECT_EQ(c.key_of("blue_block"), "blue_block");
  EXPECT_EQ(c.names(), (std::vector<std::string>{"blue_block", "green_block", "red_cup"}));
  EXPECT_EQ(c.objects().at("red_cup"), o.spoken);
  // Case and an article do not make another name.
  ObjectCatalog d(configured());
  EXPECT_EQ(d.name(4, "A  Yellow Ball").name, "yellow_ball");
}

TEST(Objects, ANameInUseOrNoNameIsRefusedAndNothingChanges) {
  ObjectCatalog c(configured());
  c.name(3, "the red cup");
  auto refused = [&](int marker, const std::string& words, const std::string& why) {
    try {
      c.name(marker, words);
      ADD_FAILURE() << words << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    EXPECT_EQ(c.named().size(), 1u);
  };
  refused(3, "the white box", "is the red cup already");
  refused(4, "the red cup", "another object");
  refused(4, "the blue block", "another object");  // a configured object
  refused(4, "the right hand", "my hands");
  refused(4, "the", "not a name");
  refused(4, "the big red cup on the table", "not a name");
  refused(4, "the red cup!", "not a name");
  refused(4, "marker 7", "not a name");  // letters only: never a marker key
  refused(4, "the marker_7", "not a name");
  refused(-1, "the white box", "not a marker id");
}

TEST(Objects, TheCatalogIsStoredAndReadBack) {
  ObjectCatalog c(configured());
  c.name(3, "the red cup");
  c.name(7, "the white box");
  const json j = c.to_json();
  const ObjectCatalog back = ObjectCatalog::from_json(configured(), json::parse(j.dump()));
  ASSERT_EQ(back.named().size(), 2u);
  EXPECT_EQ(back.named()[1].name, "white_box");
  EXPECT_EQ(back.named()[1].marker, 7);
  EXPECT_EQ(back.objects(), c.objects());
  // What a damaged or edited file can hold is an error naming it, never a catalog that disagrees.
  for (const char* bad : {R"([])", R"({"objects": 3})", R"({"objects": [{"name": "red_cup", "marker": 3}]})",
                          R"({"objects": [{"name": "red_cup", "spoken": ["the red cup"], "marker": 1e30}]})",
                          R"({"objects": [{"name": "red_cup", "spoken": ["the red cup"], "marker": 18446744073709551615}]})",
                          R"({"objects": [{"name": "cup", "spoken": ["the red cup"], "marker": 3}]})",
                          R"({"objects": [{"name": "red_cup", "spoken": ["the red cup"], "marker": 3}, {"name": "red_cup", "spoken": ["the red cup"], "marker": 4}]})",
                          R"({"objects": [{"name": "blue_block", "spoken": ["the blue block"], "marker": 3}]})"})
    EXPECT_THROW((void)ObjectCatalog::from_json(configured(), json::parse(bad)), Error) << bad;
}

TEST(Objects, EveryNameTheGrammarOffersCanBeGiven) {
  // Each sentence "the new object is ..." names a new object, and the grammar with it says its subject.
  const CommandGrammar g(configured());
  int offered = 0;
  for (const auto& s : g.sentences()) {
    const Command c = g.parse(s);
    if (c.type != CommandType::name_object) continue;
    ++offered;
    ObjectCatalog cat(configured());
    const NamedObject o = cat.name(1 + offered, c.object_name);
    const CommandGrammar with(cat.objects());
    const Command sel = with.parse(c.object_name + " is very important");
    EXPECT_EQ(sel.type, CommandType::select_task_space);
    EXPECT_EQ(sel.selection.subject, o.name);
    EXPECT_EQ(with.parse(c.object_name + "'s relative position is unimportant").selection.subject, o.name);
  }
  EXPECT_EQ(offered, static_cast<int>(CommandGrammar::name_colours().size() * CommandGrammar::name_things().size()));
}
