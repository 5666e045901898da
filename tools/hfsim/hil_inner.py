"""The part of tools/hil that runs where the CAN interface is: inside the CAN VM (tools/vm/run)
or inside an `unshare -n` network namespace with its own vcan0 (a host whose kernel has vcan).

For each job of a batch file (written by tools/hfsim/hil.py): candump -L on the interface, the
LCM recorder (hfsim.recorder), hf-controller --lockstep --can IFACE, then hf-plant --lockstep
--can IFACE; optionally a frame injector (a corrupted frame with cansend, a replayed frame on a
raw CAN socket) and a barrier keeper (kills the controller with SIGKILL at a simulated time and
then answers the plant's lockstep barrier on LCM without sending any CAN frame, so the drives
see a dead controller while the simulation goes on). Writes the raw outputs into the job's
folder; summary.json and the report are made afterwards, outside (hfsim.hil.finish_job).

Kept free of numpy (imports over 9p under emulation are slow): only the standard library, and
lcm plus the generated holdfast types for the barrier keeper.

usage: python -m hfsim.hil_inner BATCH.json
"""
import json
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

from .recorder import parse_url

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "can"))
from e2e_ref import frame_crc  # noqa: E402

CAN_FRAME = "=IB3x8s"  # struct can_frame: id, len, pad, data
CAN_FRAME_SIZE = struct.calcsize(CAN_FRAME)
ID_THR_CMD = 0x100
ID_THR_FB = 0x180


def now_us():
    return int(time.time() * 1e6)


T0 = time.monotonic()


def log(msg):
    print(f"[hil {time.monotonic() - T0:6.1f} s] {msg}", flush=True)


def iface_stats(iface):
    """The interface's packet counters (ip -s -j link show)."""
    try:
        out = subprocess.run(["ip", "-s", "-j", "link", "show", iface], capture_output=True,
                             text=True, timeout=20).stdout
        d = json.loads(out)[0].get("stats64", {})
        return {"rx": d.get("rx", {}), "tx": d.get("tx", {})}
    except (OSError, ValueError, IndexError, subprocess.SubprocessError):
        return {}


def can_receivers(iface):
    """How many receive-list entries the CAN core has on iface (/proc/net/can/rcvlist_all)."""
    try:
        with open("/proc/net/can/rcvlist_all") as f:
            return sum(1 for line in f if line.split()[:1] == [iface])
    except OSError:
        return 0


def udp_listeners(port):
    try:
        with open("/proc/net/udp") as f:
            next(f)
            return sum(1 for line in f if line.split()[1].endswith(f":{port:04X}"))
    except (OSError, StopIteration, IndexError):
        return 0


def wait_until(cond, proc, timeout_s, step=0.05):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if cond():
            return time.monotonic() - t0
        if proc is not None and proc.poll() is not None:
            return None
        time.sleep(step)
    return None


def stop_proc(p, sig, timeout):
    if p is None or p.poll() is not None:
        return None if p is None else p.returncode
    p.send_signal(sig)
    try:
        return p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        return p.wait()


def open_can(iface, ids):
    """A raw CAN socket on iface receiving only the standard-frame identifiers `ids`."""
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    filt = b"".join(struct.pack("=II", i, 0x7FF | socket.CAN_EFF_FLAG | socket.CAN_RTR_FLAG)
                    for i in ids)
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, filt)
    s.bind((iface,))
    return s


