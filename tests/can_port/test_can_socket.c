// can/hf_can_socket.c against the fake SocketCAN (fake_can_ops.c): the socket options of the
// two roles, non-blocking send with ENOBUFS / EAGAIN / short writes counted and the caller's
// loop going on, error frames classified (bus-off, restarted, controller, ...), the interface
// going down and coming back (also with a new index), receive timestamps, bad arguments.
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include <linux/can.h>
#include <linux/can/error.h>

#include "fake_can_ops.h"
#include "hf_can_socket.h"

static fake_can_t g_f;
static hf_can_ops_t g_ops;
static hf_can_socket_t g_s;

static int setup(void **state)
{
    (void)state;
    fake_can_init(&g_f, "vcan0");
    g_ops = fake_can_ops(&g_f);
    memset(&g_s, 0, sizeof g_s);
    return 0;
}

static hf_can_socket_config_t tx_cfg(void)
{
    hf_can_socket_config_t c;
    memset(&c, 0, sizeof c);
    c.ifname = "vcan0";
    c.retry_us = 1000000;
    return c;
}

static const uint32_t k_ids[3] = {0x180u, 0x181u, 0x200u};

static hf_can_socket_config_t rx_cfg(void)
{
    hf_can_socket_config_t c = tx_cfg();
    c.rx = true;
    c.ids = k_ids;
    c.n_ids = 3u;
    return c;
}

static hf_can_frame_t frame(uint32_t id, uint8_t b0)
{
    hf_can_frame_t fr;
    memset(&fr, 0, sizeof fr);
    fr.id = id;
    fr.len = 8u;
    for (unsigned k = 0; k < 8u; ++k) {
        fr.data[k] = (uint8_t)(b0 + k);
    }
    return fr;
}

static void test_can_socket__tx_socket_receives_nothing_and_is_nonblocking(void **state)
{
    (void)state;
    hf_can_socket_config_t c = tx_cfg();
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    const fake_fd_t *fd = &g_f.fd[g_s.fd - 100];
    assert_true((fd->type & SOCK_NONBLOCK) != 0);
    assert_true(fd->filter_set);
    assert_int_equal(fd->n_filters, 0); /* no filter: nothing received */
    assert_int_equal(fd->ifindex, 3);
    /* a frame on the bus is not seen by the write-only socket */
    fake_can_push(&g_f, 0x180u, 8u, NULL);
    hf_can_frame_t got;
    int64_t t = 0;
    assert_int_equal(hf_can_socket_recv(&g_s, &got, &t), HF_CAN_SOCK_EMPTY);
    assert_int_equal(t, -1);
    hf_can_frame_t fr = frame(0x105u, 0x10u);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_OK);
    assert_int_equal(g_f.n_log, 1);
    assert_int_equal(g_f.log[0].can_id, 0x105u);
    assert_int_equal(g_f.log[0].can_dlc, 8);
    assert_memory_equal(g_f.log[0].data, fr.data, 8);
    assert_int_equal(g_s.counters.tx_frames, 1);
    hf_can_socket_close(&g_s);
    hf_can_socket_close(&g_s);
    assert_int_equal(fake_can_open_fds(&g_f), 0);
}

static void test_can_socket__rx_filters_exactly_its_ids_and_all_error_classes(void **state)
{
    (void)state;
    hf_can_socket_config_t c = rx_cfg();
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    const fake_fd_t *fd = &g_f.fd[g_s.fd - 100];
    assert_int_equal(fd->n_filters, 3);
    assert_int_equal(fd->err_mask, CAN_ERR_MASK);
    for (unsigned i = 0; i < 3u; ++i) {
        assert_int_equal(fd->filters[i].can_id, k_ids[i]);
        assert_int_equal(fd->filters[i].can_mask, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
    }
    fake_can_push(&g_f, 0x182u, 8u, NULL);                /* not ours */
    fake_can_push(&g_f, 0x181u | CAN_EFF_FLAG, 8u, NULL); /* extended: not ours */
    hf_can_frame_t fr = frame(0x181u, 1u);
    fake_can_push_frame(&g_f, &fr);
    hf_can_frame_t got;
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_OK);
    assert_int_equal(got.id, 0x181u);
    assert_memory_equal(got.data, fr.data, 8);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_EMPTY);
    assert_int_equal(g_s.counters.rx_frames, 1);
    hf_can_socket_close(&g_s);
}

