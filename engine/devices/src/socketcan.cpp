#include "sonopilot/devices/socketcan.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

#include <libsocketcan.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "sonopilot/core/errors.hpp"

namespace sonopilot::devices {
namespace {

std::string osError(int err) {
    return std::string(std::strerror(err)) + " (errno " + std::to_string(err) + ")";
}

}  // namespace

UniqueFd::~UniqueFd() {
    if (fd_ >= 0) {
        ::close(fd_);
    }
}

UniqueFd& UniqueFd::operator=(UniqueFd&& other) noexcept {
    if (this != &other) {
        UniqueFd old(fd_);
        fd_ = other.release();
    }
    return *this;
}

int UniqueFd::release() noexcept {
    const int fd = fd_;
    fd_ = -1;
    return fd;
}

SocketCanTransport SocketCanTransport::open(const std::string& interfaceName) {
    UniqueFd fd(::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW));
    if (!fd.valid()) {
        throw DeviceError(interfaceName + ": cannot open a raw CAN socket: " + osError(errno));
    }
    if (interfaceName.size() >= IFNAMSIZ) {
        throw DeviceError(interfaceName + ": interface name longer than " + std::to_string(IFNAMSIZ - 1));
    }
    const unsigned index = ::if_nametoindex(interfaceName.c_str());
    if (index == 0) {
        throw DeviceError(interfaceName + ": no such CAN interface: " + osError(errno));
    }
    // Error frames (bus-off, controller problems) are delivered as frames with CAN_ERR_FLAG set.
    const can_err_mask_t errorMask = CAN_ERR_MASK;
    if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errorMask, sizeof(errorMask)) != 0) {
        throw DeviceError(interfaceName + ": cannot enable CAN error frames: " + osError(errno));
    }
    // The kernel counts what it drops from the receive queue; recvmsg() reports the count.
    const int one = 1;
    if (::setsockopt(fd.get(), SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one)) != 0) {
        throw DeviceError(interfaceName + ": cannot enable receive-overflow counting: " + osError(errno));
    }
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = static_cast<int>(index);
    if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {  // NOLINT
        throw DeviceError(interfaceName + ": cannot bind the CAN socket: " + osError(errno));
    }
    return {std::move(fd), interfaceName,
            [interfaceName] { return ::can_do_restart(interfaceName.c_str()) == 0; }};
}

SocketCanTransport::SocketCanTransport(UniqueFd fd, std::string name,
                                       std::function<bool()> restarter) noexcept
    : fd_(std::move(fd)), name_(std::move(name)), restarter_(std::move(restarter)) {}

bool SocketCanTransport::restart() {
    return restarter_ && restarter_();
}

std::uint32_t SocketCanTransport::takeDrops() noexcept {
    const std::uint32_t n = kernelDropsSeen_ - kernelDropsTaken_;
    kernelDropsTaken_ = kernelDropsSeen_;
    return n;
}

SocketCanTransport::SendResult SocketCanTransport::send(std::span<const can_frame> frames) noexcept {
    SendResult result;
    std::array<iovec, kBatch> io{};
    std::array<mmsghdr, kBatch> messages{};
    while (result.sent < frames.size()) {
        const std::size_t count = std::min(kBatch, frames.size() - result.sent);
        for (std::size_t i = 0; i < count; ++i) {
            // sendmmsg() only reads the frames; iovec has no const member.
            io[i] = {.iov_base = const_cast<can_frame*>(&frames[result.sent + i]),  // NOLINT
                     .iov_len = sizeof(can_frame)};
            messages[i] = {};
            messages[i].msg_hdr.msg_iov = &io[i];
            messages[i].msg_hdr.msg_iovlen = 1;
        }
        const int n =
            ::sendmmsg(fd_.get(), messages.data(), static_cast<unsigned>(count), MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n < 0) {
            result.status = errno == EPIPE ? CanIoStatus::Closed : CanIoStatus::Error;
            return result;
        }
        for (int i = 0; i < n; ++i) {
            if (messages[static_cast<std::size_t>(i)].msg_len != sizeof(can_frame)) {
                result.status = CanIoStatus::Error;
                return result;
            }
            ++result.sent;
        }
        if (static_cast<std::size_t>(n) < count) {  // the rest did not fit the queue
            result.status = CanIoStatus::Error;
            return result;
        }
    }
    return result;
}

