#include "sonopilot/sim/bmode.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "sonopilot/core/errors.hpp"

namespace sonopilot::sim {
namespace {

// Echogenicity: relative scattering amplitude of each tissue (blood is nearly anechoic at 13 MHz, the
// adventitia the brightest soft tissue). Calibrated so the lumen-to-wall contrast falls in the range measured
// on the real images (tests/unit/test_sim_bmode.cpp measures both).
constexpr float kSkin = 0.8F;
constexpr float kFat = 0.12F;
constexpr float kMuscle = 0.22F;
constexpr float kDeep = 0.20F;
constexpr float kBlood = 0.016F;
constexpr float kIntima = 0.03F;  // off axis the intima and media are nearly as dark as blood: the LI line is
constexpr float kMedia = 0.03F;   // the specular echo, seen only where the interface faces the beam
constexpr float kAdventitia = 1.0F;
constexpr float kVeinWall = 0.40F;
constexpr float kThyroid = 0.45F;
constexpr float kGap = 0.02F;
constexpr float kCartilage = 0.6F;
// Specular echoes (coherent, no speckle): the CCA's lumen-intima and media-adventitia interfaces, air and
// bone.
constexpr float kSpecularLi = 1.5F;
constexpr float kSpecularMa = 2.0F;
constexpr float kAirInterface = 4.0F;
constexpr float kBoneSurface = 4.0F;
constexpr float kShadow = 0.03F;  // what is left behind air or bone (reverberation)
// 3 degrees: a smooth interface reflects back into the array only while it faces the beam within about the
// diffraction angle of the elevation aperture (lambda / D = 0.12 mm / 4 mm, some 2 degrees); so the double
// line shows only within about 0.4 mm of the artery's axis, as the seed paper reports.
constexpr double kSpecularWidthRad = 0.0524;
constexpr double kDeformationDepthMm = 12.0;  // the probe's indentation decays with this depth into tissue
constexpr double kRigidMarginMm = 0.5;        // beyond the artery's adventitia, tissue moving with it
constexpr double kTgcDbCmMhz = 0.65;     // TGC as a sonographer sets it: the middle of the attenuation range
constexpr double kWhiteAmplitude = 3.0;  // envelope shown as white
constexpr double kDisplayGamma = 1.8;    // the scanner's grey map over the log-compressed range
constexpr double kScattererCellMm = 0.07;
// Soft tissue's diffuse backscatter amplitude grows as f^0.6 (intensity as f^1.0-1.5 in the 2-15 MHz band,
// Duck 1990): echogenicities are the preset's, scaled by (f / f_preset)^0.6 at another frequency.
constexpr double kBackscatterExponent = 0.6;
constexpr double kInvStriationMm = 1.0 / 0.9;  // the muscle's striations: one per 0.9 mm of depth
constexpr double kNegligibleExponent = 30.0;   // exp(-30) = 1e-13: a specular echo that small is left out
constexpr std::size_t kNoiseEntries = std::size_t{1} << 16U;  // electronic noise table, complex values

inline std::uint64_t mix(std::uint64_t x) {
    x ^= x >> 33U;
    x *= 0xFF51AFD7ED558CCDULL;
    x ^= x >> 33U;
    x *= 0xC4CEB9FE1A85EC53ULL;
    x ^= x >> 33U;
    return x;
}

// A complex scatterer from 32 bits of a hash: real and imaginary parts uniform with unit variance. The
// point-spread function sums many of them, so the field it gives is complex Gaussian (and its envelope
// Rayleigh) all the same.
constexpr float kUniformScale = 1.7320508F / 32768.0F;  // sqrt(3) / 2^15: uniform in [-sqrt 3, sqrt 3)
inline float uniformPart(std::uint32_t bits16) {
    return static_cast<float>(static_cast<std::int32_t>(bits16) - 32768) * kUniformScale;
}

// Offsets the scaled coordinates so that truncation is floor() (cells within +-2^20 of the origin).
constexpr double kCellOffset = 1048576.0;

// The scatterer of the cell that sample depth d of a pixel column lies in: the column's cells run from
// cellOrigin along cellStep (offset by kCellOffset), and each is a hash of its indices (so speckle moves with
// the tissue). 32-bit integer arithmetic and no branches, so that the loops below vectorise.
inline std::uint32_t cellHash(const double* cellOrigin, const double* cellStep, double d,
                              std::uint32_t seed) {
    const auto ix = static_cast<std::uint32_t>(static_cast<std::int32_t>(cellOrigin[0] + cellStep[0] * d));
    const auto iy = static_cast<std::uint32_t>(static_cast<std::int32_t>(cellOrigin[1] + cellStep[1] * d));
    const auto iz = static_cast<std::uint32_t>(static_cast<std::int32_t>(cellOrigin[2] + cellStep[2] * d));
    std::uint32_t x = seed ^ (ix * 0x9E3779B1U) ^ (iy * 0x85EBCA77U) ^ (iz * 0xC2B2AE3DU);
    x ^= x >> 16U;  // murmur3's finaliser: every input bit reaches every output bit
    x *= 0x85EBCA6BU;
    x ^= x >> 13U;
    x *= 0xC2B2AE35U;
    x ^= x >> 16U;
    return x;
}

// The scattering field along one beam line from the scatterers of its own pixel column: at sample v,
// weight * amp[v] * scatterer + spec[v] (the coherent echo adds to the real part). Built for AVX2 as well
// where the CPU has it (the renderer spends much of its time here). It writes the field rather than add to
// a cleared one: that pass made `bench sim` 6-12% slower.
__attribute__((target_clones("avx2", "default"))) void scatterBeam(const double* depth, const float* amp,
                                                                   const float* spec, float weight, int n,
                                                                   const double* cellOrigin,
                                                                   const double* cellStep, std::uint32_t seed,
                                                                   float* out) {
    for (int v = 0; v < n; ++v) {
        const std::uint32_t x = cellHash(cellOrigin, cellStep, depth[v], seed);
        const float a = amp[v] * weight;
        out[2 * v] = a * uniformPart(x & 0xFFFFU) + spec[v];
        out[2 * v + 1] = a * uniformPart(x >> 16U);
    }
}

// ...and the scatterers of another pixel column the line stands for, added: weight * amp[v] * scatterer.
__attribute__((target_clones("avx2", "default"))) void addScatterers(const double* depth, const float* amp,
                                                                     float weight, int n,
                                                                     const double* cellOrigin,
                                                                     const double* cellStep,
                                                                     std::uint32_t seed, float* out) {
    for (int v = 0; v < n; ++v) {
        const std::uint32_t x = cellHash(cellOrigin, cellStep, depth[v], seed);
        const float a = amp[v] * weight;
        out[2 * v] += a * uniformPart(x & 0xFFFFU);
        out[2 * v + 1] += a * uniformPart(x >> 16U);
    }
}

// One image row's envelope: |field + noiseLevel * noise| over n pixels (complex values interleaved).
__attribute__((target_clones("avx2", "default"))) void envelopeRow(const float* field, const float* noise,
                                                                   float noiseLevel, int n, float* envelope) {
    for (int i = 0; i < n; ++i) {
        const float re = field[2 * i] + noiseLevel * noise[2 * i];
        const float im = field[2 * i + 1] + noiseLevel * noise[2 * i + 1];
        envelope[i] = std::sqrt(re * re + im * im);
    }
}

// One image row's grey levels from its envelope: the log-compression table indexed by each float's top 17
// bits (the envelope is never negative, so they fit an int), clamped to the table's range. 32-bit table
// entries, so that AVX2 can gather them (the byte-wise loop was a tenth of the renderer's time).
__attribute__((target_clones("avx2", "default"))) void greyRow(const float* __restrict envelope,
                                                               const std::int32_t* __restrict lut,
                                                               std::int32_t first, std::int32_t last, int n,
                                                               unsigned char* __restrict grey) {
    for (int i = 0; i < n; ++i) {
        const std::int32_t index = std::bit_cast<std::int32_t>(envelope[i]) >> 15;
        grey[i] = static_cast<unsigned char>(lut[std::clamp(index, first, last) - first]);
    }
}

// The diffuse echo's variance at a pixel with a beam line every k columns (render() interpolates each
// column's scatterers onto the two lines beside it) over its variance with a line on every column, averaged
// over the pixels between two lines: below 1 by the interpolation's smoothing, second order in the spacing
// over the beam's width (2% at the preset's 2 columns). `lateral` is the lateral kernel in pixels.
double interpolatedVariance(const std::vector<float>& lateral, int k) {
    if (k == 1) {
        return 1.0;
    }
    const int half = static_cast<int>(lateral.size() / 2);
    const auto beam = [&](int offset) {  // the kernel at a pixel offset, 0 past its ends
        return std::abs(offset) <= half
                   ? static_cast<double>(lateral[static_cast<std::size_t>(half + offset)])
                   : 0.0;
    };
    double plain = 0.0;
    for (const float g : lateral) {
        plain += static_cast<double>(g) * g;
    }
    double interpolated = 0.0;
    for (int pixel = 0; pixel < k; ++pixel) {
        for (int column = pixel - half - k; column <= pixel + half + k; ++column) {
            double weight = 0.0;  // of this column's scatterer at the pixel: through every line it reaches
            for (int line = (column - k) / k - 1; line * k <= column + k; ++line) {
                const int fromLine = column - line * k;
                if (std::abs(fromLine) < k) {
                    weight += k * beam(pixel - line * k) * (k - std::abs(fromLine)) / (k * k);
                }
            }
            interpolated += weight * weight;
        }
    }
    return interpolated / k / plain;
}

inline std::uint64_t xorshift(std::uint64_t& state) {
    state ^= state << 13U;
    state ^= state >> 7U;
    state ^= state << 17U;
    return state;
}

// A smooth periodic profile in [0, 1] (a cheap stand-in for a cosine): the muscle's striations.
inline float striation(double x) {
    const double f = x - std::floor(x);
    const double tri = 2.0 * std::abs(f - 0.5);
    return static_cast<float>(tri * tri * (3.0 - 2.0 * tri));
}

inline double eval(const Quadric::Line& l, double t) {
    return (l.a * t + l.b) * t + l.c;
}

// Each sample's undeformed depth along a beam line: depth[v] = row[v] - indentation * decay[v] (tissue
// moves along the beam as the probe presses it). Built for AVX2 as well.
__attribute__((target_clones("avx2", "default"))) void undeformedDepths(const double* __restrict row,
                                                                        const float* __restrict decay,
                                                                        double indentation, int n,
                                                                        double* __restrict depth) {
    for (int v = 0; v < n; ++v) {
        depth[v] = row[v] - indentation * decay[v];
    }
}

// Samples from..to of plain tissue (echo `tissue`, no specular echo), scaled by shadow, gain[i] and the
// diffuse backscatter. Built for AVX2 as well.
__attribute__((target_clones("avx2", "default"))) void tissueRun(const float* __restrict gain, int from,
                                                                 int to, float tissue, float shadow,
                                                                 float diffuse, float* __restrict amp,
                                                                 float* __restrict spec) {
    for (int i = from; i < to; ++i) {
        amp[i] = shadow * gain[i] * tissue * diffuse;
        spec[i] = 0.0F;
    }
}

// The squared radii from the artery's axis where its layers end: lumen, intima, media, adventitia.
struct ArteryLayers {
    double lumen2;
    double intima2;
    double media2;
    double adventitia2;
};

// The diffuse echo at squared radius r2 from the artery's axis: its layer's, or `tissue` outside it.
inline float arteryEcho(double r2, const ArteryLayers& layers, float tissue) {
    return r2 < layers.lumen2        ? kBlood
           : r2 < layers.intima2     ? kIntima
           : r2 < layers.media2      ? kMedia
           : r2 < layers.adventitia2 ? kAdventitia
                                     : tissue;
}

// Samples from..to of a beam line near the artery (no air or bone there): each sample's layer by its squared
// radius rc2 from the axis (kept for the specular echoes), its echo scaled by shadow, gain[i] and the diffuse
// backscatter. Built for AVX2 as well (compares and selects: the same results).
__attribute__((target_clones("avx2", "default"))) void arteryRun(
    const double* __restrict depth, const float* __restrict gain, int from, int to, Quadric::Line ccaLine,
    ArteryLayers layers, float tissue, float shadow, float diffuse, float* __restrict amp,
    double* __restrict rc2) {
    for (int i = from; i < to; ++i) {
        const double r2 = eval(ccaLine, depth[i]);
        amp[i] = shadow * gain[i] * arteryEcho(r2, layers, tissue) * diffuse;
        rc2[i] = r2;
    }
}

// Samples from..to of a beam line in the sternocleidomastoid: its fascicles, striations parallel to the skin
// (at the radius sqrt(q) from the neck's axis, q along the line), each sample's echo scaled by shadow,
// gain[i] and the diffuse backscatter.
// Built for AVX2 as well, where the square root and the floor vectorise (to the same results: GCC in ISO C++
// mode, -std=c++20, contracts nothing into fused multiply-adds, and both are exact).
__attribute__((target_clones("avx2", "default"))) void muscleRun(const double* __restrict depth,
                                                                 const float* __restrict gain, int from,
                                                                 int to, Quadric::Line neckLine, float shadow,
                                                                 float diffuse, float* __restrict amp,
                                                                 float* __restrict spec) {
    for (int i = from; i < to; ++i) {
        const float m =
            kMuscle * (0.4F + 1.2F * striation(std::sqrt(eval(neckLine, depth[i])) * kInvStriationMm));
        amp[i] = shadow * gain[i] * m * diffuse;
        spec[i] = 0.0F;
    }
}

// The depths along a beam line where a quadric is below `level`: an interval, since q is convex along a line.
struct Interval {
    double lo = 0.0;
    double hi = -1.0;  // empty by default
    [[nodiscard]] bool contains(double t) const { return t > lo && t < hi; }
};

Interval below(const Quadric::Line& l, double level) {
    constexpr double kInf = 1e30;
    const double c = l.c - level;
    if (l.a < 1e-12) {  // the beam runs along the quadric's open axis: q is linear in depth
        if (std::abs(l.b) < 1e-12) {
            return c < 0.0 ? Interval{-kInf, kInf} : Interval{};
        }
        const double t0 = -c / l.b;
        return l.b > 0.0 ? Interval{-kInf, t0} : Interval{t0, kInf};
    }
    const double disc = l.b * l.b - 4.0 * l.a * c;
    if (disc <= 0.0) {
        return {};
    }
    const double root = std::sqrt(disc);
    return {(-l.b - root) / (2.0 * l.a), (-l.b + root) / (2.0 * l.a)};
}

// The regions a beam line can cross, as bits of a mask.
enum Region : std::size_t {
    rInNeck,
    rBelowSkin,
    rBelowFat,
    rBelowMuscle,
    rInBone,
    rNearCca,
    rIjvOuter,
    rIjvLumen,
    rThyroid,
    rTracheaOuter,
    rTracheaAir,
    rFirstGap,
};
constexpr std::size_t kMaxGaps = kMaxConfounders;
constexpr std::size_t kRegions = rFirstGap + kMaxGaps;

struct Boundary {
    double t = 0.0;
    std::size_t region = 0;
};

// What a run of samples between two boundaries is made of: a base echogenicity, and which per-sample work it
// needs (the muscle's striations, the CCA's layers and specular echoes, a shadowing surface).
struct Segment {
    float amp = 0.0F;
    bool muscle = false;
    bool nearCca = false;
    bool air = false;
    bool bone = false;
};

Segment describeSegment(std::uint32_t inside) {
    const auto in = [inside](std::size_t region) { return (inside & (1U << region)) != 0U; };
    Segment s;
    if (!in(rInNeck)) {
        return s;  // gel or air outside the skin: anechoic
    }
    if (!in(rBelowSkin)) {
        s.amp = kSkin;
    } else if (!in(rBelowFat)) {
        s.amp = kFat;
    } else if (!in(rBelowMuscle)) {
        s.muscle = true;
    } else {
        s.amp = kDeep;
    }
    // Later structures lie over earlier ones.
    if (in(rThyroid)) {
        s.amp = kThyroid;
        s.muscle = false;
    }
    if (in(rTracheaOuter)) {
        s.air = in(rTracheaAir);
        s.amp = s.air ? 0.0F : kCartilage;
        s.muscle = false;
    }
    for (std::size_t k = rFirstGap; k < kRegions; ++k) {
        if (in(k)) {
            s.amp = kGap;
            s.muscle = false;
        }
    }
    if (in(rIjvOuter)) {
        s.amp = in(rIjvLumen) ? kBlood : kVeinWall;
        s.muscle = false;
    }
    s.nearCca = in(rNearCca);
    s.muscle = s.muscle && !s.nearCca;
    s.bone = in(rInBone);
    return s;
}

}  // namespace

bool RenderedFrame::showsCcaAt(double depthMm) const {
    constexpr double kPlaneWithinMm = 2.0;  // beyond this the plane misses most of a 6-8 mm lumen
    constexpr double kDepthWithinMm = 2.0;
    return planeOffsetMm < kPlaneWithinMm && std::isfinite(ccaDepthMm) &&
           std::abs(depthMm - ccaDepthMm) < std::max(kDepthWithinMm, ccaLumenRadiusMm);
}

BModeRenderer::BModeRenderer(ProbeSpec spec) : spec_(spec), frequencyMhz_(spec.frequencyMhz) {
    if (!(spec_.frequencyMhz > 0.0) || !(spec_.minFrequencyMhz > 0.0) ||
        spec_.minFrequencyMhz > spec_.frequencyMhz) {
        throw UsageError("the probe's band must run from a positive minimum frequency up to its preset");
    }
    setFrequency(spec_.frequencyMhz);
    // Log compression and grey map in one table indexed by a float's top 17 bits (exponent and 8 mantissa
    // bits): monotonic for positive floats, about 0.03 dB a step. Only the indices between the bottom of the
    // dynamic range and white are kept (some 2,600 ints, which stay in the L1 cache); the rest are 0 or 255.
    const auto lutIndex = [](double value) {
        return std::bit_cast<std::int32_t>(static_cast<float>(value)) >> 15;
    };
    lutFirst_ = lutIndex(kWhiteAmplitude * std::pow(10.0, -spec_.dynamicRangeDb / 20.0));
    lutLast_ = lutIndex(kWhiteAmplitude) + 1;
    logLut_.resize(static_cast<std::size_t>(lutLast_ - lutFirst_ + 1));
    for (std::int32_t i = lutFirst_; i <= lutLast_; ++i) {
        const auto value = std::bit_cast<float>(i << 15);
        const double db = value > 0.0F ? 20.0 * std::log10(value / kWhiteAmplitude) : -1e9;
        const double n = std::clamp((db + spec_.dynamicRangeDb) / spec_.dynamicRangeDb, 0.0, 1.0);
        logLut_[static_cast<std::size_t>(i - lutFirst_)] =
            static_cast<std::int32_t>(std::lround(255.0 * std::pow(n, kDisplayGamma)));
    }
    // Complex noise, uniform parts of unit variance, with room for a whole row after any start.
    noise_.resize(2 * (kNoiseEntries + static_cast<std::size_t>(spec_.width)));
    std::uint64_t state = 0x9E3779B97F4A7C15ULL;
    for (float& n : noise_) {
        n = uniformPart(static_cast<std::uint32_t>(xorshift(state) >> 48U));
    }
}

void BModeRenderer::setFrequency(double frequencyMhz) {
    if (!spec_.inBand(frequencyMhz)) {
        throw UsageError("transmit frequency outside the probe's band");
    }
    frequencyMhz_ = frequencyMhz;
    // The point-spread function's Gaussians (FWHM = the resolutions, which grow with the wavelength), cut at
    // two standard deviations (96% of the energy): along the beam (the transposed field's rows) and across
    // it. Each keeps the preset's energy (its sum grows as the root of its widening): speckle's level, the
    // root of the scatterers' energy the cell sums (Wagner 1983), and the peak echo of a flat interface (the
    // lateral sum's gain over the axial peak's loss) then stay the preset's; what changes is their grain and
    // the tissue's backscatter.
    const double stretch = spec_.frequencyMhz / frequencyMhz;
    const auto gaussian = [scale = std::sqrt(stretch)](double sigmaPx) {
        const int half = std::max(1, static_cast<int>(std::ceil(2.0 * sigmaPx)));
        const cv::Mat k = cv::getGaussianKernel(2 * half + 1, sigmaPx, CV_32F) * scale;
        return std::vector<float>(k.begin<float>(), k.end<float>());
    };
    std::vector<float> lateral = gaussian(stretch * spec_.lateralResolutionMm / (2.355 * spec_.pixelMm()));
    // Beam lines some columns apart: their interpolation smooths the diffuse echo a little, which the
    // tissue's echo makes up for, so that speckle's level stays the same.
    const double smoothing = interpolatedVariance(lateral, spec_.pixelsPerLine());
    psf_.configure(gaussian(stretch * spec_.axialResolutionMm / (2.355 * spec_.pixelMm())),
                   std::move(lateral), spec_.imageColumns(), spec_.height, spec_.pixelsPerLine());
    diffuseScale_ = static_cast<float>(std::pow(frequencyMhz / spec_.frequencyMhz, kBackscatterExponent) /
                                       std::sqrt(smoothing));
}

const RenderedFrame& BModeRenderer::render(const Subject& s, const ProbePose& pose, double tS) {
    const cv::Rect area = spec_.imageArea();
    const int w = area.width;
    const int h = spec_.height;
    const double dx = spec_.pixelMm();
    const double dz = spec_.pixelMm();
    if (frame_.grey.rows != h || frame_.grey.cols != spec_.width) {
        // The frame outside the image area is the scanner's black; every frame writes only the area.
        frame_.grey = cv::Mat::zeros(h, spec_.width, CV_8UC1);
        frame_.envelope = cv::Mat::zeros(h, spec_.width, CV_32FC1);
    } else if (frame_.grey.u != nullptr && CV_XADD(&frame_.grey.u->refcount, 0) > 1) {  // an atomic read
        // The last frame's pixels left with a caller that still holds them: render into fresh ones (a new
        // cv::Mat: assigning cv::Mat::zeros would write into the shared pixels).
        frame_.grey = cv::Mat(h, spec_.width, CV_8UC1, cv::Scalar(0));
    } else {
        // Reused: the bands beside the image area black again, whatever a caller drew there.
        frame_.grey.colRange(0, area.x).setTo(0);
        frame_.grey.colRange(area.x + w, spec_.width).setTo(0);
    }
    beamDepth_.resize(static_cast<std::size_t>(h));
    beamAmp_.resize(static_cast<std::size_t>(h));
    beamSpec_.resize(static_cast<std::size_t>(h));
    beamRc2_.resize(static_cast<std::size_t>(h));
    frame_.imageArea = area;

    const Eigen::Isometry3d& t = pose.patientFromProbe;
    const Eigen::Vector3d xAxis = t.linear().col(0);
    const Eigen::Vector3d yAxis = t.linear().col(1);
    const Eigen::Vector3d zAxis = t.linear().col(2);
    const Eigen::Vector3d faceCentre = t.translation();

    // The skin does not depend on indentation; the vessels under the face do.
    const Anatomy skin = anatomyAt(s, tS, 0.0);
    frame_.indentationMm = std::max(0.0, skinDepthMm(skin, faceCentre));
    const Anatomy a = anatomyAt(s, tS, frame_.indentationMm);
    {
        const Eigen::Vector3d u = a.ccaAxis.normalized();
        const Eigen::Vector3d onBeam = faceCentre + zAxis * (a.ccaCentre - faceCentre).dot(zAxis);
        const Eigen::Vector3d nearest = a.ccaCentre + u * (onBeam - a.ccaCentre).dot(u);
        frame_.axisAcrossMm = yAxis.dot(nearest - faceCentre);
        frame_.planeOffsetMm = std::abs(frame_.axisAcrossMm);
        frame_.planeAngleRad = std::asin(std::min(1.0, std::abs(yAxis.dot(u))));
    }

    // Per row: depth, round-trip attenuation less TGC, gain, and the indentation's decay. The pressurised
    // artery does not squash with the soft tissue around it: over its depth span the tissue moves rigidly
    // (the decay holds its value from the span's top), so that the artery's own compression stays the
    // anatomy's (ccaCompressedDiameterMm, a few percent); below it the decay resumes. The span is found on
    // the centre beam, in image depth, by a few fixed-point steps of d = d_undeformed + indentation e^(-d/D).
    rowGain_.resize(static_cast<std::size_t>(h) * 2U);
    const double alphaNp = (s.attenuationDbCmMhz - kTgcDbCmMhz) * std::log(10.0) / 20.0;
    const double gain = std::pow(10.0, s.gainDb / 20.0);
    const double rOuterMm = a.ccaLumenRadiusMm + a.imtMm + a.adventitiaMm + kRigidMarginMm;
    // Where the centre beam passes the artery's axis (undeformed depth below the face).
    const Eigen::Vector3d axisDir = a.ccaAxis.normalized();
    const Eigen::Vector3d beamPerp = zAxis - zAxis.dot(axisDir) * axisDir;
    const double beamDot = zAxis.dot(beamPerp);
    const double ccaTopMm =
        beamDot > 1e-6 ? (a.ccaCentre - faceCentre).dot(beamPerp) / beamDot - rOuterMm : -1.0;
    double rigidFromMm = std::numeric_limits<double>::infinity();
    if (ccaTopMm + frame_.indentationMm > 0.0) {  // below the undeformed skin (the face is ind below it)
        rigidFromMm = ccaTopMm;
        for (int k = 0; k < 6; ++k) {
            rigidFromMm = ccaTopMm + frame_.indentationMm * std::exp(-rigidFromMm / kDeformationDepthMm);
        }
    }
    const double rigidSpanMm = 2.0 * rOuterMm;
    frame_.ccaLumenRadiusMm = a.ccaLumenRadiusMm;
    frame_.ccaDepthMm = beamDot <= 1e-6              ? std::numeric_limits<double>::quiet_NaN()
                        : std::isfinite(rigidFromMm) ? rigidFromMm + rOuterMm
                                                     : ccaTopMm + rOuterMm;
    receiveGain_.resize(static_cast<std::size_t>(h));
    rowDepth_.resize(static_cast<std::size_t>(h));
    for (int v = 0; v < h; ++v) {
        const double d = (v + 0.5) * dz;
        rowDepth_[static_cast<std::size_t>(v)] = d;
        const double receive = std::pow(10.0, (receiveGainDb_ + receiveTgcDbPerCm_ * d / 10.0) / 20.0);
        receiveGain_[static_cast<std::size_t>(v)] = static_cast<float>(receive);
        rowGain_[static_cast<std::size_t>(v)] =
            static_cast<float>(receive * gain * std::exp(-alphaNp * 2.0 * (d / 10.0) * frequencyMhz_));
        const double decayDepth = d < rigidFromMm ? d : std::max(rigidFromMm, d - rigidSpanMm);
        rowGain_[static_cast<std::size_t>(h + v)] =
            static_cast<float>(std::exp(-decayDepth / kDeformationDepthMm));
    }

    const double r = a.neckRadiusMm;
    const double rSkin2 = std::pow(r - a.skinMm, 2);
    const double rFat2 = std::pow(r - a.skinMm - a.fatMm, 2);
    const double rMuscle2 = std::pow(r - a.skinMm - a.fatMm - a.muscleMm, 2);
    const double rBone2 = std::pow(std::max(1.0, r - a.boneDepthMm), 2);
    const double rL = a.ccaLumenRadiusMm;
    const double rI = rL + 0.1;
    const double rMa = rL + a.imtMm;
    const double rOut = rMa + a.adventitiaMm;
    const ArteryLayers layers{rL * rL, rI * rI, rMa * rMa, rOut * rOut};
    const double invSpecularWidth = 1.0 / (0.6 * dz);
    // The squared radii of the interfaces' specular bands (|rho - r| < 3 widths), each widened by 1% of its
    // half-width: a sample outside both cannot pass the exact test on rho, whatever the rounding.
    const double bandHalfMm = 1.01 * 3.0 / invSpecularWidth;
    const auto bandOf = [bandHalfMm](double radius) {
        return std::array<double, 2>{std::pow(std::max(0.0, radius - bandHalfMm), 2),
                                     std::pow(radius + bandHalfMm, 2)};
    };
    const std::array<double, 2> liBand = bandOf(rL);
    const std::array<double, 2> maBand = bandOf(rMa);
    const auto nearInterface = [&liBand, &maBand](double rc2) {
        return (rc2 > liBand[0] && rc2 < liBand[1]) || (rc2 > maBand[0] && rc2 < maBand[1]);
    };
    const Quadric neck = tube(a.neckAxisPoint, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 1.0, 1.0);
    const Quadric cca = tube(a.ccaCentre, a.ccaAxis, Eigen::Vector3d::UnitX(), 1.0, 1.0);
    const Eigen::Vector3d u = a.ccaAxis.normalized();
    const Eigen::Vector3d zPerp = zAxis - zAxis.dot(u) * u;
    const double ijvWall2 = std::pow(1.0 + a.ijvWallMm / 2.0, 2);
    const double trachealWall2 = std::pow(1.0 + a.tracheaWallMm / 9.0, 2);
    const std::size_t gaps = a.gaps.size();  // at most kMaxConfounders: the subject file is checked
    std::array<Boundary, 2 * kRegions> boundaries{};
    const double invCell = 1.0 / kScattererCellMm;
    // The scatterers sit in the tissue: their cells are laid out in the neck at rest, so that the speckle
    // moves with the neck's motion (breathing, a head turn, a swallow) as the vessels do.
    const Eigen::Isometry3d restFromPatient = neckMotionAt(s, tS).inverse();
    const Eigen::Vector3d restX = restFromPatient.linear() * xAxis;
    const Eigen::Vector3d restZ = restFromPatient.linear() * zAxis;
    const auto seed = static_cast<std::uint32_t>(mix(s.seed + 0x5EEDULL));
    const float diffuse = diffuseScale_;  // the tissue's echogenicity at the transmit frequency

    int contactLines = 0;
    const int lines = psf_.lines();
    const int perLine = spec_.pixelsPerLine();
    // A pixel column's share of the line `column` columns from it: linear interpolation's, the next line
    // taking the rest (see the scatterers below).
    const auto columnWeight = [perLine](int column) {
        return static_cast<float>(perLine - std::abs(column)) / static_cast<float>(perLine * perLine);
    };
    for (int line = 0; line < lines; ++line) {
        const double lateral = (line * perLine + 0.5 - 0.5 * w) * dx;  // the line's pixel column
        const Eigen::Vector3d face = faceCentre + xAxis * lateral;
        const double faceDepth = skinDepthMm(skin, face);
        if (faceDepth < -spec_.gelMm) {  // air under this element: nothing but the probe's own noise
            psf_.clearBeam(line);
            continue;
        }
        ++contactLines;
        const double indentation = std::max(0.0, faceDepth);
        // Where along this beam each structure lies: intervals of the undeformed depth, found once per line.
        const auto neckLine = neck.alongLine(face, zAxis);
        const auto ccaLine = cca.alongLine(face, zAxis);
        const auto ijvLine = a.ijv.alongLine(face, zAxis);
        const auto tracheaLine = a.trachea.alongLine(face, zAxis);  // q < 1 inside the air column
        std::array<Interval, kRegions> regions{};
        regions[rInNeck] = below(neckLine, r * r);
        regions[rBelowSkin] = below(neckLine, rSkin2);
        regions[rBelowFat] = below(neckLine, rFat2);
        regions[rBelowMuscle] = below(neckLine, rMuscle2);
        regions[rInBone] = below(neckLine, rBone2);
        regions[rNearCca] = below(ccaLine, (rOut + 0.5) * (rOut + 0.5));
        regions[rIjvOuter] = below(ijvLine, ijvWall2);
        regions[rIjvLumen] = below(ijvLine, 1.0);
        regions[rThyroid] = below(a.thyroid.alongLine(face, zAxis), 1.0);
        regions[rTracheaOuter] = below(tracheaLine, trachealWall2);
        regions[rTracheaAir] = below(tracheaLine, 1.0);
        for (std::size_t k = 0; k < gaps; ++k) {
            regions[rFirstGap + k] = below(a.gaps[k].alongLine(face, zAxis), 1.0);
        }
        // Their end-points in depth order: walking down the beam, the set of regions containing the sample
        // changes only there (the undeformed depth grows with the row).
        std::size_t events = 0;
        for (std::size_t k = 0; k < kRegions; ++k) {
            if (regions[k].hi > regions[k].lo) {
                boundaries[events++] = Boundary{regions[k].lo, k};
                boundaries[events++] = Boundary{regions[k].hi, k};
            }
        }
        std::sort(boundaries.begin(), boundaries.begin() + static_cast<std::ptrdiff_t>(events),
                  [](const Boundary& x, const Boundary& y) { return x.t < y.t; });
        const double dp0 = 0.5 * dz - indentation * rowGain_[static_cast<std::size_t>(h)];
        std::uint32_t inside = 0;
        for (std::size_t k = 0; k < kRegions; ++k) {
            inside |= regions[k].contains(dp0) ? (1U << k) : 0U;
        }
        std::size_t next = 0;
        while (next < events && boundaries[next].t <= dp0) {
            ++next;
        }
        Segment segment = describeSegment(inside);
        const double g0 = (face - a.ccaCentre).dot(zPerp);
        const double g1 = zAxis.dot(zPerp);
        // Specular echoes of the artery's two interfaces at squared radius rc2 and depth dp, strongest where
        // they face the beam; 0 away from both (most samples near the artery: no square root for them).
        const auto specularEcho = [&](double rc2, double dp) {
            if (!nearInterface(rc2)) {
                return 0.0F;
            }
            const double rho = std::sqrt(rc2);
            const double li = (rho - rL) * invSpecularWidth;
            const double ma = (rho - rMa) * invSpecularWidth;
            if (std::abs(li) >= 3.0 && std::abs(ma) >= 3.0) {
                return 0.0F;
            }
            const double cosTheta = std::min(1.0, std::abs(g0 + dp * g1) / std::max(1e-6, rho));
            const double away = 2.0 * (1.0 - cosTheta) / (kSpecularWidthRad * kSpecularWidthRad);
            if (away >= kNegligibleExponent) {  // the interface faces away: no echo
                return 0.0F;
            }
            const double echo = (std::abs(li) < 3.0 ? kSpecularLi * std::exp(-li * li) : 0.0) +
                                (std::abs(ma) < 3.0 ? kSpecularMa * std::exp(-ma * ma) : 0.0);
            return static_cast<float>(std::exp(-away) * echo);
        };
        float shadow = 1.0F;
        bool inAir = false;
        bool inBone = false;
        // Where each sample's tissue was before the probe pressed it (tissue moves along the beam).
        const float* decay = rowGain_.data() + h;
        undeformedDepths(rowDepth_.data(), decay, indentation, h, beamDepth_.data());
        // Runs of samples between boundaries share a tissue; plain tissue, muscle, the artery and bone have
        // loops of their own, and the rarer mixes (air or bone with the artery) the general loop below.
        int v = 0;
        while (v < h) {
            // The undeformed depth grows strictly with the row (the decay never grows), so the run ends at
            // the first sample at or past the next boundary.
            const double nextT = next < events ? boundaries[next].t : std::numeric_limits<double>::infinity();
            const int end = static_cast<int>(
                std::lower_bound(beamDepth_.begin() + v, beamDepth_.begin() + h, nextT) - beamDepth_.begin());
            const float* gainAt = rowGain_.data();
            if (!segment.muscle && !segment.nearCca && !segment.air && !segment.bone) {
                tissueRun(gainAt, v, end, segment.amp, shadow, diffuse, beamAmp_.data(), beamSpec_.data());
            } else if (segment.muscle &&
                       !segment.bone) {  // describeSegment: no muscle near the CCA or in air
                muscleRun(beamDepth_.data(), gainAt, v, end, neckLine, shadow, diffuse, beamAmp_.data(),
                          beamSpec_.data());
            } else if (segment.nearCca && !segment.air && !segment.bone) {
                // Near the artery: the layers in one pass, then the specular echoes, which most samples lack.
                arteryRun(beamDepth_.data(), gainAt, v, end, ccaLine, layers, segment.amp, shadow, diffuse,
                          beamAmp_.data(), beamRc2_.data());
                for (int i = v; i < end; ++i) {
                    const auto k = static_cast<std::size_t>(i);
                    beamSpec_[k] = shadow * gainAt[i] * specularEcho(beamRc2_[k], beamDepth_[k]);
                }
            } else if (segment.bone && !segment.nearCca && !segment.air) {
                // Bone, down to the image's foot in a deep image: its surface's echo on the first sample, the
                // shadow behind it (as the loop below does, without its per-sample tests).
                int i = v;
                if (i < end && !inBone) {
                    const float level = shadow * gainAt[i];
                    beamAmp_[static_cast<std::size_t>(i)] = level * kDeep * diffuse;
                    beamSpec_[static_cast<std::size_t>(i)] = level * kBoneSurface;
                    inBone = true;
                    shadow = kShadow;
                    ++i;
                }
                tissueRun(gainAt, i, end, kDeep, shadow, diffuse, beamAmp_.data(), beamSpec_.data());
            } else {
                for (int i = v; i < end; ++i) {
                    const double dp = beamDepth_[static_cast<std::size_t>(i)];
                    float amp = segment.amp;  // muscle here is under bone, whose echo replaces it
                    float spec = 0.0F;
                    if (segment.air && !inAir) {
                        spec += kAirInterface;
                        inAir = true;
                    }
                    if (segment.nearCca) {
                        const double rc2 = eval(ccaLine, dp);
                        amp = arteryEcho(rc2, layers, amp);
                        spec += specularEcho(rc2, dp);
                    }
                    if (segment.bone) {
                        if (!inBone) {
                            spec += kBoneSurface;
                            inBone = true;
                        }
                        amp = kDeep;
                    }
                    const float level = shadow * gainAt[i];
                    beamAmp_[static_cast<std::size_t>(i)] = level * amp * diffuse;
                    beamSpec_[static_cast<std::size_t>(i)] = level * spec;
                    if (inAir || inBone) {
                        shadow = kShadow;  // behind the air's or the bone's surface
                    }
                }
            }
            if (end < h) {  // a boundary: the tissue changes
                while (next < events && beamDepth_[static_cast<std::size_t>(end)] >= boundaries[next].t) {
                    inside ^= 1U << boundaries[next].region;
                    ++next;
                }
                segment = describeSegment(inside);
            }
            v = end;
        }
        // The scatterers of every pixel column within a line's spacing, each column's weighed by its distance
        // from the line (linear interpolation's share of it: the next line takes the rest), with the tissue's
        // echo the line's: the field between the lines is the one a line on every column gave, to the
        // blur's second order, and it moves with the tissue as that did (with only the line's own columns,
        // speckle decorrelated as the probe slid by a pixel; test_sim_bmode compares the two).
        const std::array<double, 3> cellStep{restZ.x() * invCell, restZ.y() * invCell, restZ.z() * invCell};
        const Eigen::Vector3d restFace = restFromPatient * face;
        const auto cellOrigin = [&](int column) {
            const Eigen::Vector3d at = restFace + restX * (column * dx);
            return std::array<double, 3>{at.x() * invCell + kCellOffset, at.y() * invCell + kCellOffset,
                                         at.z() * invCell + kCellOffset};
        };
        scatterBeam(beamDepth_.data(), beamAmp_.data(), beamSpec_.data(), columnWeight(0), h,
                    cellOrigin(0).data(), cellStep.data(), seed, psf_.beamField());
        for (int column = 1 - perLine; column < perLine; ++column) {
            if (column != 0) {
                addScatterers(beamDepth_.data(), beamAmp_.data(), columnWeight(column), h,
                              cellOrigin(column).data(), cellStep.data(), seed, psf_.beamField());
            }
        }
        psf_.takeBeam(line);  // the axial pulse, while the beam is in the cache
    }
    frame_.contactFraction = static_cast<double>(contactLines) / lines;
    // The lateral beam a row at a time, then the envelope with the probe's electronic noise (fresh every
    // frame: each row starts at a random place in the noise table), then log compression.
    std::uint64_t noiseState = mix(static_cast<std::uint64_t>(std::llround(tS * 1e4)) + s.seed) | 1U;
    const float noise = static_cast<float>(kWhiteAmplitude * std::pow(10.0, -spec_.dynamicRangeDb / 20.0));
    for (int v = 0; v < h; ++v) {
        const std::size_t start = (xorshift(noiseState) >> 16U) % kNoiseEntries;
        auto* env = frame_.envelope.ptr<float>(v) + area.x;
        envelopeRow(psf_.row(v), noise_.data() + 2 * start, noise * receiveGain_[static_cast<std::size_t>(v)],
                    w, env);
        greyRow(env, logLut_.data(), lutFirst_, lutLast_, w, frame_.grey.ptr<unsigned char>(v) + area.x);
    }
    return frame_;
}

}  // namespace sonopilot::sim
