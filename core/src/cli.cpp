#include "lfd/cli.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "lfd/error.hpp"

namespace lfd {

namespace {
std::string range_text(double lo, double hi) {
  auto num = [](double v) {
    if (v == std::numeric_limits<double>::max() || v == std::numeric_limits<long>::max()) return std::string("");
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  const std::string h = num(hi);
  return num(lo) + ".." + h;
}
}  // namespace

long parse_integer(const std::string& text, long lo, long hi, const std::string& what) {
  const std::string accepted = "a whole number " + std::to_string(lo) + ".." + (hi == std::numeric_limits<long>::max() ? "" : std::to_string(hi));
  if (text.empty()) throw Error(what + " takes " + accepted + ", not ''", accepted);
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end != text.c_str() + text.size() || errno == ERANGE || v < lo || v > hi)
    throw Error(what + " takes " + accepted + ", not '" + text + "'", accepted);
  return v;
}

double parse_number(const std::string& text, double lo, double hi, const std::string& what) {
  const std::string accepted = "a number " + range_text(lo, hi);
  errno = 0;
  char* end = nullptr;
  const double v = text.empty() ? 0 : std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < lo || v > hi)
    throw Error(what + " takes " + accepted + ", not '" + text + "'", accepted);
  return v;
}

Options::Options(std::string program, std::string synopsis) : program_(std::move(program)), synopsis_(std::move(synopsis)) {}

Options& Options::add(Option o) {
  for (const auto& e : options_)
    if (e.name == o.name) throw Error("option " + o.name + " is declared twice");
  options_.push_back(std::move(o));
  return *this;
}

Options& Options::flag(const std::string& name, bool* target, const std::string& help) {
  return add({name, "", help, [target](const std::string&) { *target = true; }});
}

Options& Options::action(const std::string& name, std::function<void()> apply, const std::string& help) {
  return add({name, "", help, [apply = std::move(apply)](const std::string&) { apply(); }});
}

Options& Options::text(const std::string& name, std::string* target, const std::string& metavar, const std::string& help) {
  return add({name, metavar, help, [target](const std::string& v) { *target = v; }});
}

Options& Options::texts(const std::string& name, std::vector<std::string>* target, const std::string& metavar, const std::string& help) {
  return add({name, metavar, help, [target](const std::string& v) { target->push_back(v); }});
}

Options& Options::integer(const std::string& name, long* target, long lo, long hi, const std::string& help) {
  return add({name, "N", help, [=](const std::string& v) { *target = parse_integer(v, lo, hi, name); }});
}

Options& Options::integer(const std::string& name, int* target, int lo, int hi, const std::string& help) {
  return add({name, "N", help, [=](const std::string& v) { *target = static_cast<int>(parse_integer(v, lo, hi, name)); }});
}

Options& Options::integer(const std::string& name, unsigned* target, unsigned lo, unsigned hi, const std::string& help) {
  return add({name, "N", help, [=](const std::string& v) { *target = static_cast<unsigned>(parse_integer(v, lo, hi, name)); }});
}

Options& Options::number(const std::string& name, double* target, double lo, double hi, const std::string& help) {
  return add({name, "X", help, [=](const std::string& v) { *target = parse_number(v, lo, hi, name); }});
}

Options& Options::custom(const std::string& name, const std::string& metavar, std::function<void(const std::string&)> apply,
                         const std::string& help) {
  return add({name, metavar, help, std::move(apply)});
}

bool Options::parse(int argc, const char* const* argv) const {
  // --help anywhere wins over everything else on the line.
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return false;
  }
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const Option* o = nullptr;
    for (const auto& e : options_)
      if (e.name == a) o = &e;
    if (!o) throw Error("unknown option '" + a + "'", names());
    if (o->metavar.empty()) {
      o->apply("");
      continue;
    }
    if (i + 1 >= argc) throw Error("option " + a + " needs a value", a + " " + o->metavar);
    o->apply(argv[++i]);
  }
  return true;
}

std::optional<int> Options::run(int argc, char** argv) const {
  try {
    if (parse(argc, argv)) return std::nullopt;
    std::fputs(usage().c_str(), stdout);
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: %s%s%s\n%s", program_.c_str(), e.what(), e.accepted().empty() ? "" : "; expected: ", e.accepted().c_str(),
                 usage().c_str());
    return 2;
  }
}

std::string Options::usage() const {
  std::string out = "usage: " + program_ + (synopsis_.empty() ? "" : " " + synopsis_) + "\n";
  size_t width = 0;
  for (const auto& o : options_) width = std::max(width, o.name.size() + (o.metavar.empty() ? 0 : o.metavar.size() + 1));
  for (const auto& o : options_) {
    std::string left = o.name + (o.metavar.empty() ? "" : " " + o.metavar);
    left.resize(width, ' ');
    out += "  " + left + "  " + o.help + "\n";
  }
  out += "  --help" + std::string(width > 6 ? width - 6 : 0, ' ') + "  this text\n";
  return out;
}

std::string Options::names() const {
  std::string out;
  for (const auto& o : options_) out += (out.empty() ? "" : ", ") + o.name;
  return out.empty() ? "no options" : out + ", --help";
}

void print_progress(int done, int total, const char* what) {
  const int width = 40, filled = total ? width * done / total : width;
  std::fprintf(stderr, "\r[%s%s] %d/%d %s", std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), done, total, what);
  if (done == total) std::fprintf(stderr, "\n");
}

std::optional<bool> Options::takes_value(const std::string& name) const {
  for (const auto& o : options_)
    if (o.name == name) return !o.metavar.empty();
  return std::nullopt;
}

}  // namespace lfd
