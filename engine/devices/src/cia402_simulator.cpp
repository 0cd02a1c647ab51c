#include "sonopilot/devices/cia402_simulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <span>

#include <linux/can/error.h>

#include "sonopilot/core/errors.hpp"

namespace sonopilot::devices {

using namespace canopen;

namespace {

std::uint32_t key(Object o) {
    return (std::uint32_t{o.index} << 8) | o.sub;
}

// What a drive may map, and the width of each.
bool mappable(std::uint32_t entry, bool receive) {
    if (receive) {
        return entry == mappingEntry(kControlword, 16) || entry == mappingEntry(kTargetPosition, 32);
    }
    return entry == mappingEntry(kStatusword, 16) || entry == mappingEntry(kPositionActual, 32);
}

bool leavesOperation(Cia402State from, Cia402State to) {
    return from == Cia402State::OperationEnabled && to != Cia402State::OperationEnabled;
}

}  // namespace

Cia402Simulator::Cia402Simulator(std::unique_ptr<CanTransport> bus, std::uint8_t firstNode, DriveModel model)
    : bus_(std::move(bus)), model_(model) {
    if (!bus_) {
        throw UsageError("Cia402Simulator: no CAN transport");
    }
    for (int i = 0; i < kDrives; ++i) {
        drives_[idx(i)].node = static_cast<std::uint8_t>(firstNode + i);
        boot(drives_[idx(i)]);
    }
}

void Cia402Simulator::boot(Drive& d) {
    // The object dictionary after a reset: PDOs disabled with empty mappings, no heartbeat.
    d.od = {
        {key(kDeviceType), 0x00020192},  // CiA 402 servo drive
        {key(kCyclePeriodUs), 0},
        {key(kConsumerHeartbeat), 0},
        {key(kProducerHeartbeatMs), 0},
        {key(kRpdo1CobId), kPdoDisabled | (kRpdo1Base + d.node)},
        {key(kRpdo1Type), 255},
        {key({kRpdo1Mapping, 0}), 0},
        {key({kRpdo1Mapping, 1}), 0},
        {key({kRpdo1Mapping, 2}), 0},
        {key(kTpdo1CobId), kPdoDisabled | (kTpdo1Base + d.node)},
        {key(kTpdo1Type), 255},
        {key({kTpdo1Mapping, 0}), 0},
        {key({kTpdo1Mapping, 1}), 0},
        {key({kTpdo1Mapping, 2}), 0},
        {key(kControlword), 0},
        {key(kModesOfOperation), 0},
        {key(kTargetPosition), 0},
    };
    d.nmt = NmtState::BootUp;
    d.bootSent = false;
    d.state = Cia402State::SwitchOnDisabled;
    d.controlword = 0;
    d.rpdoPending = false;
    d.masterHeartbeatS = -1.0;
    d.target = static_cast<std::int32_t>(std::lround(d.position));
}

void Cia402Simulator::send(const can_frame& f) {
    send(std::span<const can_frame>(&f, 1));
}

void Cia402Simulator::send(std::span<const can_frame> frames) {
    if (!busOff_ && !frames.empty()) {
        (void)bus_->send(frames);
    }
}

std::uint32_t Cia402Simulator::read(const Drive& d, Object o) const {
    if (o == kStatusword) {
        return encodeStatusword(d.state) | 0x0200U;  // bit 9: remote
    }
    if (o == kPositionActual) {
        return static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(d.position)));
    }
    if (o == kModesDisplay) {
        return d.od.at(key(kModesOfOperation));
    }
    return d.od.at(key(o));
}

