#include "sonopilot/core/clock.hpp"

#include <cerrno>
#include <cmath>
#include <ctime>

namespace sonopilot {

double SteadyClock::nowS() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

void SteadyClock::sleepUntil(double deadlineS) {
    timespec ts{};
    const double whole = std::floor(deadlineS);
    ts.tv_sec = static_cast<time_t>(whole);
    ts.tv_nsec = static_cast<long>((deadlineS - whole) * 1e9);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

}  // namespace sonopilot
