// The full per-frame B-mode analysis (area, CCA, LI/MA of both walls, intima score, contact) on 640x480
// frames, single-threaded, against a memory-bandwidth floor: one cv::sum over the same frame.
//
// Frames: the real carotid captures of ../shared/data/carotid-cy (or $SONOPILOT_DATA_DIR/carotid-cy), scaled
// to 640x480 as a frame grabber at that size would deliver them, cycled in order so that every frame differs
// from the one before (the contact stage compares consecutive frames).

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sonopilot/bench/registry.hpp"
#include "sonopilot/bench/stats.hpp"
#include "sonopilot/ultrasound/analyzer.hpp"

namespace sonopilot::bench {
namespace {

std::filesystem::path dataDir() {
    if (const char* env = std::getenv("SONOPILOT_DATA_DIR"); env != nullptr && *env != '\0') {
        return std::filesystem::path(env) / "carotid-cy" / "images";
    }
    return std::filesystem::path(SONOPILOT_SHARED_DATA) / "carotid-cy" / "images";
}

std::vector<cv::Mat> loadFrames() {
    const auto dir = dataDir();
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
        if (e.path().extension() == ".png") {
            files.push_back(e.path());
        }
    }
    if (files.empty()) {
        throw std::runtime_error("bench ultrasound: no PNG frames in " + dir.string() +
                                 " (set SONOPILOT_DATA_DIR to the folder holding carotid-cy/)");
    }
    std::sort(files.begin(), files.end());
    std::vector<cv::Mat> frames;
    for (const auto& f : files) {
        const cv::Mat grey = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
        if (!grey.empty()) {
            cv::Mat scaled;
            cv::resize(grey, scaled, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
            frames.push_back(scaled);
        }
    }
    return frames;
}

template <typename F>
std::vector<double> timeLoop(const std::vector<cv::Mat>& frames, double seconds, F&& body) {
    using Clock = std::chrono::steady_clock;
    std::vector<double> us;
    us.reserve(1U << 20U);
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    for (std::size_t i = 0; Clock::now() < end; ++i) {
        const cv::Mat& frame = frames[i % frames.size()];
        const auto t0 = Clock::now();
        body(frame);
        us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    return us;
}

std::vector<Figure> runUltrasound(const Options& options) {
    const auto frames = loadFrames();
    const double spacingMm = 0.06 * 768.0 / 640.0;  // the captures' typical spacing, scaled with the frame
    ultrasound::BModeAnalyzer analyzer;
    int detected = 0;
    for (const auto& f : frames) {  // warm-up: buffers reach their size
        detected += analyzer.analyze(f, spacingMm).cca.cca ? 1 : 0;
    }
    volatile int sink = 0;
    auto analysis = timeLoop(frames, options.seconds, [&](const cv::Mat& f) {
        sink = sink + analyzer.analyze(f, spacingMm).farWall.intimaScore;
    });
    volatile double sumSink = 0.0;
    auto floor = timeLoop(frames, std::max(0.2, options.seconds / 4.0),
                          [&](const cv::Mat& f) { sumSink = sumSink + cv::sum(f)[0]; });
    const double n = static_cast<double>(analysis.size());
    double total = 0.0;
    for (const double v : analysis) {
        total += v;
    }
    double floorTotal = 0.0;
    for (const double v : floor) {
        floorTotal += v;
    }
    const double framesPerS = n / (total * 1e-6);
    const double floorPerS = static_cast<double>(floor.size()) / (floorTotal * 1e-6);
    return {
        {"frames_per_s", framesPerS},
        {"mean_us", total / n},
        {"p50_us", quantile(analysis, 0.5)},
        {"p99_us", quantile(analysis, 0.99)},
        {"floor_frames_per_s", floorPerS},
        {"floor_ratio", floorPerS / framesPerS},
        {"frames", static_cast<double>(frames.size())},
        {"cca_detected", static_cast<double>(detected)},
    };
}

}  // namespace

Benchmark ultrasoundBenchmark() {
    return {.name = "ultrasound",
            .description = "B-mode analysis per 640x480 frame, single-threaded, vs a cv::sum floor",
            .run = runUltrasound};
}

}  // namespace sonopilot::bench