static void
test_can_socket__enobufs_and_eagain_drop_the_frame_counted_and_the_loop_goes_on(void **state)
{
    (void)state;
    hf_can_socket_config_t c = tx_cfg();
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    for (int k = 0; k < 5; ++k) {
        fake_can_script(&g_f, -ENOBUFS);
    }
    fake_can_script(&g_f, -EAGAIN);
    fake_can_script(&g_f, 0);
    fake_can_script(&g_f, -ENOBUFS);
    /* a tick loop of 10 sends: every one returns at once, the frames after the full queue go */
    uint32_t ok = 0, dropped = 0;
    for (int k = 0; k < 10; ++k) {
        hf_can_frame_t fr = frame(0x100u + (uint32_t)(k % 6), (uint8_t)k);
        const hf_can_sock_status_t st = hf_can_socket_send(&g_s, &fr);
        ok += st == HF_CAN_SOCK_OK ? 1u : 0u;
        dropped += st == HF_CAN_SOCK_DROPPED ? 1u : 0u;
    }
    assert_int_equal(g_f.n_write_calls, 10); /* one write per frame, no retry loop */
    assert_int_equal(dropped, 7);
    assert_int_equal(ok, 3);
    assert_int_equal(g_s.counters.tx_dropped, 7);
    assert_int_equal(g_s.counters.tx_frames, 3);
    assert_int_equal(g_f.n_log, 3);
    assert_int_equal(g_s.last_errno, ENOBUFS); /* the last failure */
    assert_true(g_s.up);
    hf_can_socket_close(&g_s);
}

static void test_can_socket__a_short_write_is_detected_and_counted(void **state)
{
    (void)state;
    hf_can_socket_config_t c = tx_cfg();
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    fake_can_script(&g_f, 8);  /* half a struct can_frame */
    fake_can_script(&g_f, 15); /* one byte short */
    hf_can_frame_t fr = frame(0x100u, 0u);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_SHORT);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_SHORT);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_OK);
    assert_int_equal(g_s.counters.tx_short, 2);
    assert_int_equal(g_s.counters.tx_frames, 1);
    /* another errno: counted as an error, the socket stays up */
    fake_can_script(&g_f, -EINVAL);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_EIO);
    assert_int_equal(g_s.counters.tx_errors, 1);
    assert_int_equal(g_s.last_errno, EINVAL);
    assert_true(g_s.up);
    hf_can_socket_close(&g_s);
}

/* ---- CAN FD (cfg.fd) ------------------------------------------------------------------- */

