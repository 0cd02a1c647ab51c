#pragma once
// Time for the real-time path, injectable: the control loop asks a Clock for the time and sleeps on absolute
// deadlines through it, so tests and the headless runtime can run it on a virtual or scripted clock.

namespace sonopilot {

class Clock {
public:
    virtual ~Clock() = default;
    Clock() = default;
    Clock(const Clock&) = delete;
    Clock& operator=(const Clock&) = delete;
    Clock(Clock&&) = delete;
    Clock& operator=(Clock&&) = delete;

    /// Seconds on a monotonic time line.
    [[nodiscard]] virtual double nowS() = 0;
    /// Returns at (or after) the absolute time `deadlineS`.
    virtual void sleepUntil(double deadlineS) = 0;
};

/// CLOCK_MONOTONIC, sleeping with clock_nanosleep(TIMER_ABSTIME): no drift from relative sleeps.
class SteadyClock final : public Clock {
public:
    [[nodiscard]] double nowS() override;
    void sleepUntil(double deadlineS) override;
};

/// Time that moves only when its owner says: the headless runtime and the tests step it, so a run is as fast
/// as the CPU allows and repeats exactly. Sleeping is jumping to the deadline. One thread only.
class VirtualClock final : public Clock {
public:
    [[nodiscard]] double nowS() override { return t; }
    void sleepUntil(double deadlineS) override { t = deadlineS > t ? deadlineS : t; }
    double t = 0.0;
};

}  // namespace sonopilot