CanIoStatus SocketCanTransport::readBatch() noexcept {
    std::array<iovec, kBatch> io{};
    std::array<mmsghdr, kBatch> messages{};
    alignas(cmsghdr) std::array<std::array<unsigned char, CMSG_SPACE(sizeof(std::uint32_t))>, kBatch>
        control{};
    for (std::size_t i = 0; i < kBatch; ++i) {
        io[i] = {.iov_base = rx_[i].data(), .iov_len = rx_[i].size()};
        messages[i].msg_hdr.msg_iov = &io[i];
        messages[i].msg_hdr.msg_iovlen = 1;
        messages[i].msg_hdr.msg_control = control[i].data();
        messages[i].msg_hdr.msg_controllen = control[i].size();
    }
    const int n = ::recvmmsg(fd_.get(), messages.data(), kBatch, MSG_DONTWAIT, nullptr);
    if (n < 0) {
        return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? CanIoStatus::Timeout
                                                                         : CanIoStatus::Error;
    }
    if (n == 0) {
        return CanIoStatus::Timeout;
    }
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
        msghdr& m = messages[i].msg_hdr;
        for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
            if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
                std::memcpy(&kernelDropsSeen_, CMSG_DATA(c), sizeof(kernelDropsSeen_));
            }
        }
        rxSize_[i] = messages[i].msg_len;  // 0: the peer closed (a closed stream reads as empty messages)
    }
    rxNext_ = 0;
    rxCount_ = static_cast<std::size_t>(n);
    drained_ = rxCount_ < kBatch;
    return CanIoStatus::Ok;
}

CanIoStatus SocketCanTransport::receiveQueued(can_frame& frame) noexcept {
    if (rxNext_ == rxCount_ && drained_) {
        drained_ = false;  // the next drain reads again
        return CanIoStatus::Timeout;
    }
    return receive(frame, std::chrono::milliseconds(0));
}

CanIoStatus SocketCanTransport::receive(can_frame& frame, std::chrono::milliseconds timeout) noexcept {
    if (rxNext_ == rxCount_) {
        if (timeout.count() > 0) {
            pollfd pfd{.fd = fd_.get(), .events = POLLIN, .revents = 0};
            const int ready = ::poll(&pfd, 1, static_cast<int>(timeout.count()));
            if (ready == 0) {
                return CanIoStatus::Timeout;
            }
            if (ready < 0) {
                return errno == EINTR ? CanIoStatus::Timeout : CanIoStatus::Error;
            }
        }
        const CanIoStatus status = readBatch();
        if (status != CanIoStatus::Ok) {
            return status;
        }
    }
    const std::size_t i = rxNext_++;
    if (rxSize_[i] == 0) {
        rxNext_ = rxCount_ = 0;  // and again at the next call: the peer stays closed
        return CanIoStatus::Closed;
    }
    if (rxSize_[i] != sizeof(can_frame)) {
        return CanIoStatus::Malformed;
    }
    std::memcpy(&frame, rx_[i].data(), sizeof(frame));
    return CanIoStatus::Ok;
}

DeviceStatus SocketCanTransport::probe(const std::string& interfaceName) {
    DeviceStatus status{.role = "robot", .backend = "socketcan"};
    try {
        const auto transport = open(interfaceName);
        status.state = DeviceState::Ready;
        status.detail = interfaceName + ": raw CAN socket bound";
    } catch (const DeviceError& e) {
        status.state = DeviceState::Unavailable;
        status.detail = e.what();
    }
    return status;
}

}  // namespace sonopilot::devices