static void test_can_socket__fd_writes_whole_canfd_frames_with_fdf_and_brs(void **state)
{
    (void)state;
    g_f.mtu = (unsigned)CANFD_MTU; /* ip link set vcan0 mtu 72 */
    hf_can_socket_config_t c = tx_cfg();
    c.fd = true;
    c.brs = true;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    assert_true(g_f.fd[g_s.fd - 100].fd_frames); /* CAN_RAW_FD_FRAMES set */
    hf_can_frame_t fr = frame(0x105u, 0x30u);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_OK);
    assert_int_equal(g_f.n_log, 1);
    assert_int_equal(g_f.log_mtu[0], CANFD_MTU); /* one write of a whole struct canfd_frame */
    assert_int_equal(g_f.log_flags[0], CANFD_FDF | CANFD_BRS);
    assert_int_equal(g_f.log[0].can_id, 0x105u);
    assert_int_equal(g_f.log[0].can_dlc, 8u);
    assert_memory_equal(g_f.log[0].data, fr.data, 8u);
    /* a write that took a classic frame's worth of bytes (or one less than FD) is short */
    fake_can_script(&g_f, (int)CAN_MTU);
    fake_can_script(&g_f, (int)CANFD_MTU - 1);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_SHORT);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_SHORT);
    assert_int_equal(g_s.counters.tx_short, 2);
    assert_int_equal(g_s.counters.tx_frames, 1);
    hf_can_socket_close(&g_s);
    /* without BRS: FDF only */
    c.brs = false;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_OK);
    assert_int_equal(g_f.log_flags[g_f.n_log - 1u], CANFD_FDF);
    hf_can_socket_close(&g_s);
    /* an interface that does not carry FD (MTU 16): every write fails with EINVAL, counted as
       errors, the socket stays up and the loop goes on */
    g_f.mtu = (unsigned)CAN_MTU;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_EIO);
    assert_int_equal(g_s.last_errno, EINVAL);
    assert_int_equal(g_s.counters.tx_errors, 1);
    assert_true(g_s.up);
    hf_can_socket_close(&g_s);
    /* and a classic socket writes CAN_MTU bytes, no flags */
    c.fd = false;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    assert_false(g_f.fd[g_s.fd - 100].fd_frames);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_OK);
    assert_int_equal(g_f.log_mtu[g_f.n_log - 1u], CAN_MTU);
    hf_can_socket_close(&g_s);
}

static void test_can_socket__fd_reads_both_mtus_and_refuses_long_fd_frames(void **state)
{
    (void)state;
    g_f.mtu = (unsigned)CANFD_MTU;
    hf_can_socket_config_t c = rx_cfg();
    c.fd = true;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    const hf_can_frame_t a = frame(0x180u, 0x10u);
    uint8_t long_data[64];
    for (unsigned k = 0; k < 64u; ++k) {
        long_data[k] = (uint8_t)k;
    }
    fake_can_push_fd(&g_f, 0x180u, 8u, a.data, CANFD_FDF | CANFD_BRS); /* FD, 8 bytes */
    fake_can_push(&g_f, 0x181u, 8u, a.data);                           /* classic */
    fake_can_push_fd(&g_f, 0x200u, 12u, long_data, CANFD_FDF);         /* FD, 12 bytes */
    fake_can_push_fd(&g_f, 0x200u, 64u, long_data, CANFD_FDF);         /* FD, 64 bytes */
    fake_can_push_fd(&g_f, 0x181u, 6u, a.data, CANFD_FDF);             /* FD, 6 bytes */
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8u, NULL);      /* error frames: classic */
    hf_can_frame_t got;
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_OK);
    assert_true(g_s.last_rx_fd);
    assert_int_equal(got.id, 0x180u);
    assert_int_equal(got.len, 8u);
    assert_memory_equal(got.data, a.data, 8u);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_OK);
    assert_false(g_s.last_rx_fd); /* a classic frame on an FD socket: CAN_MTU read */
    assert_int_equal(got.id, 0x181u);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_SHORT); /* 12 bytes */
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_SHORT); /* 64 bytes */
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_OK);
    assert_true(g_s.last_rx_fd);
    assert_int_equal(got.len, 6u); /* (the codec refuses it: HF_CAN_E_DLC) */
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_ERRFRAME);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_EMPTY);
    assert_int_equal(g_s.counters.rx_frames, 3);
    assert_int_equal(g_s.counters.rx_fd, 2);
    assert_int_equal(g_s.counters.rx_long, 2);
    assert_int_equal(g_s.counters.rx_short, 0);
    assert_int_equal(g_s.counters.err_bus_off, 1);
    hf_can_socket_close(&g_s);
    /* a classic socket never sees FD frames (the kernel does not deliver them to it) */
    c.fd = false;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    fake_can_push_fd(&g_f, 0x180u, 8u, a.data, CANFD_FDF);
    fake_can_push(&g_f, 0x181u, 8u, a.data);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_OK);
    assert_int_equal(got.id, 0x181u);
    assert_false(g_s.last_rx_fd);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_EMPTY);
    assert_int_equal(g_s.counters.rx_fd, 0);
    hf_can_socket_close(&g_s);
}