void Cia402Simulator::pump(double nowS) {
    for (Drive& d : drives_) {
        if (!d.bootSent && !d.silent) {
            send(frame(kHeartbeatBase + d.node, {static_cast<std::uint8_t>(NmtState::BootUp)}));
            d.bootSent = true;
            d.nmt = NmtState::PreOperational;
            d.lastHeartbeatS = nowS;
        }
    }
    can_frame f{};
    while (bus_->receiveQueued(f) == CanIoStatus::Ok) {
        if (busOff_) {
            continue;  // nothing passes a bus-off controller
        }
        if (recording_) {
            received_.push_back({syncCount_, f.can_id});
        }
        handle(f, nowS);
    }
    // The drives' heartbeats due now go out together (one system call, as the TPDOs do).
    std::array<can_frame, kDrives> heartbeats{};
    std::size_t due = 0;
    for (Drive& d : drives_) {
        const std::uint32_t periodMs = d.od.at(key(kProducerHeartbeatMs));
        if (periodMs > 0 && !d.silent && nowS - d.lastHeartbeatS >= periodMs / 1000.0 - 1e-9) {
            heartbeats[due++] = frame(kHeartbeatBase + d.node, {static_cast<std::uint8_t>(d.nmt)});
            d.lastHeartbeatS = nowS;
        }
        // The drive's own watch on the master, armed as soon as its consumer time is set (not at the master's
        // first heartbeat), so that a master that never speaks stops it too.
        const std::uint32_t consumer = d.od.at(key(kConsumerHeartbeat));
        const double timeoutS = (consumer & 0xFFFF) / 1000.0;
        if (timeoutS > 0.0 && d.masterHeartbeatS < 0.0) {
            d.masterHeartbeatS = nowS;
        }
        if (timeoutS > 0.0 && d.nmt == NmtState::Operational && nowS - d.masterHeartbeatS > timeoutS &&
            d.state != Cia402State::Fault) {
            fault(d, 0x8130);
        }
    }
    if (due > 0) {
        send(std::span<const can_frame>(heartbeats.data(), due));
    }
}

void Cia402Simulator::handle(const can_frame& f, double nowS) {
    const canid_t id = f.can_id & CAN_SFF_MASK;
    if ((f.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG | CAN_EFF_FLAG)) != 0) {
        return;
    }
    if (id == kNmtId && f.len == 2) {
        for (Drive& d : drives_) {
            if (f.data[1] != 0 && f.data[1] != d.node) {
                continue;
            }
            switch (static_cast<NmtCommand>(f.data[0])) {
                case NmtCommand::Start:
                    d.nmt = NmtState::Operational;
                    break;
                case NmtCommand::Stop:
                    d.nmt = NmtState::Stopped;
                    break;
                case NmtCommand::EnterPreOperational:
                    d.nmt = NmtState::PreOperational;
                    break;
                case NmtCommand::ResetNode:
                case NmtCommand::ResetCommunication:
                    boot(d);
                    break;
            }
        }
        return;
    }
    if (id == kSyncId) {
        handleSync(nowS);
        return;
    }
    for (Drive& d : drives_) {
        const std::uint32_t consumer = d.od.at(key(kConsumerHeartbeat));
        if (consumer != 0 && id == kHeartbeatBase + ((consumer >> 16) & 0x7F) && f.len == 1) {
            d.masterHeartbeatS = nowS;
        }
        if (id == kSdoRequestBase + d.node && d.nmt != NmtState::Stopped) {
            handleSdo(d, f);
        }
        const std::uint32_t rpdo = d.od.at(key(kRpdo1CobId));
        if ((rpdo & kPdoDisabled) == 0 && id == (rpdo & CAN_SFF_MASK) && d.nmt == NmtState::Operational) {
            // Unpack by the configured mapping; a frame of the wrong length is ignored, as a drive does.
            const std::uint32_t entries = d.od.at(key({kRpdo1Mapping, 0}));
            int at = 0;
            for (std::uint8_t e = 1; e <= entries; ++e) {
                at += static_cast<int>(d.od.at(key({kRpdo1Mapping, e})) & 0xFF) / 8;
            }
            if (f.len != at) {
                continue;
            }
            at = 0;
            for (std::uint8_t e = 1; e <= entries; ++e) {
                const std::uint32_t entry = d.od.at(key({kRpdo1Mapping, e}));
                if (entry == mappingEntry(kControlword, 16)) {
                    d.latchedControlword = get16(f, at);
                } else {
                    d.latchedTarget = static_cast<std::int32_t>(get32(f, at));
                }
                at += static_cast<int>(entry & 0xFF) / 8;
            }
            d.rpdoPending = true;
        }
    }
}

