#pragma once
// CANopen (CiA 301) and the CiA 402 drive profile: the identifiers, objects and frame codings shared by the
// master (canopen_master.hpp) and the drive simulator on the other end of the bus (cia402_simulator.hpp).

#include <cstdint>
#include <optional>
#include <string>

#include <linux/can.h>

namespace sonopilot::devices::canopen {

// Function codes of the predefined connection set; a node's COB-ID is the base plus its node-id (1..127).
inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080;
inline constexpr std::uint32_t kTpdo1Base = 0x180;  ///< drive to master: statusword, actual position
inline constexpr std::uint32_t kRpdo1Base = 0x200;  ///< master to drive: controlword, target position
inline constexpr std::uint32_t kSdoReplyBase = 0x580;
inline constexpr std::uint32_t kSdoRequestBase = 0x600;
inline constexpr std::uint32_t kHeartbeatBase = 0x700;

enum class NmtCommand : std::uint8_t {
    Start = 0x01,
    Stop = 0x02,
    EnterPreOperational = 0x80,
    ResetNode = 0x81,
    ResetCommunication = 0x82,
};

enum class NmtState : std::uint8_t {
    BootUp = 0x00,
    Stopped = 0x04,
    Operational = 0x05,
    PreOperational = 0x7F
};

/// Object dictionary entries used here.
struct Object {
    std::uint16_t index;
    std::uint8_t sub;
    friend bool operator==(Object, Object) = default;
};
inline constexpr Object kDeviceType{0x1000, 0};
inline constexpr Object kCyclePeriodUs{0x1006, 0};
inline constexpr Object kConsumerHeartbeat{0x1016, 1};  ///< (producer node-id << 16) | time in ms
inline constexpr Object kProducerHeartbeatMs{0x1017, 0};
inline constexpr Object kRpdo1CobId{0x1400, 1};
inline constexpr Object kRpdo1Type{0x1400, 2};
inline constexpr std::uint16_t kRpdo1Mapping = 0x1600;
inline constexpr Object kTpdo1CobId{0x1800, 1};
inline constexpr Object kTpdo1Type{0x1800, 2};
inline constexpr std::uint16_t kTpdo1Mapping = 0x1A00;
inline constexpr Object kControlword{0x6040, 0};
inline constexpr Object kStatusword{0x6041, 0};
inline constexpr Object kModesOfOperation{0x6060, 0};
inline constexpr Object kModesDisplay{0x6061, 0};
inline constexpr Object kPositionActual{0x6064, 0};
inline constexpr Object kTargetPosition{0x607A, 0};
inline constexpr std::uint32_t kPdoDisabled = 0x80000000U;  ///< COB-ID bit 31
inline constexpr std::uint8_t kModeCyclicSyncPosition = 8;
/// A PDO mapping entry: index << 16 | sub << 8 | bit length.
[[nodiscard]] constexpr std::uint32_t mappingEntry(Object o, std::uint8_t bits) {
    return (std::uint32_t{o.index} << 16) | (std::uint32_t{o.sub} << 8) | bits;
}

// CiA 402 controlword commands.
namespace controlword {
inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOn = 0x0007;  ///< also "disable operation"
inline constexpr std::uint16_t kEnableOperation = 0x000F;
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
inline constexpr std::uint16_t kQuickStop = 0x0002;
inline constexpr std::uint16_t kFaultReset = 0x0080;  ///< on its rising edge
}  // namespace controlword

enum class Cia402State {
    NotReadyToSwitchOn,
    SwitchOnDisabled,
    ReadyToSwitchOn,
    SwitchedOn,
    OperationEnabled,
    QuickStopActive,
    FaultReactionActive,
    Fault,
};
[[nodiscard]] Cia402State decodeStatusword(std::uint16_t statusword) noexcept;
[[nodiscard]] std::uint16_t encodeStatusword(Cia402State state) noexcept;
[[nodiscard]] const char* stateName(Cia402State state) noexcept;

// Expedited SDO (at most 4 data bytes).
struct SdoRequest {
    bool write = false;
    Object object{0, 0};
    std::uint32_t value = 0;
    std::uint8_t size = 4;  ///< bytes, 1..4, for writes
};
struct SdoReply {
    enum class Kind { Written, Read, Aborted } kind = Kind::Aborted;
    Object object{0, 0};
    std::uint32_t value = 0;      ///< for Read
    std::uint32_t abortCode = 0;  ///< for Aborted
};
[[nodiscard]] can_frame sdoRequestFrame(std::uint8_t node, const SdoRequest& request);
/// Empty when the frame is not a well-formed SDO reply.
[[nodiscard]] std::optional<SdoReply> parseSdoReply(const can_frame& frame);
/// The server's side: the request in a frame to 0x600 + node. Empty when malformed.
[[nodiscard]] std::optional<SdoRequest> parseSdoRequest(const can_frame& frame);
[[nodiscard]] can_frame sdoReplyFrame(std::uint8_t node, const SdoReply& reply, std::uint8_t size = 4);
/// "object does not exist in the object dictionary (0x06020000)".
[[nodiscard]] std::string abortText(std::uint32_t code);

inline constexpr std::uint32_t kAbortTimeout = 0x05040000;
inline constexpr std::uint32_t kAbortUnknownCommand = 0x05040001;
inline constexpr std::uint32_t kAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kAbortNotMappable = 0x06040041;
inline constexpr std::uint32_t kAbortIncompatible = 0x06040043;
inline constexpr std::uint32_t kAbortLength = 0x06070010;
inline constexpr std::uint32_t kAbortValueRange = 0x06090030;

/// An emergency message: 16-bit error code, error register, manufacturer bytes.
struct Emcy {
    std::uint16_t code = 0;
    std::uint8_t errorRegister = 0;
};
[[nodiscard]] std::optional<Emcy> parseEmcy(const can_frame& frame);
[[nodiscard]] can_frame emcyFrame(std::uint8_t node, Emcy emcy);
/// "0x8130 heartbeat or life guard error": the CiA 301/402 class of an error code.
[[nodiscard]] std::string emcyText(std::uint16_t code);

[[nodiscard]] can_frame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes);
void put16(can_frame& f, int at, std::uint16_t v) noexcept;
void put32(can_frame& f, int at, std::uint32_t v) noexcept;
[[nodiscard]] std::uint16_t get16(const can_frame& f, int at) noexcept;
[[nodiscard]] std::uint32_t get32(const can_frame& f, int at) noexcept;

}  // namespace sonopilot::devices::canopen