class Injector(threading.Thread):
    """Watches the controller's ThrCmd frames of the target thrusters and, when a target's
    frame count reaches at_s / period (its tick), injects:
      corrupt: the frame just seen with the next Counter and its set point bits flipped, with a
               wrong CRC (the right one xor 0x01), sent with cansend;
      replay:  the frame just seen, byte for byte, sent at once on this raw socket (a repeated
               Counter: the drive must refuse it).
    Records what it sent (identifier, data, tick, wall time)."""

    def __init__(self, iface, period_s, items):
        super().__init__(daemon=True)
        self.iface, self.period_s = iface, period_s
        self.items = sorted(items, key=lambda x: x["at_s"])
        self.done = []
        self.errors = []
        self.stop = threading.Event()
        ids = sorted({ID_THR_CMD + it["thruster"] for it in self.items})
        self.sock = open_can(iface, ids)
        self.sock.settimeout(0.2)

    def run(self):
        count = {}
        pending = list(self.items)
        while pending and not self.stop.is_set():
            try:
                raw = self.sock.recv(CAN_FRAME_SIZE)
            except socket.timeout:
                continue
            except OSError as e:
                self.errors.append(str(e))
                return
            can_id, dlc, data = struct.unpack(CAN_FRAME, raw)
            count[can_id] = count.get(can_id, 0) + 1
            tick = count[can_id] - 1  # the controller's first frame answers measurement 0
            it = pending[0]
            if can_id != ID_THR_CMD + it["thruster"] or tick * self.period_s < it["at_s"] - 1e-9:
                continue
            pending.pop(0)
            rec = {"kind": it["kind"], "thruster": it["thruster"], "id": can_id,
                   "after_tick": tick, "after_sim_s": tick * self.period_s,
                   "genuine_data": data[:dlc].hex().upper(), "wall_us": now_us()}
            if it["kind"] == "replay":
                self.sock.send(raw)
                rec["data"] = data[:dlc].hex().upper()
                rec["via"] = "raw socket"
            elif it["kind"] == "corrupt":
                b = bytearray(data[:8])
                b[0] ^= 0xFF  # the set point's low bits
                b[1] ^= 0x0F
                ctr = (b[6] >> 4 & 0x0F) + 1 & 0x0F
                b[6] = (b[6] & 0x0F) | ctr << 4
                b[7] = frame_crc(can_id, b[:7]) ^ 0x01
                rec["data"] = bytes(b).hex().upper()
                rec["via"] = "cansend"
                rc = subprocess.run(["cansend", self.iface, f"{can_id:03X}#{rec['data']}"],
                                    capture_output=True, text=True, timeout=60)
                if rc.returncode != 0:
                    self.errors.append(f"cansend: {rc.stderr.strip()}")
            else:
                self.errors.append(f"unknown injection kind {it['kind']!r}")
                continue
            rec["sent_wall_us"] = now_us()
            self.done.append(rec)
            log(f"injected {it['kind']} frame {can_id:03X}#{rec['data']} after tick {tick}")
        self.sock.close()


class BarrierKeeper(threading.Thread):
    """From the first HF_MEAS at or after kill_at_s: SIGKILL the controller, then answer every
    measurement with an HF_CMD of the same seq (zero set points, nothing enabled). With --can
    the plant uses HF_CMD only as the lockstep barrier, so the simulation goes on while no
    command frame reaches the drives."""

    def __init__(self, url, kill_at_s, n_thrusters):
        super().__init__(daemon=True)
        import lcm
        import holdfast
        self.holdfast = holdfast
        self.lc = lcm.LCM(url)
        self.kill_at_us = int(round(kill_at_s * 1e6))
        self.n = n_thrusters
        self.ctrl = None
        self.killed = None
        self.answered = 0
        self.stop = threading.Event()
        self.lc.subscribe("HF_MEAS", self.on_meas)

    def on_meas(self, _chan, data):
        m = self.holdfast.measurement_t.decode(data)
        if self.killed is None and m.sim_time_us >= self.kill_at_us and self.ctrl is not None:
            os.kill(self.ctrl.pid, signal.SIGKILL)
            self.killed = {"at_meas_seq": int(m.seq), "at_sim_s": m.sim_time_us / 1e6,
                           "wall_us": now_us()}
            log(f"controller killed (SIGKILL) at measurement {m.seq}, sim {m.sim_time_us / 1e6:.1f} s")
        if self.killed is not None:
            c = self.holdfast.thruster_command_t()
            c.timestamp_us = now_us()
            c.meas_sim_time_us = m.sim_time_us
            c.seq = m.seq
            c.n_thrusters = self.n
            c.mode = 0
            c.enabled_mask = 0
            self.lc.publish("HF_CMD", c.encode())
            self.answered += 1

    def run(self):
        while not self.stop.is_set():
            self.lc.handle_timeout(200)


def last_sim_time(csv_path):
    try:
        with open(csv_path, "rb") as f:
            f.seek(0, 2)
            f.seek(max(0, f.tell() - 4096))
            tail = f.read().decode(errors="replace").splitlines()
        for line in reversed(tail[1:]):
            try:
                return float(line.split(",", 1)[0])
            except ValueError:
                continue
    except OSError:
        pass
    return 0.0


