/// @file can_io.hpp
/// hf-plant's CAN side (docs/can-drives.md): one SocketCAN raw socket (can/hf_can_socket.h) on
/// the named interface that receives the controller's ThrCmd frames and heartbeat (kernel filter
/// on exactly those identifiers) and sends the drives' ThrFb and DrvStatus frames.
///
/// Test bus: an interface named "unix:NAME" is no CAN interface but a pair of AF_UNIX datagram
/// sockets in the abstract namespace (per network namespace), through the socket wrapper's ops
/// table: the plant binds "hf-can-NAME-drives" and sends to "hf-can-NAME-ctrl"; each datagram
/// is one 16-byte struct can_frame. A test acting as the controller binds the other name. It
/// lets tests run hf-plant --can on a kernel without AF_CAN (tests/plant_app); it does not
/// filter identifiers (the drives count foreign frames) and has no error frames. With CAN FD
/// (fd) each datagram is a 72-byte struct canfd_frame; a 16-byte one is read as a classic frame.
#pragma once

#include "hf_can_socket.h"

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace hfapp
{

struct UnixBus; // the test bus's state (can_io.cpp)

/// The plant's CAN socket.
class CanIo
{
  public:
    /// Open `iface` ("can0", "vcan0", or "unix:NAME") for n_thrusters drives. Throws
    /// std::runtime_error naming the interface and the reason (no such device, no AF_CAN).
    /// fd: CAN FD frames with bit-rate switch (hf_can_socket_config_t.fd / .brs).
    CanIo(const std::string &iface, std::size_t n_thrusters, bool fd = false);
    ~CanIo();
    CanIo(const CanIo &) = delete;
    CanIo &operator=(const CanIo &) = delete;

    /// The socket's file descriptor for poll(), -1 while the interface is down.
    int fd() const
    {
        return sock_.up ? sock_.fd : -1;
    }
    /// Read every frame waiting (at most max_frames) and pass each data frame to on_frame.
    /// Error frames are counted by the socket, not passed. Returns the data frames read.
    std::size_t drain(const std::function<void(const hf_can_frame_t &)> &on_frame,
                      std::size_t max_frames = 4096);
    /// Send frames in order (failures counted in the socket counters, never blocking).
    void send(const std::vector<hf_can_frame_t> &frames);
    /// Once per period: reopen a socket whose interface went down (at most once per 0.5 s).
    void maintain();
    /// Socket counters.
    const hf_can_socket_counters_t &counters() const
    {
        return sock_.counters;
    }
    /// CAN FD frames.
    bool can_fd() const
    {
        return sock_.fd_frames;
    }
    /// Interface name as given.
    const std::string &iface() const
    {
        return iface_;
    }

  private:
    std::string iface_;
    std::unique_ptr<UnixBus> unix_;
    hf_can_socket_t sock_{};
};

} // namespace hfapp