static void test_can_socket__fd_option_refused_by_the_kernel_fails_the_open(void **state)
{
    (void)state;
    /* a kernel without CAN_RAW_FD_FRAMES (ENOPROTOOPT): the open fails, nothing stays open */
    g_f.no_fd = true;
    hf_can_socket_config_t c = rx_cfg();
    c.fd = true;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_EIO);
    assert_int_equal(g_s.last_errno, ENOPROTOOPT);
    assert_int_equal(fake_can_open_fds(&g_f), 0);
    /* the same kernel opens a classic socket */
    c.fd = false;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    hf_can_socket_close(&g_s);
    assert_int_equal(fake_can_open_fds(&g_f), 0);
}

static void test_can_socket__error_frames_are_classified_and_bus_off_tracked(void **state)
{
    (void)state;
    hf_can_socket_config_t c = rx_cfg();
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    uint8_t d[8] = {0};
    d[1] = CAN_ERR_CRTL_TX_PASSIVE;
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_CRTL, 8u, d);
    d[1] = CAN_ERR_CRTL_RX_OVERFLOW;
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_CRTL, 8u, d);
    d[1] = 0;
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8u, d);
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_ACK | CAN_ERR_BUSERROR, 8u, d);
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_PROT | CAN_ERR_LOSTARB, 8u, d);
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_TX_TIMEOUT | CAN_ERR_TRX, 8u, d);
    hf_can_frame_t fr = frame(0x180u, 7u);
    fake_can_push_frame(&g_f, &fr);
    hf_can_frame_t got;
    for (int k = 0; k < 6; ++k) {
        assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_ERRFRAME);
        assert_true((got.id & CAN_ERR_FLAG) != 0u);
        if (k == 2) {
            assert_true(g_s.bus_off);
        }
    }
    const hf_can_socket_counters_t *k = &g_s.counters;
    assert_int_equal(k->err_frames, 6);
    assert_int_equal(k->err_ctrl, 2);
    assert_int_equal(k->err_passive, 1);
    assert_int_equal(k->err_overflow, 1);
    assert_int_equal(k->err_bus_off, 1);
    assert_int_equal(k->err_ack, 1);
    assert_int_equal(k->err_bus_error, 1);
    assert_int_equal(k->err_prot, 1);
    assert_int_equal(k->err_lost_arb, 1);
    assert_int_equal(k->err_tx_timeout, 1);
    assert_int_equal(k->err_trx, 1);
    assert_true(g_s.bus_off);
    /* the data frame behind the error frames still comes, and clears bus-off */
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_OK);
    assert_int_equal(got.id, 0x180u);
    assert_false(g_s.bus_off);
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8u, d);
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_RESTARTED, 8u, d);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_ERRFRAME);
    assert_true(g_s.bus_off);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_ERRFRAME);
    assert_false(g_s.bus_off);
    assert_int_equal(k->err_bus_off, 2);
    assert_int_equal(k->err_restarted, 1);
    assert_int_equal(k->rx_frames, 1);
    hf_can_socket_close(&g_s);
}