def set_mtu(iface, mtu):
    """The interface's MTU: 72 (CANFD_MTU) carries CAN FD frames, 16 (CAN_MTU) classic only.
    Returns the MTU read back, None when it could not be read."""
    for cmd in (["ip", "link", "set", iface, "down"], ["ip", "link", "set", iface, "mtu", str(mtu)],
                ["ip", "link", "set", iface, "up"]):
        subprocess.run(cmd, capture_output=True, timeout=20)
    try:
        out = subprocess.run(["ip", "-j", "link", "show", iface], capture_output=True, text=True,
                             timeout=20).stdout
        return json.loads(out)[0].get("mtu")
    except (OSError, ValueError, IndexError, subprocess.SubprocessError):
        return None


def run_job(job, iface, url):
    """One closed-loop run over CAN; returns the process results (also in procs.json)."""
    final = job["out"]
    os.makedirs(final, exist_ok=True)
    # inside the VM the output folder is a 9p share: every write is a round trip to the host,
    # which slows the loop (candump writes a line per frame). The run writes to the VM's tmpfs
    # and the files are moved at the end.
    out = final
    if os.environ.get("HF_IN_VM") == "1":
        out = os.path.join("/tmp/hil-stage", os.path.basename(final.rstrip("/")))
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
    port = int(re.search(r":(\d+)", url.split("//", 1)[1]).group(1))
    res = {"iface": iface, "where": job.get("where"), "started_wall_us": now_us()}
    files = {k: open(os.path.join(out, k), "w") for k in
             ("plant.out", "plant.err", "controller.out", "controller.err", "logger.out",
              "candump.err")}
    # CAN FD (--can-fd): the interface must carry FD frames; a classic run gets CAN_MTU back
    res["mtu"] = set_mtu(iface, 72 if job.get("can_fd") else 16)
    fd_args = ["--can-fd"] if job.get("can_fd") else []
    res["iface_before"] = iface_stats(iface)
    if out != final:
        # the VM runs the host's files through 9p, page by page: a binary rebuilt on the host
        # during the run would change under the running process. Private copies in tmpfs.
        bindir = os.path.join("/tmp/hil-bin", job["name"])
        os.makedirs(bindir, exist_ok=True)
        for key in ("plant", "controller"):
            dst = os.path.join(bindir, os.path.basename(job[key]))
            shutil.copy2(job[key], dst)
            job = dict(job, **{key: dst})
    # candump: every frame on the bus with its kernel receive timestamp; line-buffered so
    # nothing is lost when it is stopped
    n0 = can_receivers(iface)
    # a large receive buffer (-r: SO_RCVBUFFORCE as root): under a loaded emulation candump
    # falls behind the bus for a while and would lose frames from its socket queue
    dump = subprocess.Popen(["stdbuf", "-oL", "candump", "-L", "-r", "8388608", iface],
                            stdout=open(os.path.join(out, "candump.log"), "w"),
                            stderr=files["candump.err"])
    if wait_until(lambda: can_receivers(iface) > n0, dump, 60.0) is None:
        res["error"] = "candump did not start"
    logger = subprocess.Popen([sys.executable, "-m", "hfsim.recorder", url,
                               os.path.join(out, "lcm.log")],
                              stdout=subprocess.PIPE, stderr=files["logger.out"], text=True)
    ready = logger.stdout.readline().strip()
    if ready != "ready":
        res["error"] = f"recorder did not start: {ready!r}"
    ctrl_cmd = [job["controller"], "--vessel", job["vessel"], "--lcm-url", url, "--quiet",
                "--lockstep", "--can", iface] + fd_args + job.get("controller_args", [])
    res["controller_cmd"] = ctrl_cmd
    ctrl = subprocess.Popen(ctrl_cmd, stdout=files["controller.out"],
                            stderr=files["controller.err"])
    listeners = 2
    keeper = None
    if job.get("kill_controller_at_s") is not None:
        keeper = BarrierKeeper(url, job["kill_controller_at_s"], job["n_thrusters"])
        keeper.ctrl = ctrl
        keeper.start()
        listeners += 1
    log(f"{job['name']}: candump, recorder and controller started")
    res["controller_ready_s"] = wait_until(lambda: udp_listeners(port) >= listeners, ctrl, 120.0)
    time.sleep(1.0)  # its remaining subscriptions
    if ctrl.poll() is not None:
        res["error"] = f"controller exited at start with code {ctrl.returncode}"
    inj = None
    if job.get("inject"):
        inj = Injector(iface, job["period_s"], job["inject"])
        inj.start()
    plant_cmd = [job["plant"], "--scenario", job["scenario"], "--lockstep", "--csv",
                 os.path.join(out, "truth.csv"), "--lcm-url", url, "--duration",
                 repr(job["duration_s"]), "--quiet", "--can", iface, "--summary-json",
                 os.path.join(out, "plant.json")]
    if job.get("reply_timeout_s") is not None:
        plant_cmd += ["--reply-timeout", repr(job["reply_timeout_s"])]
    plant_cmd += fd_args + job.get("plant_args", [])
    res["plant_cmd"] = plant_cmd
    log(f"{job['name']}: {job['duration_s']:.0f} s simulated over {iface}")
    t0 = time.monotonic()
    plant = subprocess.Popen(plant_cmd, stdout=files["plant.out"], stderr=files["plant.err"])
    last = t0
    while plant.poll() is None:
        time.sleep(0.2)
        if time.monotonic() - last >= 30.0:
            last = time.monotonic()
            log(f"{job['name']}: {last_sim_time(os.path.join(out, 'truth.csv')):.0f}/"
                f"{job['duration_s']:.0f} s after {last - t0:.0f} s")
    res["plant_rc"] = plant.returncode
    res["wall_s"] = time.monotonic() - t0
    res["controller_rc"] = stop_proc(ctrl, signal.SIGTERM, 30.0)
    if keeper is not None:
        keeper.stop.set()
        keeper.join(5.0)
        res["controller_killed"] = keeper.killed
        res["barriers_answered_after_kill"] = keeper.answered
    if inj is not None:
        inj.stop.set()
        inj.join(5.0)
        res["injected"] = inj.done
        res["injector_errors"] = inj.errors
        res["injections_missing"] = len(job["inject"]) - len(inj.done)
    time.sleep(0.5)  # the all-stop frames reach candump
    res["candump_rc"] = stop_proc(dump, signal.SIGINT, 10.0)
    res["logger_rc"] = stop_proc(logger, signal.SIGINT, 60.0)
    files["logger.out"].write(logger.stdout.read())
    logger.stdout.close()
    for f in files.values():
        f.close()
    res["iface_after"] = iface_stats(iface)
    if out != final:
        t1 = time.monotonic()
        for fn in os.listdir(out):
            shutil.copyfile(os.path.join(out, fn), os.path.join(final, fn))
        shutil.rmtree(out, ignore_errors=True)
        res["copy_out_s"] = time.monotonic() - t1
    with open(os.path.join(final, "procs.json"), "w") as f:
        json.dump(res, f, indent=1)
    log(f"{job['name']}: plant exit {res['plant_rc']}, controller exit {res['controller_rc']}, "
        f"{res['wall_s']:.1f} s wall")
    return res


def run_extra(cmd, out):
    """A command of the batch that is not a closed-loop run (a test script needing AF_CAN):
    its output to OUT/extra.out, exit code returned."""
    os.makedirs(out, exist_ok=True)
    t0 = time.monotonic()
    with open(os.path.join(out, "extra.out"), "w") as f:
        rc = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode
    with open(os.path.join(out, "extra.json"), "w") as f:
        json.dump({"cmd": cmd, "rc": rc, "wall_s": time.monotonic() - t0}, f)
    return rc


def main(argv):
    with open(argv[1]) as f:
        batch = json.load(f)
    iface, url = batch["iface"], batch["lcm_url"]
    parse_url(url)
    for job in batch["jobs"]:
        try:
            if job.get("extra_cmd"):
                rc = run_extra(job["extra_cmd"], job["out"])
                log(f"{job['name']}: exit {rc}")
            else:
                run_job(job, iface, url)
        except Exception as e:  # noqa: BLE001 - the next job still runs; the outside reports it
            os.makedirs(job["out"], exist_ok=True)
            with open(os.path.join(job["out"], "inner_error.txt"), "w") as f:
                f.write(f"{type(e).__name__}: {e}\n")
            log(f"{job['name']}: {type(e).__name__}: {e}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
