#include "synthetic_bmode.hpp"

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace sonopilot::testing {
namespace {

constexpr float kTissue = 0.30F;
constexpr float kLumen = 0.02F;
constexpr float kIntima = 0.75F;
constexpr float kMedia = 0.12F;
constexpr float kAdventitia = 1.0F;

// Echogenicity across one wall, by distance d (mm) from the lumen edge outward. Without the intima (the plane
// off the artery's axis) the layers blur into one echo: no intima line and no dark media between.
float wallProfile(double d, double imt, bool intima) {
    if (d < 0.0) {
        return kLumen;
    }
    if (!intima) {
        return d < imt + 0.8 ? 0.7F * kAdventitia : kTissue;
    }
    if (d < 0.22) {
        return kIntima;
    }
    if (d < imt) {
        return kMedia;
    }
    if (d < imt + 0.8) {
        return kAdventitia;
    }
    return kTissue;
}

}  // namespace

SyntheticFrame makeFrame(const SyntheticSpec& spec) {
    const int w = spec.size.width;
    const int h = spec.size.height;
    const double s = spec.spacingMm;
    cv::Mat echo(h, w, CV_32FC1, cv::Scalar(kTissue));
    SyntheticFrame out;
    const double cy = spec.depthMm / s;
    const double r = 0.5 * spec.diameterMm / s;
    out.farLiY = cy + r;
    out.farMaY = cy + r + spec.imtMm / s;
    out.nearLiY = cy - r;
    for (int y = 0; y < h; ++y) {
        auto* row = echo.ptr<float>(y);
        for (int x = 0; x < w; ++x) {
            float e = kTissue;
            // Superficial layers: skin line and a muscle band with striations.
            if (y < 0.8 / s) {
                e = 0.8F;
            } else if (y > 3.0 / s && y < 7.0 / s) {
                e = 0.22F + 0.15F * static_cast<float>((y % 9) < 2);
            }
            switch (spec.vessel) {
                case Vessel::None:
                    break;
                case Vessel::Longitudinal: {
                    const double d = std::abs(y - cy) - r;  // px beyond the lumen edge, either wall
                    e = d < 0 ? kLumen
                              : (d * s < spec.imtMm + 0.8 ? wallProfile(d * s, spec.imtMm, spec.intima) : e);
                    break;
                }
                case Vessel::Transverse:
                case Vessel::Oval:
                case Vessel::DarkGap: {
                    const double ax =
                        spec.vessel == Vessel::Oval ? 2.8 : (spec.vessel == Vessel::DarkGap ? 3.5 : 1.0);
                    const double dx = (x - spec.centreXFraction * w) / ax;
                    const double rr = std::hypot(dx, y - cy);
                    const double d = rr - r;
                    if (d < 0) {
                        e = kLumen;
                    } else if (spec.vessel != Vessel::DarkGap && d * s < spec.imtMm + 0.8) {
                        e = wallProfile(d * s, spec.imtMm, spec.intima);
                    }
                    break;
                }
            }
            if (spec.ijvAbove) {
                const double jc = cy - r - spec.ijvGapMm / s - 1.6 / s;  // its lumen that far above
                const double jr = 1.6 / s;
                const double d = std::abs(y - jc) - jr;
                if (d < 0) {
                    e = kLumen;
                } else if (d * s < 0.3) {
                    e = 0.55F;  // a vein's thin wall
                }
            }
            row[x] = e * static_cast<float>(std::max(0.2, 1.0 - spec.falloffPerMm * y * s));
        }
    }
    // Fully developed speckle: the amplitude of a circular Gaussian (Rayleigh), mean 1; correlated over about
    // a resolution cell by the point-spread function below.
    cv::RNG rng(spec.seed);
    cv::Mat re(h, w, CV_32FC1);
    cv::Mat im(h, w, CV_32FC1);
    rng.fill(re, cv::RNG::NORMAL, 0.0, 1.0);
    rng.fill(im, cv::RNG::NORMAL, 0.0, 1.0);
    cv::Mat field;
    cv::GaussianBlur(echo.mul(re), re, cv::Size(0, 0), 1.6, 0.7);
    cv::GaussianBlur(echo.mul(im), im, cv::Size(0, 0), 1.6, 0.7);
    cv::magnitude(re, im, field);
    cv::Mat smooth;
    cv::GaussianBlur(echo, smooth, cv::Size(0, 0), 1.6, 0.7);
    const double fieldMean = cv::mean(field)[0] / std::max(1e-6, cv::mean(smooth)[0]);
    cv::Mat amplitude = (1.0 - spec.speckle) * smooth + (spec.speckle / fieldMean) * field;
    if (spec.noContact) {
        amplitude = cv::Mat(h, w, CV_32FC1, cv::Scalar(0.0));
    }
    for (int x = 0; x < w; ++x) {
        const bool air = x < spec.leftDarkFraction * w || x >= (1.0 - spec.rightDarkFraction) * w;
        if (air) {
            amplitude.col(x).setTo(0.0);
        }
    }
    // Probe noise, then gain and 8-bit clipping as the scanner's display would.
    cv::Mat noise(h, w, CV_32FC1);
    rng.fill(noise, cv::RNG::UNIFORM, 0.0, 0.012);
    amplitude += noise;
    amplitude.convertTo(out.grey, CV_8UC1, 170.0 * spec.gain);
    return out;
}

}  // namespace sonopilot::testing
