// CCA longitudinal section: eq. 1 (dark runs on sampled columns), eq. 2 (grouping and penalty) and the
// iterative threshold growth of section III.B.
//
// Departures from the paper, each because of what real images do:
// - The growth threshold rises from the column mean T_f(x) towards a cap at lumen + 35% of (wall - lumen),
// taken
//   from the band itself, in 30 equal steps. The paper's +1 grey level a step depends on gain and, on bright
//   images, carries the contour through the intima into the media.
// - A band must look like a longitudinal section, not just be dark: it must cover much of the width, keep a
//   nearly constant diameter (a transverse vessel or an oval gap narrows at its ends), and have echogenic
//   tissue beyond both walls (the paper's suggested cure for the dark gaps of Fig. 8b).
// - Neighbouring columns are linked when their bottoms are within `gap` and the runs overlap; one missing
//   column may be bridged (it still costs a penalty point), so a single speckle does not split the lumen;
//   runs also link when their tops continue, since a leak through a faint far wall moves only the bottom.
// - Among valid bands within 10% of the width of the lowest penalty, the one with the brightest tissue beyond
// its
//   walls is chosen: artery walls (intima-media-adventitia) are thicker and more echogenic than a vein's.

#include <limits>
#include <numeric>

#include "internal.hpp"

namespace sonopilot::ultrasound::detail {
namespace {

int findRoot(std::vector<int>& parent, int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
        parent[static_cast<std::size_t>(i)] =
            parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
        i = parent[static_cast<std::size_t>(i)];
    }
    return i;
}

void unite(std::vector<int>& parent, int a, int b) {
    a = findRoot(parent, a);
    b = findRoot(parent, b);
    if (a != b) {
        parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
}

// Smoothed profiles along every sampled column: a (2r+1) x (2r+1) box mean. Rows outer, columns inner, so the
// frame is read once, in order.
void sampleProfiles(const Geometry& g, int r, CcaWorkspace& ws) {
    const cv::Mat& roi = g.roi;
    const int h = roi.rows;
    const int n = static_cast<int>(ws.columnX.size());
    ws.height = h;
    ws.profiles.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(h));
    ws.columnMean.resize(static_cast<std::size_t>(n));
    ws.rowSum.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(h));
    ws.boxStart.resize(static_cast<std::size_t>(n));
    ws.prefix.resize(static_cast<std::size_t>(h) + 1);
    ws.reciprocal.resize(static_cast<std::size_t>(2 * r + 2));
    ws.boxStride =
        std::max(1, r);  // taps r apart across the box: about one speckle apart, so they are independent
    ws.boxTaps.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        const int xa = std::max(0, ws.columnX[static_cast<std::size_t>(i)] - r);
        const int xb = std::min(roi.cols - 1, ws.columnX[static_cast<std::size_t>(i)] + r);
        ws.boxStart[static_cast<std::size_t>(i)] = xa;
        ws.boxTaps[static_cast<std::size_t>(i)] = (xb - xa) / ws.boxStride + 1;
    }
    for (int y = 0; y < h; ++y) {
        const unsigned char* row = roi.ptr<unsigned char>(y);
        for (int i = 0; i < n; ++i) {
            const unsigned char* p = row + ws.boxStart[static_cast<std::size_t>(i)];
            const int taps = ws.boxTaps[static_cast<std::size_t>(i)];
            const int stride = ws.boxStride;
            int s = 0;
            if (taps == 3) {  // the usual case, unrolled
                s = p[0] + p[stride] + p[2 * stride];
            } else {
                for (int t = 0; t < taps; ++t) {
                    s += p[t * stride];
                }
            }
            ws.rowSum[static_cast<std::size_t>(i) * h + y] = s;
        }
    }
    for (int i = 0; i < n; ++i) {
        const int taps = ws.boxTaps[static_cast<std::size_t>(i)];
        const int* sums = ws.rowSum.data() + static_cast<std::size_t>(i) * h;
        float* out = ws.profiles.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(h);
        // Vertical box by prefix sums; one reciprocal per window size instead of a division per sample.
        int* prefix = ws.prefix.data();
        prefix[0] = 0;
        for (int y = 0; y < h; ++y) {
            prefix[y + 1] = prefix[y] + sums[y];
        }
        for (int k = 1; k <= 2 * r + 1; ++k) {
            ws.reciprocal[static_cast<std::size_t>(k)] = 1.0F / static_cast<float>(k * taps);
        }
        double total = 0.0;
        for (int y = 0; y < h; ++y) {
            const int lo = std::max(0, y - r);
            const int hi = std::min(h - 1, y + r);
            out[y] = static_cast<float>(prefix[hi + 1] - prefix[lo]) *
                     ws.reciprocal[static_cast<std::size_t>(hi - lo + 1)];
            total += out[y];
        }
        ws.columnMean[static_cast<std::size_t>(i)] = static_cast<float>(total / h);
    }
}

