// The programs' option parser: every option declared once, values range-checked whole, clear errors.
#include <gtest/gtest.h>

#include "lfd/cli.hpp"
#include "lfd/error.hpp"

using namespace lfd;

namespace {
struct Parsed {
  int demos = 5;
  long big = 0;
  unsigned seed = 1;
  double speed = 1.0;
  bool truth = false, quick = false;
  std::string json;
  std::vector<std::string> hosts;
  std::string cells;
  Options cli{"prog", "[options]"};
  Parsed() {
    cli.integer("--demos", &demos, 1, 10, "demonstrations")
        .integer("--big", &big, 0, 1000000, "a long")
        .integer("--seed", &seed, 0u, 4294967295u, "seed")
        .number("--speed", &speed, 0, 1000, "speed")
        .flag("--truth", &truth, "true poses")
        .action("--quick", [this] { quick = true; demos = 1; }, "smoke")
        .text("--json", &json, "FILE", "output")
        .texts("--allow", &hosts, "NAME", "repeatable")
        .custom("--cells", "\"c,r;...\"", [this](const std::string& v) {
          if (v.find(',') == std::string::npos) throw Error("cells need a comma", "\"2,3;4,5\"");
          cells = v;
        }, "cells");
  }
  bool parse(std::vector<const char*> args) {
    args.insert(args.begin(), "prog");
    return cli.parse(static_cast<int>(args.size()), args.data());
  }
  std::string error(std::vector<const char*> args) {
    try {
      parse(std::move(args));
    } catch (const Error& e) {
      return std::string(e.what()) + " | " + e.accepted();
    }
    return "";
  }
};
}  // namespace

TEST(Cli, ParsesEveryKindOfOption) {
  Parsed p;
  ASSERT_TRUE(p.parse({"--demos", "7", "--big", "123456", "--seed", "4294967295", "--speed", "2.5", "--truth", "--json", "o.json",
                       "--allow", "a", "--allow", "b", "--cells", "2,3"}));
  EXPECT_EQ(p.demos, 7);
  EXPECT_EQ(p.big, 123456);
  EXPECT_EQ(p.seed, 4294967295u);
  EXPECT_DOUBLE_EQ(p.speed, 2.5);
  EXPECT_TRUE(p.truth);
  EXPECT_EQ(p.json, "o.json");
  EXPECT_EQ(p.hosts, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(p.cells, "2,3");
  Parsed q;
  ASSERT_TRUE(q.parse({"--quick"}));
  EXPECT_TRUE(q.quick);
  EXPECT_EQ(q.demos, 1);
}

TEST(Cli, BadValuesAreClearErrorsNotTruncations) {
  // std::stoi took "3x" as 3 and "1e400" threw "stod"; these are errors naming the option and what it takes.
  EXPECT_EQ(Parsed().error({"--demos", "3x"}), "--demos takes a whole number 1..10, not '3x' | a whole number 1..10");
  EXPECT_EQ(Parsed().error({"--demos", "11"}), "--demos takes a whole number 1..10, not '11' | a whole number 1..10");
  EXPECT_EQ(Parsed().error({"--demos", ""}), "--demos takes a whole number 1..10, not '' | a whole number 1..10");
  EXPECT_NE(Parsed().error({"--seed", "4294967296"}).find("not '4294967296'"), std::string::npos);
  EXPECT_NE(Parsed().error({"--seed", "-1"}).find("not '-1'"), std::string::npos);
  EXPECT_NE(Parsed().error({"--big", "99999999999999999999"}).find("not '99999999999999999999'"), std::string::npos);
  EXPECT_EQ(Parsed().error({"--speed", "1e400"}), "--speed takes a number 0..1000, not '1e400' | a number 0..1000");
  EXPECT_NE(Parsed().error({"--speed", "nan"}).find("not 'nan'"), std::string::npos);
  EXPECT_NE(Parsed().error({"--speed", "-0.5"}).find("not '-0.5'"), std::string::npos);
  EXPECT_EQ(Parsed().error({"--json"}), "option --json needs a value | --json FILE");
  EXPECT_EQ(Parsed().error({"--cells", "23"}), "cells need a comma | \"2,3;4,5\"");
  const std::string unknown = Parsed().error({"--demo", "3"});
  EXPECT_EQ(unknown.rfind("unknown option '--demo' | --demos, --big", 0), 0u) << unknown;
  EXPECT_NE(unknown.find("--help"), std::string::npos);
}

TEST(Cli, HelpWinsAndUsageListsEveryOption) {
  Parsed p;
  EXPECT_FALSE(p.parse({"--demos", "99", "--help"}));  // --help anywhere: nothing else is parsed
  EXPECT_EQ(p.demos, 5);
  const std::string u = p.cli.usage();
  EXPECT_EQ(u.rfind("usage: prog [options]\n", 0), 0u) << u;
  for (const char* name : {"--demos N", "--speed X", "--truth", "--json FILE", "--allow NAME", "--cells \"c,r;...\"", "--help"})
    EXPECT_NE(u.find(name), std::string::npos) << name << "\n" << u;
  EXPECT_THROW(Options("x").flag("--a", nullptr, "").flag("--a", nullptr, ""), Error);
}

TEST(Cli, RunGivesTheExitCodeOnlyWhenTheProgramMustNotGoOn) {
  auto run = [](std::vector<const char*> args) {
    Parsed p;
    args.insert(args.begin(), "prog");
    return p.cli.run(static_cast<int>(args.size()), const_cast<char**>(args.data()));
  };
  EXPECT_EQ(run({"--demos", "3"}), std::nullopt);
  EXPECT_EQ(run({"--help"}), 0);
  EXPECT_EQ(run({"--demos", "x"}), 2);
  EXPECT_EQ(run({"--nope"}), 2);
}
