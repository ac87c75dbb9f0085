#!/usr/bin/python3
"""Robot controller emulator for the arm streaming protocol (docs/drivers.md, arm_stream.hpp).

Binds UDP 127.0.0.1 on a free port and prints "PORT <n>". The first command datagram names the
client; from then on a state datagram goes to it every period. Joints follow position commands
(rate limited) or velocity commands (acceleration limited). When no command arrives for the
watchdog time while following, the arm decelerates to a stop at the deceleration limit, the
watchdog flag is latched until a stop command, and the peer prints
"STOPPED from=<speed> peak_decel=<rad/s^2> final=<speed>" once all joints stand still.

Commands on stdin, one a line:
  stall       stop everything (no more states; the socket stays bound)
  exit        die at once (the port becomes unreachable)
  malformed   the next state datagram is cut short
  reorder     send an old state datagram again after the next one
End of stdin also ends the peer.
"""
import argparse
import os
import select
import socket
import struct
import sys
import time

STATE_MAGIC = 0x53415054
COMMAND_MAGIC = 0x43415054
VERSION = 1
STOP, POSITION, VELOCITY, TORQUE = 0, 1, 2, 3
F_ACCEPTED, F_WATCHDOG = 0x01, 0x02


def parse_command(data, dof):
    if len(data) < 16:
        return None
    magic, version, n, mode, seq, state_seq = struct.unpack_from("<IHBBII", data, 0)
    if magic != COMMAND_MAGIC or version != VERSION or n != dof or len(data) != 16 + 16 * n:
        return None
    vals = struct.unpack_from("<" + "d" * (2 * n), data, 16)
    return mode, seq, state_seq, list(vals[0::2]), list(vals[1::2])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dof", type=int, default=6)
    ap.add_argument("--period-ms", type=float, default=1.0)
    ap.add_argument("--watchdog-ms", type=float, default=100.0)
    ap.add_argument("--decel", type=float, default=5.0, help="stop / acceleration limit [rad/s^2]")
    ap.add_argument("--vmax", type=float, default=2.0, help="joint speed limit [rad/s]")
    ap.add_argument("--modes", default="position,velocity")
    args = ap.parse_args()
    dof, dt = args.dof, args.period_ms / 1000.0
    names = {"position": POSITION, "velocity": VELOCITY, "torque": TORQUE}
    supported = 1 << STOP
    for m in args.modes.split(","):
        supported |= 1 << names[m]

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    print(f"PORT {sock.getsockname()[1]}", flush=True)

    q, qd = [0.0] * dof, [0.0] * dof
    mode, target, vel_cmd = STOP, [0.0] * dof, [0.0] * dof
    client, last_cmd, latched = None, None, False
    stop_from, peak_decel, reporting = 0.0, 0.0, False
    seq, malformed, reorder, old = 0, False, False, None
    next_tick = time.monotonic()
    t0 = next_tick

    while True:
        now = time.monotonic()
        wait = max(0.0, next_tick - now)
        ready, _, _ = select.select([sock, sys.stdin], [], [], wait)
        if sys.stdin in ready:
            line = sys.stdin.readline()
            if not line or line.strip() == "exit":
                os._exit(0)
            word = line.strip()
            if word == "stall":
                time.sleep(3600)
            elif word == "malformed":
                malformed = True
            elif word == "reorder":
                reorder = True
        if sock in ready:
            data, addr = sock.recvfrom(4096)
            if len(data) >= 4 and struct.unpack_from("<I", data, 0)[0] == COMMAND_MAGIC:
                client = addr  # a client of this protocol: stream to it (even if it is wrong)
            cmd = parse_command(data, dof)
            if cmd is not None:
                cmode, _, _, vals, _ = cmd
                if cmode == STOP:
                    latched = False
                    mode = STOP
                elif not latched and (supported >> cmode) & 1:
                    mode, last_cmd = cmode, time.monotonic()
                    if cmode == POSITION:
                        target = vals
                    elif cmode == VELOCITY:
                        vel_cmd = vals
        now = time.monotonic()
        if now < next_tick:
            continue
        next_tick += dt
        if next_tick < now:
            next_tick = now + dt

        # watchdog: following and no command for too long -> controlled stop, latched
        if mode in (POSITION, VELOCITY) and now - last_cmd > args.watchdog_ms / 1000.0:
            latched, mode = True, STOP
            stop_from, peak_decel, reporting = max(abs(v) for v in qd), 0.0, True

        for j in range(dof):
            if mode == POSITION:
                step = max(-args.vmax * dt, min(args.vmax * dt, target[j] - q[j]))
                new_qd = step / dt
            elif mode == VELOCITY:
                want = max(-args.vmax, min(args.vmax, vel_cmd[j]))
                dv = max(-args.decel * dt, min(args.decel * dt, want - qd[j]))
                new_qd = qd[j] + dv
            else:  # stop: bounded deceleration to zero
                dv = min(args.decel * dt, abs(qd[j]))
                new_qd = qd[j] - dv if qd[j] > 0 else qd[j] + dv
            if reporting:
                peak_decel = max(peak_decel, abs(new_qd - qd[j]) / dt)
            qd[j] = new_qd
            q[j] += qd[j] * dt
        if reporting and all(v == 0.0 for v in qd):
            print(f"STOPPED from={stop_from:.6f} peak_decel={peak_decel:.6f} final=0", flush=True)
            reporting = False

        if client is None:
            continue
        seq = (seq + 1) & 0xFFFFFFFF
        flags = (0 if latched else F_ACCEPTED) | (F_WATCHDOG if latched else 0)
        body = struct.pack("<IHBBB3xIq", STATE_MAGIC, VERSION, dof, flags, supported, seq,
                           int((now - t0) * 1e9))
        joints = b"".join(struct.pack("<ddd", q[j], qd[j], 0.0) for j in range(dof))
        packet = body + joints
        if malformed:
            packet, malformed = packet[:-5], False
        try:
            sock.sendto(packet, client)
            if reorder and old is not None:
                sock.sendto(old, client)
                reorder = False
        except OSError:
            pass  # the client went away; keep serving
        old = packet


if __name__ == "__main__":
    main()
