#include "sonopilot/devices/socketcan.hpp"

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

std::uint32_t SocketCanTransport::takeKernelDrops() noexcept {
    const std::uint32_t n = kernelDropsSeen_ - kernelDropsTaken_;
    kernelDropsTaken_ = kernelDropsSeen_;
    return n;
}

CanIoStatus SocketCanTransport::send(const can_frame& frame) noexcept {
    const ssize_t n = ::send(fd_.get(), &frame, sizeof(frame), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(sizeof(frame))) {
        return CanIoStatus::Ok;
    }
    if (n < 0 && errno == EPIPE) {
        return CanIoStatus::Closed;
    }
    return CanIoStatus::Error;
}

CanIoStatus SocketCanTransport::receive(can_frame& frame, std::chrono::milliseconds timeout) noexcept {
    pollfd pfd{.fd = fd_.get(), .events = POLLIN, .revents = 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(timeout.count()));
    if (ready == 0) {
        return CanIoStatus::Timeout;
    }
    if (ready < 0) {
        return errno == EINTR ? CanIoStatus::Timeout : CanIoStatus::Error;
    }
    // One byte more than a frame, so that an oversized message shows up as malformed rather than truncated.
    std::array<unsigned char, sizeof(can_frame) + 1> buffer{};
    iovec io{.iov_base = buffer.data(), .iov_len = buffer.size()};
    alignas(cmsghdr) std::array<unsigned char, CMSG_SPACE(sizeof(std::uint32_t))> control{};
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control.data();
    message.msg_controllen = control.size();
    const ssize_t n = ::recvmsg(fd_.get(), &message, MSG_DONTWAIT);
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); n > 0 && c != nullptr; c = CMSG_NXTHDR(&message, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
            std::memcpy(&kernelDropsSeen_, CMSG_DATA(c), sizeof(kernelDropsSeen_));
        }
    }
    if (n == 0) {
        return CanIoStatus::Closed;
    }
    if (n < 0) {
        return errno == EAGAIN ? CanIoStatus::Timeout : CanIoStatus::Error;
    }
    if (n != static_cast<ssize_t>(sizeof(can_frame))) {
        return CanIoStatus::Malformed;
    }
    std::memcpy(&frame, buffer.data(), sizeof(frame));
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
