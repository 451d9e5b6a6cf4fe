#pragma once
// Percentiles of measured figures for the benchmarks' JSON.
#include <algorithm>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lfd::test {

inline nlohmann::json percentiles(std::vector<double> v, const std::string& unit) {
  if (v.empty()) return {{"count", 0}};
  std::sort(v.begin(), v.end());
  auto at = [&](double p) { return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))]; };
  return {{"count", v.size()}, {"unit", unit}, {"p50", at(0.5)}, {"p95", at(0.95)}, {"p99", at(0.99)}, {"max", v.back()}};
}

}  // namespace lfd::test
