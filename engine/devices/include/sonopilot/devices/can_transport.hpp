#pragma once
// What the CANopen master and the simulated drives read and write: one `struct can_frame` per message, in
// order. Two kinds stand behind it: SocketCanTransport (a raw SocketCAN socket, or any descriptor that keeps
// one frame per message, such as a socketpair), and the ends of an in-process link, InProcessCanEnd (the
// simulated bus of `devices.robot.backend = canopen-sim`, without the kernel).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <linux/can.h>

namespace sonopilot::devices {

enum class CanIoStatus {
    Ok,
    Timeout,    ///< nothing arrived within the timeout
    Malformed,  ///< a message of the wrong size arrived; it was dropped
    Closed,     ///< the peer closed its end
    Error,      ///< the transport could not take the frame (the OS's error, or a full queue)
};

class CanTransport {
public:
    /// What a batch send did: how many frames left, in order, and the status of the first that did not.
    struct SendResult {
        CanIoStatus status = CanIoStatus::Ok;
        std::size_t sent = 0;
    };

    CanTransport() = default;
    virtual ~CanTransport() = default;
    CanTransport(const CanTransport&) = delete;
    CanTransport& operator=(const CanTransport&) = delete;

    [[nodiscard]] CanIoStatus send(const can_frame& frame) noexcept {
        return send(std::span<const can_frame>(&frame, 1)).status;
    }
    /// Sends the frames in order; stops at the first the transport does not take.
    [[nodiscard]] virtual SendResult send(std::span<const can_frame> frames) noexcept = 0;
    /// The next received frame; waits up to `timeout` (zero: only what is queued now).
    [[nodiscard]] virtual CanIoStatus receive(can_frame& frame,
                                              std::chrono::milliseconds timeout) noexcept = 0;
    /// receive(frame, 0) for a loop that drains the queue once a cycle, until Timeout: the drain takes what
    /// was queued when it began; a frame that arrives during it is the next drain's.
    [[nodiscard]] virtual CanIoStatus receiveQueued(can_frame& frame) noexcept = 0;
    [[nodiscard]] virtual const std::string& name() const noexcept = 0;
    /// Restarts a bus-off controller. Returns false when it could not.
    [[nodiscard]] virtual bool restart() = 0;
    /// Frames lost from this end's receive queue since the last call (the kernel's SO_RXQ_OVFL count).
    [[nodiscard]] virtual std::uint32_t takeDrops() noexcept = 0;

protected:
    CanTransport(CanTransport&&) noexcept = default;
    CanTransport& operator=(CanTransport&&) noexcept = default;
};

}  // namespace sonopilot::devices
