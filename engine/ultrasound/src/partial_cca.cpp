#include "sonopilot/ultrasound/partial_cca.hpp"

#include <algorithm>
#include <cmath>

namespace sonopilot::ultrasound {

PartialCcaTracker::PartialCcaTracker(double minLocusFraction, int maxMissedFrames)
    : minLocusFraction_(minLocusFraction), maxMissedFrames_(maxMissedFrames) {}

void PartialCcaTracker::reset() {
    tracks_.fill(Track{});
    result_ = PartialCcaResult{};
}

const PartialCcaResult& PartialCcaTracker::update(const FrameAnalysis& frame) {
    result_.zones = 0;
    for (auto& t : tracks_) {
        t.missed += t.live ? 1 : 0;
    }
    if (frame.ok) {
        const auto w = static_cast<float>(frame.area.rect.width);
        const auto h = static_cast<float>(frame.area.rect.height);
        for (const auto& c : frame.cca.candidates) {
            // Small vessel-like zones: too short for a longitudinal section, but with echogenic walls.
            const bool small = !c.longitudinal && c.columns >= 2 && c.wallRatio > 1.5 &&
                               c.diameterPx * frame.spacingMm >= 2.0 &&
                               c.diameterPx * frame.spacingMm <= 14.0 &&
                               static_cast<float>(c.columns) < 0.5F * w / 10.0F;
            if (!small) {
                continue;
            }
            ++result_.zones;
            // The nearest live track within a plausible jump between frames, else a new track.
            Track* match = nullptr;
            float bestDistance = 0.0F;
            for (auto& t : tracks_) {
                if (!t.live || t.missed == 0) {
                    continue;  // a track takes one zone per frame
                }
                const float dx = std::abs(c.centre.x - t.last.x);
                const float dy = std::abs(c.centre.y - t.last.y);
                if (dx <= 0.15F * w && dy <= 0.08F * h && (match == nullptr || dx + dy < bestDistance)) {
                    match = &t;
                    bestDistance = dx + dy;
                }
            }
            if (match == nullptr) {
                auto free =
                    std::find_if(tracks_.begin(), tracks_.end(), [](const Track& t) { return !t.live; });
                if (free == tracks_.end()) {
                    continue;
                }
                *free = Track{
                    .last = c.centre, .minX = c.centre.x, .maxX = c.centre.x, .missed = 0, .live = true};
                continue;
            }
            match->last = c.centre;
            match->minX = std::min(match->minX, c.centre.x);
            match->maxX = std::max(match->maxX, c.centre.x);
            match->missed = 0;
        }
    }
    result_.locusWidthPx = 0.0;
    for (auto& t : tracks_) {
        if (t.live && t.missed > maxMissedFrames_) {
            t.live = false;
        }
        if (t.live) {
            result_.locusWidthPx = std::max(result_.locusWidthPx, static_cast<double>(t.maxX - t.minX));
        }
    }
    result_.locusWidthMm.reset();
    if (frame.ok && frame.spacingKnown) {
        result_.locusWidthMm = result_.locusWidthPx * frame.spacingMm;
    }
    result_.partialCca =
        frame.ok && result_.locusWidthPx >= minLocusFraction_ * static_cast<double>(frame.area.rect.width);
    return result_;
}

}  // namespace sonopilot::ultrasound
