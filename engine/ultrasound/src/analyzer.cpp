#include "sonopilot/ultrasound/analyzer.hpp"

#include "internal.hpp"

namespace sonopilot::ultrasound {

namespace detail {
struct Workspace {
    AreaWorkspace area;
    CcaWorkspace cca;
    WallWorkspace wall;
    ContactWorkspace contact;
};
}  // namespace detail

BModeAnalyzer::BModeAnalyzer(AnalysisParams params)
    : params_(params), ws_(std::make_unique<detail::Workspace>()) {}
BModeAnalyzer::~BModeAnalyzer() = default;
BModeAnalyzer::BModeAnalyzer(BModeAnalyzer&&) noexcept = default;
BModeAnalyzer& BModeAnalyzer::operator=(BModeAnalyzer&&) noexcept = default;

void BModeAnalyzer::setFixedArea(std::optional<cv::Rect> area) {
    fixedArea_ = area;
}

void BModeAnalyzer::resetStream() {
    ws_->contact.havePrevious = false;
}

const FrameAnalysis& BModeAnalyzer::analyze(const cv::Mat& grey, std::optional<double> spacingMm) {
    FrameAnalysis& r = result_;
    r.ok = false;
    r.error = nullptr;
    r.cca.cca = false;
    r.cca.reason = nullptr;
    if (grey.empty() || grey.dims != 2) {
        r.error = "empty frame";
        return r;
    }
    if (grey.type() != CV_8UC1) {
        r.error = "frame is not 8-bit single-channel grey";
        return r;
    }
    if (grey.cols < 16 || grey.rows < 16) {
        r.error = "frame smaller than 16x16";
        return r;
    }
    if (spacingMm && !(std::isfinite(*spacingMm) && *spacingMm > 0.0)) {
        r.error = "pixel spacing must be a positive number";
        return r;
    }

    r.area = detail::detectImageArea(grey, params_, ws_->area);  // also finds the noise floor
    if (fixedArea_) {
        const cv::Rect clipped = *fixedArea_ & cv::Rect(0, 0, grey.cols, grey.rows);
        if (clipped.width < 16 || clipped.height < 16) {
            r.error = "fixed image area lies outside the frame";
            return r;
        }
        r.area = ImageArea{.rect = clipped, .source = AreaSource::Fixed, .found = true};
    }
    detail::Geometry g;
    g.roi = grey(r.area.rect);
    g.offset = r.area.rect.tl();
    g.spacingKnown = spacingMm.has_value();
    g.spacingMm = spacingMm.value_or(params_.assumedDepthMm / r.area.rect.height);
    r.spacingMm = g.spacingMm;
    r.spacingKnown = g.spacingKnown;

    detail::detectContact(g, params_, std::max(ws_->area.noiseFloor, noiseGrey_), ws_->contact, r.contact,
                          r.partialContact);
    if (auto& c = ws_->cca; c.noiseByRow.size() != static_cast<std::size_t>(g.roi.rows) ||
                            c.noiseOfRows != noise_ || c.noiseRowsSpacingMm != g.spacingMm) {
        c.noiseByRow.resize(static_cast<std::size_t>(g.roi.rows));
        for (int y = 0; y < g.roi.rows; ++y) {
            c.noiseByRow[static_cast<std::size_t>(y)] =
                static_cast<float>(noise_.meanGreyAt(y * g.spacingMm));
        }
        c.noiseOfRows = noise_;
        c.noiseRowsSpacingMm = g.spacingMm;
    }
    detail::detectCca(g, params_, followDepthMm_, avoidDepthMm_, ws_->cca, r.cca);
    if (r.cca.cca && g.spacingKnown) {
        r.cca.diameterMm = r.cca.diameterPx * g.spacingMm;
    }
    if (layersWanted_ != WallLayersWanted::None) {
        detail::detectWall(g, params_, ws_->cca, r.cca, true, ws_->wall, r.farWall);
    } else {
        detail::clearLayers(r.farWall);
    }
    if (layersWanted_ == WallLayersWanted::FarAndNear) {
        detail::detectWall(g, params_, ws_->cca, r.cca, false, ws_->wall, r.nearWall);
    } else {
        detail::clearLayers(r.nearWall);
    }
    r.ok = true;
    return r;
}

std::optional<double> compressibility(const CcaResult& before, const CcaResult& after) {
    if (!before.cca || !after.cca || before.diameterPx <= 0.0) {
        return std::nullopt;
    }
    return (before.diameterPx - after.diameterPx) / before.diameterPx;
}

}  // namespace sonopilot::ultrasound