// Eq. 1 on every sampled column, at threshold T_f(x) = column mean.
void extractRuns(int minRun, CcaWorkspace& ws) {
    const int n = static_cast<int>(ws.columnX.size());
    const int h = ws.height;
    ws.runs.resize(static_cast<std::size_t>(n) * kMaxRunsPerColumn);
    ws.runCount.assign(static_cast<std::size_t>(n), 0);
    for (int i = 0; i < n; ++i) {
        const float* p = ws.profile(i);
        const float t = ws.columnMean[static_cast<std::size_t>(i)];
        int y = 0;
        while (y < h) {
            if (p[y] >= t) {
                ++y;
                continue;
            }
            const int y0 = y;
            while (y < h && p[y] < t) {
                ++y;
            }
            int& count = ws.runCount[static_cast<std::size_t>(i)];
            if (y - y0 > minRun && y < h &&
                count < kMaxRunsPerColumn) {  // longer than min L, not at the bottom
                ws.runs[static_cast<std::size_t>(i * kMaxRunsPerColumn + count++)] = Run{y0, y, -1};
            }
        }
    }
}

// Runs continue each other when they overlap and either boundary continues (a faint far wall in one column
// moves only the bottom), but a run twice as long as its neighbour has leaked into another band and only
// links by its bottom.
bool linked(const Run& a, const Run& b, int gap) {
    if (!(a.y0 < b.y1 && b.y0 < a.y1)) {
        return false;
    }
    if (std::abs(a.y1 - b.y1) < gap) {
        return true;  // eq. 2's criterion: the bottoms continue
    }
    // The tops continue and the lengths are alike: not a run that leaked into a neighbouring dark band.
    const int la = a.y1 - a.y0;
    const int lb = b.y1 - b.y0;
    return std::abs(a.y0 - b.y0) < gap && 3 * std::min(la, lb) >= 2 * std::max(la, lb);
}

