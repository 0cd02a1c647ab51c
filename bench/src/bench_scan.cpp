// The autonomous sequence headless on a 100-subject default cohort (seed 1), with the default configuration,
// on every core: the wall time of the whole cohort, the success rate, and the runtime's own frame-to-setpoint
// latency over all runs.

#include <chrono>
#include <thread>

#include "sonopilot/bench/registry.hpp"
#include "sonopilot/core/config.hpp"
#include "sonopilot/runtime/scan.hpp"
#include "sonopilot/sim/cohort.hpp"

namespace sonopilot::bench {
namespace {

constexpr int kSubjects = 100;

std::vector<Figure> runScan(const Options& /*fixed workload*/) {
    const auto subjects = sim::drawCohort(kSubjects, 1, false);
    const config::Config config;
    const int jobs = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
    const auto t0 = std::chrono::steady_clock::now();
    const auto reports = runtime::runScans(subjects, config, {}, jobs);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    runtime::LatencyStats latency;
    std::vector<nlohmann::json> lines;
    for (const auto& r : reports) {
        latency.merge(r.latency);
        lines.push_back(r.toJson());
    }
    const nlohmann::json summary = runtime::summarise(lines)["summary"];
    return {
        {"subjects", static_cast<double>(reports.size())},
        {"wall_s", wall},
        {"success_rate", summary["rate"].get<double>()},
        {"median_sim_time_s", summary["median_sim_time_s"].get<double>()},
        {"latency_p50_ms", latency.quantile(0.5)},
        {"latency_p99_ms", latency.quantile(0.99)},
        {"jobs", static_cast<double>(jobs)},
    };
}

}  // namespace

Benchmark scanBenchmark() {
    return {.name = "scan",
            .description = "autonomous sequence headless on a 100-subject default cohort, all cores",
            .run = runScan};
}

}  // namespace sonopilot::bench
