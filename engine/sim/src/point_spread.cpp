#include "sonopilot/sim/point_spread.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>

#include "sonopilot/core/errors.hpp"

namespace sonopilot::sim::detail {
namespace {

// Eight floats, an AVX register (two SSE ones in the default build).
using Lanes = float __attribute__((vector_size(32)));  // NOLINT: GCC's vector extension

// An unaligned load (through a reference: a vector returned by value would change the default build's ABI).
inline void load(Lanes& v, const float* p) {
    std::memcpy(&v, p, sizeof v);
}

// out[i] = sum_j kernel[j] * in[i + 2 j], i < n: one pass of the blur over complex values interleaved (each
// tap steps two floats), `in` holding the borders. 32 outputs at a time summed over all taps in registers,
// then stored once (tap by tap over the whole line, the loop was bound by its loads and stores); the taps
// are summed in the same order everywhere. Built for AVX2 as well where the CPU has it.
__attribute__((target_clones("avx2", "default"))) void convolve(const float* __restrict in,
                                                                const float* __restrict kernel, int taps,
                                                                int n, float* __restrict out) {
    constexpr int kWidth = static_cast<int>(sizeof(Lanes) / sizeof(float));
    int i = 0;
    for (; i + 4 * kWidth <= n; i += 4 * kWidth) {
        Lanes a0{};
        Lanes a1{};
        Lanes a2{};
        Lanes a3{};
        for (int j = 0; j < taps; ++j) {
            const float* p = in + i + 2 * j;
            const float k = kernel[j];
            Lanes x0;
            Lanes x1;
            Lanes x2;
            Lanes x3;
            load(x0, p);
            load(x1, p + kWidth);
            load(x2, p + 2 * kWidth);
            load(x3, p + 3 * kWidth);
            a0 += k * x0;
            a1 += k * x1;
            a2 += k * x2;
            a3 += k * x3;
        }
        std::memcpy(out + i, &a0, sizeof a0);
        std::memcpy(out + i + kWidth, &a1, sizeof a1);
        std::memcpy(out + i + 2 * kWidth, &a2, sizeof a2);
        std::memcpy(out + i + 3 * kWidth, &a3, sizeof a3);
    }
    for (; i < n; ++i) {
        float a = 0.0F;
        for (int j = 0; j < taps; ++j) {
            a += kernel[j] * in[i + 2 * j];
        }
        out[i] = a;
    }
}

// BORDER_REFLECT_101: -1 -> 1, n -> n - 2 (the kernels' halves are shorter than the line).
int reflect(int i, int n) {
    return i < 0 ? -i : (i >= n ? 2 * n - 2 - i : i);
}

// Fills the `half` complex values before and after a line of n (interleaved) with their reflections.
void reflectBorders(float* line, int n, int half) {
    for (int b = 1; b <= half; ++b) {
        const int before = reflect(-b, n);
        const int after = reflect(n - 1 + b, n);
        for (int c = 0; c < 2; ++c) {
            line[2 * -b + c] = line[2 * before + c];
            line[2 * (n - 1 + b) + c] = line[2 * after + c];
        }
    }
}

}  // namespace

void PointSpread::configure(std::vector<float> axial, std::vector<float> lateral, int pixels, int samples,
                            int pixelsPerLine) {
    if (pixelsPerLine < 1 || pixels < 1) {
        throw UsageError(
            "the point-spread function needs a pixel, and its beam lines one pixel apart or more");
    }
    const int lines = (pixels - 1) / pixelsPerLine + 1;
    const int k = pixelsPerLine;
    const int half = static_cast<int>(lateral.size() / 2);
    // Pixel m k + p is the sum over lines m + t of k * lateral[half + k t - p], for the t that keep the index
    // inside the kernel: ceil((p - half) / k) to floor((p + half) / k).
    const auto floorDiv = [](int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); };
    std::vector<Phase> phases(static_cast<std::size_t>(k));
    int border = 0;
    for (int p = 0; p < k; ++p) {
        Phase& phase = phases[static_cast<std::size_t>(p)];
        phase.first = -floorDiv(half - p, k);
        const int last = floorDiv(p + half, k);
        for (int t = phase.first; t <= last; ++t) {
            phase.taps.push_back(static_cast<float>(k) * lateral[static_cast<std::size_t>(half + k * t - p)]);
        }
        border = std::max({border, -phase.first, last});
    }
    const auto oddAndShorter = [](const std::vector<float>& kernel, int reach, int side) {
        return kernel.size() % 2 == 1 && reach < side;
    };
    if (!oddAndShorter(axial, static_cast<int>(axial.size() / 2), samples) ||
        !oddAndShorter(lateral, border, lines)) {
        throw UsageError("the point-spread kernels must be odd and their halves shorter than the image");
    }
    axial_ = std::move(axial);
    phases_ = std::move(phases);
    lateralBorder_ = border;
    pixels_ = pixels;
    lines_ = lines;
    samples_ = samples;
    padded_.assign(2 * static_cast<std::size_t>(samples_ + 2 * axialHalf()), 0.0F);
    line_.assign(2 * static_cast<std::size_t>(samples_), 0.0F);
    image_.assign(rowStride() * static_cast<std::size_t>(samples_), 0.0F);
    phaseOut_.assign(k > 1 ? 2 * static_cast<std::size_t>(lines_) : 0, 0.0F);
    out_.assign(2 * static_cast<std::size_t>(pixels_), 0.0F);
}

