#include "sonopilot/devices/canopen.hpp"

#include <array>
#include <cstdio>

namespace sonopilot::devices::canopen {

Cia402State decodeStatusword(std::uint16_t s) noexcept {
    // CiA 402 table of statusword bit patterns (bits 0-3, 5 and 6).
    if ((s & 0x004F) == 0x0000) {
        return Cia402State::NotReadyToSwitchOn;
    }
    if ((s & 0x004F) == 0x0040) {
        return Cia402State::SwitchOnDisabled;
    }
    if ((s & 0x006F) == 0x0021) {
        return Cia402State::ReadyToSwitchOn;
    }
    if ((s & 0x006F) == 0x0023) {
        return Cia402State::SwitchedOn;
    }
    if ((s & 0x006F) == 0x0027) {
        return Cia402State::OperationEnabled;
    }
    if ((s & 0x006F) == 0x0007) {
        return Cia402State::QuickStopActive;
    }
    if ((s & 0x004F) == 0x000F) {
        return Cia402State::FaultReactionActive;
    }
    if ((s & 0x004F) == 0x0008) {
        return Cia402State::Fault;
    }
    return Cia402State::NotReadyToSwitchOn;
}

std::uint16_t encodeStatusword(Cia402State state) noexcept {
    switch (state) {
        case Cia402State::NotReadyToSwitchOn:
            return 0x0000;
        case Cia402State::SwitchOnDisabled:
            return 0x0040;
        case Cia402State::ReadyToSwitchOn:
            return 0x0021;
        case Cia402State::SwitchedOn:
            return 0x0023;
        case Cia402State::OperationEnabled:
            return 0x0027;
        case Cia402State::QuickStopActive:
            return 0x0007;
        case Cia402State::FaultReactionActive:
            return 0x000F;
        case Cia402State::Fault:
            return 0x0008;
    }
    return 0x0000;
}

const char* stateName(Cia402State state) noexcept {
    switch (state) {
        case Cia402State::NotReadyToSwitchOn:
            return "not ready to switch on";
        case Cia402State::SwitchOnDisabled:
            return "switch on disabled";
        case Cia402State::ReadyToSwitchOn:
            return "ready to switch on";
        case Cia402State::SwitchedOn:
            return "switched on";
        case Cia402State::OperationEnabled:
            return "operation enabled";
        case Cia402State::QuickStopActive:
            return "quick stop active";
        case Cia402State::FaultReactionActive:
            return "fault reaction active";
        case Cia402State::Fault:
            return "fault";
    }
    return "unknown";
}

can_frame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
    can_frame f{};
    f.can_id = id;
    f.len = static_cast<std::uint8_t>(bytes.size());
    int i = 0;
    for (const auto b : bytes) {
        f.data[i++] = b;
    }
    return f;
}

void put16(can_frame& f, int at, std::uint16_t v) noexcept {
    f.data[at] = static_cast<std::uint8_t>(v & 0xFF);
    f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

void put32(can_frame& f, int at, std::uint32_t v) noexcept {
    for (int i = 0; i < 4; ++i) {
        f.data[at + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
    }
}

std::uint16_t get16(const can_frame& f, int at) noexcept {
    return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}

std::uint32_t get32(const can_frame& f, int at) noexcept {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) {
        v = (v << 8) | f.data[at + i];
    }
    return v;
}

namespace {

// Command specifiers of expedited transfers.
constexpr std::uint8_t kUploadRequest = 0x40;
constexpr std::uint8_t kDownloadReply = 0x60;
constexpr std::uint8_t kAbort = 0x80;

std::uint8_t downloadCommand(std::uint8_t size) {
    return static_cast<std::uint8_t>(0x23 | ((4 - size) << 2));  // expedited, size indicated
}

std::uint8_t uploadReplyCommand(std::uint8_t size) {
    return static_cast<std::uint8_t>(0x43 | ((4 - size) << 2));
}

void putObject(can_frame& f, Object o) {
    put16(f, 1, o.index);
    f.data[3] = o.sub;
}

Object getObject(const can_frame& f) {
    return {get16(f, 1), f.data[3]};
}

}  // namespace

can_frame sdoRequestFrame(std::uint8_t node, const SdoRequest& r) {
    can_frame f = frame(kSdoRequestBase + node, {0, 0, 0, 0, 0, 0, 0, 0});
    f.data[0] = r.write ? downloadCommand(r.size) : kUploadRequest;
    putObject(f, r.object);
    if (r.write) {
        put32(f, 4, r.value);
    }
    return f;
}

std::optional<SdoRequest> parseSdoRequest(const can_frame& f) {
    if (f.len != 8) {
        return std::nullopt;
    }
    SdoRequest r;
    r.object = getObject(f);
    const std::uint8_t cmd = f.data[0];
    if (cmd == kUploadRequest) {
        return r;
    }
    if ((cmd & 0xE3) == 0x23) {
        r.write = true;
        r.size = static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x3));
        r.value = get32(f, 4);
        if (r.size < 4) {
            r.value &= (1U << (8 * r.size)) - 1U;
        }
        return r;
    }
    return std::nullopt;
}

