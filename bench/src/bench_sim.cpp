// Virtual-patient B-mode rendering, 640x480, single-threaded: the probe sweeps across the CCA, so every frame
// has a new pose (and the heart and breathing move on at 20 frames/s of simulated time).

#include <chrono>

#include "sonopilot/bench/registry.hpp"
#include "sonopilot/bench/stats.hpp"
#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/bmode.hpp"

namespace sonopilot::bench {
namespace {

std::vector<Figure> runSim(const Options& options) {
    using Clock = std::chrono::steady_clock;
    sim::Subject subject;
    subject.motion.breathingMm = 1.0;
    sim::BModeRenderer renderer;
    std::vector<double> us;
    us.reserve(1U << 16U);
    double checksum = 0.0;
    const auto end = Clock::now() + std::chrono::duration<double>(options.seconds);
    for (int i = 0; Clock::now() < end; ++i) {
        const double offset = -6.0 + 12.0 * (i % 120) / 120.0;
        const auto pose = sim::probeOverCca(subject, offset, -1.0);
        const auto t0 = Clock::now();
        checksum += renderer.render(subject, pose, i / 20.0).planeOffsetMm;
        us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    double total = 0.0;
    for (const double v : us) {
        total += v;
    }
    return {
        {"frames_per_s", static_cast<double>(us.size()) / (total * 1e-6)},
        {"p50_us", quantile(us, 0.5)},
        {"p99_us", quantile(us, 0.99)},
        {"frames", static_cast<double>(us.size())},
        {"mean_plane_offset_mm", checksum / static_cast<double>(us.size())},
    };
}

}  // namespace

Benchmark simBenchmark() {
    return {.name = "sim",
            .description = "virtual-patient B-mode rendering per 640x480 frame, single-threaded",
            .run = runSim};
}

}  // namespace sonopilot::bench
