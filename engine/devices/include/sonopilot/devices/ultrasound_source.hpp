#pragma once
// What every B-mode source offers the engine, real or simulated (PLUS-style: replay and simulation are
// sources like any other, chosen in config and told apart only by name).

#include <optional>
#include <string_view>
#include <vector>

#include "sonopilot/devices/ultrasound_frame.hpp"

namespace sonopilot::devices {

/// Imaging settings the engine may set on a scanner that takes them (as PLUS's imaging parameters do for
/// research scanners), on top of the scanner's own preset: an overall receive gain and a
/// time-gain-compensation slope, which amplify the receiver's noise with the echoes and so cannot show what
/// lies below the noise; and the transmit centre frequency, a lower one of which reaches deeper (attenuation
/// is proportional to it) at a coarser resolution.
struct ImagingSettings {
    double gainDb = 0.0;      ///< added to the preset's gain, dB
    double tgcDbPerCm = 0.0;  ///< added to the preset's TGC, dB per cm of depth
    /// Transmit centre frequency, MHz; none: the preset's (the first of frequenciesMhz()).
    std::optional<double> frequencyMhz;
    /// Imaging depth, mm (the image's height); none: the preset's.
    std::optional<double> depthMm;
};

class UltrasoundSource {
public:
    UltrasoundSource() = default;
    UltrasoundSource(const UltrasoundSource&) = delete;
    UltrasoundSource& operator=(const UltrasoundSource&) = delete;
    UltrasoundSource(UltrasoundSource&&) = delete;
    UltrasoundSource& operator=(UltrasoundSource&&) = delete;
    virtual ~UltrasoundSource() = default;

    /// The name used in config (`devices.ultrasound.source`).
    [[nodiscard]] virtual std::string_view backend() const = 0;
    /// The next frame: Ok with an 8-bit grey frame, Corrupt with the reason (the stream goes on), or
    /// EndOfStream.
    [[nodiscard]] virtual ReadResult next() = 0;
    /// Pixel spacing of the frames in mm, where the source knows it.
    [[nodiscard]] virtual std::optional<double> spacingMm() const = 0;
    /// Whether the engine can set gain and TGC (a scanner's research interface can; a frame grabber or a
    /// replay cannot, and its images are analysed at whatever gain they have).
    [[nodiscard]] virtual bool takesImagingSettings() const { return false; }
    /// The transmit frequencies the engine may choose in ImagingSettings, MHz, the preset's first and then
    /// downwards (a scanner's resolution, general and penetration presets); empty where it cannot choose.
    [[nodiscard]] virtual std::vector<double> frequenciesMhz() const { return {}; }
    /// Applies from the next frame on; false where the source does not take settings, or not this frequency
    /// (nothing changes).
    [[nodiscard]] virtual bool setImaging(const ImagingSettings& /*settings*/) { return false; }
};

}  // namespace sonopilot::devices
