#pragma once
// The benchmark registry behind `sonopilot bench`. A benchmark returns named figures whose keys carry their
// units (`frames_per_s`, `p99_us`); `--json` prints them as one JSON object.

#include <functional>
#include <string>
#include <vector>

namespace sonopilot::bench {

struct Figure {
    std::string key;  ///< with its unit: records_per_s, push_p99_ns
    double value = 0.0;
};

struct Options {
    double seconds = 1.0;  ///< how long a timed loop runs; benchmarks with a fixed workload ignore it
};

struct Benchmark {
    std::string name;
    std::string description;
    std::function<std::vector<Figure>(const Options&)> run;
    double defaultSeconds = 1.0;  ///< Options::seconds when --seconds is not given
};

/// Every benchmark, in the order `bench --list` prints them.
[[nodiscard]] const std::vector<Benchmark>& all();
[[nodiscard]] const Benchmark* find(const std::string& name);

}  // namespace sonopilot::bench
