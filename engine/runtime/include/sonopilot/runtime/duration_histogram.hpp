#pragma once
// Durations in a fixed histogram, so that recording on the control thread allocates nothing: `Bins` bins of
// `BinWidth` units each (the last one also takes everything longer), quantiles reported in the same unit, a
// unit being 1 / UnitsPerS of a second.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace sonopilot::runtime {

template <std::size_t Bins, double BinWidth, double UnitsPerS>
class DurationHistogram {
public:
    void add(double seconds) noexcept {
        const double units = std::max(0.0, seconds * UnitsPerS);
        ++bins_[static_cast<std::size_t>(std::min(units / BinWidth, static_cast<double>(Bins)))];
        ++count_;
        max_ = std::max(max_, units);
    }
    /// The q-quantile (0..1): the middle of its bin, never above the largest duration seen; 0 when empty.
    [[nodiscard]] double quantile(double q) const noexcept {
        if (count_ == 0) {
            return 0.0;
        }
        const auto rank = std::max<std::uint64_t>(
            1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
        std::uint64_t seen = 0;
        for (std::size_t i = 0; i < bins_.size(); ++i) {
            seen += bins_[i];
            if (seen >= rank) {
                return std::min((static_cast<double>(i) + 0.5) * BinWidth, max_);
            }
        }
        return max_;
    }
    [[nodiscard]] double max() const noexcept { return max_; }
    [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
    void merge(const DurationHistogram& other) noexcept {
        for (std::size_t i = 0; i < bins_.size(); ++i) {
            bins_[i] += other.bins_[i];
        }
        count_ += other.count_;
        max_ = std::max(max_, other.max_);
    }

private:
    std::array<std::uint32_t, Bins + 1> bins_{};
    std::uint64_t count_ = 0;
    double max_ = 0.0;
};

/// Wake-up lateness of the control loop, in microseconds: 10 us bins up to 20 ms.
using JitterStats = DurationHistogram<2000, 10.0, 1e6>;
/// Frame-to-setpoint latency, in milliseconds: 0.1 ms bins up to 2 s.
using LatencyStats = DurationHistogram<20000, 0.1, 1e3>;

}  // namespace sonopilot::runtime
