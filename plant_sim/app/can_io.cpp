// hf-plant CAN socket: hf_can_socket on a real interface, or the AF_UNIX test bus (can_io.hpp).
#include "can_io.hpp"

#include "clock.hpp"

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

namespace hfapp
{

// The test bus: the wrapper's syscalls redirected to an AF_UNIX datagram socket.
struct UnixBus {
    sockaddr_un self_addr{};
    sockaddr_un peer_addr{};
    socklen_t self_len = 0, peer_len = 0;
    hf_can_ops_t ops{};
};

namespace
{

socklen_t abstract_addr(sockaddr_un &a, const std::string &name)
{
    a = sockaddr_un{};
    a.sun_family = AF_UNIX;
    const std::size_t n = std::min(name.size(), sizeof a.sun_path - 1);
    std::memcpy(a.sun_path + 1, name.data(), n); // sun_path[0] = 0: abstract namespace
    return static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + n);
}

int ux_socket(void *, int, int type, int)
{
    return ::socket(AF_UNIX, (type & (SOCK_NONBLOCK | SOCK_CLOEXEC)) | SOCK_DGRAM, 0);
}
int ux_bind(void *ctx, int fd, const struct sockaddr *, socklen_t)
{
    const auto *b = static_cast<const UnixBus *>(ctx);
    return ::bind(fd, reinterpret_cast<const sockaddr *>(&b->self_addr), b->self_len);
}
int ux_setsockopt(void *, int, int, int, const void *, socklen_t)
{
    return 0; // no filters, no timestamps on the test bus
}
ssize_t ux_write(void *ctx, int fd, const void *buf, size_t len)
{
    const auto *b = static_cast<const UnixBus *>(ctx);
    const ssize_t n = ::sendto(fd, buf, len, MSG_DONTWAIT,
                               reinterpret_cast<const sockaddr *>(&b->peer_addr), b->peer_len);
    if (n < 0 && (errno == ECONNREFUSED || errno == ENOENT)) {
        return static_cast<ssize_t>(len); // nobody listening: lost on the wire, as on a bus
    }
    return n;
}
ssize_t ux_read(void *, int fd, struct msghdr *msg, int flags)
{
    msg->msg_controllen = 0;
    return ::recvmsg(fd, msg, flags);
}
int ux_close(void *, int fd)
{
    return ::close(fd);
}
unsigned ux_if_index(void *, const char *)
{
    return 1;
}

} // namespace

CanIo::CanIo(const std::string &iface, std::size_t n_thrusters, bool fd) : iface_(iface)
{
    uint32_t ids[HF_CAN_SOCKET_MAX_IDS];
    uint32_t n_ids = 0;
    ids[n_ids++] = HF_CAN_ID_HEARTBEAT;
    for (std::size_t i = 0; i < n_thrusters && i < HF_CAN_MAX_THRUSTERS; ++i) {
        ids[n_ids++] = HF_CAN_ID_THR_CMD + static_cast<uint32_t>(i);
    }
    hf_can_socket_config_t cfg{};
    cfg.rx = true;
    cfg.ids = ids;
    cfg.n_ids = n_ids;
    cfg.timestamps = false;
    cfg.retry_us = 500000;
    cfg.fd = fd;
    cfg.brs = fd;
    const hf_can_ops_t *ops = nullptr;
    const std::string prefix = "unix:";
    if (iface.compare(0, prefix.size(), prefix) == 0) {
        const std::string name = iface.substr(prefix.size());
        if (name.empty()) {
            throw std::runtime_error("--can unix:NAME: the test bus needs a name");
        }
        unix_ = std::make_unique<UnixBus>();
        unix_->self_len = abstract_addr(unix_->self_addr, "hf-can-" + name + "-drives");
        unix_->peer_len = abstract_addr(unix_->peer_addr, "hf-can-" + name + "-ctrl");
        unix_->ops = hf_can_ops_t{ux_socket, ux_bind,  ux_setsockopt, ux_write,
                                  ux_read,   ux_close, ux_if_index,   unix_.get()};
        ops = &unix_->ops;
        cfg.ifname = "unix";
    } else {
        cfg.ifname = iface.c_str();
    }
    const hf_can_sock_status_t st = hf_can_socket_open(&sock_, &cfg, ops);
    if (st != HF_CAN_SOCK_OK) {
        const std::string why = st == HF_CAN_SOCK_EARG ? "bad interface name (1..15 characters)"
                                                       : std::strerror(sock_.last_errno);
        throw std::runtime_error(
            "cannot open CAN interface '" + iface + "': " + why +
            (sock_.last_errno == EAFNOSUPPORT
                 ? " (this kernel has no SocketCAN; docs/can-drives.md: vcan or the HIL VM)"
                 : ""));
    }
}

CanIo::~CanIo()
{
    hf_can_socket_close(&sock_);
}

std::size_t CanIo::drain(const std::function<void(const hf_can_frame_t &)> &on_frame,
                         std::size_t max_frames)
{
    std::size_t n = 0;
    for (std::size_t k = 0; k < max_frames; ++k) {
        hf_can_frame_t f{};
        const hf_can_sock_status_t st = hf_can_socket_recv(&sock_, &f, nullptr);
        if (st == HF_CAN_SOCK_OK) {
            on_frame(f);
            ++n;
        } else if (st != HF_CAN_SOCK_ERRFRAME && st != HF_CAN_SOCK_SHORT) {
            break; // empty, down or an error: the counters have it
        }
    }
    return n;
}

void CanIo::send(const std::vector<hf_can_frame_t> &frames)
{
    for (const hf_can_frame_t &f : frames) {
        (void)hf_can_socket_send(&sock_, &f);
    }
}

void CanIo::maintain()
{
    (void)hf_can_socket_maintain(&sock_, static_cast<int64_t>(mono_s() * 1e6));
}

} // namespace hfapp
