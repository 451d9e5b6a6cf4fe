#pragma once
// The command language of thesis §5.3 (Tables 5.1, 5.2): one grammar definition, the single source of
// truth. It parses typed (or recognised) text into a Command, enumerates every sentence it accepts
// (for help, completion and speech test corpora), writes the speech recogniser's JSGF grammar, and
// answers text it does not know with a clear error and the nearest sentences it does know.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "lfd/precision.hpp"
#include "lfd/robot_model.hpp"

namespace lfd {

enum class CommandType {
  enter_learning, leave_learning, start_demonstration, stop_demonstration, new_demonstration,
  forget_everything, yes, no, imitate, select_task_space,
  stop, choose_hand, like_this, not_like_this, continue_reproduction,
  move, turn, set_speed, name_object
};
[[nodiscard]] const char* command_name(CommandType t);

/// What it costs when a command is heard that nobody said: dictation accepts a command the more
/// strictly the more its mistake costs (one place for the classes; the recogniser's thresholds per
/// class are in SphinxOptions).
///   halts:    "stop" (a needless stop is cheap, a missed one is the expensive error: spotted at once)
///   confirms: "yes" (answers "forget everything?" and "which hand?" questions)
///   moves:    the robot moves: teleoperation (move, turn, speed), "show me what you've learned",
///             "continue", the hand chosen in a correction
///   teaches:  what is learned changes: importance levels, corrections ("like this", "not like this"),
///             demonstrations started, stopped, added, forgotten, a new object named
///   harmless: "no", learning mode in and out (nothing moves, nothing learned changes)
enum class Risk { halts, confirms, moves, teaches, harmless };
[[nodiscard]] Risk risk(CommandType t);
[[nodiscard]] const char* risk_name(Risk r);
/// The Risk named by risk_name(); nullopt for any other text.
[[nodiscard]] std::optional<Risk> risk_from_name(const std::string& name);

enum class Direction { forward, backward, left, right };
enum class Speed { full, half, low };

struct Command {
  CommandType type{};
  std::string text;                  // the canonical sentence that matched
  std::optional<Hand> hand;          // choose_hand
  Selection selection;               // select_task_space
  Importance importance = Importance::none;
  Direction direction = Direction::forward;  // move, turn
  bool step = false;                 // "move a step forward": a fixed time with a sine profile
  Speed speed = Speed::full;         // set_speed
  std::string object_name;           // name_object: the name given ("the red cup")
};

/// Whether two commands do the same (their sentences may differ: "not like that" and "not like this").
[[nodiscard]] bool same_meaning(const Command& a, const Command& b);

/// A spoken instruction for one task space: the sentence, and every task space it addresses.
struct Instruction {
  std::string sentence;
  std::vector<std::string> task_spaces;
};

/// Every task-space selection the grammar can say: the words before the level ("the blue block", "the
/// right hand's relative position"), the task spaces it addresses, and a sentence per level.
struct InstructionGroup {
  std::string subject;
  std::vector<std::string> task_spaces;
  std::map<Importance, std::string> sentences;
};

class CommandGrammar {
 public:
  /// The words a new object can be named with ("the new object is the red cup"): a colour and a thing.
  /// A closed list, so that the recogniser's grammar and dictionary hold every name that can be said.
  static const std::vector<std::string>& name_colours();
  static const std::vector<std::string>& name_things();

  static constexpr size_t kMaxLength = 500;  // characters of a text parse() considers

  /// objects: internal name -> spoken names ("the blue block", "the blue block's"); a name ending in
  /// "'s" is a possessive form (Table 5.2).
  explicit CommandGrammar(const std::map<std::string, std::vector<std::string>>& objects);

  /// Parse a sentence (case and punctuation are ignored). Throws lfd::Error naming the text, with the
  /// nearest accepted sentences in accepted() (see suggestions()).
  [[nodiscard]] Command parse(const std::string& text) const;
  /// The accepted sentences nearest to text (word edit distance), best first.
  [[nodiscard]] std::vector<std::string> suggestions(const std::string& text, size_t n = 3) const;
  /// Every sentence the grammar accepts, in canonical form.
  [[nodiscard]] const std::vector<std::string>& sentences() const { return sentences_; }
  /// JSGF grammar "lfd" with public rule <command>, for PocketSphinx.
  [[nodiscard]] std::string jsgf() const;
  /// Sentences that start with prefix (for completion).
  [[nodiscard]] std::vector<std::string> complete(const std::string& prefix, size_t n = 10) const;

  /// The sentence that labels task space `index` of `pool` with `imp` while addressing as few other
  /// task spaces as possible (the dashboard's importance controls say exactly this, so a click and the
  /// spoken sentence are the same instruction). Empty when no sentence addresses that task space.
  [[nodiscard]] std::optional<Instruction> instruction(const TaskSpacePool& pool, int index, Importance imp) const;
  /// Every distinct selection of the pool's task spaces the grammar can say, in canonical order (the first
  /// sentence of each meaning; two selections that address the same task spaces are one group).
  [[nodiscard]] std::vector<InstructionGroup> instruction_groups(const TaskSpacePool& pool) const;

  /// Lowercase, punctuation removed (apostrophes kept), single spaces.
  [[nodiscard]] static std::string normalise(const std::string& text);

 private:
  std::vector<std::string> sentences_;
  std::map<std::string, Command> table_;  // normalised sentence -> command
  std::vector<std::pair<std::string, std::vector<std::string>>> jsgf_rules_;
};

}  // namespace lfd
