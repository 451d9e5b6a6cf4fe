#pragma once
// Command-line options of the project's programs, declared once each: its name, what value it takes,
// what it does. The same list parses argv (a wrong option or value is an lfd::Error naming it and what
// would be accepted: "--demos takes a whole number 1..10, not 'x'") and prints the usage.
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace lfd {

class Options {
 public:
  /// program: its name in messages; synopsis: what follows "usage: program" before the options.
  explicit Options(std::string program, std::string synopsis = "");

  /// An option without a value (sets *target to true).
  Options& flag(const std::string& name, bool* target, const std::string& help);
  /// An option without a value that runs `apply` (e.g. --quick setting several values).
  Options& action(const std::string& name, std::function<void()> apply, const std::string& help);
  Options& text(const std::string& name, std::string* target, const std::string& metavar, const std::string& help);
  /// Given once or more: each value is appended.
  Options& texts(const std::string& name, std::vector<std::string>* target, const std::string& metavar, const std::string& help);
  /// A whole number in [lo, hi].
  Options& integer(const std::string& name, long* target, long lo, long hi, const std::string& help);
  Options& integer(const std::string& name, int* target, int lo, int hi, const std::string& help);
  Options& integer(const std::string& name, unsigned* target, unsigned lo, unsigned hi, const std::string& help);
  /// A finite number in [lo, hi].
  Options& number(const std::string& name, double* target, double lo, double hi, const std::string& help);
  /// A value that `apply` parses (it throws lfd::Error to refuse it).
  Options& custom(const std::string& name, const std::string& metavar, std::function<void(const std::string&)> apply,
                  const std::string& help);

  /// Parse argv[1..argc). False: --help or -h was given (nothing else is applied; print usage()).
  /// Throws lfd::Error for an unknown option, a missing value or one out of range.
  bool parse(int argc, const char* const* argv) const;
  bool parse(int argc, char** argv) const { return parse(argc, const_cast<const char* const*>(argv)); }
  /// What every program's main() does with its options: parse, and when it should not go on, the exit
  /// code: 0 after --help (the usage on stdout), 2 after a bad option ("program: what; expected: ..."
  /// and the usage on stderr). nullopt: go on.
  [[nodiscard]] std::optional<int> run(int argc, char** argv) const;
  /// "usage: program synopsis" and one line per option with its help.
  [[nodiscard]] std::string usage() const;
  /// Every option's name, comma-separated (what an unknown option's error offers).
  [[nodiscard]] std::string names() const;
  /// Whether the option `name` (with its dashes) takes a value; nullopt: there is no such option.
  [[nodiscard]] std::optional<bool> takes_value(const std::string& name) const;

 private:
  struct Option {
    std::string name, metavar, help;  // metavar empty: takes no value
    std::function<void(const std::string&)> apply;
  };
  Options& add(Option o);
  std::string program_, synopsis_;
  std::vector<Option> options_;
};

/// "\r[#####.....] 3/8 <what>" on stderr (a newline once done == total): the programs' progress bar.
/// Not synchronised: callers from several threads hold a lock.
void print_progress(int done, int total, const char* what);

/// A whole number in [lo, hi] from text, all of it (lfd::Error naming `what` otherwise).
[[nodiscard]] long parse_integer(const std::string& text, long lo, long hi, const std::string& what);
/// A finite number in [lo, hi] from text, all of it (lfd::Error naming `what` otherwise).
[[nodiscard]] double parse_number(const std::string& text, double lo, double hi, const std::string& what);

}  // namespace lfd
