#pragma once
// A fixed-size latency histogram (10 µs bins up to 100 ms, one overflow bin): recording costs a few
// nanoseconds and no allocation, so the control loop can time every tick.
#include <algorithm>
#include <array>
#include <cstdint>

#include <nlohmann/json.hpp>

namespace lfd::server {

class Histogram {
 public:
  static constexpr double kBinMs = 0.01;
  static constexpr size_t kBins = 10000;  // 0 .. 100 ms
  void add(double ms) {
    const size_t b = ms <= 0 ? 0 : std::min(kBins, static_cast<size_t>(ms / kBinMs));
    ++bins_[b];
    ++count_;
    max_ = std::max(max_, ms);
  }
  [[nodiscard]] uint64_t count() const { return count_; }
  /// The upper edge of the bin holding the p-quantile (ms); the max for the overflow bin.
  [[nodiscard]] double quantile(double p) const {
    if (count_ == 0) return 0;
    const auto want = static_cast<uint64_t>(p * static_cast<double>(count_ - 1)) + 1;
    uint64_t seen = 0;
    for (size_t b = 0; b < kBins; ++b)
      if ((seen += bins_[b]) >= want) return std::min(max_, (static_cast<double>(b) + 1) * kBinMs);
    return max_;
  }
  [[nodiscard]] nlohmann::json to_json() const {
    return {{"count", count_}, {"unit", "ms"}, {"p50", quantile(0.5)}, {"p99", quantile(0.99)}, {"p999", quantile(0.999)}, {"max", max_}};
  }
  void reset() { *this = Histogram(); }

 private:
  std::array<uint64_t, kBins + 1> bins_{};
  uint64_t count_ = 0;
  double max_ = 0;
};

}  // namespace lfd::server
