/// @file fake_can_ops.c
/// The fake SocketCAN of fake_can_ops.h.
#include "fake_can_ops.h"

#include <errno.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>

#include <linux/can/raw.h>
#include <linux/net_tstamp.h>

void fake_can_init(fake_can_t *f, const char *name)
{
    memset(f, 0, sizeof *f);
    (void)strncpy(f->ifname, name, sizeof f->ifname - 1u);
    f->exists = true;
    f->up = true;
    f->ifindex = 3u;
    f->mtu = (unsigned)CAN_MTU;
    f->rx_time_ns = -1;
}

static fake_fd_t *get(fake_can_t *f, int fd)
{
    if (fd < 100 || fd >= 100 + FAKE_MAX_FDS || !f->fd[fd - 100].used) {
        return NULL;
    }
    return &f->fd[fd - 100];
}

static int fk_socket(void *ctx, int domain, int type, int protocol)
{
    fake_can_t *f = ctx;
    if (f->no_af_can || domain != PF_CAN || protocol != CAN_RAW) {
        errno = EAFNOSUPPORT;
        return -1;
    }
    for (int i = 0; i < FAKE_MAX_FDS; ++i) {
        if (!f->fd[i].used) {
            memset(&f->fd[i], 0, sizeof f->fd[i]);
            f->fd[i].used = true;
            f->fd[i].type = type;
            f->n_socket++;
            return 100 + i;
        }
    }
    errno = EMFILE;
    return -1;
}

static int fk_bind(void *ctx, int fd, const struct sockaddr *addr, socklen_t len)
{
    fake_can_t *f = ctx;
    fake_fd_t *s = get(f, fd);
    if (s == NULL) {
        errno = EBADF;
        return -1;
    }
    struct sockaddr_can a;
    if (len < (socklen_t)sizeof a) {
        errno = EINVAL;
        return -1;
    }
    memcpy(&a, addr, sizeof a);
    if (a.can_family != AF_CAN) {
        errno = EINVAL;
        return -1;
    }
    if (!f->exists || (unsigned)a.can_ifindex != f->ifindex) {
        errno = ENODEV;
        return -1;
    }
    s->bound = true;
    s->ifindex = (unsigned)a.can_ifindex;
    s->pending_netdown = !f->up; /* the kernel reports a down interface after the bind */
    return 0;
}

static int fk_setsockopt(void *ctx, int fd, int level, int name, const void *val, socklen_t len)
{
    fake_can_t *f = ctx;
    fake_fd_t *s = get(f, fd);
    if (s == NULL) {
        errno = EBADF;
        return -1;
    }
    if (level == SOL_CAN_RAW && name == CAN_RAW_FILTER) {
        const uint32_t n = (uint32_t)len / (uint32_t)sizeof(struct can_filter);
        if (n > FAKE_MAX_FILTERS || (n > 0u && val == NULL)) {
            errno = EINVAL;
            return -1;
        }
        s->filter_set = true;
        s->n_filters = n;
        if (n > 0u) {
            memcpy(s->filters, val, n * sizeof(struct can_filter));
        }
        return 0;
    }
    if (level == SOL_CAN_RAW && name == CAN_RAW_ERR_FILTER && len == sizeof(can_err_mask_t)) {
        memcpy(&s->err_mask, val, sizeof s->err_mask);
        return 0;
    }
    if (level == SOL_CAN_RAW && name == CAN_RAW_FD_FRAMES && len == sizeof(int) && !f->no_fd) {
        int on = 0;
        memcpy(&on, val, sizeof on);
        s->fd_frames = on != 0;
        return 0;
    }
    if (level == SOL_SOCKET && name == SO_TIMESTAMPING) {
        s->timestamping = true;
        return 0;
    }
    errno = ENOPROTOOPT;
    return -1;
}

static ssize_t fk_write(void *ctx, int fd, const void *buf, size_t len)
{
    fake_can_t *f = ctx;
    f->n_write_calls++;
    fake_fd_t *s = get(f, fd);
    if (s == NULL || !s->bound) {
        errno = EBADF;
        return -1;
    }
    if (s->pending_netdown) {
        s->pending_netdown = false;
        errno = ENETDOWN;
        return -1;
    }
    if (f->script_pos < f->n_script) {
        const int r = f->script[f->script_pos++];
        if (r < 0) {
            errno = -r;
            return -1;
        }
        if (r > 0) {
            return (ssize_t)r; /* short: nothing goes on the bus */
        }
    }
    if (!f->exists || s->ifindex != f->ifindex) {
        errno = ENXIO;
        return -1;
    }
    if (!f->up) {
        errno = ENETDOWN;
        return -1;
    }
    const bool fd_write = len == CANFD_MTU;
    if ((len != CAN_MTU && !fd_write) || (fd_write && (!s->fd_frames || f->mtu != CANFD_MTU))) {
        errno = EINVAL; /* as the kernel: an FD frame needs the option and an FD interface */
        return -1;
    }
    if (f->n_log < FAKE_MAX_LOG) {
        memcpy(&f->log[f->n_log], buf, sizeof(struct can_frame));
        f->log_fd[f->n_log] = fd;
        f->log_mtu[f->n_log] = (unsigned)len;
        f->log_flags[f->n_log] = fd_write ? ((const struct canfd_frame *)buf)->flags : 0u;
        if (fd_write) {
            f->log[f->n_log].__pad = 0; /* the flags byte, kept in log_flags */
        }
        f->n_log++;
    }
    return (ssize_t)len;
}

