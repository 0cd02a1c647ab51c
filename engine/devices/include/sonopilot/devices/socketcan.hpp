#pragma once
// A raw SocketCAN transport: one `struct can_frame` per message, bound to one interface. Receiving reads up
// to kBatch queued frames with one recvmmsg() and hands them out one by one; a batch of frames leaves with
// one sendmmsg(). The 200 Hz control thread moves some fourteen frames a cycle, and a system call each was
// most of its time.
//
// Besides opening a named interface it takes an already-open descriptor, so the same code runs over a
// socketpair(AF_UNIX, SOCK_SEQPACKET) in tests (which keeps one 16-byte frame per message, as a raw CAN
// socket does) and on machines whose kernel has no CAN family.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>

#include <linux/can.h>

#include "sonopilot/devices/can_transport.hpp"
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

class SocketCanTransport final : public CanTransport {
public:
    /// Opens and binds a raw CAN socket on `interfaceName`, with error frames enabled. Throws DeviceError
    /// naming the interface and the OS error (EAFNOSUPPORT where the kernel has no CAN family, ENODEV for a
    /// missing one).
    [[nodiscard]] static SocketCanTransport open(const std::string& interfaceName);

    /// Takes over an open descriptor that carries one can_frame per message. `restarter` is what restart()
    /// does (none: restart() fails).
    SocketCanTransport(UniqueFd fd, std::string name, std::function<bool()> restarter = {}) noexcept;

    ~SocketCanTransport() override = default;
    SocketCanTransport(SocketCanTransport&&) noexcept = default;
    SocketCanTransport& operator=(SocketCanTransport&&) noexcept = default;

    static constexpr std::size_t kBatch = 16;  ///< frames per system call, either way

    using CanTransport::send;
    /// Sends the frames in order, kBatch per system call; stops at the first the OS does not take.
    [[nodiscard]] SendResult send(std::span<const can_frame> frames) noexcept override;
    /// The next received frame. Frames already read in a batch come first; otherwise waits up to `timeout`
    /// (zero: only what is queued now) and reads what is queued.
    [[nodiscard]] CanIoStatus receive(can_frame& frame, std::chrono::milliseconds timeout) noexcept override;
    /// A batch that read fewer than kBatch frames emptied the queue, so once its frames are taken the next
    /// call says Timeout without a system call.
    [[nodiscard]] CanIoStatus receiveQueued(can_frame& frame) noexcept override;
    [[nodiscard]] const std::string& name() const noexcept override { return name_; }
    /// libsocketcan's can_do_restart for a named interface (needs CAP_NET_ADMIN), the given restarter for a
    /// descriptor.
    [[nodiscard]] bool restart() override;
    /// Frames the kernel dropped from this socket's receive queue since the last call (SO_RXQ_OVFL).
    [[nodiscard]] std::uint32_t takeDrops() noexcept override;

    /// The status the self-check reports: opens the interface and closes it again.
    [[nodiscard]] static DeviceStatus probe(const std::string& interfaceName);

private:
    CanIoStatus readBatch() noexcept;

    UniqueFd fd_;
    std::string name_;
    // One byte more than a frame per message, so that an oversized message shows up as malformed rather than
    // truncated.
    std::array<std::array<unsigned char, sizeof(can_frame) + 1>, kBatch> rx_{};
    std::array<unsigned, kBatch> rxSize_{};
    std::size_t rxNext_ = 0;
    std::size_t rxCount_ = 0;
    bool drained_ = false;  ///< the last batch read emptied the queue (receiveQueued)
    std::function<bool()> restarter_;
    std::uint32_t kernelDropsSeen_ = 0;  ///< the kernel's running count, as last read
    std::uint32_t kernelDropsTaken_ = 0;
};

}  // namespace sonopilot::devices