static void test_can_socket__interface_down_and_back_is_survived_with_retries_spaced(void **state)
{
    (void)state;
    hf_can_socket_config_t c = tx_cfg();
    c.retry_us = 1000;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    hf_can_frame_t fr = frame(0x100u, 0u);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_OK);
    fake_can_set_up(&g_f, false);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_DOWN);
    assert_false(g_s.up);
    assert_int_equal(fake_can_open_fds(&g_f), 0); /* closed */
    assert_int_equal(g_s.counters.down, 1);
    const uint32_t writes = g_f.n_write_calls;
    /* while down: no syscall per frame */
    for (int k = 0; k < 5; ++k) {
        assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_DOWN);
    }
    assert_int_equal(g_f.n_write_calls, writes);
    assert_int_equal(g_s.counters.tx_down, 6);
    /* first maintain reopens at once (binds a down interface, as the kernel does) */
    assert_true(hf_can_socket_maintain(&g_s, 5000));
    assert_int_equal(g_s.counters.reopens, 1);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_DOWN); /* still down */
    assert_int_equal(g_s.counters.down, 2);
    /* the next attempt waits retry_us */
    assert_false(hf_can_socket_maintain(&g_s, 5999));
    assert_int_equal(g_f.n_socket, 2);
    assert_true(hf_can_socket_maintain(&g_s, 6000));
    assert_int_equal(g_f.n_socket, 3);
    /* deleted, then created again with another index */
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_DOWN);
    g_f.exists = false;
    assert_false(hf_can_socket_maintain(&g_s, 7000));
    assert_int_equal(g_s.counters.reopen_fails, 1);
    assert_int_equal(g_s.last_errno, ENODEV);
    g_f.exists = true;
    g_f.ifindex = 9u;
    fake_can_set_up(&g_f, true);
    assert_false(hf_can_socket_maintain(&g_s, 7500)); /* too soon */
    assert_true(hf_can_socket_maintain(&g_s, 8000));
    assert_int_equal(g_f.fd[g_s.fd - 100].ifindex, 9);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_OK);
    assert_true(hf_can_socket_maintain(&g_s, 8001)); /* up: nothing to do */
    assert_int_equal(g_s.counters.reopens, 3);
    assert_int_equal(g_s.counters.tx_frames, 2);
    assert_int_equal(fake_can_open_fds(&g_f), 1);
    hf_can_socket_close(&g_s);
    assert_int_equal(fake_can_open_fds(&g_f), 0);
}

static void test_can_socket__receive_reports_the_interface_down_then_reopens(void **state)
{
    (void)state;
    hf_can_socket_config_t c = rx_cfg();
    c.retry_us = 0;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    hf_can_frame_t got;
    fake_can_set_up(&g_f, false);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_DOWN);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_DOWN);
    assert_int_equal(g_s.counters.down, 1);
    fake_can_set_up(&g_f, true);
    assert_true(hf_can_socket_maintain(&g_s, 0));
    assert_int_equal(g_f.fd[g_s.fd - 100].n_filters, 3); /* filters set again */
    hf_can_frame_t fr = frame(0x200u, 3u);
    fake_can_push_frame(&g_f, &fr);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, NULL), HF_CAN_SOCK_OK);
    assert_int_equal(got.id, 0x200u);
    hf_can_socket_close(&g_s);
}

static void test_can_socket__receive_timestamps_when_asked(void **state)
{
    (void)state;
    hf_can_socket_config_t c = rx_cfg();
    c.timestamps = true;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    assert_true(g_s.timestamps);
    g_f.rx_time_ns = 1700000000123456789LL;
    hf_can_frame_t fr = frame(0x180u, 0u), got;
    fake_can_push_frame(&g_f, &fr);
    int64_t t = 0;
    assert_int_equal(hf_can_socket_recv(&g_s, &got, &t), HF_CAN_SOCK_OK);
    assert_true(t == 1700000000123456789LL);
    hf_can_socket_close(&g_s);
    /* not asked: none */
    c.timestamps = false;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    fake_can_push_frame(&g_f, &fr);
    assert_int_equal(hf_can_socket_recv(&g_s, &got, &t), HF_CAN_SOCK_OK);
    assert_true(t == -1);
    hf_can_socket_close(&g_s);
}

