#pragma once
// Cohorts of virtual patients drawn from physiological ranges; each range and its published source is in
// docs/virtual-patient.md. `hard` widens the draws into the tails and adds confounders, an IJV lying over the
// CCA, tilted arteries, breathing and head-turn or swallowing events.

#include <cstdint>
#include <vector>

#include "sonopilot/sim/subject.hpp"

namespace sonopilot::sim {

/// Deterministic for a given (count, seed, hard): subject k is drawn from its own seed, derived from `seed`
/// and k.
[[nodiscard]] std::vector<Subject> drawCohort(int count, std::uint64_t seed, bool hard);

[[nodiscard]] nlohmann::json cohortToJson(const std::vector<Subject>& subjects);

}  // namespace sonopilot::sim
