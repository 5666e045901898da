/// @file loop_udp.c
/// Raw UDP ping-pong: the floor under the closed-loop benchmarks (docs/benchmarks-loop.md).
///
/// The same shape as one lockstep step of hf-plant against hf-controller, with no LCM and no
/// computation: per round the client sends two datagrams (the sizes of the plant's HF_THR_FB and
/// HF_MEAS packets; the second carries the round's sequence number) and the echo answers the
/// second with two datagrams (the sizes of HF_CMD and HF_STATUS, the first carrying the same
/// sequence number). The client times each round from just before the second send (hf-plant
/// times its reply wait from the measurement's publication) to the arrival of the answer with
/// its sequence number (CLOCK_MONOTONIC).
///
/// Transport: IPv4 multicast on the loopback interface, TTL 0, the way LCM's udpm provider is
/// used (tools/bench_loop.py runs it inside `unshare -n` with 239.0.0.0/8 routed to lo).
/// Client -> echo on group:port, echo -> client on group:port+1, so neither process reads its
/// own datagrams (the floor; LCM's single group does make every process read everything).
///
///   loop_udp echo   [--group A] [--port P]
///   loop_udp client [--group A] [--port P] [--n N] [--warmup W]
///                   [--ping-bytes FB,MEAS] [--pong-bytes CMD,STATUS]
///
/// The client prints one line
///   result udp n=N wall_s=<sum of the N timed rounds> p50_us= p99_us= max_us= mean_us=
/// and sends a stop datagram to the echo. Exit status 0, 1 on a socket error or a round that
/// got no answer within 2 s, 2 on a usage error.
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

/// Largest datagram either side sends, bytes.
#define MAX_DGRAM 2048
/// Datagram kinds (first byte).
#define KIND_FB     'F'
#define KIND_MEAS   'M'
#define KIND_CMD    'C'
#define KIND_STATUS 'S'
#define KIND_STOP   'Q'
/// Header: kind (1 byte), 7 spare, seq (int64, host order: both ends are this machine).
#define HDR_BYTES 16

typedef struct {
    const char *group;
    int port;
    long n, warmup;
    int ping[2], pong[2];
} opts_t;

static int64_t mono_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + (int64_t)ts.tv_nsec;
}

/// A socket that receives datagrams sent to group:port on any interface (lo in the namespace).
static int open_rx(const char *group, int port)
{
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) {
        perror("loop_udp: socket");
        return -1;
    }
    const int one = 1;
    (void)setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    if (bind(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        perror("loop_udp: bind");
        (void)close(fd);
        return -1;
    }
    struct ip_mreq m;
    memset(&m, 0, sizeof m);
    if (inet_pton(AF_INET, group, &m.imr_multiaddr) != 1) {
        (void)fprintf(stderr, "loop_udp: bad group address '%s'\n", group);
        (void)close(fd);
        return -1;
    }
    m.imr_interface.s_addr = htonl(INADDR_ANY);
    if (setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m) != 0) {
        perror("loop_udp: IP_ADD_MEMBERSHIP (is 239.0.0.0/8 routed to lo?)");
        (void)close(fd);
        return -1;
    }
    struct timeval tv = {2, 0};
    (void)setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    return fd;
}

/// A sending socket with TTL 0 and multicast loopback on (as LCM's udpm with ttl=0).
static int open_tx(void)
{
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) {
        perror("loop_udp: socket");
        return -1;
    }
    const unsigned char ttl = 0, loop = 1;
    if (setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0 ||
        setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) {
        perror("loop_udp: multicast options");
        (void)close(fd);
        return -1;
    }
    return fd;
}

static struct sockaddr_in dest(const char *group, int port)
{
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    (void)inet_pton(AF_INET, group, &a.sin_addr);
    return a;
}