// The typical tissue down the image (CcaWorkspace::tissueAt): Tukey's resistant line through the rows'
// medians across the columns (the medians of the upper and lower thirds of the rows, and of their depths),
// then again without the rows well below that line (a longitudinal lumen or gap darkens its rows across the
// image). Medians, because the walls' and the skin's bright rows would pull a least-squares line up. Our
// addition: the paper's images are gained to an even brightness, but where the attenuation outruns the TGC
// (hard0039 at 13 MHz: tissue at grey 83 at 10 mm, 60 at 29 mm) a deep artery's walls, plainly echogenic
// against the tissue beside them, stood below the frame's median column mean (41 against 45), and failed
// the contrast test on every frame on its axis.
//
// The line is fitted to about kLineRows rows spread evenly down the image (the profiles are smoothed over
// several rows already): a median across the columns on every row of every frame cost a third of the
// analysis (bench ultrasound: 550 us a frame, 426 with 80 rows). With 40 (370 us) the walls' contrast on
// the 40 real frames moved by up to 2.4 (0.9 with 80), and s0088 of the default 100 held a shallow lumen.
void fitTissueLine(CcaWorkspace& ws, int columns) {
    constexpr double kDarkRow = 0.75;  // of the line: a row this far below it is a lumen's
    constexpr int kLineRows = 80;
    const int h = ws.height;
    const int step = std::max(1, h / kLineRows);
    const int sampled = (h + step - 1) / step;
    const auto cols = static_cast<std::size_t>(columns);
    ws.tissueRow0 = 0.0;
    ws.tissueSlope = 0.0;
    ws.tissueLine = ws.tissueLevel;
    if (cols == 0) {
        return;
    }
    // The sampled rows' values, row by row, filled column by column (the profiles are column-major).
    std::vector<float>& byRow = ws.scratch3;
    byRow.resize(static_cast<std::size_t>(sampled) * cols);
    for (std::size_t i = 0; i < cols; ++i) {
        const float* p = ws.profile(static_cast<int>(i));
        for (int k = 0; k < sampled; ++k) {
            byRow[static_cast<std::size_t>(k) * cols + i] = p[k * step];
        }
    }
    std::vector<float>& rows = ws.scratch2;  // the median of sampled row k, which is image row k * step
    rows.resize(static_cast<std::size_t>(sampled));
    for (int k = 0; k < sampled; ++k) {
        const auto first = byRow.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(k) * cols);
        const auto mid = first + static_cast<std::ptrdiff_t>(cols / 2);
        std::nth_element(first, mid, first + static_cast<std::ptrdiff_t>(cols));
        rows[static_cast<std::size_t>(k)] = *mid;
    }
    for (int pass = 0; pass < 2; ++pass) {
        // The median value and the median row of one third's rows, those not dark on the second pass.
        const auto third = [&](int from, int to) -> std::optional<std::pair<double, double>> {
            ws.scratch.clear();
            int first = -1;
            int last = -1;
            for (int k = (from + step - 1) / step; k * step < to; ++k) {
                const int y = k * step;
                const float v = rows[static_cast<std::size_t>(k)];
                if (pass == 0 || v >= kDarkRow * ws.tissueLineAt(y)) {
                    ws.scratch.push_back(v);
                    first = first < 0 ? y : first;
                    last = y;
                }
            }
            if (ws.scratch.empty()) {
                return std::nullopt;
            }
            return std::pair{0.5 * (first + last),
                             static_cast<double>(median(ws.scratch, ws.scratch.size()))};
        };
        const auto upper = third(0, h / 3);
        const auto lower = third(h - h / 3, h);
        if (!upper || !lower || lower->first <= upper->first) {
            break;
        }
        ws.tissueSlope = (lower->second - upper->second) / (lower->first - upper->first);
        ws.tissueRow0 = upper->first;
        ws.tissueLine = upper->second;
    }
}

// Eq. 2: a point for every neighbouring pair of columns that is not continuous.
int penaltyOf(const CcaWorkspace::Band& band, int gap) {
    const int n = static_cast<int>(band.y0.size());
    int penalty = 0;
    for (int i = 0; i + 1 < n; ++i) {
        const int a = band.y1[static_cast<std::size_t>(i)];
        const int b = band.y1[static_cast<std::size_t>(i + 1)];
        penalty += (a < 0 || b < 0 || std::abs(a - b) >= gap) ? 1 : 0;
    }
    return penalty;
}

double bandMean(const float* p, int y0, int y1, int h) {
    y0 = std::clamp(y0, 0, h);
    y1 = std::clamp(y1, 0, h);
    return y1 > y0 ? mean(p + y0, p + y1) : -1.0;
}

