#pragma once
// What every B-mode source offers the engine, real or simulated (PLUS-style: replay and simulation are
// sources like any other, chosen in config and told apart only by name).

#include <optional>
#include <string_view>

#include "sonopilot/devices/ultrasound_frame.hpp"

namespace sonopilot::devices {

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
};

}  // namespace sonopilot::devices
