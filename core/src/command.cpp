#include "lfd/command.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "lfd/error.hpp"
#include "lfd/names.hpp"

namespace lfd {

const char* command_name(CommandType t) {
  static constexpr const char* names[] = {"enter_learning", "leave_learning", "start_demonstration", "stop_demonstration",
                                          "new_demonstration", "forget_everything", "yes", "no", "imitate",
                                          "select_task_space", "stop", "choose_hand", "like_this", "not_like_this",
                                          "continue", "move", "turn", "set_speed", "name_object"};
  return names[static_cast<int>(t)];
}

Risk risk(CommandType t) {
  switch (t) {
    case CommandType::stop: return Risk::halts;
    case CommandType::yes: return Risk::confirms;
    case CommandType::imitate: case CommandType::continue_reproduction: case CommandType::choose_hand:
    case CommandType::move: case CommandType::turn: case CommandType::set_speed: return Risk::moves;
    case CommandType::select_task_space: case CommandType::like_this: case CommandType::not_like_this:
    case CommandType::start_demonstration: case CommandType::stop_demonstration: case CommandType::new_demonstration:
    case CommandType::forget_everything: case CommandType::name_object: return Risk::teaches;
    case CommandType::no: case CommandType::enter_learning: case CommandType::leave_learning: return Risk::harmless;
  }
  return Risk::moves;  // unreachable; the strictest but one
}

const char* risk_name(Risk r) {
  static constexpr const char* names[] = {"halts", "confirms", "moves", "teaches", "harmless"};
  return names[static_cast<int>(r)];
}

std::optional<Risk> risk_from_name(const std::string& name) {
  return find_by_name(name, {Risk::halts, Risk::confirms, Risk::moves, Risk::teaches, Risk::harmless}, risk_name);
}

std::string CommandGrammar::normalise(const std::string& text) {
  std::string out;
  bool space = false;
  for (char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) || c == '\'') {
      if (space && !out.empty()) out += ' ';
      space = false;
      out += static_cast<char>(std::tolower(c));
    } else {
      space = true;
    }
  }
  return out;
}

namespace {
std::vector<std::string> words(const std::string& s) {
  std::vector<std::string> w;
  std::stringstream ss(s);
  for (std::string x; ss >> x;) w.push_back(x);
  return w;
}
size_t edit_distance(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}
std::string jsgf_alt(const std::vector<std::string>& alts) {
  std::string s = "(";
  for (size_t i = 0; i < alts.size(); ++i) s += (i ? " | " : "") + alts[i];
  return s + ")";
}
}  // namespace

const std::vector<std::string>& CommandGrammar::name_colours() {
  static const std::vector<std::string> v = {"red", "yellow", "orange", "white", "black", "purple"};
  return v;
}

const std::vector<std::string>& CommandGrammar::name_things() {
  static const std::vector<std::string> v = {"cup", "box", "ball", "bottle", "can", "bowl"};
  return v;
}