// The nearest dark run's end above row y0 of column i (0 where none), and the nearest's start below row y1
// (h where none): the wall between two stacked lumens (the IJV over the CCA) is the septum between them.
int darkRunAbove(const CcaWorkspace& ws, int i, int y0) {
    int edge = 0;
    for (int k = 0; k < ws.runCount[static_cast<std::size_t>(i)]; ++k) {
        const Run& r = ws.runs[static_cast<std::size_t>(i * kMaxRunsPerColumn + k)];
        edge = r.y1 < y0 ? std::max(edge, r.y1) : edge;
    }
    return edge;
}

int darkRunBelow(const CcaWorkspace& ws, int i, int y1) {
    int edge = ws.height;
    for (int k = 0; k < ws.runCount[static_cast<std::size_t>(i)]; ++k) {
        const Run& r = ws.runs[static_cast<std::size_t>(i * kMaxRunsPerColumn + k)];
        edge = r.y0 > y1 ? std::min(edge, r.y0) : edge;
    }
    return edge;
}

// The measures of one band that decide whether it is a longitudinal CCA section.
LumenCandidate describe(const Geometry& g, const AnalysisParams& params, CcaWorkspace& ws,
                        const CcaWorkspace::Band& band, int gap) {
    LumenCandidate c;
    std::vector<float>& diameters = ws.scratch;
    diameters.clear();
    const int n = static_cast<int>(band.y0.size());
    const int h = ws.height;
    const int wallBand = g.px(1.0);
    double sumD = 0.0;
    double sumDepth = 0.0;
    double sumX = 0.0;
    double lumen = 0.0;
    // Sums over the band's columns: the 1 mm beyond each wall, and the receiver's noise there and in the
    // lumen (rows deeper are lifted more by the TGC).
    struct Side {
        double wall = 0.0;
        double noise = 0.0;
        double row = 0.0;  // the 1 mm's middle
        int count = 0;
    };
    Side far;
    Side near;
    double lumenNoise = 0.0;
    const auto noiseAt = [&](int y) {
        return ws.noiseByRow[static_cast<std::size_t>(std::clamp(y, 0, h - 1))];
    };
    int first = -1;
    int last = -1;
    for (int i = 0; i < n; ++i) {
        const int y0 = band.y0[static_cast<std::size_t>(i)];
        const int y1 = band.y1[static_cast<std::size_t>(i)];
        if (y1 < 0) {
            continue;
        }
        first = first < 0 ? i : first;
        last = i;
        ++c.columns;
        const double d = y1 - y0;
        sumD += d;
        diameters.push_back(static_cast<float>(d));
        sumDepth += 0.5 * (y0 + y1);
        sumX += ws.columnX[static_cast<std::size_t>(i)];
        const float* p = ws.profile(i);
        lumen += mean(p + y0, p + y1);
        lumenNoise += noiseAt((y0 + y1) / 2);
        // The 1 mm beyond each wall, up to another lumen's edge: past a septum that band took the next
        // lumen's dark rows for the wall's (hard0039: the artery's near wall, the IJV's far one, at 41
        // against the tissue's 40 beside it, with the septum itself at 60-76).
        const int farEnd = std::min(y1 + wallBand, darkRunBelow(ws, i, y1));
        far.wall += std::max(0.0, bandMean(p, y1, farEnd, h));
        far.noise += noiseAt((y1 + farEnd) / 2);
        far.row += 0.5 * (y1 + farEnd);
        ++far.count;
        const int nearStart = std::max(y0 - wallBand, darkRunAbove(ws, i, y0));
        const double nearMean = bandMean(p, nearStart, y0, h);
        if (y0 >= wallBand / 2 && nearMean >= 0.0) {
            near.wall += nearMean;
            near.noise += noiseAt((nearStart + y0) / 2);
            near.row += 0.5 * (nearStart + y0);
            ++near.count;
        }
    }
    if (c.columns == 0) {
        c.rejected = "empty";
        return c;
    }
    const double k = c.columns;
    c.penalty = penaltyOf(band, gap);
    c.diameterPx = sumD / k;
    // Interquartile spread over the median: robust to the few columns where the run leaks or is cut short.
    std::sort(diameters.begin(), diameters.end());
    const auto quartile = [&](double q) {
        return diameters[static_cast<std::size_t>(q * static_cast<double>(diameters.size() - 1))];
    };
    c.diameterVariation = (quartile(0.75) - quartile(0.25)) / std::max(1.0F, quartile(0.5));
    c.centre =
        cv::Point2f(static_cast<float>(sumX / k + g.offset.x), static_cast<float>(sumDepth / k + g.offset.y));
    c.lumenMean = lumen / k;
    if (near.count == 0) {
        near = far;  // no room above: judge by the far wall
    }
    // Walls against lumen, each less the receiver's noise where the gain lifted it into the image: there the
    // lumen shows the noise, not black, and a wall echoing well above it still gives a low ratio of the raw
    // greys (hard0013 at 7.5 MHz and +16 dB: 1.46 against the 2.0 asked, its walls plainly visible). At the
    // preset the noise is black and the ratio is the raw one. The noise is each one's depth's: the TGC lifts
    // a deep wall's noise more than a shallow lumen's. Tissue around a dark gap is no brighter than the rest
    // of the tissue at its depth, which wallContrast still tests on the raw greys.
    const double farMean = far.wall / far.count;
    const double nearMean = near.wall / near.count;
    const double wallOverNoise =
        std::min(farMean - far.noise / far.count, nearMean - near.noise / near.count);
    c.wallRatio = wallOverNoise / std::max(1.0, c.lumenMean - lumenNoise / k);
    c.wallContrast = std::min(farMean / std::max(1.0, ws.tissueAt(far.row / far.count)),
                              nearMean / std::max(1.0, ws.tissueAt(near.row / near.count)));

    const double coverage = static_cast<double>(last - first + 1) / n;
    const double diameterMm = c.diameterPx * g.spacingMm;
    if (coverage < params.minCoverageFraction) {
        c.rejected = "too short across the image for a longitudinal section (transverse vessel or small gap)";
    } else if (diameterMm < params.minDiameterMm) {
        c.rejected = "too narrow for a carotid lumen";
    } else if (diameterMm > params.maxDiameterMm) {
        c.rejected = "too wide for a carotid lumen";
    } else if (c.diameterVariation > params.maxDiameterVariation) {
        c.rejected = "walls not parallel: the diameter varies along the band (oval or irregular gap)";
    } else if (c.wallRatio < params.minWallToLumenRatio || c.wallContrast < params.minWallContrast) {
        c.rejected = "no echogenic wall beyond the contour: a dark gap in tissue, not a vessel";
    }
    c.longitudinal = c.rejected == nullptr;
    return c;
}

