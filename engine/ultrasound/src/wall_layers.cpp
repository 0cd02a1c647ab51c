// Lumen-intima (LI) and media-adventitia (MA) interfaces of one wall, and the paper's intima score (eq. 3).
//
// Within a band around the wall contour, the image is smoothed along the wall (a 0.3 mm half-width horizontal
// box, 3 rows vertically: interfaces are near-horizontal lines and speckle is not), and the positive gradient
// from the lumen outward is taken on every pixel column. On each column the largest local maximum, and the
// largest other one between minImt and maxImt from it and at least secondPeakFraction as strong, are the
// candidates (the paper's "largest and second largest"). Candidates continue across neighbouring columns when
// their rows differ by 0 or 1; those in chains of at least minContinuousPx pixels count towards the score. On
// a column with two counted candidates the one nearer the lumen is LI and the other MA; with one, it is LI
// (the first bright edge beyond the lumen, as clinicians trace it).
//
// Note: eq. 3 as printed writes the near-wall gradient as I(y+1) - I(y) and the far-wall one as I(y-1) -
// I(y), which with y growing downwards points into the lumen. The text says "from inside towards outside of
// the CCA"; that is what is implemented: increasing brightness away from the lumen.

#include <opencv2/core.hpp>

#include "internal.hpp"

namespace sonopilot::ultrasound::detail {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Contour y at every pixel column between the first and last sampled point, by linear interpolation.
void interpolate(const Polyline& contour, cv::Point offset, int xa, int xb, std::vector<float>& base) {
    base.assign(static_cast<std::size_t>(xb - xa + 1), kNaN);
    std::size_t k = 0;
    for (int x = xa; x <= xb; ++x) {
        const auto fx = static_cast<float>(x + offset.x);
        while (k + 1 < contour.size() && contour[k + 1].x < fx) {
            ++k;
        }
        const auto& a = contour[k];
        const auto& b = contour[std::min(k + 1, contour.size() - 1)];
        const float t = b.x > a.x ? std::clamp((fx - a.x) / (b.x - a.x), 0.0F, 1.0F) : 0.0F;
        base[static_cast<std::size_t>(x - xa)] = a.y + t * (b.y - a.y) - static_cast<float>(offset.y);
    }
}

// sums[i] += sign * row[i]: one whole transposed row (a pixel column of the band), vectorised.
void addRow(const unsigned char* __restrict row, int n, int* __restrict sums, int sign) {
    for (int i = 0; i < n; ++i) {
        sums[i] += sign * row[i];
    }
}

float refine(const int* g, int y) {
    const auto a = static_cast<float>(g[y - 1]);
    const auto b = static_cast<float>(g[y]);
    const auto c = static_cast<float>(g[y + 1]);
    const float d = a - 2.0F * b + c;
    return d < 0.0F ? static_cast<float>(y) + std::clamp(0.5F * (a - c) / d, -0.5F, 0.5F)
                    : static_cast<float>(y);
}

}  // namespace

void clearLayers(WallLayers& out) {
    out.li.clear();
    out.ma.clear();
    out.intimaScore = 0;
    out.doubleLineScore = 0;
    out.imtPx.reset();
    out.imtMm.reset();
}

