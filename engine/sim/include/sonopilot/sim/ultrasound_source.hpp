#pragma once
// The virtual patient as a B-mode source: the same interface as a frame grabber or a replay folder, so the
// engine cannot tell it from hardware except by its name ("sim"). Frames come at `fps` of simulated time,
// rendered at the probe pose last set (by the robot plant through followRobot, or a test); until one is set,
// the probe rests on the skin over the CCA. Not thread-safe: the runtime's acquisition stage owns it.

#include <memory>
#include <string>

#include "sonopilot/core/clock.hpp"
#include "sonopilot/devices/device_status.hpp"
#include "sonopilot/devices/ultrasound_source.hpp"
#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/bmode.hpp"
#include "sonopilot/sim/virtual_patient.hpp"

namespace sonopilot::sim {

class SimUltrasoundSource final : public devices::UltrasoundSource {
public:
    /// With a clock, each frame is stamped with the clock's time when it is taken (the runtime's virtual or
    /// steady clock); without one, frame k is stamped k / fps.
    explicit SimUltrasoundSource(Subject subject, double fps = 20.0, ProbeSpec spec = {},
                                 Clock* clock = nullptr);

    void setProbePose(const ProbePose& pose) { pose_ = pose; }
    /// Images from wherever the robot plant puts the probe: each frame takes the newest pose the patient's
    /// coupling published (from the control thread) before rendering.
    void followRobot(std::shared_ptr<VirtualPatient> patient) { patient_ = std::move(patient); }
    [[nodiscard]] std::string_view backend() const override { return "sim"; }
    [[nodiscard]] devices::ReadResult next() override;
    [[nodiscard]] std::optional<double> spacingMm() const override { return renderer_.spec().pixelMm(); }
    /// The virtual scanner takes gain, TGC and frequency, as a research scanner's interface does.
    [[nodiscard]] bool takesImagingSettings() const override { return true; }
    /// The preset, the band's middle and its bottom (ProbeSpec): 13, 10.25 and 7.5 MHz by default.
    [[nodiscard]] std::vector<double> frequenciesMhz() const override;
    [[nodiscard]] bool setImaging(const devices::ImagingSettings& settings) override;
    [[nodiscard]] const devices::ImagingSettings& imaging() const noexcept { return imaging_; }
    /// The last rendered frame's ground truth (plane offset, CCA depth, indentation, contact, image area);
    /// its pixels went with next() and are not kept here.
    [[nodiscard]] const RenderedFrame& lastFrame() const noexcept { return last_; }

    /// The status the self-check reports for the subject file in config ("" is the built-in default subject).
    [[nodiscard]] static devices::DeviceStatus probe(const std::string& subjectPath);

private:
    Subject subject_;
    double fps_;
    ProbeSpec preset_;  ///< the probe as constructed: its depth is the preset's
    BModeRenderer renderer_;
    ProbePose pose_;
    std::shared_ptr<VirtualPatient> patient_;
    RenderedFrame last_;
    devices::ImagingSettings imaging_;
    std::uint64_t index_ = 0;
    Clock* clock_;  // not owned
};

}  // namespace sonopilot::sim