// The iterative growth of section III.B on the chosen band: returns the chosen step.
int grow(const Geometry& g, const AnalysisParams& params, CcaWorkspace& ws, const LumenCandidate& chosen,
         int gap) {
    const int n = static_cast<int>(ws.columnX.size());
    const int h = ws.height;
    const int wallBand = g.px(1.0);
    // The far-wall level: mean over 1 mm beyond the initial contour, over the band's columns.
    double wall = 0.0;
    int count = 0;
    for (int i = 0; i < n; ++i) {
        const int y1 = ws.best.y1[static_cast<std::size_t>(i)];
        if (y1 >= 0) {
            wall += std::max(0.0, bandMean(ws.profile(i), y1, y1 + wallBand, h));
            ++count;
        }
    }
    wall /= std::max(1, count);
    const double cap = chosen.lumenMean + params.growthCapFraction * (wall - chosen.lumenMean);

    auto& cur = ws.grown;
    cur = ws.best;
    double bestScore = -1e18;
    int bestStep = 0;
    for (int k = 0; k < params.growthSteps; ++k) {
        const double f = params.growthSteps > 1 ? static_cast<double>(k) / (params.growthSteps - 1) : 0.0;
        double sumD = 0.0;
        int present = 0;
        for (int i = 0; i < n; ++i) {
            auto& y0 = cur.y0[static_cast<std::size_t>(i)];
            auto& y1 = cur.y1[static_cast<std::size_t>(i)];
            if (y1 < 0) {
                continue;
            }
            const double start = std::min<double>(ws.columnMean[static_cast<std::size_t>(i)], cap);
            const auto t = static_cast<float>(start + f * (cap - start));
            const float* p = ws.profile(i);
            while (y0 > 0 && p[y0 - 1] < t) {
                --y0;
            }
            while (y1 < h && p[y1] < t) {
                ++y1;
            }
            if (y1 >= h) {  // leaked to the bottom: this column is lost from now on
                y0 = -1;
                y1 = -1;
                continue;
            }
            sumD += y1 - y0;
            ++present;
        }
        const double diameter = present > 0 ? sumD / present : 0.0;
        const double score = diameter - penaltyOf(cur, gap);
        if (score > bestScore) {
            bestScore = score;
            bestStep = k;
            ws.best = cur;
        }
    }
    return bestStep;
}