static int send_kind(int fd, const struct sockaddr_in *to, char kind, int64_t seq, int bytes)
{
    unsigned char buf[MAX_DGRAM];
    memset(buf, 0, (size_t)bytes);
    buf[0] = (unsigned char)kind;
    memcpy(buf + 8, &seq, sizeof seq);
    const ssize_t r = sendto(fd, buf, (size_t)bytes, 0, (const struct sockaddr *)to, sizeof *to);
    if (r != (ssize_t)bytes) {
        perror("loop_udp: sendto");
        return -1;
    }
    return 0;
}

/// Receive one datagram: its kind and seq. 0, -1 on timeout or error.
static int recv_kind(int fd, char *kind, int64_t *seq)
{
    unsigned char buf[MAX_DGRAM];
    for (;;) {
        const ssize_t r = recv(fd, buf, sizeof buf, 0);
        if (r < 0 && errno == EINTR) {
            continue;
        }
        if (r < HDR_BYTES) {
            return -1;
        }
        *kind = (char)buf[0];
        memcpy(seq, buf + 8, sizeof *seq);
        return 0;
    }
}

static int run_echo(const opts_t *o)
{
    const int rx = open_rx(o->group, o->port), tx = open_tx();
    if (rx < 0 || tx < 0) {
        return 1;
    }
    struct timeval tv = {0, 0}; /* block: the client's stop datagram ends the run */
    (void)setsockopt(rx, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    const struct sockaddr_in to = dest(o->group, o->port + 1);
    (void)fprintf(stderr, "loop_udp echo: ready on %s:%d\n", o->group, o->port);
    long answered = 0;
    for (;;) {
        char kind = 0;
        int64_t seq = 0;
        if (recv_kind(rx, &kind, &seq) != 0) {
            perror("loop_udp echo: recv");
            return 1;
        }
        if (kind == KIND_STOP) {
            break;
        }
        if (kind != KIND_MEAS) {
            continue;
        }
        if (send_kind(tx, &to, KIND_CMD, seq, o->pong[0]) != 0 ||
            send_kind(tx, &to, KIND_STATUS, seq, o->pong[1]) != 0) {
            return 1;
        }
        answered++;
    }
    (void)fprintf(stderr, "loop_udp echo: answered %ld\n", answered);
    return 0;
}

static int cmp_i64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/// Round trip of seq: both ping datagrams out, wait for the CMD with the same seq (STATUS and
/// answers to earlier rounds are read and dropped). Returns ns, or -1 on timeout.
static int64_t round_trip(int rx, int tx, const struct sockaddr_in *to, const opts_t *o,
                          int64_t seq)
{
    if (send_kind(tx, to, KIND_FB, seq, o->ping[0]) != 0) {
        return -1;
    }
    const int64_t t0 = mono_ns(); /* as hf-plant: from the measurement's publication */
    if (send_kind(tx, to, KIND_MEAS, seq, o->ping[1]) != 0) {
        return -1;
    }
    for (;;) {
        char kind = 0;
        int64_t s = 0;
        if (recv_kind(rx, &kind, &s) != 0) {
            return -1;
        }
        if (kind == KIND_CMD && s == seq) {
            return mono_ns() - t0;
        }
    }
}

static int run_client(const opts_t *o)
{
    const int rx = open_rx(o->group, o->port + 1), tx = open_tx();
    if (rx < 0 || tx < 0) {
        return 1;
    }
    const struct sockaddr_in to = dest(o->group, o->port);
    int64_t *rt = malloc(sizeof(int64_t) * (size_t)o->n);
    if (rt == NULL) {
        (void)fprintf(stderr, "loop_udp: out of memory\n");
        return 1;
    }
    /* The echo may still be starting: retry the first round for up to 10 s. */
    int64_t seq = 0;
    int ok = 0;
    for (int k = 0; k < 5 && !ok; ++k) {
        ok = round_trip(rx, tx, &to, o, seq) >= 0;
    }
    if (!ok) {
        (void)fprintf(stderr, "loop_udp client: no echo on %s:%d\n", o->group, o->port);
        free(rt);
        return 1;
    }
    for (long k = 0; k < o->warmup; ++k) {
        if (round_trip(rx, tx, &to, o, ++seq) < 0) {
            (void)fprintf(stderr, "loop_udp client: warm-up round %ld: no answer\n", k);
            free(rt);
            return 1;
        }
    }
    int64_t sum = 0;
    for (long k = 0; k < o->n; ++k) {
        rt[k] = round_trip(rx, tx, &to, o, ++seq);
        if (rt[k] < 0) {
            (void)fprintf(stderr, "loop_udp client: round %ld: no answer within 2 s\n", k);
            free(rt);
            return 1;
        }
        sum += rt[k];
    }
    (void)send_kind(tx, &to, KIND_STOP, -1, HDR_BYTES);
    qsort(rt, (size_t)o->n, sizeof rt[0], cmp_i64);
    /* order statistics: the ceil(p n)-th smallest */
    const size_t i50 = (size_t)((o->n + 1) / 2) - 1U;
    const size_t i99 = (size_t)((99 * o->n + 99) / 100) - 1U;
    (void)printf("result udp n=%ld wall_s=%.6f p50_us=%.3f p99_us=%.3f max_us=%.3f mean_us=%.3f "
                 "ping_bytes=%d,%d pong_bytes=%d,%d\n",
                 o->n, (double)sum * 1e-9, (double)rt[i50] * 1e-3, (double)rt[i99] * 1e-3,
                 (double)rt[o->n - 1] * 1e-3, (double)sum * 1e-3 / (double)o->n, o->ping[0],
                 o->ping[1], o->pong[0], o->pong[1]);
    free(rt);
    return 0;
}

static int parse_pair(const char *s, int out[2])
{
    char *end = NULL;
    const long a = strtol(s, &end, 10);
    if (*end != ',') {
        return -1;
    }
    const long b = strtol(end + 1, &end, 10);
    if (*end != '\0' || a < HDR_BYTES || b < HDR_BYTES || a > MAX_DGRAM || b > MAX_DGRAM) {
        return -1;
    }
    out[0] = (int)a;
    out[1] = (int)b;
    return 0;
}

int main(int argc, char **argv)
{
    static const char usage[] =
        "usage: loop_udp echo|client [--group A] [--port P] [--n N] [--warmup W]\n"
        "                [--ping-bytes FB,MEAS] [--pong-bytes CMD,STATUS]\n";
    opts_t o = {"239.255.76.70", 7701, 21600, 200, {400, 140}, {440, 420}};
    if (argc < 2 || (strcmp(argv[1], "echo") != 0 && strcmp(argv[1], "client") != 0)) {
        (void)fputs(usage, stderr);
        return 2;
    }
    for (int i = 2; i < argc; ++i) {
        if (i + 1 >= argc) {
            (void)fputs(usage, stderr);
            return 2;
        }
        const char *k = argv[i], *v = argv[++i];
        int bad = 0;
        if (strcmp(k, "--group") == 0) {
            o.group = v;
        } else if (strcmp(k, "--port") == 0) {
            o.port = atoi(v);
            bad = o.port <= 0 || o.port > 65534;
        } else if (strcmp(k, "--n") == 0) {
            o.n = atol(v);
            bad = o.n <= 0;
        } else if (strcmp(k, "--warmup") == 0) {
            o.warmup = atol(v);
            bad = o.warmup < 0;
        } else if (strcmp(k, "--ping-bytes") == 0) {
            bad = parse_pair(v, o.ping) != 0;
        } else if (strcmp(k, "--pong-bytes") == 0) {
            bad = parse_pair(v, o.pong) != 0;
        } else {
            bad = 1;
        }
        if (bad) {
            (void)fprintf(stderr, "loop_udp: bad option %s %s\n%s", k, v, usage);
            return 2;
        }
    }
    return strcmp(argv[1], "echo") == 0 ? run_echo(&o) : run_client(&o);
}
