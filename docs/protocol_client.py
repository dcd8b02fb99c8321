#!/usr/bin/env python3
"""Minimal hydrohil-rt controller (Python 3 stdlib only: socket, struct).

Reads sensor frames from the target, replies to each with a command frame that
carries the same sequence number, implementing a proportional controller on
channel 0 (volts):  cmd[0] = clamp(kp * (ref - sensor[0]), -vmax, vmax);
the other command channels are sent as 0 V.

    python3 docs/protocol_client.py --target 127.0.0.1:5600 --bind 127.0.0.1:5601 --steps 1000

Exit status: 0 after replying to --steps sensor frames, 2 if no valid sensor
frame arrived within --timeout seconds, 1 on bad arguments.
See docs/protocol.md for the frame layout.
"""

import argparse
import socket
import struct
import sys

MAGIC = b"HHIL"
VERSION = 1
KIND_SENSOR = 1
KIND_COMMAND = 2
# magic, version, kind, sequence, sim_time, flags, count
HEADER = struct.Struct("<4sHHQdHH")
MAX_CHANNELS = 64
FLAG_WATCHDOG_TRIPPED = 1
FLAG_PLANT_FROZEN = 2


def addr(text):
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit():
        raise argparse.ArgumentTypeError("expected HOST:PORT, got %r" % text)
    return (host, int(port))


def decode_sensor(data):
    """Returns (seq, sim_time, flags, volts) or None if the frame is malformed."""
    if len(data) < HEADER.size:
        return None
    magic, version, kind, seq, sim_time, flags, count = HEADER.unpack_from(data)
    if magic != MAGIC or version != VERSION or kind != KIND_SENSOR:
        return None
    if count > MAX_CHANNELS or len(data) != HEADER.size + 4 * count:
        return None
    volts = struct.unpack_from("<%df" % count, data, HEADER.size)
    return seq, sim_time, flags, volts


def encode_command(seq, sim_time, volts):
    return HEADER.pack(MAGIC, VERSION, KIND_COMMAND, seq, sim_time, 0, len(volts)) + struct.pack(
        "<%df" % len(volts), *volts
    )


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--target", type=addr, required=True, help="target HOST:PORT (its io.bind)")
    p.add_argument("--bind", type=addr, required=True, help="our HOST:PORT (the target's io.peer)")
    p.add_argument("--steps", type=int, default=1000, help="sensor frames to answer, then exit")
    p.add_argument("--commands", type=int, default=1, help="command channels the target expects")
    p.add_argument("--kp", type=float, default=2.0, help="proportional gain [V/V]")
    p.add_argument("--ref", type=float, default=5.0, help="reference for sensor channel 0 [V]")
    p.add_argument("--vmax", type=float, default=10.0, help="command limit [V]")
    p.add_argument("--timeout", type=float, default=5.0, help="longest wait for a sensor frame [s]")
    args = p.parse_args(argv)
    if not 1 <= args.commands <= MAX_CHANNELS:
        p.error("--commands must be 1..%d" % MAX_CHANNELS)

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(args.bind)
    sock.settimeout(args.timeout)
    # Readiness: from now on sensor frames reach us (the tests wait for this line).
    print("listening on %s:%d for the target at %s:%d" % (args.bind + args.target), file=sys.stderr, flush=True)
    replied = rejected = tripped = resent = 0
    last_seq = None
    last = None
    last_cmd = b""
    while replied < args.steps:
        try:
            data, src = sock.recvfrom(2048)
        except socket.timeout:
            print("no sensor frame within %.1f s after %d replies" % (args.timeout, replied), file=sys.stderr)
            return 2
        frame = decode_sensor(data)
        # Drain whatever else is pending and keep the newest valid frame.
        sock.setblocking(False)
        try:
            while True:
                more, _ = sock.recvfrom(2048)
                newer = decode_sensor(more)
                if newer is not None:
                    frame = newer
                else:
                    rejected += 1
        except (BlockingIOError, socket.timeout):
            pass
        finally:
            sock.settimeout(args.timeout)
        if frame is None or (last_seq is not None and frame[0] < last_seq):
            rejected += 1
            continue
        if last_seq is not None and frame[0] == last_seq:
            # The target re-sent an unanswered frame (our reply was lost): answer again.
            sock.sendto(last_cmd, args.target)
            resent += 1
            continue
        seq, sim_time, flags, volts = frame
        last_seq = seq
        if flags & FLAG_WATCHDOG_TRIPPED:
            tripped += 1
        u = max(-args.vmax, min(args.vmax, args.kp * (args.ref - volts[0])))
        cmd = [u] + [0.0] * (args.commands - 1)
        last_cmd = encode_command(seq, sim_time, cmd)
        sock.sendto(last_cmd, args.target)
        replied += 1
        last = (seq, sim_time, volts[0], u)
    seq, sim_time, y, u = last
    print(
        "replied to %d sensor frames; last seq %d, t = %.6f s, y = %.4f V, u = %.4f V; "
        "%d malformed/old frames ignored, %d replies re-sent; watchdog flag seen %d times"
        % (replied, seq, sim_time, y, u, rejected, resent, tripped)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
