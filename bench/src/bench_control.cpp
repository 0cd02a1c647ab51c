// The control loop on its own thread at 200 Hz for 60 s (by default), on the steady clock, against the whole
// simulated CANopen path (master, frames over the in-process link, six CiA 402 drives), following a slow
// sweep: the wake-up jitter and the missed deadlines of this machine.

#include <chrono>
#include <cmath>
#include <thread>

#include "sonopilot/bench/registry.hpp"
#include "sonopilot/core/units.hpp"
#include "sonopilot/devices/simulated_can_bus.hpp"
#include "sonopilot/runtime/control_loop.hpp"
#include "sonopilot/runtime/joints.hpp"

namespace sonopilot::bench {
namespace {

std::vector<Figure> runControl(const Options& options) {
    devices::SimulatedCanRobot robot;
    motion::SafetyLimiter limiter(motion::Kinematics(motion::makeGeometry({})),
                                  motion::defaultLimits(motion::Mechanism::Ups));
    robot.placeAt(runtime::toArray(limiter.kinematics().inverse(limiter.kinematics().home()).joints));
    SteadyClock clock;
    runtime::ControlLoop loop(robot, limiter, clock, runtime::ControlSettings{});
    robot.enable(clock.nowS());  // before the thread starts: from then on only the loop touches the robot
    loop.start();
    const double start = clock.nowS();
    while (clock.nowS() - start < options.seconds) {
        // The sequence's side: a new target every 50 ms, a 10 mm sweep at 0.2 Hz.
        Eigen::Isometry3d target = limiter.kinematics().home();
        target.translation().x() += 10.0 * std::sin(2.0 * units::kPi * 0.2 * (clock.nowS() - start));
        loop.setTarget({.probe = target, .stampS = clock.nowS()});
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    loop.stop();
    const auto& j = loop.jitter();
    const auto stats = loop.stats();
    return {
        {"p50_us", j.quantile(0.5)},
        {"p99_us", j.quantile(0.99)},
        {"max_us", j.max()},
        {"missed", static_cast<double>(stats.missed)},
        {"cycles", static_cast<double>(stats.cycles)},
        {"limiter_rejections", static_cast<double>(stats.limiterRejections)},
        {"enabled", stats.robot == devices::RobotState::Enabled ? 1.0 : 0.0},
    };
}

}  // namespace

Benchmark controlBenchmark() {
    return {.name = "control",
            .description = "200 Hz control loop with simulated CANopen drives: wake-up jitter (default 60 s)",
            .run = runControl,
            .defaultSeconds = 60.0};
}

}  // namespace sonopilot::bench