can_frame sdoReplyFrame(std::uint8_t node, const SdoReply& reply, std::uint8_t size) {
    can_frame f = frame(kSdoReplyBase + node, {0, 0, 0, 0, 0, 0, 0, 0});
    putObject(f, reply.object);
    switch (reply.kind) {
        case SdoReply::Kind::Written:
            f.data[0] = kDownloadReply;
            break;
        case SdoReply::Kind::Read:
            f.data[0] = uploadReplyCommand(size);
            put32(f, 4, reply.value);
            break;
        case SdoReply::Kind::Aborted:
            f.data[0] = kAbort;
            put32(f, 4, reply.abortCode);
            break;
    }
    return f;
}

std::optional<SdoReply> parseSdoReply(const can_frame& f) {
    if (f.len != 8) {
        return std::nullopt;
    }
    SdoReply r;
    r.object = getObject(f);
    const std::uint8_t cmd = f.data[0];
    if (cmd == kDownloadReply) {
        r.kind = SdoReply::Kind::Written;
    } else if (cmd == kAbort) {
        r.kind = SdoReply::Kind::Aborted;
        r.abortCode = get32(f, 4);
    } else if ((cmd & 0xF3) == 0x43) {
        r.kind = SdoReply::Kind::Read;
        const int size = 4 - ((cmd >> 2) & 0x3);
        r.value = get32(f, 4);
        if (size < 4) {
            r.value &= (1U << (8 * size)) - 1U;
        }
    } else {
        return std::nullopt;
    }
    return r;
}

std::string abortText(std::uint32_t code) {
    static constexpr std::array<std::pair<std::uint32_t, const char*>, 9> kTexts{{
        {kAbortTimeout, "SDO protocol timed out"},
        {kAbortUnknownCommand, "command specifier not valid or unknown"},
        {kAbortReadOnly, "attempt to write a read only object"},
        {kAbortNoObject, "object does not exist in the object dictionary"},
        {kAbortNotMappable, "object cannot be mapped to the PDO"},
        {kAbortIncompatible, "general parameter incompatibility"},
        {kAbortLength, "data type does not match, length of service parameter does not match"},
        {kAbortValueRange, "invalid value for parameter"},
        {0x08000000, "general error"},
    }};
    std::array<char, 16> hex{};
    std::snprintf(hex.data(), hex.size(), "0x%08X", code);
    for (const auto& [c, text] : kTexts) {
        if (c == code) {
            return std::string(text) + " (" + hex.data() + ")";
        }
    }
    return std::string("abort ") + hex.data();
}

std::optional<Emcy> parseEmcy(const can_frame& f) {
    if (f.len != 8) {
        return std::nullopt;
    }
    return Emcy{get16(f, 0), f.data[2]};
}

can_frame emcyFrame(std::uint8_t node, Emcy emcy) {
    can_frame f = frame(kEmcyBase + node, {0, 0, 0, 0, 0, 0, 0, 0});
    put16(f, 0, emcy.code);
    f.data[2] = emcy.errorRegister;
    return f;
}

std::string emcyText(std::uint16_t code) {
    std::array<char, 8> hex{};
    std::snprintf(hex.data(), hex.size(), "0x%04X", code);
    const char* kind = "device specific";
    switch (code >> 12) {
        case 0x0:
            kind = code == 0 ? "error reset or no error" : "generic";
            break;
        case 0x1:
            kind = "generic error";
            break;
        case 0x2:
            kind = "current";
            break;
        case 0x3:
            kind = "voltage";
            break;
        case 0x4:
            kind = "temperature";
            break;
        case 0x5:
            kind = "device hardware";
            break;
        case 0x6:
            kind = "device software";
            break;
        case 0x7:
            kind = "additional modules";
            break;
        case 0x8:
            kind = (code & 0xFFF0) == 0x8130 ? "heartbeat or life guard error" : "monitoring";
            break;
        case 0x9:
            kind = "external error";
            break;
        default:
            break;
    }
    return std::string(hex.data()) + " " + kind;
}

}  // namespace sonopilot::devices::canopen
