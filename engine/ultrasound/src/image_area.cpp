// Finding the ultrasound image area inside a frame-grabber capture.
//
// A capture carries the scanner's text, depth scale, caliper marks and logos around (and over) the image.
// Text and marks are sparse strokes on black; the image is dense speckle. So the area is the longest run of
// columns in which a large fraction of pixels is above the background and textured, then, within those
// columns, the rows from the first tall block of dense rows to the last (text comes in short blocks between
// empty rows). The background level comes from the frame's own histogram, so the detection does not depend on
// the scanner's gain or black level. Rows are sampled every 2nd pixel: the area is a large rectangle.

#include "internal.hpp"

namespace sonopilot::ultrasound::detail {
namespace {

constexpr int kSample = 4;  // rows (columns) sampled for the column (row) counts

// Longest run of indices where counts[i] >= need, bridging gaps of up to maxGap.
std::pair<int, int> longestRun(const std::vector<int>& counts, int need, int maxGap) {
    int bestStart = -1;
    int bestEnd = -1;
    int start = -1;
    int lastGood = -1;
    const int n = static_cast<int>(counts.size());
    for (int i = 0; i <= n; ++i) {
        const bool good = i < n && counts[static_cast<std::size_t>(i)] >= need;
        if (good) {
            if (start < 0 || i - lastGood - 1 > maxGap) {
                start = i;
            }
            lastGood = i;
            if (lastGood - start > bestEnd - bestStart) {
                bestStart = start;
                bestEnd = lastGood;
            }
        }
    }
    return {bestStart, bestEnd};
}

}  // namespace

ImageArea detectImageArea(const cv::Mat& grey, const AnalysisParams& params, AreaWorkspace& ws) {
    const int w = grey.cols;
    const int h = grey.rows;
    ImageArea area{.rect = cv::Rect(0, 0, w, h), .source = AreaSource::WholeFrame, .found = false};

    ws.histogram.fill(0);
    int total = 0;
    for (int y = 0; y < h; y += kSample) {
        const unsigned char* row = grey.ptr<unsigned char>(y);
        for (int x = 0; x < w; x += kSample) {
            ++ws.histogram[row[x]];
            ++total;
        }
    }
    // Background: the 10th percentile (captures are framed in black); content: the 80th.
    const int background = histogramPercentile(ws.histogram, total, 0.10);
    const int content = histogramPercentile(ws.histogram, total, 0.80);
    ws.noiseFloor = background + 3;
    if (content - background < 6) {
        return area;  // blank or saturated: nothing to find
    }
    const auto floor = static_cast<unsigned char>(std::min(ws.noiseFloor, 254));
    // Image content is bright and textured: flat grey panels (a scanner's header background) have no texture,
    // and text is textured only along its strokes.
    const int texture = std::max(3, (content - background) / 12);
    const auto tex = static_cast<unsigned char>(std::min(texture, 255));
    const auto textured = [floor, tex](const unsigned char* row, int x) {
        const unsigned char a = row[x];
        const unsigned char b = row[x + 2];
        const auto diff = static_cast<unsigned char>(a > b ? a - b : b - a);
        return static_cast<int>(a > floor) & static_cast<int>(diff >= tex);
    };

    constexpr int kRowStep = 4 * kSample;  // dense columns are dense on any rows; 30 of 480 rows are plenty
    const int sampledRows = (h + kRowStep - 1) / kRowStep;
    ws.columnCounts16.assign(static_cast<std::size_t>(w), 0);
    for (int y = 0; y < h; y += kRowStep) {
        const unsigned char* row = grey.ptr<unsigned char>(y);
        std::uint16_t* counts = ws.columnCounts16.data();
        for (int x = 0; x + 2 < w; ++x) {  // branch-free, so the compiler vectorises it
            counts[x] = static_cast<std::uint16_t>(counts[x] + textured(row, x));
        }
    }
    ws.columnCounts.assign(ws.columnCounts16.begin(), ws.columnCounts16.end());
    // Smooth across +-8 columns: single dark columns (a caliper, a shadow) must not split the area.
    ws.rowCounts.assign(ws.columnCounts.begin(), ws.columnCounts.end());  // scratch copy, reset below
    for (int x = 0, acc = 0; x < w + 8; ++x) {
        acc += x < w ? ws.rowCounts[static_cast<std::size_t>(x)] : 0;
        acc -= x >= 17 ? ws.rowCounts[static_cast<std::size_t>(x - 17)] : 0;
        if (x >= 8) {
            ws.columnCounts[static_cast<std::size_t>(x - 8)] = acc / 17;
        }
    }
    const auto [x0, x1] = longestRun(
        ws.columnCounts, static_cast<int>(params.areaColumnFraction * sampledRows), std::max(2, w / 100));
    if (x0 < 0 || x1 - x0 + 1 < w / 4) {
        return area;
    }
    // Row counts are computed lazily: only the rows the edge scans below visit (from the top and the bottom).
    ws.rowCounts.assign(static_cast<std::size_t>(h), -1);
    // Rows: blocks of non-empty rows. Header and footer text come in short blocks (one or two text lines)
    // separated by empty rows; the image is the first tall block from the top to the last from the bottom.
    const int sampledCols = (x1 - x0) / kSample + 1;
    const auto need = static_cast<int>(params.areaRowFraction * sampledCols);
    const int empty = std::max(1, sampledCols / 30);
    const int tallBlock = std::max(4, h / 25);
    const auto rowCount = [&](int y) {
        int& count = ws.rowCounts[static_cast<std::size_t>(y)];
        if (count < 0) {
            const unsigned char* row = grey.ptr<unsigned char>(y);
            const int end = std::min(x1 + 1, w - 2);
            int all = 0;
            for (int x = x0; x < end; ++x) {  // contiguous and branch-free: vectorised
                all += textured(row, x);
            }
            count = all / kSample;  // in units of the sampled columns the thresholds count
        }
        return count;
    };
    // Scans blocks from `from` in direction `dir`; returns the first dense row of the first tall block.
    const auto edge = [&](int from, int dir) {
        int y = from;
        while (y >= 0 && y < h) {
            while (y >= 0 && y < h && rowCount(y) < empty) {
                y += dir;
            }
            int dense = 0;
            int firstDense = -1;
            int z = y;
            for (; z >= 0 && z < h && rowCount(z) >= empty; z += dir) {
                if (rowCount(z) >= need) {
                    ++dense;
                    firstDense = firstDense < 0 ? z : firstDense;
                    if (dense >= tallBlock) {
                        return firstDense;  // tall enough: no need to read the rest of the block
                    }
                }
            }
            y = z;
        }
        return -1;
    };
    const int y0 = edge(0, 1);
    const int y1 = edge(h - 1, -1);
    if (y0 < 0 || y1 < 0 || y1 - y0 + 1 < h / 4) {
        return area;
    }
    area.rect = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
    area.source = AreaSource::Auto;
    area.found = true;
    return area;
}

}  // namespace sonopilot::ultrasound::detail
