#pragma once
// Six CiA 402 servo drives on the far end of a CAN transport (a SocketCAN socket or the in-process link): the
// bench a lab would put on the bus before the robot, and the drive model of the virtual patient's robot plant
// (`devices.robot.backend = canopen-sim`).
//
// Each drive has an object dictionary with the objects the master configures, NMT states with a boot-up
// message, a heartbeat producer and a consumer of the master's heartbeat, SDO expedited server with abort
// codes, PDO mappings set by SDO and honoured when packing and unpacking PDOs, the CiA 402 state machine,
// EMCY on a fault, and cyclic synchronous position mode: on each SYNC the latched target is followed through
// a first-order lag with a speed limit, and the actual position is reported in whole encoder counts.
//
// It is driven by pump(now): it reads every frame waiting on its transport and answers. Time is the
// caller's, so the same code runs on a virtual clock in closed-loop tests and on the steady clock on a bench.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "sonopilot/devices/can_transport.hpp"
#include "sonopilot/devices/canopen.hpp"

namespace sonopilot::devices {

/// A servo axis's position loop: a first-order lag towards the target at most at the drive's own speed. The
/// drive simulator and the virtual patient's fast robot plant both follow targets through it.
struct DriveModel {
    double lagS = 0.010;                ///< time constant of the position loop
    double maxSpeedCountsPerS = 2.0e6;  ///< the drive's own speed limit

    /// The position (counts) after dtS (s) of following `target` from `position`.
    [[nodiscard]] double follow(double position, double target, double dtS) const {
        if (dtS <= 0.0) {
            return position;
        }
        const double alpha = 1.0 - std::exp(-dtS / lagS);
        const double limit = maxSpeedCountsPerS * dtS;
        return position + std::clamp((target - position) * alpha, -limit, limit);
    }
};

class Cia402Simulator {
public:
    static constexpr int kDrives = 6;

    /// Drives with node-ids firstNode .. firstNode + 5, reading and writing `bus`.
    Cia402Simulator(std::unique_ptr<CanTransport> bus, std::uint8_t firstNode = 1, DriveModel model = {});

    /// Handles every waiting frame, produces heartbeats and checks the master's heartbeat at time nowS.
    void pump(double nowS);

    // Fault injection, for tests and for the plant.
    void injectFault(int drive, std::uint16_t emcyCode);  ///< the drive faults and sends EMCY
    void silenceHeartbeat(int drive, bool silent);        ///< stops its heartbeats (a node that died)
    void setSdoMuted(bool muted) noexcept { sdoMuted_ = muted; }
    /// Bus-off: the controller on the master's side reports it with an error frame, and nothing passes until
    /// restoreBus().
    void raiseBusOff();
    void restoreBus() noexcept { busOff_ = false; }
    /// Sets the encoder reading of a drive (for a drive that starts outside its range, say).
    void setPositionCounts(int drive, double counts);

    // What the drives see, for tests: recorded only while recording is on (off by default, so that a
    // simulator running for hours holds no growing log).
    void setRecording(bool on) noexcept { recording_ = on; }
    struct Received {
        std::uint64_t syncCount = 0;  ///< SYNCs seen before this frame
        canid_t id = 0;
    };
    [[nodiscard]] const std::vector<Received>& received() const noexcept { return received_; }
    [[nodiscard]] std::uint64_t syncCount() const noexcept { return syncCount_; }
    [[nodiscard]] canopen::Cia402State state(int drive) const { return drives_.at(idx(drive)).state; }
    [[nodiscard]] canopen::NmtState nmt(int drive) const { return drives_.at(idx(drive)).nmt; }
    [[nodiscard]] double positionCounts(int drive) const { return drives_.at(idx(drive)).position; }
    [[nodiscard]] std::int32_t targetCounts(int drive) const { return drives_.at(idx(drive)).target; }
    /// The SYNC count at which the drive last left operation enabled (quick stop, fault, disable); -1: never.
    [[nodiscard]] long long stoppedAtSync(int drive) const { return drives_.at(idx(drive)).stoppedAtSync; }

private:
    struct Drive {
        std::uint8_t node = 0;
        canopen::NmtState nmt = canopen::NmtState::BootUp;
        bool bootSent = false;
        canopen::Cia402State state = canopen::Cia402State::SwitchOnDisabled;
        std::map<std::uint32_t, std::uint32_t> od;  ///< (index << 8 | sub) -> value
        std::uint16_t controlword = 0;
        std::uint16_t latchedControlword = 0;
        std::int32_t latchedTarget = 0;
        bool rpdoPending = false;
        std::int32_t target = 0;
        double position = 0.0;
        double lastHeartbeatS = -1e9;
        double masterHeartbeatS = -1.0;  ///< when the master's heartbeat was last seen; <0: not yet
        bool silent = false;
        long long stoppedAtSync = -1;
    };

    static std::size_t idx(int drive) { return static_cast<std::size_t>(drive); }
    void boot(Drive& d);
    void handle(const can_frame& f, double nowS);
    void handleSdo(Drive& d, const can_frame& f);
    void handleSync(double nowS);
    void applyControlword(Drive& d, std::uint16_t cw);
    void enterState(Drive& d, canopen::Cia402State s);
    void fault(Drive& d, std::uint16_t code);
    [[nodiscard]] std::uint32_t read(const Drive& d, canopen::Object o) const;
    void send(const can_frame& f);
    void send(std::span<const can_frame> frames);  ///< in one batch; nothing passes a bus-off controller

    std::unique_ptr<CanTransport> bus_;  ///< never null
    DriveModel model_;
    std::array<Drive, kDrives> drives_{};
    std::vector<Received> received_;
    std::uint64_t syncCount_ = 0;
    double lastSyncS_ = -1.0;
    bool sdoMuted_ = false;
    bool busOff_ = false;
    bool recording_ = false;
};

}  // namespace sonopilot::devices
