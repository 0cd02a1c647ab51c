#include "sonopilot/bench/stats.hpp"

#include <algorithm>
#include <cmath>

namespace sonopilot::bench {

double quantile(std::vector<double>& samples, double q) {
    if (samples.empty()) {
        return 0.0;
    }
    std::sort(samples.begin(), samples.end());
    const double rank = std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(samples.size()));
    const auto index = static_cast<std::size_t>(std::max(rank, 1.0)) - 1;
    return samples[index];
}

}  // namespace sonopilot::bench
