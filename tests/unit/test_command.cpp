#include <set>
#include <map>
#include <gtest/gtest.h>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/error.hpp"

using namespace lfd;

namespace {
const CommandGrammar& grammar() {
  static const CommandGrammar g(load_config().objects);
  return g;
}
}  // namespace

TEST(Command, SessionCommandsOfSection53) {
  EXPECT_EQ(grammar().parse("Start demonstration.").type, CommandType::start_demonstration);
  EXPECT_EQ(grammar().parse("start recording").type, CommandType::start_demonstration);
  EXPECT_EQ(grammar().parse("stop recording").type, CommandType::stop_demonstration);
  EXPECT_EQ(grammar().parse("new demonstration").type, CommandType::new_demonstration);
  EXPECT_EQ(grammar().parse("Forget everything!").type, CommandType::forget_everything);
  EXPECT_EQ(grammar().parse("yes").type, CommandType::yes);
  EXPECT_EQ(grammar().parse("Show me what you've learned").type, CommandType::imitate);
  EXPECT_EQ(grammar().parse("imitate").type, CommandType::imitate);
  EXPECT_EQ(grammar().parse("stop").type, CommandType::stop);
  const Command h = grammar().parse("the left hand");
  EXPECT_EQ(h.type, CommandType::choose_hand);
  EXPECT_EQ(*h.hand, Hand::left);
  EXPECT_EQ(grammar().parse("like that").type, CommandType::like_this);
  EXPECT_EQ(grammar().parse("not like this").type, CommandType::not_like_this);
  EXPECT_EQ(grammar().parse("continue").type, CommandType::continue_reproduction);
}

TEST(Command, TaskSpaceSelectionWithTheScopesOfTables51And52) {
  const Command a = grammar().parse("the right hand's position is important");
  const Command b = grammar().parse("The position of the right hand is important");
  for (const Command& c : {a, b}) {
    EXPECT_EQ(c.type, CommandType::select_task_space);
    EXPECT_EQ(c.selection.subject, "right_hand");
    EXPECT_EQ(*c.selection.kind, TaskKind::position);
    EXPECT_EQ(c.importance, Importance::important);
  }
  const Command blue = grammar().parse("the blue block is very important");
  EXPECT_EQ(blue.selection.subject, "blue_block");
  EXPECT_FALSE(blue.selection.kind.has_value());
  EXPECT_EQ(blue.importance, Importance::very_important);
  const Command rel = grammar().parse("the relative orientation of the green block is unimportant");
  EXPECT_EQ(rel.selection.subject, "green_block");
  EXPECT_EQ(*rel.selection.kind, TaskKind::alignment);
  EXPECT_EQ(rel.importance, Importance::unimportant);
  EXPECT_EQ(*grammar().parse("the green block's relative position is important").selection.kind, TaskKind::relative_position);
  EXPECT_EQ(*grammar().parse("the orientation of the left hand is unimportant").selection.kind, TaskKind::orientation);
}

TEST(Command, TeleoperationCommands) {
  const Command m = grammar().parse("move a step forward");
  EXPECT_EQ(m.type, CommandType::move);
  EXPECT_EQ(m.direction, Direction::forward);
  EXPECT_TRUE(m.step);
  const Command t = grammar().parse("turn left");
  EXPECT_EQ(t.type, CommandType::turn);
  EXPECT_FALSE(t.step);
  EXPECT_EQ(grammar().parse("half speed").speed, Speed::half);
}

TEST(Command, UnknownTextGetsSuggestions) {
  try {
    (void)grammar().parse("start the demonstration");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("start the demonstration"), std::string::npos);
    EXPECT_EQ(e.accepted().rfind("start demonstration", 0), 0u) << e.accepted();
  }
  EXPECT_EQ(grammar().suggestions("the blu block is very important").front(), "the blue block is very important");
  EXPECT_THROW((void)grammar().parse("what time is it"), Error);
  EXPECT_THROW((void)grammar().parse(""), Error);
}

TEST(Command, OneGrammarEnumeratesParsesAndWritesJsgf) {
  const auto& all = grammar().sentences();
  EXPECT_GT(all.size(), 70u);
  for (const auto& s : all) EXPECT_NO_THROW((void)grammar().parse(s)) << s;
  const std::string j = grammar().jsgf();
  EXPECT_EQ(j.rfind("#JSGF V1.0;", 0), 0u);
  EXPECT_NE(j.find("public <command>"), std::string::npos);
  EXPECT_NE(j.find("show me what you've learned"), std::string::npos);
  EXPECT_NE(j.find("the blue block's"), std::string::npos);
  const auto c = grammar().complete("start");
  EXPECT_EQ(c, (std::vector<std::string>{"start demonstration", "start recording"}));
}