void detectWall(const Geometry& g, const AnalysisParams& params, const CcaWorkspace& cca,
                const CcaResult& result, bool farWall, WallWorkspace& ws, WallLayers& out) {
    clearLayers(out);
    const Polyline& contour = farWall ? result.farWall : result.nearWall;
    if (!result.cca || contour.size() < 2) {
        return;
    }
    const cv::Mat& roi = g.roi;
    const int xa = std::max(0, static_cast<int>(contour.front().x) - g.offset.x);
    const int xb = std::min(roi.cols - 1, static_cast<int>(contour.back().x) - g.offset.x);
    const int width = xb - xa + 1;
    interpolate(contour, g.offset, xa, xb, ws.base);

    const int inner = g.px(params.wallSearchAboveMm);
    const int outer = g.px(params.wallSearchBeyondMm);
    const int dir = farWall ? 1 : -1;  // outward from the lumen
    // Rows the band can touch, with one row of margin for the vertical smoothing and the gradient.
    float lo = 1e9F;
    float hi = -1e9F;
    for (const float b : ws.base) {
        lo = std::min(lo, b);
        hi = std::max(hi, b);
    }
    const int rowA = std::max(0, static_cast<int>(lo) - (farWall ? inner : outer) - 3);
    const int rowB = std::min(roi.rows - 1, static_cast<int>(hi) + (farWall ? outer : inner) + 3);
    const int rows = rowB - rowA + 1;
    if (rows < 5) {
        return;
    }
    // The band, transposed: each pixel column becomes a contiguous row. The horizontal box of 2hx+1 pixels
    // around a column is then a running sum of neighbouring transposed rows, updated by one add and one
    // subtract of whole rows as the column advances (the wall's x range is kept hx away from the area's
    // sides: every box is whole).
    const int hx = g.px(0.3);
    const int xa2 = std::max(xa, hx);
    const int xb2 = std::min(xb, roi.cols - 1 - hx);
    if (xb2 - xa2 < 2) {
        return;
    }
    const int bandCols = xb2 - xa2 + 1 + 2 * hx;
    if (ws.transposed.rows < bandCols ||
        ws.transposed.cols < rows) {  // grows to the largest band, then stays
        ws.transposed.create(std::max(bandCols, ws.transposed.rows), std::max(rows, ws.transposed.cols),
                             CV_8UC1);
    }
    cv::Mat transposed = ws.transposed(cv::Rect(0, 0, rows, bandCols));
    cv::transpose(roi(cv::Rect(xa2 - hx, rowA, bandCols, rows)), transposed);
    ws.columnSums.assign(static_cast<std::size_t>(rows), 0);
    for (int k = 0; k < 2 * hx; ++k) {  // the first box, less its last column (added at the loop's top)
        addRow(transposed.ptr<unsigned char>(k), rows, ws.columnSums.data(), 1);
    }
    for (auto& c : ws.candidateY) {
        c.assign(static_cast<std::size_t>(width), kNaN);
    }
    ws.gradient.resize(static_cast<std::size_t>(rows));
    ws.columnSums.resize(static_cast<std::size_t>(rows));
    const int minSep = g.px(params.minImtMm);
    const int maxSep = g.px(params.maxImtMm);
    for (int x = 0; x < width; ++x) {
        if (x + xa < xa2 || x + xa > xb2) {
            continue;
        }
        // Slide the box to transposed rows j .. j + 2hx: add the column entering, drop the one that left.
        const int j = x + xa - xa2;
        addRow(transposed.ptr<unsigned char>(j + 2 * hx), rows, ws.columnSums.data(), 1);
        if (j > 0) {
            addRow(transposed.ptr<unsigned char>(j - 1), rows, ws.columnSums.data(), -1);
        }
        const int base = static_cast<int>(ws.base[static_cast<std::size_t>(x)] + 0.5F) - rowA;
        const int ya = std::max(2, farWall ? base - inner : base - outer);
        const int yb = std::min(rows - 3, farWall ? base + outer : base + inner);
        if (yb - ya < 3) {
            continue;
        }
        int* gr = ws.gradient.data();
        const int* c = ws.columnSums.data();
        int gmax = 0;
        for (int r = ya - 1; r <= yb + 1; ++r) {
            const int d = dir * (c[r + 1] - c[r - 1]);
            gr[r] = d > 0 ? d : 0;
            gmax = std::max(gmax, gr[r]);
        }
        const auto isPeak = [gr](int r) { return gr[r] > 0 && gr[r] >= gr[r - 1] && gr[r] > gr[r + 1]; };
        if (gmax <= 0) {
            continue;
        }
        // LI: the first significant edge met going outward from the lumen (clinicians trace the first bright
        // line).
        // ...and above the lumen's own speckle: the gradient in the lumen-most strip of the window (over 1 mm
        // from the contour on the lumen side, where no wall layer can be) sets a noise floor.
        const int strip = std::max(2, g.px(params.lumenNoiseStripMm));
        long noise = 0;
        for (int k = 0; k < strip; ++k) {
            noise += gr[farWall ? ya + k : yb - k];
        }
        const auto liThreshold =
            static_cast<int>(std::max(params.lumenSidePeakFraction * gmax,
                                      params.lumenNoiseFactor * static_cast<double>(noise) / strip));
        int p1 = -1;
        for (int k = 0; k <= yb - ya && p1 < 0; ++k) {
            const int r = farWall ? ya + k : yb - k;
            if (isPeak(r) && gr[r] >= liThreshold) {
                p1 = r;
            }
        }
        if (p1 < 0) {
            continue;
        }
        // MA: the strongest edge between minImt and maxImt beyond it.
        const auto maThreshold = static_cast<int>(params.secondPeakFraction * gmax);
        int p2 = -1;
        const int from = farWall ? p1 + minSep : p1 - maxSep;
        const int to = farWall ? p1 + maxSep : p1 - minSep;
        for (int r = std::max(ya, from); r <= std::min(yb, to); ++r) {
            if (isPeak(r) && gr[r] >= maThreshold && (p2 < 0 || gr[r] > gr[p2])) {
                p2 = r;
            }
        }
        const auto ux = static_cast<std::size_t>(x);
        ws.candidateY[0][ux] = refine(gr, p1) + static_cast<float>(rowA);
        if (p2 >= 0) {
            ws.candidateY[1][ux] = refine(gr, p2) + static_cast<float>(rowA);
        }
    }

    // Horizontal continuity: link each candidate to one in the previous column whose row differs by 0 or 1.
    ws.chainLength.clear();
    for (auto& c : ws.chain) {
        c.assign(static_cast<std::size_t>(width), -1);
    }
    for (int x = 0; x < width; ++x) {
        for (std::size_t k = 0; k < 2; ++k) {
            const float y = ws.candidateY[k][static_cast<std::size_t>(x)];
            if (std::isnan(y)) {
                continue;
            }
            int id = -1;
            if (x > 0) {
                for (std::size_t j = 0; j < 2 && id < 0; ++j) {
                    const float yp = ws.candidateY[j][static_cast<std::size_t>(x - 1)];
                    if (!std::isnan(yp) &&
                        std::abs(static_cast<int>(y + 0.5F) - static_cast<int>(yp + 0.5F)) <= 1) {
                        id = ws.chain[j][static_cast<std::size_t>(x - 1)];
                    }
                }
            }
            if (id < 0) {
                id = static_cast<int>(ws.chainLength.size());
                ws.chainLength.push_back(0);
            }
            ws.chain[k][static_cast<std::size_t>(x)] = id;
            ++ws.chainLength[static_cast<std::size_t>(id)];
        }
    }
    // Score, and LI / MA per column from the counted candidates.
    ws.liY.assign(static_cast<std::size_t>(width), kNaN);
    ws.maY.assign(static_cast<std::size_t>(width), kNaN);
    int both = 0;
    ws.window.clear();
    for (int x = 0; x < width; ++x) {
        const auto ux = static_cast<std::size_t>(x);
        std::array<float, 2> kept{kNaN, kNaN};
        int m = 0;
        for (std::size_t k = 0; k < 2; ++k) {
            const int id = ws.chain[k][ux];
            if (id >= 0 && ws.chainLength[static_cast<std::size_t>(id)] >= params.minContinuousPx) {
                kept[static_cast<std::size_t>(m++)] = ws.candidateY[k][ux];
                ++out.intimaScore;
            }
        }
        if (m == 2) {
            const bool firstNearer = farWall ? kept[0] < kept[1] : kept[0] > kept[1];
            ws.liY[ux] = firstNearer ? kept[0] : kept[1];
            ws.maY[ux] = firstNearer ? kept[1] : kept[0];
            ws.window.push_back(std::abs(kept[1] - kept[0]));
            ++both;
        } else if (m == 1) {
            ws.liY[ux] = kept[0];
        }
    }
    out.doubleLineScore = 2 * both;
    if (both >= std::max(params.minContinuousPx, width / 5)) {
        out.imtPx = median(ws.window, ws.window.size());
        if (g.spacingKnown) {
            out.imtMm = *out.imtPx * g.spacingMm;
        }
    }
    // One point per sampled column: the median of the column's neighbourhood (half a step either side).
    const int half = std::max(1, params.columnStepPx / 2);
    const auto emit = [&](const std::vector<float>& ys, Polyline& line) {
        for (const int cx : cca.columnX) {
            if (cx < xa || cx > xb) {
                continue;
            }
            ws.window.clear();
            for (int x = std::max(xa, cx - half); x <= std::min(xb, cx + half - 1); ++x) {
                const float y = ys[static_cast<std::size_t>(x - xa)];
                if (!std::isnan(y)) {
                    ws.window.push_back(y);
                }
            }
            if (ws.window.size() * 2 >=
                static_cast<std::size_t>(half)) {  // found on at least a quarter of them
                line.emplace_back(static_cast<float>(cx + g.offset.x),
                                  median(ws.window, ws.window.size()) + static_cast<float>(g.offset.y));
            }
        }
    };
    emit(ws.liY, out.li);
    emit(ws.maY, out.ma);
}

}  // namespace sonopilot::ultrasound::detail
