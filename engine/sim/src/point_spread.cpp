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

void PointSpread::configure(std::vector<float> axial, std::vector<float> lateral, int beams, int samples) {
    const auto oddAndShorter = [](const std::vector<float>& k, int side) {
        return k.size() % 2 == 1 && static_cast<int>(k.size() / 2) < side;
    };
    if (!oddAndShorter(axial, samples) || !oddAndShorter(lateral, beams)) {
        throw UsageError("the point-spread kernels must be odd and their halves shorter than the image");
    }
    axial_ = std::move(axial);
    lateral_ = std::move(lateral);
    beams_ = beams;
    samples_ = samples;
    padded_.assign(2 * static_cast<std::size_t>(samples_ + 2 * axialHalf()), 0.0F);
    line_.assign(2 * static_cast<std::size_t>(samples_), 0.0F);
    image_.assign(rowStride() * static_cast<std::size_t>(samples_), 0.0F);
    out_.assign(2 * static_cast<std::size_t>(beams_), 0.0F);
}

void PointSpread::checkBeam(int beam) const {
    if (beam < 0 || beam >= beams_) {
        throw UsageError("a beam outside the point-spread function's field");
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
    float* to = image_.data() + 2 * static_cast<std::size_t>(lateralHalf() + beam);
    const std::size_t stride = rowStride();
    for (int v = 0; v < samples_; ++v) {
        std::memcpy(to + stride * static_cast<std::size_t>(v), line_.data() + 2 * v, 2 * sizeof(float));
    }
}

const float* PointSpread::row(int row) {
    if (row < 0 || row >= samples_) {
        throw UsageError("an image row outside the point-spread function's field");
    }
    const int half = lateralHalf();
    float* line = image_.data() + rowStride() * static_cast<std::size_t>(row);
    reflectBorders(line + 2 * half, beams_, half);  // in place: each row has room for its borders
    convolve(line, lateral_.data(), static_cast<int>(lateral_.size()), 2 * beams_, out_.data());
    return out_.data();
}

}  // namespace sonopilot::sim::detail
