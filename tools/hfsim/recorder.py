"""A lossless LCM recorder for tools/sim runs: reads the UDP multicast datagrams of LCM's udpm
provider straight from a socket and writes them to an LCM event log (the same file format as
lcm-logger, read with lcm.EventLog).

Why not lcm-logger: it is outside the lockstep handshake (the plant and the controller go on
at full speed while it waits), and on a loaded machine its handler thread falls behind LCM's
internal receive ring buffer, which then drops datagrams silently (seen: 1-4 % of a run's
messages, with no kernel receive-buffer error). This recorder has one job, recv and append,
and asks for a 64 MB kernel buffer with SO_RCVBUFFORCE (allowed as root in the run's own
network namespace; falls back to SO_RCVBUF). Kernel-side drops would show in the namespace's
UDP RcvbufErrors, which tools/sim puts in summary.json (udp_stats).

usage: python -m hfsim.recorder URL LOGFILE     (stops on SIGINT/SIGTERM; prints "ready")

LCM udpm wire format (LCM 1.x): short messages "LC02" magic, u32 sequence number (big
endian), channel name NUL-terminated, payload; longer ones "LC03" fragments: magic, u32
seqno, u32 message size, u32 fragment offset, u16 fragment number, u16 fragment count;
fragment 0 carries the channel name before its data. LCM_SELF_TEST is recorded like any
channel.
"""
import re
import select
import signal
import socket
import struct
import sys
import time

MAGIC_SHORT = 0x4C433032
MAGIC_LONG = 0x4C433033
SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)


def parse_url(url):
    m = re.match(r"udpm://([\d.]+):(\d+)", url)
    if not m:
        raise ValueError(f"recorder: only udpm:// URLs, got {url!r}")
    return m.group(1), int(m.group(2))


def open_socket(addr, port, rcvbuf=64 << 20):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        s.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, rcvbuf)
    except OSError:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.bind(("", port))
    mreq = struct.pack("4s4s", socket.inet_aton(addr), socket.inet_aton("0.0.0.0"))
    s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
    return s


class Decoder:
    """LCM datagrams -> (channel, payload) messages; reassembles fragmented ones."""

    def __init__(self):
        self.frags = {}
        self.bad = 0

    def feed(self, dgram, sender):
        if len(dgram) < 8:
            self.bad += 1
            return None
        magic, seq = struct.unpack_from(">II", dgram, 0)
        if magic == MAGIC_SHORT:
            z = dgram.find(b"\0", 8)
            if z < 0:
                self.bad += 1
                return None
            return dgram[8:z].decode(errors="replace"), dgram[z + 1:]
        if magic == MAGIC_LONG and len(dgram) >= 20:
            size, off, no, count = struct.unpack_from(">IIHH", dgram, 8)
            key = (sender, seq)
            body = dgram[20:]
            if no == 0:
                z = body.find(b"\0")
                if z < 0:
                    self.bad += 1
                    return None
                self.frags[key] = [body[:z].decode(errors="replace"), bytearray(size), count]
                body = body[z + 1:]
            ent = self.frags.get(key)
            if ent is None:
                self.bad += 1
                return None
            ent[1][off:off + len(body)] = body
            ent[2] -= 1
            if ent[2] == 0:
                del self.frags[key]
                return ent[0], bytes(ent[1])
            return None
        self.bad += 1
        return None


def main(argv):
    import lcm
    url, path = argv[1], argv[2]
    addr, port = parse_url(url)
    sock = open_socket(addr, port)
    log = lcm.EventLog(path, "w", overwrite=True)
    dec = Decoder()
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    print("ready", flush=True)
    n = 0
    sock.setblocking(False)
    while True:
        if stop:
            break
        try:
            r, _, _ = select.select([sock], [], [], 0.2)
        except InterruptedError:
            continue
        if not r:
            continue
        while True:  # drain everything queued
            try:
                d, sender = sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                break
            msg = dec.feed(d, sender)
            if msg is not None:
                log.write_event(int(time.time() * 1e6), msg[0], msg[1])
                n += 1
    # what is still queued after the stop request
    while True:
        try:
            d, sender = sock.recvfrom(65536)
        except (BlockingIOError, InterruptedError):
            break
        msg = dec.feed(d, sender)
        if msg is not None:
            log.write_event(int(time.time() * 1e6), msg[0], msg[1])
            n += 1
    log.close()
    rcv = sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
    print(f"recorder: {n} messages, {dec.bad} bad datagrams, {len(dec.frags)} incomplete; "
          f"socket buffer {rcv} bytes", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