TEST(Command, AnInstructionForEveryTaskSpaceAndLevel) {
  const Config cfg = load_config();
  const TaskSpacePool pool = TaskSpacePool::full(cfg.object_names());
  for (int i = 0; i < pool.size(); ++i)
    for (Importance imp : {Importance::important, Importance::very_important, Importance::unimportant}) {
      const auto in = grammar().instruction(pool, i, imp);
      ASSERT_TRUE(in) << pool.spaces()[i].name;
      // The sentence is one the grammar accepts, with that level, and it addresses exactly the listed spaces.
      const Command c = grammar().parse(in->sentence);
      EXPECT_EQ(c.type, CommandType::select_task_space);
      EXPECT_EQ(c.importance, imp);
      std::vector<std::string> names;
      for (int k : select(pool, c.selection)) names.push_back(pool.spaces()[k].name);
      EXPECT_EQ(names, in->task_spaces);
      EXPECT_NE(std::find(names.begin(), names.end(), pool.spaces()[i].name), names.end());
    }
  // The narrowest sentence: the position of the right hand alone.
  const auto pos = grammar().instruction(pool, pool.index("right_hand.position"), Importance::unimportant);
  EXPECT_EQ(pos->sentence, "the right hand's position is unimportant");
  EXPECT_EQ(pos->task_spaces, std::vector<std::string>{"right_hand.position"});
  // No sentence for the importance "none" (it is not something a teacher says).
  EXPECT_FALSE(grammar().instruction(pool, 0, Importance::none));
}

// The dashboard's instruction list: every selection the grammar can say, each once, with the task
// spaces its sentences address (checked by parsing them) and a sentence for every level; the thesis's
// spoken selection ("the blue block is very important") is among them, addressing the blue block's four.
TEST(Command, EverySelectionTheGrammarCanSayOnceWithItsTaskSpaces) {
  const Config cfg = load_config();
  const TaskSpacePool pool = TaskSpacePool::full(cfg.object_names());
  const auto groups = grammar().instruction_groups(pool);
  ASSERT_FALSE(groups.empty());
  std::set<std::vector<std::string>> seen;
  const InstructionGroup* blue = nullptr;
  for (const auto& g : groups) {
    EXPECT_TRUE(seen.insert(g.task_spaces).second) << g.subject << ": two groups address the same task spaces";
    ASSERT_EQ(g.sentences.size(), 3u) << g.subject;
    for (const auto& [imp, sentence] : g.sentences) {
      const Command c = grammar().parse(sentence);
      EXPECT_EQ(c.importance, imp) << sentence;
      std::vector<std::string> names;
      for (int k : select(pool, c.selection)) names.push_back(pool.spaces()[k].name);
      std::sort(names.begin(), names.end());
      std::vector<std::string> expected = g.task_spaces;
      std::sort(expected.begin(), expected.end());
      EXPECT_EQ(names, expected) << sentence;
      EXPECT_EQ(sentence.rfind(g.subject + " ", 0), 0u) << sentence;
    }
    if (g.subject == "the blue block") blue = &g;
  }
  ASSERT_NE(blue, nullptr);
  EXPECT_EQ(blue->sentences.at(Importance::very_important), "the blue block is very important");
  EXPECT_EQ(blue->task_spaces.size(), 4u);  // both hands' relative position and alignment
  // Every per-task-space instruction is one of the groups.
  for (int i = 0; i < pool.size(); ++i) {
    const auto in = grammar().instruction(pool, i, Importance::important);
    EXPECT_TRUE(std::any_of(groups.begin(), groups.end(), [&](const InstructionGroup& g) { return g.sentences.at(Importance::important) == in->sentence; }))
        << in->sentence;
  }
}