// The grammar. Each entry is a family of sentences with the same meaning; the task-space selection
// composes subjects (Table 5.2), scopes (Table 5.1) and importance levels.
CommandGrammar::CommandGrammar(const std::map<std::string, std::vector<std::string>>& objects) {
  auto of = [](CommandType t) {
    Command c;
    c.type = t;
    return c;
  };
  auto add = [&](const std::string& sentence, Command c) {
    c.text = sentence;
    const std::string key = normalise(sentence);
    if (table_.count(key)) return;
    table_[key] = c;
    sentences_.push_back(sentence);
  };
  auto simple = [&](CommandType t, const std::vector<std::string>& phrases, const std::string& rule) {
    for (const auto& p : phrases) add(p, of(t));
    jsgf_rules_.push_back({rule, phrases});
  };
  simple(CommandType::enter_learning, {"pay attention", "learning mode", "let's learn"}, "enter_learning");
  simple(CommandType::leave_learning, {"stop learning", "that's all"}, "leave_learning");
  simple(CommandType::start_demonstration, {"start demonstration", "start recording"}, "start_demonstration");
  simple(CommandType::stop_demonstration, {"stop demonstration", "stop recording"}, "stop_demonstration");
  simple(CommandType::new_demonstration, {"new demonstration"}, "new_demonstration");
  simple(CommandType::forget_everything, {"forget everything"}, "forget");
  simple(CommandType::yes, {"yes"}, "yes");
  simple(CommandType::no, {"no"}, "no");
  simple(CommandType::imitate, {"show me what you've learned", "imitate"}, "imitate");
  simple(CommandType::stop, {"stop"}, "stop");
  simple(CommandType::like_this, {"like this", "like that"}, "like_this");
  simple(CommandType::not_like_this, {"not like this", "not like that"}, "not_like_this");
  simple(CommandType::continue_reproduction, {"continue"}, "continue");
  {
    std::vector<std::string> alts;
    for (auto [h, name] : {std::pair{Hand::right, "the right hand"}, std::pair{Hand::left, "the left hand"}}) {
      Command c = of(CommandType::choose_hand);
      c.hand = h;
      add(name, c);
      alts.push_back(name);
    }
    jsgf_rules_.push_back({"choose_hand", alts});
  }
  // Teleoperation (§5.3.1): move / turn until "stop", or a step with a sine profile; three speeds.
  {
    const std::vector<std::pair<Direction, std::string>> dirs = {
        {Direction::forward, "forward"}, {Direction::backward, "backward"}, {Direction::left, "left"}, {Direction::right, "right"}};
    std::vector<std::string> alts;
    for (const auto& [d, w] : dirs) {
      for (bool step : {false, true}) {
        Command c = of(CommandType::move);
        c.direction = d;
        c.step = step;
        const std::string s = std::string("move ") + (step ? "a step " : "") + w;
        add(s, c);
        alts.push_back(s);
        if (d == Direction::left || d == Direction::right) {
          Command t = of(CommandType::turn);
          t.direction = d;
          t.step = step;
          const std::string ts = std::string("turn ") + (step ? "a step " : "") + w;
          add(ts, t);
          alts.push_back(ts);
        }
      }
    }
    for (const auto& [sp, w] : {std::pair{Speed::full, "full speed"}, std::pair{Speed::half, "half speed"}, std::pair{Speed::low, "low speed"}}) {
      Command c = of(CommandType::set_speed);
      c.speed = sp;
      add(w, c);
      alts.push_back(w);
    }
    jsgf_rules_.push_back({"teleoperation", alts});
  }
  // A marker the camera sees that no object carries gets a name (objects.hpp): a colour and a thing.
  {
    for (const auto& colour : name_colours())
      for (const auto& thing : name_things()) {
        Command c = of(CommandType::name_object);
        c.object_name = "the " + colour + " " + thing;
        add("the new object is " + c.object_name, c);
      }
    jsgf_rules_.push_back({"name_colour", name_colours()});
    jsgf_rules_.push_back({"name_thing", name_things()});
    jsgf_rules_.push_back({"name_object", {"the new object is the <name_colour> <name_thing>"}});
  }
  // Task-space selection (§5.3.3, Tables 5.1 and 5.2).
  {
    struct Subject {
      std::string internal, name, possessive;
    };
    std::vector<Subject> subjects = {{"right_hand", "the right hand", "the right hand's"},
                                     {"left_hand", "the left hand", "the left hand's"}};
    for (const auto& [internal, spoken] : objects) {
      Subject s{internal, "", ""};
      for (const auto& n : spoken) {
        const std::string nn = normalise(n);
        if (nn.size() > 2 && nn.compare(nn.size() - 2, 2, "'s") == 0) s.possessive = nn;
        else if (s.name.empty()) s.name = nn;
      }
      if (s.name.empty() && !s.possessive.empty()) s.name = s.possessive.substr(0, s.possessive.size() - 2);
      if (s.possessive.empty()) s.possessive = s.name + "'s";
      subjects.push_back(s);
    }
    const std::vector<std::pair<std::string, TaskKind>> scopes = {{"relative position", TaskKind::relative_position},
                                                                  {"relative orientation", TaskKind::alignment},
                                                                  {"position", TaskKind::position},
                                                                  {"orientation", TaskKind::orientation}};
    const std::vector<std::pair<std::string, Importance>> levels = {
        {"very important", Importance::very_important}, {"important", Importance::important}, {"unimportant", Importance::unimportant}};
    std::vector<std::string> subject_alts, possessive_alts;
    for (const auto& s : subjects) {
      subject_alts.push_back(s.name);
      possessive_alts.push_back(s.possessive);
    }
    std::vector<std::string> scope_alts;
    for (const auto& [w, k] : scopes) scope_alts.push_back(w);
    std::vector<std::string> level_alts;
    for (const auto& [w, l] : levels) level_alts.push_back(w);
    for (const auto& s : subjects)
      for (const auto& [lw, level] : levels) {
        Command c = of(CommandType::select_task_space);
        c.importance = level;
        c.selection = {s.internal, std::nullopt};
        add(s.name + " is " + lw, c);
        for (const auto& [sw, kind] : scopes) {
          c.selection = {s.internal, kind};
          add(s.possessive + " " + sw + " is " + lw, c);
          add("the " + sw + " of " + s.name + " is " + lw, c);
        }
      }
    jsgf_rules_.push_back({"subject", subject_alts});
    jsgf_rules_.push_back({"possessive", possessive_alts});
    jsgf_rules_.push_back({"scope", scope_alts});
    jsgf_rules_.push_back({"level", level_alts});
    jsgf_rules_.push_back({"selection", {"<subject> is <level>", "<possessive> <scope> is <level>", "the <scope> of <subject> is <level>"}});
  }
}

