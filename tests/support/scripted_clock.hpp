#pragma once
// A clock the test scripts: never used to sleep, the tests call runCycle with the times they choose.

#include <algorithm>

#include "sonopilot/core/clock.hpp"

namespace sonopilot::test {

class ScriptedClock final : public Clock {
public:
    double nowS() override { return t; }
    void sleepUntil(double deadlineS) override { t = std::max(t, deadlineS); }
    double t = 0.0;
};

}  // namespace sonopilot::test
