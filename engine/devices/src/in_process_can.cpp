#include "sonopilot/devices/in_process_can.hpp"

#include <algorithm>
#include <array>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <mutex>

namespace sonopilot::devices {
namespace {

// One message as it was sent: a frame's bytes, or a test's malformed ones (one byte more than a frame is
// enough to tell an oversized message, as SocketCanTransport's receive buffer does).
struct Message {
    std::array<unsigned char, sizeof(can_frame) + 1> bytes{};
    std::size_t size = 0;
};

// A fixed ring of kCapacity messages: the 200 Hz cycle allocates nothing.
class Queue {
public:
    [[nodiscard]] bool full() const noexcept { return count_ == InProcessCanEnd::kCapacity; }
    [[nodiscard]] std::size_t size() const noexcept { return count_; }
    void push(const void* data, std::size_t size) noexcept {
        Message& m = ring_[(head_ + count_) % InProcessCanEnd::kCapacity];
        m.size = std::min(size, m.bytes.size());
        std::memcpy(m.bytes.data(), data, m.size);
        ++count_;
    }
    [[nodiscard]] const Message& front() const noexcept { return ring_[head_]; }
    void pop() noexcept {
        head_ = (head_ + 1) % InProcessCanEnd::kCapacity;
        --count_;
    }

private:
    std::array<Message, InProcessCanEnd::kCapacity> ring_{};
    std::size_t head_ = 0;
    std::size_t count_ = 0;
};

}  // namespace

struct InProcessCanEnd::Link {
    std::mutex mutex;
    std::condition_variable arrived;
    std::array<Queue, 2> toSide;  ///< the queue each side reads
    std::array<int, 2> openEnds{};
};

std::pair<std::unique_ptr<InProcessCanEnd>, std::unique_ptr<InProcessCanEnd>> InProcessCanEnd::link(
    std::string nameA, std::string nameB) {
    auto shared = std::make_shared<Link>();
    std::unique_ptr<InProcessCanEnd> a(new InProcessCanEnd(shared, 0, std::move(nameA)));
    std::unique_ptr<InProcessCanEnd> b(new InProcessCanEnd(shared, 1, std::move(nameB)));
    return {std::move(a), std::move(b)};
}

InProcessCanEnd::InProcessCanEnd(std::shared_ptr<Link> link, int side, std::string name)
    : link_(std::move(link)), side_(side), name_(std::move(name)) {
    const std::scoped_lock lock(link_->mutex);
    ++link_->openEnds[static_cast<std::size_t>(side_)];
}

InProcessCanEnd::~InProcessCanEnd() {
    {
        const std::scoped_lock lock(link_->mutex);
        --link_->openEnds[static_cast<std::size_t>(side_)];
    }
    link_->arrived.notify_all();  // a reader waiting on the peer learns it is gone
}

std::unique_ptr<InProcessCanEnd> InProcessCanEnd::duplicate() const {
    std::unique_ptr<InProcessCanEnd> twin(new InProcessCanEnd(link_, side_, name_));
    twin->restarter_ = restarter_;
    return twin;
}

CanIoStatus InProcessCanEnd::sendRaw(std::span<const unsigned char> bytes) noexcept {
    {
        const std::scoped_lock lock(link_->mutex);
        const auto peer = static_cast<std::size_t>(1 - side_);
        if (link_->openEnds[peer] == 0) {
            return CanIoStatus::Closed;
        }
        if (link_->toSide[peer].full()) {
            return CanIoStatus::Error;
        }
        link_->toSide[peer].push(bytes.data(), bytes.size());
    }
    link_->arrived.notify_all();
    return CanIoStatus::Ok;
}

CanTransport::SendResult InProcessCanEnd::send(std::span<const can_frame> frames) noexcept {
    SendResult result;
    {
        const std::scoped_lock lock(link_->mutex);
        const auto peer = static_cast<std::size_t>(1 - side_);
        if (link_->openEnds[peer] == 0) {
            result.status = CanIoStatus::Closed;
            return result;
        }
        Queue& queue = link_->toSide[peer];
        for (const can_frame& f : frames) {
            if (queue.full()) {  // the rest does not fit
                result.status = CanIoStatus::Error;
                break;
            }
            queue.push(&f, sizeof f);
            ++result.sent;
        }
    }
    if (result.sent > 0) {
        link_->arrived.notify_all();
    }
    return result;
}

CanIoStatus InProcessCanEnd::take(can_frame& frame) {
    Queue& queue = link_->toSide[static_cast<std::size_t>(side_)];
    const Message& m = queue.front();
    const bool whole = m.size == sizeof frame;
    if (whole) {
        std::memcpy(&frame, m.bytes.data(), sizeof frame);
    }
    queue.pop();
    return whole ? CanIoStatus::Ok : CanIoStatus::Malformed;
}

CanIoStatus InProcessCanEnd::receive(can_frame& frame, std::chrono::milliseconds timeout) noexcept {
    std::unique_lock lock(link_->mutex);
    const auto mine = static_cast<std::size_t>(side_);
    const auto peer = static_cast<std::size_t>(1 - side_);
    const auto ready = [&] { return link_->toSide[mine].size() > 0 || link_->openEnds[peer] == 0; };
    if (!ready() && timeout.count() > 0) {
        link_->arrived.wait_for(lock, timeout, ready);
    }
    if (link_->toSide[mine].size() > 0) {
        return take(frame);
    }
    return link_->openEnds[peer] == 0 ? CanIoStatus::Closed : CanIoStatus::Timeout;
}

CanIoStatus InProcessCanEnd::receiveQueued(can_frame& frame) noexcept {
    const std::scoped_lock lock(link_->mutex);
    const Queue& queue = link_->toSide[static_cast<std::size_t>(side_)];
    if (!draining_) {
        draining_ = true;
        drainLeft_ = queue.size();
    }
    drainLeft_ = std::min(drainLeft_, queue.size());  // receive() may have taken some meanwhile
    if (drainLeft_ == 0) {
        draining_ = false;  // the next drain takes what has arrived since
        return link_->openEnds[static_cast<std::size_t>(1 - side_)] == 0 && queue.size() == 0
                   ? CanIoStatus::Closed
                   : CanIoStatus::Timeout;
    }
    --drainLeft_;
    return take(frame);
}

bool InProcessCanEnd::restart() {
    return restarter_ && restarter_();
}

}  // namespace sonopilot::devices
