#include "sonopilot/bench/registry.hpp"

#include <algorithm>

namespace sonopilot::bench {

// Each benchmark lives in its own bench_*.cpp and is listed here, explicitly, so the order is fixed.
Benchmark logBenchmark();
Benchmark ultrasoundBenchmark();
Benchmark simBenchmark();
Benchmark controlBenchmark();
Benchmark scanBenchmark();

const std::vector<Benchmark>& all() {
    static const std::vector<Benchmark> benchmarks{logBenchmark(), ultrasoundBenchmark(), simBenchmark(),
                                                   controlBenchmark(), scanBenchmark()};
    return benchmarks;
}

const Benchmark* find(const std::string& name) {
    const auto& list = all();
    const auto it =
        std::find_if(list.begin(), list.end(), [&](const Benchmark& b) { return b.name == name; });
    return it == list.end() ? nullptr : &*it;
}

}  // namespace sonopilot::bench
