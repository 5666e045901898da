/// @file hf_can_socket.c
/// SocketCAN raw socket (hf_can_socket.h). Linux only.
#include "hf_can_socket.h"

#include <errno.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/net_tstamp.h>
#include <net/if.h>

#ifndef SO_TIMESTAMPING
#define SO_TIMESTAMPING 37
#endif
#ifndef SCM_TIMESTAMPING
#define SCM_TIMESTAMPING SO_TIMESTAMPING
#endif
#ifndef CANFD_FDF
#define CANFD_FDF 0x04 /* linux/can.h of Linux 5.14+; ignored by older kernels */
#endif

/* ---- the real syscalls ------------------------------------------------------------------- */

static int lx_socket(void *ctx, int domain, int type, int protocol)
{
    (void)ctx;
    return socket(domain, type, protocol);
}
static int lx_bind(void *ctx, int fd, const struct sockaddr *addr, socklen_t len)
{
    (void)ctx;
    return bind(fd, addr, len);
}
static int lx_setsockopt(void *ctx, int fd, int level, int name, const void *val, socklen_t len)
{
    (void)ctx;
    return setsockopt(fd, level, name, val, len);
}
static ssize_t lx_write(void *ctx, int fd, const void *buf, size_t len)
{
    (void)ctx;
    return write(fd, buf, len);
}
static ssize_t lx_read(void *ctx, int fd, struct msghdr *msg, int flags)
{
    (void)ctx;
    return recvmsg(fd, msg, flags);
}
static int lx_close(void *ctx, int fd)
{
    (void)ctx;
    return close(fd);
}
static unsigned lx_if_index(void *ctx, const char *name)
{
    (void)ctx;
    return if_nametoindex(name);
}

static const hf_can_ops_t linux_ops = {lx_socket, lx_bind,  lx_setsockopt, lx_write,
                                       lx_read,   lx_close, lx_if_index,   NULL};

const hf_can_ops_t *hf_can_ops_linux(void)
{
    return &linux_ops;
}

/* ---- helpers ----------------------------------------------------------------------------- */

static void inc(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        ++*c;
    }
}

static bool is_down_errno(int e)
{
    return e == ENETDOWN || e == ENODEV || e == ENXIO;
}

static void go_down(hf_can_socket_t *self, int e)
{
    self->last_errno = e;
    inc(&self->counters.down);
    if (self->fd >= 0) {
        (void)self->ops.close(self->ops.ctx, self->fd);
    }
    self->fd = -1;
    self->up = false;
    self->timestamps = false;
}

