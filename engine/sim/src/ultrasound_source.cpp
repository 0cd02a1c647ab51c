#include "sonopilot/sim/ultrasound_source.hpp"

#include <cmath>

#include "sonopilot/core/errors.hpp"

namespace sonopilot::sim {
SimUltrasoundSource::SimUltrasoundSource(Subject subject, double fps, ProbeSpec spec, Clock* clock)
    : subject_(std::move(subject)),
      fps_(fps > 0.0 ? fps : 20.0),
      preset_(spec),
      renderer_(spec),
      pose_(probeOverCca(subject_, 0.0, 0.0)),
      clock_(clock) {}

devices::ReadResult SimUltrasoundSource::next() {
    devices::ReadResult r;
    r.frame.index = index_++;
    r.frame.tS = clock_ != nullptr ? clock_->nowS() : static_cast<double>(r.frame.index) / fps_;
    r.frame.origin = "sim:" + subject_.id;
    if (patient_) {
        if (auto pose = patient_->poseFeed().take()) {
            pose_ = *pose;
        }
    }
    const auto& f = renderer_.render(subject_, pose_, r.frame.tS);
    // The frame's ground truth, all of it, but not its pixels: held here they would make the renderer draw
    // every frame into fresh ones (it reuses its pixels only when no one else holds them).
    last_ = f;
    last_.grey.release();
    last_.envelope.release();
    r.frame.grey = f.grey;  // shared: the renderer draws the next frame into fresh pixels while this is held
    r.status = devices::ReadStatus::Ok;
    return r;
}

std::vector<double> SimUltrasoundSource::frequenciesMhz() const {
    const ProbeSpec& p = renderer_.spec();
    return {p.frequencyMhz, 0.5 * (p.frequencyMhz + p.minFrequencyMhz), p.minFrequencyMhz};
}

bool SimUltrasoundSource::setImaging(const devices::ImagingSettings& settings) {
    if (!std::isfinite(settings.gainDb) || !std::isfinite(settings.tgcDbPerCm) ||
        (settings.frequencyMhz && !std::isfinite(*settings.frequencyMhz)) ||
        (settings.depthMm && !std::isfinite(*settings.depthMm))) {
        throw UsageError("imaging settings must be finite");
    }
    const double f = settings.frequencyMhz.value_or(renderer_.spec().frequencyMhz);
    const double depth = settings.depthMm.value_or(preset_.depthMm);
    if (!renderer_.spec().inBand(f) || depth < ProbeSpec::kMinDepthMm || depth > ProbeSpec::kMaxDepthMm) {
        return false;  // outside the probe's band or the scanner's depths: it refuses them
    }
    if (depth != renderer_.spec().depthMm) {
        ProbeSpec spec = renderer_.spec();
        spec.depthMm = depth;  // the frame keeps its pixels: they grow with the depth
        renderer_ = BModeRenderer(spec);
    }
    imaging_ = settings;
    renderer_.setReceiveGain(settings.gainDb, settings.tgcDbPerCm);
    renderer_.setFrequency(f);
    return true;
}

devices::DeviceStatus SimUltrasoundSource::probe(const std::string& subjectPath) {
    devices::DeviceStatus status{.role = "ultrasound", .backend = "sim"};
    try {
        const Subject s = subjectPath.empty() ? Subject{} : loadSubjects(subjectPath).front();
        status.state = devices::DeviceState::Ready;
        status.detail =
            "virtual patient '" + s.id + "'" + (subjectPath.empty() ? " (built-in)" : " from " + subjectPath);
    } catch (const std::exception& e) {
        status.state = devices::DeviceState::Unavailable;
        status.detail = e.what();
    }
    return status;
}

}  // namespace sonopilot::sim
