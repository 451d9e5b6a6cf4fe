#pragma once
// An enum's value from its name, for the enums a `const char* name(E)` function names (importance,
// selection rule, correction window, covariance, timing, DTW features, risk): one loop for every
// *_from_name, the words of its error the caller's.
#include <initializer_list>
#include <optional>
#include <string>

#include "lfd/error.hpp"

namespace lfd {

/// The value of `all` that `name` calls `s`, if any.
template <class E>
[[nodiscard]] std::optional<E> find_by_name(const std::string& s, std::initializer_list<E> all, const char* (*name)(E)) {
  for (E e : all)
    if (s == name(e)) return e;
  return std::nullopt;
}

/// The same, or lfd::Error "unknown <what> '<s>'" with `accepted`.
template <class E>
[[nodiscard]] E by_name(const std::string& s, std::initializer_list<E> all, const char* (*name)(E), const std::string& what, const std::string& accepted) {
  if (const auto e = find_by_name(s, all, name)) return *e;
  throw Error("unknown " + what + " '" + s + "'", accepted);
}

}  // namespace lfd