void Cia402Simulator::handleSdo(Drive& d, const can_frame& f) {
    if (sdoMuted_) {
        return;
    }
    const auto request = parseSdoRequest(f);
    if (!request) {
        send(sdoReplyFrame(d.node, {.kind = SdoReply::Kind::Aborted,
                                    .object = {get16(f, 1), f.data[3]},
                                    .abortCode = kAbortUnknownCommand}));
        return;
    }
    const Object o = request->object;
    const auto abort = [&](std::uint32_t code) {
        send(sdoReplyFrame(d.node, {.kind = SdoReply::Kind::Aborted, .object = o, .abortCode = code}));
    };
    const bool readOnly = o == kStatusword || o == kPositionActual || o == kModesDisplay || o == kDeviceType;
    const bool exists = readOnly || d.od.contains(key(o));
    if (!exists) {
        abort(kAbortNoObject);
        return;
    }
    if (!request->write) {
        const std::uint8_t size =
            o == kStatusword || o == kControlword ? 2 : (o == kModesOfOperation ? 1 : 4);
        send(sdoReplyFrame(d.node, {.kind = SdoReply::Kind::Read, .object = o, .value = read(d, o)}, size));
        return;
    }
    if (readOnly) {
        abort(kAbortReadOnly);
        return;
    }
    const std::uint32_t v = request->value;
    const bool mappingObject = o.index == kRpdo1Mapping || o.index == kTpdo1Mapping;
    if (mappingObject) {
        const bool receive = o.index == kRpdo1Mapping;
        const Object cob = receive ? kRpdo1CobId : kTpdo1CobId;
        if ((d.od.at(key(cob)) & kPdoDisabled) == 0) {
            abort(kAbortIncompatible);  // a mapping changes only while its PDO is disabled
            return;
        }
        if (o.sub == 0 ? v > 2 : !mappable(v, receive)) {
            abort(o.sub == 0 ? kAbortValueRange : kAbortNotMappable);
            return;
        }
    }
    if (o == kModesOfOperation && v != kModeCyclicSyncPosition) {
        abort(kAbortValueRange);
        return;
    }
    if (o == kControlword && request->size != 2) {
        abort(kAbortLength);
        return;
    }
    d.od[key(o)] = v;
    if (o == kControlword) {
        applyControlword(d, static_cast<std::uint16_t>(v));
    }
    send(sdoReplyFrame(d.node, {.kind = SdoReply::Kind::Written, .object = o}));
}

void Cia402Simulator::enterState(Drive& d, Cia402State s) {
    if (leavesOperation(d.state, s)) {
        d.stoppedAtSync = static_cast<long long>(syncCount_);
    }
    d.state = s;
}

void Cia402Simulator::fault(Drive& d, std::uint16_t code) {
    enterState(d, Cia402State::Fault);
    d.target = static_cast<std::int32_t>(std::lround(d.position));
    send(emcyFrame(d.node, {.code = code, .errorRegister = 0x01}));
}