void PointSpread::checkBeam(int beam) const {
    if (beam < 0 || beam >= lines_) {
        throw UsageError("a beam outside the point-spread function's lines");
    }
}

void PointSpread::takeBeam(int beam) {
    checkBeam(beam);
    reflectBorders(beamField(), samples_, axialHalf());
    convolve(padded_.data(), axial_.data(), static_cast<int>(axial_.size()), 2 * samples_, line_.data());
    layIntoRows(beam);
}

void PointSpread::clearBeam(int beam) {
    checkBeam(beam);
    std::fill(line_.begin(), line_.end(), 0.0F);
    layIntoRows(beam);
}

void PointSpread::layIntoRows(int beam) {
    // A complex value to each row (the next beams fill the rest of their cache lines), after the row's
    // border.
    float* to = image_.data() + 2 * static_cast<std::size_t>(lateralBorder_ + beam);
    const std::size_t stride = rowStride();
    for (int v = 0; v < samples_; ++v) {
        std::memcpy(to + stride * static_cast<std::size_t>(v), line_.data() + 2 * v, 2 * sizeof(float));
    }
}

const float* PointSpread::row(int row) {
    if (row < 0 || row >= samples_) {
        throw UsageError("an image row outside the point-spread function's field");
    }
    float* line = image_.data() + rowStride() * static_cast<std::size_t>(row);
    reflectBorders(line + 2 * lateralBorder_, lines_, lateralBorder_);  // in place: each row has room
    // One pass per pixel phase; with a line on every pixel column the only one writes the row directly.
    const int k = static_cast<int>(phases_.size());
    float* to = k == 1 ? out_.data() : phaseOut_.data();
    for (int p = 0; p < k && p < pixels_; ++p) {
        const Phase& phase = phases_[static_cast<std::size_t>(p)];
        const int count = (pixels_ - 1 - p) / k + 1;  // the pixels of this phase
        convolve(line + 2 * (lateralBorder_ + phase.first), phase.taps.data(),
                 static_cast<int>(phase.taps.size()), 2 * count, to);
        for (int m = 0; k > 1 && m < count; ++m) {
            const auto pixel = 2 * static_cast<std::size_t>(m * k + p);
            out_[pixel] = phaseOut_[2 * static_cast<std::size_t>(m)];
            out_[pixel + 1] = phaseOut_[2 * static_cast<std::size_t>(m) + 1];
        }
    }
    return out_.data();
}

}  // namespace sonopilot::sim::detail
