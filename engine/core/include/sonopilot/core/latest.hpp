#pragma once
// A latest-value slot between one producer thread and one consumer thread: a triple buffer. The producer
// never waits and never overwrites the buffer the consumer reads; the consumer always gets the newest
// complete value. No lock, no allocation after construction: the control thread uses these to take targets
// from the sequence and the joystick without ever blocking on them.

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>

namespace sonopilot {

template <typename T>
class LatestValue {
public:
    /// Producer side.
    void publish(const T& value) {
        buffers_[back_] = value;
        const std::uint8_t published = static_cast<std::uint8_t>(back_ | kFresh);
        back_ = static_cast<std::uint8_t>(middle_.exchange(published, std::memory_order_acq_rel) & kIndex);
    }

    /// Consumer side: the newest value if one was published since the last take().
    [[nodiscard]] std::optional<T> take() {
        if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) {
            return std::nullopt;
        }
        front_ = static_cast<std::uint8_t>(middle_.exchange(front_, std::memory_order_acq_rel) & kIndex);
        return buffers_[front_];
    }

private:
    static constexpr std::uint8_t kIndex = 0x3;
    static constexpr std::uint8_t kFresh = 0x4;
    std::array<T, 3> buffers_{};
    std::uint8_t back_ = 0;   // producer's
    std::uint8_t front_ = 1;  // consumer's
    std::atomic<std::uint8_t> middle_{2};
};

}  // namespace sonopilot
