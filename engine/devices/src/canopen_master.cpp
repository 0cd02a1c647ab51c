#include "sonopilot/devices/canopen_master.hpp"

#include <cmath>
#include <cstdio>

#include <linux/can/error.h>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/log.hpp"

namespace sonopilot::devices {

using namespace canopen;

namespace {

constexpr log::Category kLog{"robot"};

std::string objectText(Object o) {
    std::array<char, 16> text{};
    std::snprintf(text.data(), text.size(), "0x%04X:%02X", o.index, o.sub);
    return text.data();
}

SdoRequest writeReq(Object o, std::uint32_t value, std::uint8_t size = 4) {
    return {.write = true, .object = o, .value = value, .size = size};
}

}  // namespace

const char* robotStateName(RobotState state) noexcept {
    switch (state) {
        case RobotState::Disabled:
            return "disabled";
        case RobotState::Enabling:
            return "enabling";
        case RobotState::Enabled:
            return "enabled";
        case RobotState::QuickStopped:
            return "quick-stopped";
        case RobotState::Fault:
            return "fault";
        case RobotState::BusOff:
            return "bus-off";
    }
    return "unknown";
}

CanOpenSettings canOpenSettingsFromConfig(const config::Config& c) {
    CanOpenSettings s;
    s.firstNode = static_cast<std::uint8_t>(c.getInt("devices.robot.first_node"));
    s.countsPerUnit = c.getNumber("devices.robot.counts_per_unit");
    s.heartbeatTimeoutS = static_cast<double>(c.getInt("devices.robot.heartbeat_timeout_ms")) / 1000.0;
    s.driveHeartbeatMs = static_cast<std::uint16_t>(c.getInt("devices.robot.drive_heartbeat_ms"));
    s.sdoTimeoutS = static_cast<double>(c.getInt("devices.robot.sdo_timeout_ms")) / 1000.0;
    s.busOffRestartS = static_cast<double>(c.getInt("devices.robot.bus_off_restart_ms")) / 1000.0;
    return s;
}

CanOpenMaster::CanOpenMaster(std::unique_ptr<CanTransport> bus, CanOpenSettings settings)
    : bus_(std::move(bus)), settings_(settings) {
    if (!bus_) {
        throw UsageError("CanOpenMaster: no CAN transport");
    }
    for (int i = 0; i < kDrives; ++i) {
        axes_[static_cast<std::size_t>(i)].node = static_cast<std::uint8_t>(settings_.firstNode + i);
    }
}

bool CanOpenMaster::send(const can_frame& f) {
    return send(std::span<const can_frame>(&f, 1));
}

bool CanOpenMaster::send(std::span<const can_frame> frames) {
    if (state_ == RobotState::BusOff) {
        return false;
    }
    const auto result = bus_->send(frames);
    counters_.framesOut += result.sent;
    return result.status == CanIoStatus::Ok;
}

void CanOpenMaster::queueConfiguration(Axis& a) {
    const std::uint8_t n = a.node;
    const auto add = [&](const SdoRequest& r) {
        a.sdo.push_back({.ticket = 0, .request = r, .configuration = true});
    };
    // RPDO1: controlword and target position, applied on each SYNC.
    add(writeReq(kRpdo1CobId, kPdoDisabled | (kRpdo1Base + n)));
    add(writeReq({kRpdo1Mapping, 0}, 0, 1));
    add(writeReq({kRpdo1Mapping, 1}, mappingEntry(kControlword, 16)));
    add(writeReq({kRpdo1Mapping, 2}, mappingEntry(kTargetPosition, 32)));
    add(writeReq({kRpdo1Mapping, 0}, 2, 1));
    add(writeReq(kRpdo1Type, 1, 1));
    add(writeReq(kRpdo1CobId, kRpdo1Base + n));
    // TPDO1: statusword and actual position, sent on each SYNC.
    add(writeReq(kTpdo1CobId, kPdoDisabled | (kTpdo1Base + n)));
    add(writeReq({kTpdo1Mapping, 0}, 0, 1));
    add(writeReq({kTpdo1Mapping, 1}, mappingEntry(kStatusword, 16)));
    add(writeReq({kTpdo1Mapping, 2}, mappingEntry(kPositionActual, 32)));
    add(writeReq({kTpdo1Mapping, 0}, 2, 1));
    add(writeReq(kTpdo1Type, 1, 1));
    add(writeReq(kTpdo1CobId, kTpdo1Base + n));
    add(writeReq(kModesOfOperation, kModeCyclicSyncPosition, 1));
    add(writeReq(kCyclePeriodUs, static_cast<std::uint32_t>(std::lround(settings_.cycleS * 1e6))));
    add(writeReq(kProducerHeartbeatMs, settings_.driveHeartbeatMs, 2));
    add(writeReq(kConsumerHeartbeat,
                 (std::uint32_t{settings_.masterNode} << 16) | settings_.driveConsumerMs));
}

void CanOpenMaster::enable(double nowS) {
    if (state_ == RobotState::BusOff) {
        kLog.log(log::Level::Warn, "enable refused: the CAN bus is off; restart it first");
        return;
    }
    state_ = RobotState::Enabling;
    phase_ = Phase::Configuring;
    fault_.clear();
    enabledAtS_ = nowS;
    for (Axis& a : axes_) {
        std::erase_if(a.sdo, [](const PendingSdo& p) { return p.configuration; });
        queueConfiguration(a);
        // Armed now: a drive that never sends its first heartbeat blocks enabling within the consumer time.
        a.heartbeatS = nowS;
        a.heartbeatSeen = false;
        a.statusword.reset();
        a.positionSeen = false;
    }
    // Into pre-operational, so that the PDOs can be remapped.
    (void)send(frame(kNmtId, {static_cast<std::uint8_t>(NmtCommand::EnterPreOperational), 0}));
    kLog.log(log::Level::Info, "enabling %d drives on %s", kDrives, bus_->name().c_str());
}

void CanOpenMaster::stopAll(RobotState state, const std::string& reason, double nowS) {
    if (state_ != RobotState::BusOff) {
        for (const Axis& a : axes_) {
            // By SDO, which needs no SYNC: no cyclic frame leaves after this.
            (void)send(sdoRequestFrame(a.node, writeReq(kControlword, controlword::kQuickStop, 2)));
        }
        state_ = state;
    }
    stoppedAtS_ = nowS;
    fault_ = reason;
    kLog.log(state == RobotState::QuickStopped ? log::Level::Warn : log::Level::Error,
             "quick stop of all axes: %s", reason.c_str());
}

void CanOpenMaster::quickStop(const std::string& reason, double nowS) {
    stopAll(RobotState::QuickStopped, reason, nowS);
}

bool CanOpenMaster::restartBus(double nowS) {
    if (state_ != RobotState::BusOff) {
        return false;
    }
    if (!bus_->restart()) {
        kLog.log(log::Level::Error, "%s: CAN controller restart after bus-off failed", bus_->name().c_str());
        return false;
    }
    state_ = RobotState::Disabled;
    fault_ = "restarted after bus-off; enable to resume";
    lastMasterHeartbeatS_ = nowS - 1.0;
    kLog.log(log::Level::Warn,
             "%s: CAN controller restarted after bus-off; the robot stays disabled until enabled",
             bus_->name().c_str());
    return true;
}

CanOpenMaster::SdoTicket CanOpenMaster::submitSdo(int drive, const SdoRequest& request, double nowS) {
    const SdoTicket ticket = nextTicket_++;
    axes_.at(static_cast<std::size_t>(drive)).sdo.push_back({.ticket = ticket, .request = request});
    serviceSdo(nowS);
    return ticket;
}

CanOpenMaster::SdoResult CanOpenMaster::sdoResult(SdoTicket ticket) const {
    for (const auto& [t, r] : results_) {
        if (t == ticket) {
            return r;
        }
    }
    return {};
}

void CanOpenMaster::serviceSdo(double nowS) {
    for (Axis& a : axes_) {
        if (a.sdo.empty()) {
            continue;
        }
        PendingSdo& p = a.sdo.front();
        if (!p.sent) {
            p.sent = send(sdoRequestFrame(a.node, p.request));
            p.deadlineS = nowS + settings_.sdoTimeoutS;
            continue;
        }
        if (nowS > p.deadlineS) {
            const std::string what = "drive " + std::to_string(a.node) + ": SDO " +
                                     (p.request.write ? "write " : "read ") + objectText(p.request.object) +
                                     " timed out after " +
                                     std::to_string(std::lround(settings_.sdoTimeoutS * 1000.0)) + " ms";
            if (p.configuration) {
                a.sdo.clear();
                stopAll(RobotState::Fault, what, nowS);
            } else {
                results_.emplace_back(p.ticket, SdoResult{.status = SdoResult::Status::TimedOut});
                kLog.log(log::Level::Warn, "%s", what.c_str());
                a.sdo.pop_front();
            }
        }
    }
    while (results_.size() > 64) {
        results_.pop_front();
    }
}

void CanOpenMaster::handle(const can_frame& f, double nowS) {
    ++counters_.framesIn;
    if ((f.can_id & CAN_ERR_FLAG) != 0) {
        ++counters_.errorFrames;
        if ((f.can_id & CAN_ERR_BUSOFF) != 0) {
            if (state_ != RobotState::BusOff) {
                const bool wasRunning = running();
                state_ = RobotState::BusOff;
                busOffAtS_ = nowS;
                stoppedAtS_ = nowS;
                fault_ = "bus-off on " + bus_->name() + (wasRunning ? " while the drives were enabled" : "");
                kLog.log(log::Level::Error, "%s: the drives stop on their master-heartbeat watchdog",
                         fault_.c_str());
            }
        } else if ((f.can_id & CAN_ERR_CRTL) != 0 && f.len > 1 &&
                   (f.data[1] & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0) {
            ++counters_.rxOverflows;
            kLog.log(log::Level::Warn, "%s: CAN controller buffer overflow, frames lost",
                     bus_->name().c_str());
        }
        return;
    }
    if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0) {
        ++counters_.unknownId;
        return;
    }
    const canid_t id = f.can_id & CAN_SFF_MASK;
    const canid_t function = id & 0x780;
    const int node = static_cast<int>(id & 0x7F);
    const int index = node - settings_.firstNode;
    if (index < 0 || index >= kDrives || function == kNmtId) {
        ++counters_.unknownId;
        return;
    }
    Axis& a = axes_[static_cast<std::size_t>(index)];
    // Named only on the rare paths that report something: no allocation for the cyclic frames.
    const auto name = [&a] { return "drive " + std::to_string(a.node); };
    switch (function) {
        case kHeartbeatBase: {
            if (f.len != 1) {
                ++counters_.malformed;
                return;
            }
            const auto nmt = static_cast<NmtState>(f.data[0]);
            if (nmt == NmtState::BootUp && state_ == RobotState::Enabled) {
                stopAll(RobotState::Fault, name() + " rebooted", nowS);
            }
            a.nmt = nmt;
            a.heartbeatS = nowS;
            a.heartbeatSeen = true;
            return;
        }
        case kTpdo1Base:
            if (f.len != 6) {
                ++counters_.malformed;
                return;
            }
            a.statusword = get16(f, 0);
            a.positionCounts = static_cast<std::int32_t>(get32(f, 2));
            a.positionSeen = true;
            if (state_ == RobotState::Enabled &&
                decodeStatusword(*a.statusword) != Cia402State::OperationEnabled) {
                stopAll(
                    RobotState::Fault,
                    name() + " left operation enabled (" + stateName(decodeStatusword(*a.statusword)) + ")",
                    nowS);
            }
            return;
        case kEmcyBase: {
            const auto emcy = parseEmcy(f);
            if (!emcy) {
                ++counters_.malformed;
                return;
            }
            ++counters_.emcy;
            if (emcy->code == 0) {
                kLog.log(log::Level::Info, "%s: error reset", name().c_str());
                return;
            }
            const std::string what = name() + " EMCY " + emcyText(emcy->code);
            if (running()) {
                stopAll(RobotState::Fault, what, nowS);
            } else {
                kLog.log(log::Level::Warn, "%s", what.c_str());
            }
            return;
        }
        case kSdoReplyBase: {
            const auto reply = parseSdoReply(f);
            if (!reply) {
                ++counters_.malformed;
                return;
            }
            if (a.sdo.empty() || !a.sdo.front().sent || !(a.sdo.front().request.object == reply->object)) {
                return;  // the answer to a quick stop, or a late reply
            }
            const PendingSdo p = a.sdo.front();
            a.sdo.pop_front();
            if (reply->kind == SdoReply::Kind::Aborted) {
                const std::string what = name() + ": SDO " + (p.request.write ? "write " : "read ") +
                                         objectText(p.request.object) +
                                         " aborted: " + abortText(reply->abortCode);
                if (p.configuration) {
                    a.sdo.clear();
                    stopAll(RobotState::Fault, what, nowS);
                    return;
                }
                kLog.log(log::Level::Warn, "%s", what.c_str());
                results_.emplace_back(
                    p.ticket, SdoResult{.status = SdoResult::Status::Aborted, .abortCode = reply->abortCode});
            } else if (!p.configuration) {
                results_.emplace_back(p.ticket,
                                      SdoResult{.status = SdoResult::Status::Done, .value = reply->value});
            }
            return;
        }
        default:
            ++counters_.unknownId;
            return;
    }
}

void CanOpenMaster::superviseHeartbeats(double nowS) {
    if (!running()) {
        return;
    }
    for (const Axis& a : axes_) {
        if (nowS - a.heartbeatS > settings_.heartbeatTimeoutS) {
            const long ms = std::lround(settings_.heartbeatTimeoutS * 1000.0);
            stopAll(RobotState::Fault,
                    "drive " + std::to_string(a.node) +
                        (a.heartbeatSeen ? ": heartbeat lost (none for " + std::to_string(ms) + " ms)"
                                         : ": no first heartbeat within " + std::to_string(ms) + " ms"),
                    nowS);
            return;
        }
    }
}

void CanOpenMaster::advanceStartUp(double nowS) {
    if (state_ != RobotState::Enabling) {
        return;
    }
    if (nowS - enabledAtS_ > settings_.enableTimeoutS) {
        std::string slow;
        for (const Axis& a : axes_) {
            if (!a.statusword || decodeStatusword(*a.statusword) != Cia402State::OperationEnabled) {
                slow = "drive " + std::to_string(a.node) + " (" +
                       (a.statusword ? stateName(decodeStatusword(*a.statusword)) : "no statusword") + ")";
                break;
            }
        }
        stopAll(RobotState::Fault, "enabling timed out: " + slow, nowS);
        return;
    }
    const auto all = [&](auto predicate) {
        for (const Axis& a : axes_) {
            if (!predicate(a)) {
                return false;
            }
        }
        return true;
    };
    if (phase_ == Phase::Configuring && all([](const Axis& a) { return a.sdo.empty(); })) {
        (void)send(frame(kNmtId, {static_cast<std::uint8_t>(NmtCommand::Start), 0}));
        phase_ = Phase::Starting;
    } else if (phase_ == Phase::Starting &&
               all([](const Axis& a) { return a.nmt == NmtState::Operational; })) {
        phase_ = Phase::Walking;
    } else if (phase_ == Phase::Walking && all([](const Axis& a) {
                   return a.positionSeen && a.statusword &&
                          decodeStatusword(*a.statusword) == Cia402State::OperationEnabled;
               })) {
        state_ = RobotState::Enabled;
        kLog.log(log::Level::Info, "all %d drives in operation enabled, cyclic synchronous position",
                 kDrives);
    }
}

RobotFeedback CanOpenMaster::read(double nowS) {
    can_frame f{};
    for (int budget = 0; budget < 256; ++budget) {
        const CanIoStatus status = bus_->receiveQueued(f);
        if (status == CanIoStatus::Malformed) {
            ++counters_.malformed;
            continue;
        }
        if (status != CanIoStatus::Ok) {
            break;
        }
        handle(f, nowS);
    }
    counters_.rxOverflows += bus_->takeDrops();
    serviceSdo(nowS);
    superviseHeartbeats(nowS);
    advanceStartUp(nowS);
    if (state_ == RobotState::BusOff && settings_.busOffRestartS > 0.0 &&
        nowS - busOffAtS_ >= settings_.busOffRestartS) {
        (void)restartBus(nowS);
    }
    if (state_ != RobotState::BusOff &&
        nowS - lastMasterHeartbeatS_ >= settings_.masterHeartbeatMs / 1000.0 - 1e-9) {
        (void)send(
            frame(kHeartbeatBase + settings_.masterNode, {static_cast<std::uint8_t>(NmtState::Operational)}));
        lastMasterHeartbeatS_ = nowS;
    }
    RobotFeedback fb;
    fb.state = state_;
    fb.fault = fault_;
    fb.counters = counters_;
    fb.jointsValid = true;
    for (std::size_t i = 0; i < axes_.size(); ++i) {
        fb.joints[i] = axes_[i].positionCounts / settings_.countsPerUnit;
        fb.jointsValid = fb.jointsValid && axes_[i].positionSeen;
    }
    return fb;
}

WriteStatus CanOpenMaster::write(const JointArray& setpoints, double nowS) {
    if (state_ != RobotState::Enabled && !(state_ == RobotState::Enabling && phase_ == Phase::Walking)) {
        return WriteStatus::NotEnabled;
    }
    std::array<can_frame, kDrives + 1> cycle{};  // the RPDOs, then the SYNC that latches them
    for (std::size_t i = 0; i < axes_.size(); ++i) {
        Axis& a = axes_[i];
        std::uint16_t cw = controlword::kEnableOperation;
        std::int32_t target = a.positionCounts;  // while enabling: hold where the axis is
        if (state_ == RobotState::Enabled) {
            const double counts = std::round(setpoints[i] * settings_.countsPerUnit);
            if (!std::isfinite(counts) || std::abs(counts) > 2.0e9) {
                stopAll(RobotState::Fault, "setpoint out of the encoder's range", nowS);
                return WriteStatus::NotEnabled;
            }
            target = static_cast<std::int32_t>(counts);
        } else {
            const Cia402State s =
                a.statusword ? decodeStatusword(*a.statusword) : Cia402State::NotReadyToSwitchOn;
            switch (s) {
                case Cia402State::Fault:
                case Cia402State::FaultReactionActive:
                    a.resetEdge = !a.resetEdge;  // the reset acts on the bit's rising edge
                    cw = a.resetEdge ? controlword::kFaultReset : controlword::kDisableVoltage;
                    break;
                case Cia402State::SwitchOnDisabled:
                case Cia402State::QuickStopActive:
                    cw = controlword::kShutdown;
                    break;
                case Cia402State::ReadyToSwitchOn:
                    cw = controlword::kSwitchOn;
                    break;
                case Cia402State::SwitchedOn:
                case Cia402State::OperationEnabled:
                    cw = controlword::kEnableOperation;
                    break;
                case Cia402State::NotReadyToSwitchOn:
                    cw = controlword::kDisableVoltage;
                    break;
            }
        }
        can_frame& rpdo = cycle[i];
        rpdo = frame(kRpdo1Base + a.node, {0, 0, 0, 0, 0, 0});
        put16(rpdo, 0, cw);
        put32(rpdo, 2, static_cast<std::uint32_t>(target));
    }
    cycle.back() = frame(kSyncId, {});
    return send(cycle) ? WriteStatus::Sent : WriteStatus::BusError;
}

}  // namespace sonopilot::devices
