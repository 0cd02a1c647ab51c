#pragma once

#include <vector>

namespace sonopilot::bench {

/// The q-quantile (0..1) of `samples` by nearest rank; sorts the vector. 0 for an empty one.
[[nodiscard]] double quantile(std::vector<double>& samples, double q);

}  // namespace sonopilot::bench
