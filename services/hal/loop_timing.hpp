#pragma once
// How late a periodic loop wakes up, kept in a fixed histogram so the real-time path never
// allocates: 10 µs bins up to 20 ms, the rest in the last bin.

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <string>

namespace nuno::services {

class LoopTiming {
 public:
  explicit LoopTiming(double period_s) : period_s_(period_s) {}

  void add_lateness(double lateness_s) {
    const auto bin = static_cast<std::size_t>(std::clamp(lateness_s / kBin_s, 0.0, double(kBins - 1)));
    ++bins_[bin];
    ++cycles_;
    if (lateness_s > period_s_) ++overruns_;
    max_s_ = std::max(max_s_, lateness_s);
  }

  /// Upper edge of the bin holding quantile q in [0, 1], seconds.
  double quantile_s(double q) const {
    const auto wanted = static_cast<std::uint64_t>(q * double(cycles_));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += bins_[i];
      if (seen > wanted) return double(i + 1) * kBin_s;
    }
    return max_s_;
  }

  /// "N cycles, wake-up lateness p50 ... p99 ... max ..., K overruns (later than a period)".
  std::string summary() const {
    char text[200];
    std::snprintf(text, sizeof text,
                  "%llu cycles, wake-up lateness p50 %.0f us, p99 %.0f us, max %.0f us; %llu overruns (later than "
                  "the %.0f us period)",
                  static_cast<unsigned long long>(cycles_), quantile_s(0.5) * 1e6, quantile_s(0.99) * 1e6,
                  max_s_ * 1e6, static_cast<unsigned long long>(overruns_), period_s_ * 1e6);
    return text;
  }

 private:
  static constexpr double kBin_s = 10e-6;
  static constexpr std::size_t kBins = 2000;
  double period_s_;
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t cycles_ = 0;
  std::uint64_t overruns_ = 0;
  double max_s_ = 0;
};

}  // namespace nuno::services