// 3-point median, then 3-point mean, over the columns where the band is present.
void smoothContour(const std::vector<int>& y, std::vector<float>& out, std::vector<float>& scratch) {
    const int n = static_cast<int>(y.size());
    out.assign(static_cast<std::size_t>(n), std::nanf(""));
    scratch.assign(static_cast<std::size_t>(n), std::nanf(""));
    for (int i = 0; i < n; ++i) {
        if (y[static_cast<std::size_t>(i)] < 0) {
            continue;
        }
        const auto at = [&](int j) {
            return j >= 0 && j < n && y[static_cast<std::size_t>(j)] >= 0
                       ? static_cast<float>(y[static_cast<std::size_t>(j)])
                       : std::nanf("");
        };
        const float a = at(i - 1);
        const float b = at(i);
        const float c = at(i + 1);
        // Median of the present ones among the column and its two neighbours (b is present).
        float m = b;
        if (!std::isnan(a) && !std::isnan(c)) {
            m = std::max(std::min(a, b), std::min(std::max(a, b), c));
        }
        scratch[static_cast<std::size_t>(i)] = m;
    }
    for (int i = 0; i < n; ++i) {
        if (std::isnan(scratch[static_cast<std::size_t>(i)])) {
            continue;
        }
        float s = 0.0F;
        int m = 0;
        for (int j = std::max(0, i - 1); j <= std::min(n - 1, i + 1); ++j) {
            if (!std::isnan(scratch[static_cast<std::size_t>(j)])) {
                s += scratch[static_cast<std::size_t>(j)];
                ++m;
            }
        }
        out[static_cast<std::size_t>(i)] = s / static_cast<float>(m);
    }
}

}  // namespace