void Cia402Simulator::applyControlword(Drive& d, std::uint16_t cw) {
    const bool faultResetEdge = (cw & 0x80) != 0 && (d.controlword & 0x80) == 0;
    d.controlword = cw;
    using S = Cia402State;
    if (d.state == S::Fault) {
        if (faultResetEdge) {
            enterState(d, S::SwitchOnDisabled);
        }
        return;
    }
    if ((cw & 0x02) == 0) {  // disable voltage
        enterState(d, S::SwitchOnDisabled);
        return;
    }
    if ((cw & 0x04) == 0) {  // quick stop
        if (d.state == S::OperationEnabled || d.state == S::QuickStopActive) {
            enterState(d, S::QuickStopActive);
            d.target = static_cast<std::int32_t>(std::lround(d.position));
        } else {
            enterState(d, S::SwitchOnDisabled);
        }
        return;
    }
    const std::uint16_t command = cw & 0x0F;
    switch (d.state) {
        case S::SwitchOnDisabled:
            if (command == (controlword::kShutdown & 0x0F)) {
                enterState(d, S::ReadyToSwitchOn);
            }
            break;
        case S::ReadyToSwitchOn:
            if (command == controlword::kSwitchOn) {
                enterState(d, S::SwitchedOn);
            } else if (command == controlword::kEnableOperation) {
                enterState(d, S::OperationEnabled);
            }
            break;
        case S::SwitchedOn:
            if (command == controlword::kEnableOperation) {
                d.target = static_cast<std::int32_t>(std::lround(d.position));
                enterState(d, S::OperationEnabled);
            } else if (command == (controlword::kShutdown & 0x0F)) {
                enterState(d, S::ReadyToSwitchOn);
            }
            break;
        case S::OperationEnabled:
            if (command == controlword::kSwitchOn) {
                enterState(d, S::SwitchedOn);
            } else if (command == (controlword::kShutdown & 0x0F)) {
                enterState(d, S::ReadyToSwitchOn);
            }
            break;
        default:
            break;
    }
}

void Cia402Simulator::handleSync(double nowS) {
    const double dt = lastSyncS_ >= 0.0 ? std::clamp(nowS - lastSyncS_, 0.0, 0.1) : 0.0;
    lastSyncS_ = nowS;
    ++syncCount_;
    std::array<can_frame, kDrives> tpdos{};  // sent together once every drive has sampled
    std::size_t count = 0;
    for (Drive& d : drives_) {
        if (d.nmt != NmtState::Operational) {
            continue;
        }
        if (d.rpdoPending) {
            d.rpdoPending = false;
            applyControlword(d, d.latchedControlword);
            if (d.state == Cia402State::OperationEnabled &&
                d.od.at(key(kModesOfOperation)) == kModeCyclicSyncPosition) {
                d.target = d.latchedTarget;
            }
        }
        if (d.state == Cia402State::OperationEnabled || d.state == Cia402State::QuickStopActive) {
            d.position = model_.follow(d.position, d.target, dt);
        }
        const std::uint32_t tpdo = d.od.at(key(kTpdo1CobId));
        if ((tpdo & kPdoDisabled) != 0) {
            continue;
        }
        can_frame out = frame(tpdo & CAN_SFF_MASK, {});
        int at = 0;
        const std::uint32_t entries = d.od.at(key({kTpdo1Mapping, 0}));
        for (std::uint8_t e = 1; e <= entries; ++e) {
            const std::uint32_t entry = d.od.at(key({kTpdo1Mapping, e}));
            if (entry == mappingEntry(kStatusword, 16)) {
                put16(out, at, static_cast<std::uint16_t>(read(d, kStatusword)));
                at += 2;
            } else {
                put32(out, at, read(d, kPositionActual));
                at += 4;
            }
        }
        out.len = static_cast<std::uint8_t>(at);
        tpdos[count++] = out;
    }
    send(std::span<const can_frame>(tpdos.data(), count));
}

void Cia402Simulator::injectFault(int drive, std::uint16_t emcyCode) {
    fault(drives_.at(idx(drive)), emcyCode);
}

void Cia402Simulator::silenceHeartbeat(int drive, bool silent) {
    drives_.at(idx(drive)).silent = silent;
}

void Cia402Simulator::raiseBusOff() {
    can_frame error{};
    error.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
    error.len = CAN_ERR_DLC;
    (void)bus_->send(error);
    busOff_ = true;
}

void Cia402Simulator::setPositionCounts(int drive, double counts) {
    Drive& d = drives_.at(idx(drive));
    d.position = counts;
    d.target = static_cast<std::int32_t>(std::lround(counts));
}

}  // namespace sonopilot::devices