/// socket + options + bind on the stored configuration. 0 or the errno (fd closed then).
static int open_fd(hf_can_socket_t *self)
{
    const hf_can_ops_t *o = &self->ops;
    unsigned idx = o->if_index(o->ctx, self->ifname);
    if (idx == 0u) {
        return errno != 0 ? errno : ENODEV;
    }
    int fd = o->socket(o->ctx, PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        return errno != 0 ? errno : EIO;
    }
    int err = 0;
    if (self->fd_frames) {
        int on = 1;
        if (o->setsockopt(o->ctx, fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
            err = errno != 0 ? errno : EIO;
        }
    }
    if (err != 0) {
        /* no FD in this kernel: reported by the open */
    } else if (!self->rx) {
        /* no filter: receive nothing (the receive queue of a write-only socket never fills) */
        if (o->setsockopt(o->ctx, fd, SOL_CAN_RAW, CAN_RAW_FILTER, NULL, 0) != 0) {
            err = errno != 0 ? errno : EIO;
        }
    } else {
        struct can_filter flt[HF_CAN_SOCKET_MAX_IDS];
        for (uint32_t i = 0; i < self->n_ids; ++i) {
            flt[i].can_id = self->ids[i];
            /* exact 11-bit identifier, standard frames only, no RTR */
            flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
        }
        can_err_mask_t em = CAN_ERR_MASK;
        if (o->setsockopt(o->ctx, fd, SOL_CAN_RAW, CAN_RAW_FILTER,
                          self->n_ids > 0u ? (const void *)flt : NULL,
                          (socklen_t)(self->n_ids * sizeof flt[0])) != 0 ||
            o->setsockopt(o->ctx, fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) != 0) {
            err = errno != 0 ? errno : EIO;
        }
        self->timestamps = false;
        if (err == 0 && self->want_timestamps) {
            int ts = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE;
            int on = 1;
            if (o->setsockopt(o->ctx, fd, SOL_SOCKET, SO_TIMESTAMPING, &ts, sizeof ts) == 0 ||
                o->setsockopt(o->ctx, fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) == 0) {
                self->timestamps = true;
            }
        }
    }
    if (err == 0) {
        struct sockaddr_can addr;
        memset(&addr, 0, sizeof addr);
        addr.can_family = AF_CAN;
        addr.can_ifindex = (int)idx;
        if (o->bind(o->ctx, fd, (const struct sockaddr *)&addr, sizeof addr) != 0) {
            err = errno != 0 ? errno : EIO;
        }
    }
    if (err != 0) {
        (void)o->close(o->ctx, fd);
        self->timestamps = false;
        return err;
    }
    self->fd = fd;
    self->up = true;
    return 0;
}

/* ---- API --------------------------------------------------------------------------------- */

hf_can_sock_status_t hf_can_socket_open(hf_can_socket_t *self, const hf_can_socket_config_t *cfg,
                                        const hf_can_ops_t *ops)
{
    if (self == NULL) {
        return HF_CAN_SOCK_EARG;
    }
    memset(self, 0, sizeof *self);
    self->fd = -1;
    if (ops == NULL) {
        ops = hf_can_ops_linux();
    }
    if (cfg == NULL || cfg->ifname == NULL || cfg->ifname[0] == '\0' ||
        strlen(cfg->ifname) >= HF_CAN_SOCKET_IFNAME || cfg->retry_us < 0 ||
        cfg->n_ids > HF_CAN_SOCKET_MAX_IDS || (cfg->n_ids > 0u && cfg->ids == NULL) ||
        ops->socket == NULL || ops->bind == NULL || ops->setsockopt == NULL || ops->write == NULL ||
        ops->read == NULL || ops->close == NULL || ops->if_index == NULL) {
        return HF_CAN_SOCK_EARG;
    }
    for (uint32_t i = 0; i < cfg->n_ids; ++i) {
        if (cfg->ids[i] > CAN_SFF_MASK) {
            return HF_CAN_SOCK_EARG;
        }
    }
    self->ops = *ops;
    memcpy(self->ifname, cfg->ifname, strlen(cfg->ifname) + 1u);
    self->rx = cfg->rx;
    if (cfg->rx) {
        self->n_ids = cfg->n_ids;
        for (uint32_t i = 0; i < cfg->n_ids; ++i) {
            self->ids[i] = cfg->ids[i];
        }
        self->want_timestamps = cfg->timestamps;
    }
    self->retry_us = cfg->retry_us;
    self->fd_frames = cfg->fd;
    self->brs = cfg->fd && cfg->brs;
    errno = 0;
    int err = open_fd(self);
    if (err != 0) {
        self->last_errno = err;
        return HF_CAN_SOCK_EIO;
    }
    self->open = true;
    return HF_CAN_SOCK_OK;
}

hf_can_sock_status_t hf_can_socket_send(hf_can_socket_t *self, const hf_can_frame_t *frame)
{
    if (self == NULL || frame == NULL || !self->open || frame->len > 8u ||
        frame->id > CAN_SFF_MASK) {
        return HF_CAN_SOCK_EARG;
    }
    if (!self->up) {
        inc(&self->counters.tx_down);
        return HF_CAN_SOCK_DOWN;
    }
    /* struct can_frame and struct canfd_frame share their first 16 bytes (id, length, flags /
       padding, data[0..7]): one canfd_frame, written whole as either size */
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = frame->id;
    cf.len = frame->len;
    memcpy(cf.data, frame->data, frame->len);
    size_t mtu = CAN_MTU;
    if (self->fd_frames) {
        cf.flags = (uint8_t)(CANFD_FDF | (self->brs ? CANFD_BRS : 0));
        mtu = CANFD_MTU;
    }
    errno = 0;
    ssize_t n = self->ops.write(self->ops.ctx, self->fd, &cf, mtu);
    if (n == (ssize_t)mtu) {
        inc(&self->counters.tx_frames);
        return HF_CAN_SOCK_OK;
    }
    if (n >= 0) {
        inc(&self->counters.tx_short);
        self->last_errno = 0;
        return HF_CAN_SOCK_SHORT;
    }
    int e = errno;
    if (e == ENOBUFS || e == EAGAIN || e == EWOULDBLOCK) {
        inc(&self->counters.tx_dropped);
        self->last_errno = e;
        return HF_CAN_SOCK_DROPPED;
    }
    if (is_down_errno(e)) {
        inc(&self->counters.tx_down);
        go_down(self, e);
        return HF_CAN_SOCK_DOWN;
    }
    inc(&self->counters.tx_errors);
    self->last_errno = e;
    return HF_CAN_SOCK_EIO;
}

static void classify_error(hf_can_socket_t *self, const struct can_frame *cf)
{
    hf_can_socket_counters_t *c = &self->counters;
    canid_t cls = cf->can_id & CAN_ERR_MASK;
    inc(&c->err_frames);
    if ((cls & CAN_ERR_TX_TIMEOUT) != 0u) {
        inc(&c->err_tx_timeout);
    }
    if ((cls & CAN_ERR_LOSTARB) != 0u) {
        inc(&c->err_lost_arb);
    }
    if ((cls & CAN_ERR_CRTL) != 0u) {
        inc(&c->err_ctrl);
        uint8_t d1 = cf->can_dlc > 1u ? cf->data[1] : 0u;
        if ((d1 & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0u) {
            inc(&c->err_passive);
        }
        if ((d1 & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0u) {
            inc(&c->err_overflow);
        }
    }
    if ((cls & CAN_ERR_PROT) != 0u) {
        inc(&c->err_prot);
    }
    if ((cls & CAN_ERR_TRX) != 0u) {
        inc(&c->err_trx);
    }
    if ((cls & CAN_ERR_ACK) != 0u) {
        inc(&c->err_ack);
    }
    if ((cls & CAN_ERR_BUSERROR) != 0u) {
        inc(&c->err_bus_error);
    }
    if ((cls & CAN_ERR_BUSOFF) != 0u) {
        inc(&c->err_bus_off);
        self->bus_off = true;
    }
    if ((cls & CAN_ERR_RESTARTED) != 0u) {
        inc(&c->err_restarted);
        self->bus_off = false;
    }
}

static int64_t cmsg_time_ns(struct msghdr *msg)
{
    for (struct cmsghdr *cm = CMSG_FIRSTHDR(msg); cm != NULL; cm = CMSG_NXTHDR(msg, cm)) {
        if (cm->cmsg_level != SOL_SOCKET) {
            continue;
        }
        if (cm->cmsg_type == SCM_TIMESTAMPING &&
            cm->cmsg_len >= CMSG_LEN(sizeof(struct timespec))) {
            struct timespec ts;
            memcpy(&ts, CMSG_DATA(cm), sizeof ts); /* [0]: software */
            if (ts.tv_sec != 0 || ts.tv_nsec != 0) {
                return (int64_t)ts.tv_sec * 1000000000 + (int64_t)ts.tv_nsec;
            }
        } else if (cm->cmsg_type == SCM_TIMESTAMP &&
                   cm->cmsg_len >= CMSG_LEN(sizeof(struct timeval))) {
            struct timeval tv;
            memcpy(&tv, CMSG_DATA(cm), sizeof tv);
            return (int64_t)tv.tv_sec * 1000000000 + (int64_t)tv.tv_usec * 1000;
        }
    }
    return -1;
}

hf_can_sock_status_t hf_can_socket_recv(hf_can_socket_t *self, hf_can_frame_t *frame,
                                        int64_t *rx_time_ns)
{
    if (rx_time_ns != NULL) {
        *rx_time_ns = -1;
    }
    if (self == NULL || frame == NULL || !self->open) {
        return HF_CAN_SOCK_EARG;
    }
    if (!self->up) {
        return HF_CAN_SOCK_DOWN;
    }
    struct canfd_frame fdf; /* a classic frame is its first CAN_MTU bytes */
    memset(&fdf, 0, sizeof fdf);
    struct iovec iov;
    iov.iov_base = &fdf;
    iov.iov_len = self->fd_frames ? CANFD_MTU : CAN_MTU;
    union {
        struct cmsghdr align;
        char buf[CMSG_SPACE(3 * sizeof(struct timespec)) + CMSG_SPACE(sizeof(struct timeval))];
    } ctrl;
    memset(&ctrl, 0, sizeof ctrl);
    struct msghdr msg;
    memset(&msg, 0, sizeof msg);
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = ctrl.buf;
    msg.msg_controllen = sizeof ctrl.buf;
    errno = 0;
    ssize_t n = self->ops.read(self->ops.ctx, self->fd, &msg, MSG_DONTWAIT);
    if (n < 0) {
        int e = errno;
        if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR) {
            return HF_CAN_SOCK_EMPTY;
        }
        if (is_down_errno(e)) {
            go_down(self, e);
            return HF_CAN_SOCK_DOWN;
        }
        inc(&self->counters.rx_errors);
        self->last_errno = e;
        return HF_CAN_SOCK_EIO;
    }
    const bool is_fd = self->fd_frames && n == (ssize_t)CANFD_MTU;
    if ((n != (ssize_t)CAN_MTU && !is_fd) || (msg.msg_flags & MSG_TRUNC) != 0 ||
        (!is_fd && fdf.len > CAN_MAX_DLEN) || fdf.len > CANFD_MAX_DLEN) {
        inc(&self->counters.rx_short);
        return HF_CAN_SOCK_SHORT;
    }
    if (fdf.len > 8u) {
        inc(&self->counters.rx_long); /* an FD frame no holdfast frame is */
        return HF_CAN_SOCK_SHORT;
    }
    struct can_frame cf;
    memcpy(&cf, &fdf, sizeof cf);
    self->last_rx_fd = is_fd;
    frame->id = cf.can_id & ~(canid_t)CAN_ERR_FLAG;
    frame->len = cf.can_dlc;
    memset(frame->data, 0, sizeof frame->data);
    memcpy(frame->data, cf.data, cf.can_dlc);
    if (rx_time_ns != NULL && self->timestamps && msg.msg_controllen > 0u) {
        *rx_time_ns = cmsg_time_ns(&msg);
    }
    if ((cf.can_id & CAN_ERR_FLAG) != 0u) {
        frame->id = cf.can_id; /* keep the flag: not a holdfast identifier */
        classify_error(self, &cf);
        return HF_CAN_SOCK_ERRFRAME;
    }
    inc(&self->counters.rx_frames);
    if (is_fd) {
        inc(&self->counters.rx_fd);
    }
    self->bus_off = false;
    return HF_CAN_SOCK_OK;
}

bool hf_can_socket_maintain(hf_can_socket_t *self, int64_t now_us)
{
    if (self == NULL || !self->open) {
        return false;
    }
    if (self->up) {
        return true;
    }
    if (self->retried && now_us - self->last_retry_us < self->retry_us) {
        return false;
    }
    self->retried = true;
    self->last_retry_us = now_us;
    errno = 0;
    int err = open_fd(self);
    if (err != 0) {
        self->last_errno = err;
        inc(&self->counters.reopen_fails);
        return false;
    }
    inc(&self->counters.reopens);
    return true;
}

void hf_can_socket_close(hf_can_socket_t *self)
{
    if (self == NULL) {
        return;
    }
    if (self->fd >= 0) {
        (void)self->ops.close(self->ops.ctx, self->fd);
    }
    self->fd = -1;
    self->up = false;
    self->open = false;
}

const char *hf_can_sock_status_name(hf_can_sock_status_t st)
{
    switch (st) {
    case HF_CAN_SOCK_OK:
        return "ok";
    case HF_CAN_SOCK_EMPTY:
        return "empty";
    case HF_CAN_SOCK_ERRFRAME:
        return "error frame";
    case HF_CAN_SOCK_DROPPED:
        return "dropped (queue full)";
    case HF_CAN_SOCK_SHORT:
        return "short write/read";
    case HF_CAN_SOCK_DOWN:
        return "interface down";
    case HF_CAN_SOCK_EIO:
        return "i/o error";
    case HF_CAN_SOCK_EARG:
        return "bad argument";
    }
    return "unknown";
}
