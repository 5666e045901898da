#!/usr/bin/env bash
# tests/hil/bench_inner.sh: the vcan part of tools/bench_can.py, run where the CAN interface is
# (inside the CAN VM, or in a network namespace with its own vcan0). One JSON line per trial:
#   raw:       cangen -> candump on IFACE (can-utils: the baseline, no holdfast code), at a
#              frame gap of G ms (0 = as fast as cangen writes);
#   transport: hf_can_bench rate (hf_can_socket + codec, ThrCmd frames with Counter and CRC,
#              a separate receiver process unpacking and sequence-checking them);
#   latency:   hf_can_bench latency (write -> the receive socket's kernel timestamp), the floor
#              under the controller's tick-to-wire latency;
#   fd:        IFACE set to MTU 72, then the transport trial with classic frames and with CAN FD
#              frames (hf_can_bench rate ... fd: the same 8-byte frames as struct canfd_frame,
#              FDF + BRS), unpaced and at 5000/s, alternating, tagged "section": "fd"; MTU 16
#              again at the end.
# usage: bench_inner.sh BENCH_EXE IFACE FRAMES
set -euo pipefail
exe=$1 ifc=$2 n=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
receivers() { grep -c "^ *$ifc " /proc/net/can/rcvlist_all 2>/dev/null || true; }
for gap in 1 0.5 0.2 0.1 0.05 0; do
  r0=$(receivers)
  candump -L "$ifc" > "$tmp/d.log" &
  d=$!
  for _ in $(seq 200); do [ "$(receivers)" -gt "$r0" ] && break; sleep 0.05; done
  t0=$(date +%s.%N)
  cangen "$ifc" -g "$gap" -n "$n" -I 100 -L 8 -D i
  t1=$(date +%s.%N)
  sleep 1
  kill -INT $d; wait $d 2>/dev/null || true
  got=$(wc -l < "$tmp/d.log")
  echo "{\"mode\": \"raw\", \"gap_ms\": $gap, \"sent\": $n, \"received\": $got, \"tx_s\": $(echo "$t1 - $t0" | bc -l), \"tx_fps\": $(echo "$n / ($t1 - $t0)" | bc -l)}"
done
for fps in 1000 2000 5000 10000 20000 0; do
  "$exe" "$ifc" rate "$n" "$fps"
done
"$exe" "$ifc" latency 2000
ip link set "$ifc" down && ip link set "$ifc" mtu 72 && ip link set "$ifc" up
for fps in 5000 0; do
  for kind in classic fd; do
    "$exe" "$ifc" rate "$n" "$fps" $([ $kind = fd ] && echo fd) | sed 's/^{/{"section": "fd", /'
  done
done
ip link set "$ifc" down && ip link set "$ifc" mtu 16 && ip link set "$ifc" up
