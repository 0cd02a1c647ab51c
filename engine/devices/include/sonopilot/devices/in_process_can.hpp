#pragma once
// An in-process CAN link: two ends that carry one struct can_frame per message, in order, as a
// socketpair(AF_UNIX, SOCK_SEQPACKET) does, but without the kernel. The simulated bus
// (`devices.robot.backend = canopen-sim`) joins the CANopen master and the six simulated drives with it: over
// a socketpair the four system calls of each 5 ms cycle took about a tenth of a headless scan's wall time.
//
// It keeps a socket's behaviour where the master can see it: a message keeps its size (so that a test can put
// malformed bytes on the link, and the receiver reports them), each direction holds at most kCapacity
// messages (a full queue refuses the rest of a batch, as a socket's send buffer does), and an end whose peer
// side is gone reads what was left and then Closed, and its sends say Closed. Its ends may be used from
// different threads.

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>

#include "sonopilot/devices/can_transport.hpp"

namespace sonopilot::devices {

class InProcessCanEnd final : public CanTransport {
public:
    static constexpr std::size_t kCapacity = 256;  ///< messages queued a direction

    /// The two ends of a new link, named `nameA` and `nameB`.
    [[nodiscard]] static std::pair<std::unique_ptr<InProcessCanEnd>, std::unique_ptr<InProcessCanEnd>> link(
        std::string nameA, std::string nameB);

    ~InProcessCanEnd() override;
    InProcessCanEnd(const InProcessCanEnd&) = delete;
    InProcessCanEnd& operator=(const InProcessCanEnd&) = delete;
    InProcessCanEnd(InProcessCanEnd&&) = delete;
    InProcessCanEnd& operator=(InProcessCanEnd&&) = delete;

    /// Another end on this one's side, as dup() gives another descriptor: it sends to the same peer and reads
    /// from the same queue, and the side stays open while either exists.
    [[nodiscard]] std::unique_ptr<InProcessCanEnd> duplicate() const;
    /// Puts `bytes` on the link as one message, whatever their size (a test's malformed frame). At most
    /// sizeof(can_frame) + 1 bytes are kept: any longer message reads as malformed all the same.
    [[nodiscard]] CanIoStatus sendRaw(std::span<const unsigned char> bytes) noexcept;
    /// What restart() does (none: restart() fails), such as restoring a simulated bus after bus-off.
    void setRestarter(std::function<bool()> restarter) { restarter_ = std::move(restarter); }

    using CanTransport::send;
    [[nodiscard]] SendResult send(std::span<const can_frame> frames) noexcept override;
    [[nodiscard]] CanIoStatus receive(can_frame& frame, std::chrono::milliseconds timeout) noexcept override;
    [[nodiscard]] CanIoStatus receiveQueued(can_frame& frame) noexcept override;
    [[nodiscard]] const std::string& name() const noexcept override { return name_; }
    [[nodiscard]] bool restart() override;
    /// Always 0: a full queue refuses frames at the sender rather than losing them at the receiver.
    [[nodiscard]] std::uint32_t takeDrops() noexcept override { return 0; }

private:
    struct Link;
    InProcessCanEnd(std::shared_ptr<Link> link, int side, std::string name);
    [[nodiscard]] CanIoStatus take(can_frame& frame);  ///< with the link's lock held and a message queued

    std::shared_ptr<Link> link_;
    int side_;  ///< 0 or 1; this end reads the queue to its side and sends to the other
    std::string name_;
    std::function<bool()> restarter_;
    bool draining_ = false;      ///< inside a receiveQueued() drain
    std::size_t drainLeft_ = 0;  ///< messages the drain may still take (those queued when it began)
};

}  // namespace sonopilot::devices
