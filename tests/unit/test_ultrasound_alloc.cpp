// "Nothing allocates per frame after warm-up": every heap allocation of the process is counted (global
// operator new, and OpenCV's Mat allocator) while a warmed-up analyzer goes over frames it has seen the sizes
// of.

#include <QtTest>
#include <atomic>
#include <cstdlib>
#include <new>

#include <opencv2/core.hpp>

#include "sonopilot/ultrasound/analyzer.hpp"
#include "support/synthetic_bmode.hpp"

namespace {
std::atomic<long> gNews{0};
}  // namespace

void* operator new(std::size_t n) {
    gNews.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n == 0 ? 1 : n)) {
        return p;
    }
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
    std::free(p);
}

namespace {

// Counts Mat buffer allocations and hands them to OpenCV's standard allocator.
class CountingMatAllocator final : public cv::MatAllocator {
public:
    cv::UMatData* allocate(int dims, const int* sizes, int type, void* data, size_t* step,
                           cv::AccessFlag flags, cv::UMatUsageFlags usage) const override {
        count.fetch_add(1);
        cv::UMatData* u = cv::Mat::getStdAllocator()->allocate(dims, sizes, type, data, step, flags, usage);
        if (u != nullptr) {
            u->currAllocator = this;
        }
        return u;
    }
    bool allocate(cv::UMatData* data, cv::AccessFlag flags, cv::UMatUsageFlags usage) const override {
        return cv::Mat::getStdAllocator()->allocate(data, flags, usage);
    }
    void deallocate(cv::UMatData* data) const override { cv::Mat::getStdAllocator()->deallocate(data); }
    mutable std::atomic<long> count{0};
};

}  // namespace

class TestUltrasoundAlloc : public QObject {
    Q_OBJECT

private slots:
    void noAllocationAfterWarmUp() {
        using sonopilot::testing::SyntheticSpec;
        using sonopilot::testing::Vessel;
        std::vector<cv::Mat> frames;
        for (int i = 0; i < 8; ++i) {
            SyntheticSpec spec;
            spec.seed = static_cast<unsigned>(i + 1);
            spec.vessel = i % 4 == 3 ? Vessel::Transverse : Vessel::Longitudinal;
            spec.gain = 0.5 + 0.3 * i;
            spec.ijvAbove = i % 3 == 1;
            spec.intima = i % 2 == 0;
            frames.push_back(sonopilot::testing::makeFrame(spec).grey);
        }
        CountingMatAllocator matAllocator;
        cv::Mat::setDefaultAllocator(&matAllocator);
        {
            sonopilot::ultrasound::BModeAnalyzer analyzer;
            for (const auto& f : frames) {  // warm-up: every buffer reaches the size these frames need
                (void)analyzer.analyze(f, 0.06);
            }
            const long newsBefore = gNews.load();
            const long matsBefore = matAllocator.count.load();
            int detected = 0;
            for (int pass = 0; pass < 3; ++pass) {
                for (const auto& f : frames) {
                    detected += analyzer.analyze(f, 0.06).cca.cca ? 1 : 0;
                }
            }
            const long news = gNews.load() - newsBefore;
            const long mats = matAllocator.count.load() - matsBefore;
            QVERIFY(detected > 0);  // the frames were really analysed
            QVERIFY2(news == 0, qPrintable(QString("%1 operator new calls after warm-up").arg(news)));
            QVERIFY2(mats == 0, qPrintable(QString("%1 Mat allocations after warm-up").arg(mats)));
        }
        cv::Mat::setDefaultAllocator(nullptr);
    }
};

QTEST_GUILESS_MAIN(TestUltrasoundAlloc)
#include "test_ultrasound_alloc.moc"