// What a wrongly heard command costs decides how strictly dictation accepts it: every sentence of the
// grammar has one class, and the classes are the (a missed "stop"; a "yes", a movement, a
// change to what is learned taken from words nobody said).
TEST(Command, EverySentenceHasTheRiskOfItsCommand) {
  std::map<std::string, int> by_class;
  for (const auto& s : grammar().sentences()) ++by_class[risk_name(risk(grammar().parse(s).type))];
  EXPECT_EQ(by_class.size(), 5u);
  EXPECT_EQ(risk(grammar().parse("stop").type), Risk::halts);
  EXPECT_EQ(risk(grammar().parse("yes").type), Risk::confirms);
  EXPECT_EQ(risk(grammar().parse("no").type), Risk::harmless);
  for (const char* moving : {"move left", "turn a step right", "show me what you've learned", "continue", "the left hand", "half speed"})
    EXPECT_EQ(risk(grammar().parse(moving).type), Risk::moves) << moving;
  for (const char* teaching : {"the blue block is very important", "like this", "not like that", "start demonstration", "forget everything"})
    EXPECT_EQ(risk(grammar().parse(teaching).type), Risk::teaches) << teaching;
  EXPECT_EQ(risk(grammar().parse("pay attention").type), Risk::harmless);
  EXPECT_STREQ(risk_name(Risk::moves), "moves");
}

// Two sentences of one command are the same; any difference in what is done is not.
TEST(Command, SameMeaningComparesWhatIsDoneNotTheWords) {
  const CommandGrammar g(load_config().objects);
  EXPECT_TRUE(same_meaning(g.parse("not like that"), g.parse("not like this")));
  EXPECT_TRUE(same_meaning(g.parse("the blue block is very important"), g.parse("the blue block is very important")));
  EXPECT_FALSE(same_meaning(g.parse("the blue block is very important"), g.parse("the blue block is unimportant")));
  EXPECT_FALSE(same_meaning(g.parse("the blue block is very important"), g.parse("the green block is very important")));
  EXPECT_FALSE(same_meaning(g.parse("the position of the right hand is important"), g.parse("the orientation of the right hand is important")));
  EXPECT_FALSE(same_meaning(g.parse("move left"), g.parse("move right")));
  EXPECT_FALSE(same_meaning(g.parse("move forward"), g.parse("move a step forward")));
  EXPECT_FALSE(same_meaning(g.parse("the right hand"), g.parse("the left hand")));
  EXPECT_FALSE(same_meaning(g.parse("start demonstration"), g.parse("like that")));
}

TEST(Command, RiskNamesRoundTrip) {
  for (const Risk r : {Risk::halts, Risk::confirms, Risk::moves, Risk::teaches, Risk::harmless}) EXPECT_EQ(risk_from_name(risk_name(r)), r);
  EXPECT_EQ(risk_from_name("moves"), Risk::moves);
  EXPECT_FALSE(risk_from_name("Moves"));
  EXPECT_FALSE(risk_from_name(""));
}

// A new object is named by a colour and a thing from the grammar's closed lists, so the recogniser's
// grammar holds every name that can be said; the sentence teaches (a mistaken name would be learned).
TEST(Command, ANewObjectIsNamedFromTheGrammarsWords) {
  const Command c = grammar().parse("The new object is the red cup.");
  EXPECT_EQ(c.type, CommandType::name_object);
  EXPECT_EQ(c.object_name, "the red cup");
  EXPECT_STREQ(command_name(c.type), "name_object");
  EXPECT_EQ(risk(c.type), Risk::teaches);
  EXPECT_FALSE(same_meaning(c, grammar().parse("the new object is the red box")));
  EXPECT_TRUE(same_meaning(c, grammar().parse("the new object is the red cup")));
  EXPECT_THROW((void)grammar().parse("the new object is the crimson chalice"), Error);
  const std::string j = grammar().jsgf();
  EXPECT_NE(j.find("<name_object> = (the new object is the <name_colour> <name_thing>);"), std::string::npos) << j;
  EXPECT_NE(j.find("<name_colour> = (red | yellow | orange | white | black | purple);"), std::string::npos) << j;
  // The word lists are rules of the name, not commands of their own.
  const std::string top = j.substr(j.find("public <command>"));
  EXPECT_NE(top.find("<name_object>"), std::string::npos);
  EXPECT_EQ(top.find("<name_colour>"), std::string::npos);
  EXPECT_EQ(top.find("<name_thing>"), std::string::npos);
  // A grammar with the named object says it like any other: subject, possessive, scopes.
  auto objects = load_config().objects;
  objects["red_cup"] = {"the red cup", "the red cup's"};
  const CommandGrammar with(objects);
  EXPECT_EQ(with.parse("the red cup is very important").selection.subject, "red_cup");
  EXPECT_EQ(with.parse("the relative orientation of the red cup is unimportant").selection.kind, TaskKind::alignment);
  EXPECT_NE(with.jsgf().find("the red cup's"), std::string::npos);
  EXPECT_THROW((void)grammar().parse("the red cup is very important"), Error);
}
