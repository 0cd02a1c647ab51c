#include "sonopilot/ultrasound/overlay.hpp"

#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace sonopilot::ultrasound {
namespace {

void drawLine(cv::Mat& img, const Polyline& line, const cv::Scalar& colour) {
    for (std::size_t i = 0; i < line.size(); ++i) {
        cv::circle(img, line[i], 2, colour, cv::FILLED, cv::LINE_AA);
        if (i > 0) {
            cv::line(img, line[i - 1], line[i], colour, 1, cv::LINE_AA);
        }
    }
}

}  // namespace

cv::Mat renderOverlay(const cv::Mat& grey, const FrameAnalysis& a) {
    cv::Mat img;
    if (grey.type() == CV_8UC1) {
        cv::cvtColor(grey, img, cv::COLOR_GRAY2BGR);
    } else {
        img = cv::Mat(std::max(grey.rows, 64), std::max(grey.cols, 320), CV_8UC3, cv::Scalar::all(0));
    }
    if (!a.ok) {
        cv::putText(img, a.error != nullptr ? a.error : "not analysed", {8, 24}, cv::FONT_HERSHEY_SIMPLEX,
                    0.6, {0, 0, 255}, 1, cv::LINE_AA);
        return img;
    }
    cv::rectangle(img, a.area.rect, {0, 255, 255}, 1);
    drawLine(img, a.cca.nearWall, {0, 200, 0});
    drawLine(img, a.cca.farWall, {0, 200, 0});
    drawLine(img, a.farWall.li, {0, 0, 255});
    drawLine(img, a.farWall.ma, {255, 80, 0});
    drawLine(img, a.nearWall.li, {255, 0, 255});
    drawLine(img, a.nearWall.ma, {255, 255, 0});
    char text[160];
    if (a.cca.cca) {
        std::snprintf(
            text, sizeof(text), "CCA %s  penalty %d/%d  score %d  IMT %s", a.cca.clear ? "clear" : "unclear",
            a.cca.penalty, a.cca.totalColumns, a.farWall.intimaScore,
            a.farWall.imtPx ? (std::to_string(*a.farWall.imtPx).substr(0, 4) + " px").c_str() : "-");
    } else {
        std::snprintf(text, sizeof(text), "no CCA: %s", a.cca.reason != nullptr ? a.cca.reason : "-");
    }
    cv::putText(img, text, {a.area.rect.x + 4, a.area.rect.y + a.area.rect.height - 8},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 255, 255}, 1, cv::LINE_AA);
    return img;
}

}  // namespace sonopilot::ultrasound