void detectCca(const Geometry& g, const AnalysisParams& params, std::optional<double> followDepthMm,
               std::optional<double> avoidDepthMm, CcaWorkspace& ws, CcaResult& out) {
    out.cca = false;
    out.clear = false;
    out.penalty = 0;
    out.columns = 0;
    out.diameterPx = 0.0;
    out.diameterMm.reset();
    out.growthStep = 0;
    out.nearWall.clear();
    out.farWall.clear();
    out.candidates.clear();
    out.followed.reset();
    out.reason = nullptr;

    const int step = std::max(1, params.columnStepPx);
    ws.columnX.clear();
    for (int x = step / 2; x < g.roi.cols; x += step) {
        ws.columnX.push_back(x);
    }
    const int n = static_cast<int>(ws.columnX.size());
    out.totalColumns = n;
    if (n < 3 || g.roi.rows < 8) {
        out.reason = "image area too small";
        return;
    }
    sampleProfiles(g, std::max(1, g.px(params.smoothMm)), ws);
    ws.scratch.assign(ws.columnMean.begin(), ws.columnMean.end());
    ws.tissueLevel = median(ws.scratch, ws.scratch.size());
    fitTissueLine(ws, n);
    extractRuns(g.px(params.minRunMm), ws);

    // Group runs whose bottoms are close in neighbouring columns (or across one missing column).
    const int gap = std::max(2, g.px(params.gapMm));
    const std::size_t total = ws.runs.size();
    ws.parent.resize(total);
    std::iota(ws.parent.begin(), ws.parent.end(), 0);
    for (int i = 0; i < n; ++i) {
        for (int a = 0; a < ws.runCount[static_cast<std::size_t>(i)]; ++a) {
            const int ia = i * kMaxRunsPerColumn + a;
            for (int skip = 1; skip <= 2 && i + skip < n; ++skip) {
                for (int b = 0; b < ws.runCount[static_cast<std::size_t>(i + skip)]; ++b) {
                    const int ib = (i + skip) * kMaxRunsPerColumn + b;
                    if (linked(ws.runs[static_cast<std::size_t>(ia)], ws.runs[static_cast<std::size_t>(ib)],
                               gap * skip)) {
                        unite(ws.parent, ia, ib);
                    }
                }
            }
        }
    }
    // One band per group: in each column the group's longest run.
    ws.bandOfRoot.assign(total, -1);
    std::size_t bandsUsed = 0;
    for (int i = 0; i < n; ++i) {
        for (int a = 0; a < ws.runCount[static_cast<std::size_t>(i)]; ++a) {
            const int ia = i * kMaxRunsPerColumn + a;
            const int root = findRoot(ws.parent, ia);
            int& bandIndex = ws.bandOfRoot[static_cast<std::size_t>(root)];
            if (bandIndex < 0) {
                bandIndex = static_cast<int>(bandsUsed++);
                if (ws.bands.size() < bandsUsed) {
                    ws.bands.emplace_back();
                }
                auto& band = ws.bands[static_cast<std::size_t>(bandIndex)];
                band.y0.assign(static_cast<std::size_t>(n), -1);
                band.y1.assign(static_cast<std::size_t>(n), -1);
            }
            auto& band = ws.bands[static_cast<std::size_t>(bandIndex)];
            const Run& r = ws.runs[static_cast<std::size_t>(ia)];
            const auto ci = static_cast<std::size_t>(i);
            if (band.y1[ci] < 0 || r.y1 - r.y0 > band.y1[ci] - band.y0[ci]) {
                band.y0[ci] = r.y0;
                band.y1[ci] = r.y1;
            }
        }
    }

    // Describe every band with at least two columns; choose.
    int chosen = -1;
    int bestPenalty = n;
    ws.candidateBand.clear();
    for (std::size_t b = 0; b < bandsUsed; ++b) {
        int cols = 0;
        for (const int y1 : ws.bands[b].y1) {
            cols += y1 >= 0 ? 1 : 0;
        }
        if (cols < 2) {
            continue;
        }
        out.candidates.push_back(describe(g, params, ws, ws.bands[b], gap));
        ws.candidateBand.push_back(static_cast<int>(b));
        if (out.candidates.back().longitudinal) {
            bestPenalty = std::min(bestPenalty, out.candidates.back().penalty);
        }
    }
    const int tolerance = std::max(1, n / 10);
    const auto nearDepth = [&](const LumenCandidate& cand, double depthMm) {
        const double offMm =
            std::abs((static_cast<double>(cand.centre.y) - g.offset.y) * g.spacingMm - depthMm);
        return offMm <= std::max(params.followToleranceMm,
                                 params.followToleranceFraction * cand.diameterPx * g.spacingMm)
                   ? std::optional<double>(offMm)
                   : std::nullopt;
    };
    double bestRatio = -1.0;
    for (int pass = 0; pass < 2 && chosen < 0; ++pass) {  // the second pass takes an avoided one too
        for (std::size_t c = 0; c < out.candidates.size(); ++c) {
            const auto& cand = out.candidates[c];
            const bool avoided = pass == 0 && avoidDepthMm && nearDepth(cand, *avoidDepthMm);
            if (cand.longitudinal && !avoided && cand.penalty <= bestPenalty + tolerance &&
                cand.wallRatio > bestRatio) {
                bestRatio = cand.wallRatio;
                chosen = static_cast<int>(c);
            }
        }
    }
    // A followed vessel wins over the rule above: stacked vessels (the IJV above the CCA) can both look like
    // arteries in one frame, and the caller knows which one it identified.
    if (followDepthMm) {
        double nearest = std::numeric_limits<double>::infinity();
        for (std::size_t c = 0; c < out.candidates.size(); ++c) {
            const auto& cand = out.candidates[c];
            if (const auto offMm = nearDepth(cand, *followDepthMm);
                cand.longitudinal && offMm && *offMm < nearest) {
                nearest = *offMm;
                chosen = static_cast<int>(c);
            }
        }
    }
    // Once the candidates are in their reported order: the one at the followed depth, valid or not.
    const auto markFollowed = [&] {
        double nearest = std::numeric_limits<double>::infinity();
        for (std::size_t c = 0; followDepthMm && c < out.candidates.size(); ++c) {
            if (const auto offMm = nearDepth(out.candidates[c], *followDepthMm); offMm && *offMm < nearest) {
                nearest = *offMm;
                out.followed = c;
            }
        }
    };
    if (chosen < 0) {
        // Report the most continuous band's reason.
        std::sort(out.candidates.begin(), out.candidates.end(),
                  [](const LumenCandidate& a, const LumenCandidate& b) { return a.penalty < b.penalty; });
        out.reason =
            out.candidates.empty() ? "no dark band below the column threshold" : out.candidates[0].rejected;
        markFollowed();
        return;
    }
    ws.best = ws.bands[static_cast<std::size_t>(ws.candidateBand[static_cast<std::size_t>(chosen)])];
    std::swap(out.candidates[0], out.candidates[static_cast<std::size_t>(chosen)]);
    std::sort(out.candidates.begin() + 1, out.candidates.end(),
              [](const LumenCandidate& a, const LumenCandidate& b) { return a.penalty < b.penalty; });
    markFollowed();

    out.growthStep = grow(g, params, ws, out.candidates[0], gap);
    const auto& best = ws.best;
    out.penalty = penaltyOf(best, gap);
    double sumD = 0.0;
    for (int i = 0; i < n; ++i) {
        if (best.y1[static_cast<std::size_t>(i)] >= 0) {
            ++out.columns;
            sumD += best.y1[static_cast<std::size_t>(i)] - best.y0[static_cast<std::size_t>(i)];
        }
    }
    out.diameterPx = out.columns > 0 ? sumD / out.columns : 0.0;
    out.cca = out.columns >= 2;
    out.clear = out.cca && out.penalty < params.clearPenaltyFraction * n;

    // Smoothed contours: the near wall's lumen edge is y0 - 1/2, the far wall's y1 - 1/2.
    const auto emitContour = [&](const std::vector<int>& rows, Polyline& line) {
        smoothContour(rows, ws.scratch, ws.scratch2);
        for (int i = 0; i < n; ++i) {
            const float y = ws.scratch[static_cast<std::size_t>(i)];
            if (!std::isnan(y)) {
                line.emplace_back(static_cast<float>(ws.columnX[static_cast<std::size_t>(i)] + g.offset.x),
                                  y - 0.5F + static_cast<float>(g.offset.y));
            }
        }
    };
    emitContour(best.y0, out.nearWall);
    emitContour(best.y1, out.farWall);
}

}  // namespace sonopilot::ultrasound::detail