static void test_can_socket__bad_arguments_and_failed_opens_leave_nothing_open(void **state)
{
    (void)state;
    hf_can_socket_config_t c = rx_cfg();
    c.ifname = "a_name_of_16_chr";
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_EARG);
    c.ifname = "";
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_EARG);
    c = rx_cfg();
    c.n_ids = HF_CAN_SOCKET_MAX_IDS + 1u;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_EARG);
    const uint32_t ext = 0x800u;
    c = rx_cfg();
    c.ids = &ext;
    c.n_ids = 1u;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_EARG);
    c = rx_cfg();
    c.retry_us = -1;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_EARG);
    hf_can_ops_t bad = g_ops;
    bad.write = NULL;
    c = rx_cfg();
    assert_int_equal(hf_can_socket_open(&g_s, &c, &bad), HF_CAN_SOCK_EARG);
    c.ifname = "can7";
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_EIO);
    assert_int_equal(g_s.last_errno, ENODEV);
    c = rx_cfg();
    g_f.no_af_can = true;
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_EIO);
    assert_int_equal(g_s.last_errno, EAFNOSUPPORT);
    g_f.no_af_can = false;
    assert_int_equal(fake_can_open_fds(&g_f), 0);
    /* not open: send / recv refuse */
    hf_can_frame_t fr = frame(0x100u, 0u);
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_EARG);
    assert_int_equal(hf_can_socket_open(&g_s, &c, &g_ops), HF_CAN_SOCK_OK);
    fr.len = 9u;
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_EARG);
    fr.len = 8u;
    fr.id = 0x800u;
    assert_int_equal(hf_can_socket_send(&g_s, &fr), HF_CAN_SOCK_EARG);
    assert_int_equal(g_f.n_write_calls, 0);
    assert_string_equal(hf_can_sock_status_name(HF_CAN_SOCK_DROPPED), "dropped (queue full)");
    hf_can_socket_close(&g_s);
    assert_int_equal(fake_can_open_fds(&g_f), 0);
}

static void test_can_socket__real_ops_without_af_can_fail_cleanly(void **state)
{
    (void)state;
    /* this host's kernel may have no AF_CAN and no such interface: a clear error, no crash */
    hf_can_socket_config_t c = tx_cfg();
    c.ifname = "hfnoif0";
    assert_int_equal(hf_can_socket_open(&g_s, &c, NULL), HF_CAN_SOCK_EIO);
    assert_true(g_s.last_errno == ENODEV || g_s.last_errno == EAFNOSUPPORT);
    assert_int_equal(g_s.fd, -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_can_socket__tx_socket_receives_nothing_and_is_nonblocking,
                               setup),
        cmocka_unit_test_setup(test_can_socket__rx_filters_exactly_its_ids_and_all_error_classes,
                               setup),
        cmocka_unit_test_setup(
            test_can_socket__enobufs_and_eagain_drop_the_frame_counted_and_the_loop_goes_on, setup),
        cmocka_unit_test_setup(test_can_socket__a_short_write_is_detected_and_counted, setup),
        cmocka_unit_test_setup(test_can_socket__fd_writes_whole_canfd_frames_with_fdf_and_brs,
                               setup),
        cmocka_unit_test_setup(test_can_socket__fd_reads_both_mtus_and_refuses_long_fd_frames,
                               setup),
        cmocka_unit_test_setup(test_can_socket__fd_option_refused_by_the_kernel_fails_the_open,
                               setup),
        cmocka_unit_test_setup(test_can_socket__error_frames_are_classified_and_bus_off_tracked,
                               setup),
        cmocka_unit_test_setup(
            test_can_socket__interface_down_and_back_is_survived_with_retries_spaced, setup),
        cmocka_unit_test_setup(test_can_socket__receive_reports_the_interface_down_then_reopens,
                               setup),
        cmocka_unit_test_setup(test_can_socket__receive_timestamps_when_asked, setup),
        cmocka_unit_test_setup(test_can_socket__bad_arguments_and_failed_opens_leave_nothing_open,
                               setup),
        cmocka_unit_test_setup(test_can_socket__real_ops_without_af_can_fail_cleanly, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
