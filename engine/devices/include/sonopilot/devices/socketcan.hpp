#pragma once
// A raw SocketCAN transport: one `struct can_frame` per read or write, bound to one interface.
//
// Besides opening a named interface it takes an already-open descriptor, so the same code runs over a
// socketpair(AF_UNIX, SOCK_SEQPACKET) in tests (which keeps one 16-byte frame per message, as a raw CAN
// socket does) and on machines whose kernel has no CAN family.

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include <linux/can.h>

#include "sonopilot/devices/device_status.hpp"

namespace sonopilot::devices {

/// Owns one file descriptor and closes it.
class UniqueFd {
public:
    UniqueFd() noexcept = default;
    explicit UniqueFd(int fd) noexcept : fd_(fd) {}
    ~UniqueFd();
    UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
    UniqueFd& operator=(UniqueFd&& other) noexcept;
    UniqueFd(const UniqueFd&) = delete;
    UniqueFd& operator=(const UniqueFd&) = delete;

    [[nodiscard]] int get() const noexcept { return fd_; }
    [[nodiscard]] bool valid() const noexcept { return fd_ >= 0; }
    int release() noexcept;

private:
    int fd_ = -1;
};

enum class CanIoStatus {
    Ok,
    Timeout,    ///< nothing arrived within the timeout
    Malformed,  ///< a message of the wrong size arrived; it was dropped
    Closed,     ///< the peer closed the descriptor
    Error,      ///< the OS reported an error (see errno)
};

class SocketCanTransport {
public:
    /// Opens and binds a raw CAN socket on `interfaceName`, with error frames enabled. Throws DeviceError
    /// naming the interface and the OS error (EAFNOSUPPORT where the kernel has no CAN family, ENODEV for a
    /// missing one).
    [[nodiscard]] static SocketCanTransport open(const std::string& interfaceName);

    /// Takes over an open descriptor that carries one can_frame per message. `restarter` is what restart()
    /// does (none: restart() fails).
    SocketCanTransport(UniqueFd fd, std::string name, std::function<bool()> restarter = {}) noexcept;

    [[nodiscard]] CanIoStatus send(const can_frame& frame) noexcept;
    [[nodiscard]] CanIoStatus receive(can_frame& frame, std::chrono::milliseconds timeout) noexcept;
    [[nodiscard]] const std::string& name() const noexcept { return name_; }
    /// Restarts a bus-off controller: libsocketcan's can_do_restart for a named interface (needs
    /// CAP_NET_ADMIN), the given restarter for a descriptor. Returns false when it could not.
    [[nodiscard]] bool restart();
    /// Frames the kernel dropped from this socket's receive queue since the last call (SO_RXQ_OVFL).
    [[nodiscard]] std::uint32_t takeKernelDrops() noexcept;

    /// The status the self-check reports: opens the interface and closes it again.
    [[nodiscard]] static DeviceStatus probe(const std::string& interfaceName);

private:
    UniqueFd fd_;
    std::string name_;
    std::function<bool()> restarter_;
    std::uint32_t kernelDropsSeen_ = 0;  ///< the kernel's running count, as last read
    std::uint32_t kernelDropsTaken_ = 0;
};

}  // namespace sonopilot::devices