Command CommandGrammar::parse(const std::string& text) const {
  if (text.size() > kMaxLength)
    throw Error("a command of " + std::to_string(text.size()) + " characters is not one I know", "at most " + std::to_string(kMaxLength) + " characters");
  const std::string key = normalise(text);
  auto it = table_.find(key);
  if (it != table_.end()) return it->second;
  std::string accepted;
  for (const auto& s : suggestions(text)) accepted += (accepted.empty() ? "" : " | ") + s;
  throw Error("\"" + text + "\" is not a command I know", accepted);
}

std::vector<std::string> CommandGrammar::suggestions(const std::string& text, size_t n) const {
  // The edit distance costs the product of the lengths: a text far longer than any sentence is cut.
  const auto w = words(normalise(text.substr(0, kMaxLength)));
  std::vector<std::pair<size_t, const std::string*>> scored;
  for (const auto& s : sentences_) scored.push_back({edit_distance(w, words(normalise(s))), &s});
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (size_t i = 0; i < scored.size() && out.size() < n; ++i) out.push_back(*scored[i].second);
  return out;
}

std::vector<std::string> CommandGrammar::complete(const std::string& prefix, size_t n) const {
  const std::string p = normalise(prefix);
  std::vector<std::string> out;
  for (const auto& s : sentences_)
    if (normalise(s).rfind(p, 0) == 0 && out.size() < n) out.push_back(s);
  return out;
}

std::optional<Instruction> CommandGrammar::instruction(const TaskSpacePool& pool, int index, Importance imp) const {
  std::optional<Instruction> best;
  for (const auto& sentence : sentences_) {  // canonical order: the first of equally narrow sentences wins
    const Command& c = table_.at(normalise(sentence));
    if (c.type != CommandType::select_task_space || c.importance != imp) continue;
    std::vector<int> hit;
    try {
      hit = select(pool, c.selection);
    } catch (const Error&) {
      continue;  // a subject this pool does not have
    }
    if (std::find(hit.begin(), hit.end(), index) == hit.end()) continue;
    if (best && best->task_spaces.size() <= hit.size()) continue;
    Instruction in{sentence, {}};
    for (int i : hit) in.task_spaces.push_back(pool.spaces()[i].name);
    best = std::move(in);
  }
  return best;
}

std::vector<InstructionGroup> CommandGrammar::instruction_groups(const TaskSpacePool& pool) const {
  std::vector<InstructionGroup> groups;
  std::map<std::vector<int>, size_t> index;  // the task spaces addressed -> its group
  for (const auto& sentence : sentences_) {
    const Command& c = table_.at(normalise(sentence));
    if (c.type != CommandType::select_task_space) continue;
    std::vector<int> hit;
    try {
      hit = select(pool, c.selection);
    } catch (const Error&) {
      continue;  // a subject this pool does not have
    }
    std::sort(hit.begin(), hit.end());
    auto [it, added] = index.emplace(hit, groups.size());
    if (added) {
      InstructionGroup g;
      size_t verb = sentence.rfind(" is ");
      if (verb == std::string::npos) verb = sentence.rfind(" are ");
      g.subject = sentence.substr(0, verb);  // the whole sentence when it has neither
      for (int i : hit) g.task_spaces.push_back(pool.spaces()[i].name);
      groups.push_back(std::move(g));
    }
    groups[it->second].sentences.emplace(c.importance, sentence);  // the first of each level
  }
  return groups;
}

std::string CommandGrammar::jsgf() const {
  std::string g = "#JSGF V1.0;\ngrammar lfd;\n\n";
  std::vector<std::string> top;
  for (const auto& [rule, alts] : jsgf_rules_) {
    g += "<" + rule + "> = " + jsgf_alt(alts) + ";\n";
    if (rule != "subject" && rule != "possessive" && rule != "scope" && rule != "level" && rule != "name_colour" && rule != "name_thing")
      top.push_back("<" + rule + ">");
  }
  g += "\npublic <command> = " + jsgf_alt(top) + ";\n";
  return g;
}

bool same_meaning(const Command& a, const Command& b) {
  return a.type == b.type && a.hand == b.hand && a.selection.subject == b.selection.subject && a.selection.kind == b.selection.kind &&
         a.importance == b.importance && a.direction == b.direction && a.step == b.step && a.speed == b.speed &&
         a.object_name == b.object_name;
}

}  // namespace lfd