static bool passes(const fake_fd_t *s, const struct canfd_frame *cf)
{
    if ((cf->can_id & CAN_ERR_FLAG) != 0u) {
        return (cf->can_id & s->err_mask & CAN_ERR_MASK) != 0u;
    }
    if (!s->filter_set) {
        return true; /* the kernel's default filter receives everything */
    }
    for (uint32_t i = 0; i < s->n_filters; ++i) {
        if ((cf->can_id & s->filters[i].can_mask) ==
            (s->filters[i].can_id & s->filters[i].can_mask)) {
            return true;
        }
    }
    return false;
}

static ssize_t fk_read(void *ctx, int fd, struct msghdr *msg, int flags)
{
    fake_can_t *f = ctx;
    f->n_read_calls++;
    fake_fd_t *s = get(f, fd);
    if (s == NULL || (flags & MSG_DONTWAIT) == 0) {
        errno = EBADF; /* a blocking read would be a bug */
        return -1;
    }
    if (s->pending_netdown) {
        s->pending_netdown = false;
        errno = ENETDOWN;
        return -1;
    }
    while (f->q_head != f->q_tail) {
        struct canfd_frame cf = f->queue[f->q_head % FAKE_MAX_QUEUE];
        const unsigned mtu = f->queue_mtu[f->q_head % FAKE_MAX_QUEUE];
        f->q_head++;
        if (!passes(s, &cf) || (mtu == CANFD_MTU && !s->fd_frames)) {
            continue;
        }
        const size_t room = msg->msg_iov[0].iov_len;
        memcpy(msg->msg_iov[0].iov_base, &cf, room < mtu ? room : mtu);
        msg->msg_flags = room < mtu ? MSG_TRUNC : 0;
        if (s->timestamping && f->rx_time_ns >= 0 &&
            msg->msg_controllen >= CMSG_SPACE(3 * sizeof(struct timespec))) {
            struct cmsghdr *cm = CMSG_FIRSTHDR(msg);
            cm->cmsg_level = SOL_SOCKET;
            cm->cmsg_type = SO_TIMESTAMPING;
            cm->cmsg_len = CMSG_LEN(3 * sizeof(struct timespec));
            struct timespec ts[3];
            memset(ts, 0, sizeof ts);
            ts[0].tv_sec = (time_t)(f->rx_time_ns / 1000000000);
            ts[0].tv_nsec = (long)(f->rx_time_ns % 1000000000);
            memcpy(CMSG_DATA(cm), ts, sizeof ts);
            msg->msg_controllen = CMSG_SPACE(3 * sizeof(struct timespec));
        } else {
            msg->msg_controllen = 0;
        }
        return (ssize_t)mtu;
    }
    errno = EAGAIN;
    return -1;
}

static int fk_close(void *ctx, int fd)
{
    fake_can_t *f = ctx;
    fake_fd_t *s = get(f, fd);
    if (s == NULL) {
        errno = EBADF;
        return -1;
    }
    s->used = false;
    f->n_close++;
    return 0;
}

static unsigned fk_if_index(void *ctx, const char *name)
{
    fake_can_t *f = ctx;
    if (!f->exists || strcmp(name, f->ifname) != 0) {
        errno = ENODEV;
        return 0u;
    }
    return f->ifindex;
}

hf_can_ops_t fake_can_ops(fake_can_t *f)
{
    hf_can_ops_t o = {fk_socket, fk_bind,  fk_setsockopt, fk_write,
                      fk_read,   fk_close, fk_if_index,   f};
    return o;
}

static void push(fake_can_t *f, uint32_t can_id, uint8_t len, const uint8_t *data, uint8_t flags,
                 unsigned mtu)
{
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = can_id;
    cf.len = len;
    cf.flags = flags;
    if (data != NULL && len <= (mtu == CANFD_MTU ? 64u : 8u)) {
        memcpy(cf.data, data, len);
    }
    if (f->q_tail - f->q_head < FAKE_MAX_QUEUE) {
        f->queue[f->q_tail % FAKE_MAX_QUEUE] = cf;
        f->queue_mtu[f->q_tail % FAKE_MAX_QUEUE] = mtu;
        f->q_tail++;
    }
}

void fake_can_push(fake_can_t *f, uint32_t can_id, uint8_t len, const uint8_t *data)
{
    push(f, can_id, len, data, 0u, (unsigned)CAN_MTU);
}

void fake_can_push_fd(fake_can_t *f, uint32_t can_id, uint8_t len, const uint8_t *data,
                      uint8_t flags)
{
    push(f, can_id, len, data, flags, (unsigned)CANFD_MTU);
}

void fake_can_push_frame(fake_can_t *f, const hf_can_frame_t *fr)
{
    fake_can_push(f, fr->id, fr->len, fr->data);
}

void fake_can_script(fake_can_t *f, int result)
{
    if (f->n_script < FAKE_MAX_SCRIPT) {
        f->script[f->n_script++] = result;
    }
}

void fake_can_set_up(fake_can_t *f, bool up)
{
    if (f->up && !up) {
        for (int i = 0; i < FAKE_MAX_FDS; ++i) {
            if (f->fd[i].used && f->fd[i].bound) {
                f->fd[i].pending_netdown = true;
            }
        }
    }
    f->up = up;
}

uint32_t fake_can_open_fds(const fake_can_t *f)
{
    uint32_t n = 0;
    for (int i = 0; i < FAKE_MAX_FDS; ++i) {
        n += f->fd[i].used ? 1u : 0u;
    }
    return n;
}
