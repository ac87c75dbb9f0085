#!/usr/bin/python3
"""Modbus TCP device emulators for the driver tests, served by pymodbus (Debian python3-pymodbus).

  modbus_peer.py gripper   Robotiq 3-finger gripper register map (input/holding registers 0-7)
  modbus_peer.py conveyor  PLC/VFD conveyor register map (docs/drivers.md)

The server binds 127.0.0.1 on a free port and prints "PORT <n>" on stdout. Commands on stdin,
one a line, inject device behaviour:
  stall          stop answering (the event loop blocks; the connection stays open)
  exit           die at once (the OS closes the connection: a disconnect)
  malformed      answer reads with one register fewer than asked
  fault <code>   gripper: report gFLT <code>; conveyor: set the drive fault bit
  object <pos>   gripper: an object stops closing fingers at position <pos> (0-255)
End of stdin (the test is gone) also ends the peer.
"""
import argparse
import asyncio
import logging
import os
import sys
import threading
import time

from pymodbus.datastore import ModbusServerContext, ModbusSlaveContext
from pymodbus.datastore.store import ModbusSequentialDataBlock
from pymodbus.server.async_io import ModbusTcpServer

TICK_S = 0.005


class Gripper:
    """Robotiq 3F behaviour: activation, mode change, go-to at a speed, contact on an object."""

    ACTIVATION_S = 0.05
    MODE_CHANGE_S = 0.05
    STROKE_FAST_S = 0.25  # full stroke (0 -> 255) at speed 255; 4x longer at speed 0

    def __init__(self):
        self.req = [0] * 16
        self.gact = 0
        self.gmod = 0
        self.gimc = 0
        self.timer = 0.0
        self.pos = 0.0
        self.object_at = None
        self.contact = False
        self.fault = 0

    def write(self, address, values):
        for i, v in enumerate(values):
            r = address + i
            if 0 <= r < 8:
                self.req[2 * r] = (v >> 8) & 0xFF
                self.req[2 * r + 1] = v & 0xFF

    def tick(self, dt):
        ract = self.req[0] & 1
        rmod = (self.req[0] >> 1) & 3
        rgto = (self.req[0] >> 3) & 1
        if not ract:
            self.gact, self.gimc, self.timer = 0, 0, 0.0
            if self.fault < 0x0A:
                self.fault = 0
            return
        if self.gimc == 0:
            self.gimc, self.timer = 1, 0.0
        if self.gimc == 1:
            self.timer += dt
            if self.timer >= self.ACTIVATION_S:
                self.gact, self.gmod, self.gimc = 1, rmod, 3
            return
        if self.gimc == 3 and rmod != self.gmod:
            self.gimc, self.timer = 2, 0.0
        if self.gimc == 2:
            self.timer += dt
            if self.timer >= self.MODE_CHANGE_S:
                self.gmod, self.gimc = rmod, 3
            return
        if rgto and self.fault < 0x0A:
            target = self.req[3]
            speed = 255.0 / (self.STROKE_FAST_S * (4.0 - 3.0 * self.req[4] / 255.0))
            step = speed * dt
            limit = target
            if self.object_at is not None and target > self.object_at and self.pos <= self.object_at:
                limit = self.object_at  # closing onto the object: stop on contact
            self.contact = limit != target and abs(limit - self.pos) <= step
            if abs(limit - self.pos) <= step:
                self.pos = float(limit)
            else:
                self.pos += step if limit > self.pos else -step

    def status(self):
        b = [0] * 16
        rgto = (self.req[0] >> 3) & 1
        target = self.req[3]
        if not rgto or self.gact == 0:
            gsta, gdt = 0, 0
        elif round(self.pos) == target:
            gsta, gdt = 3, 3
        elif self.contact:
            gsta, gdt = 2, 2
        else:
            gsta, gdt = 0, 0
        b[0] = self.gact | (self.gmod << 1) | (rgto << 3) | (self.gimc << 4) | (gsta << 6)
        b[1] = gdt | (gdt << 2) | (gdt << 4)
        b[2] = self.fault & 0x0F
        p = int(round(self.pos))
        for f in range(3):
            b[3 + 3 * f] = target
            b[4 + 3 * f] = p
            b[5 + 3 * f] = 40 if gsta == 2 else 0
        return b

    def input_registers(self, address, count):
        b = self.status()
        regs = [(b[2 * i] << 8) | b[2 * i + 1] for i in range(8)]
        return [regs[a] if 0 <= a < 8 else 0 for a in range(address, address + count)]

    def holding_registers(self, address, count):
        regs = [(self.req[2 * i] << 8) | self.req[2 * i + 1] for i in range(8)]
        return [regs[a] if 0 <= a < 8 else 0 for a in range(address, address + count)]

    def command(self, words):
        if words[0] == "fault":
            self.fault = int(words[1], 0)
        elif words[0] == "object":
            self.object_at = int(words[1], 0)


class Conveyor:
    """Belt drive with a speed ramp, a 32-bit encoder counter and a light barrier."""

    RAMP_MPS2 = 2.0

    def __init__(self, counts_per_metre, part_pitch_m, part_length_m):
        self.control = 0
        self.setpoint_mmps = 0
        self.speed = 0.0
        self.travel_m = 0.0
        self.counts_per_metre = counts_per_metre
        self.pitch = part_pitch_m
        self.length = part_length_m
        self.edges = 0
        self.blocked = False
        self.drive_fault = False

    def write(self, address, values):
        for i, v in enumerate(values):
            r = address + i
            if r == 0:
                self.control = v
                if v & 0x2:
                    self.drive_fault = False
            elif r == 1:
                self.setpoint_mmps = v

    def tick(self, dt):
        run = bool(self.control & 1) and not self.drive_fault
        target = self.setpoint_mmps / 1000.0 if run else 0.0
        dv = self.RAMP_MPS2 * dt
        self.speed = target if abs(target - self.speed) <= dv else self.speed + (
            dv if target > self.speed else -dv)
        self.travel_m += self.speed * dt
        blocked = self.pitch > 0 and (self.travel_m % self.pitch) >= self.pitch - self.length
        if blocked != self.blocked:
            self.blocked = blocked
            self.edges = (self.edges + 1) & 0xFFFF

    def input_registers(self, address, count):
        counts = int(self.travel_m * self.counts_per_metre) & 0xFFFFFFFF
        status = (1 if self.speed > 0 or (self.control & 1 and not self.drive_fault) else 0)
        status |= (2 if self.drive_fault else 0) | (4 if self.blocked else 0)
        regs = [status, int(round(self.speed * 1000)), counts >> 16, counts & 0xFFFF, self.edges]
        return [regs[a] if 0 <= a < len(regs) else 0 for a in range(address, address + count)]

    def holding_registers(self, address, count):
        regs = [self.control, self.setpoint_mmps]
        return [regs[a] if 0 <= a < len(regs) else 0 for a in range(address, address + count)]

    def command(self, words):
        if words[0] == "fault":
            self.drive_fault = True


class DeviceBlock(ModbusSequentialDataBlock):
    """A register table backed by the emulated device (fc 3 holding, fc 4 input)."""

    def __init__(self, device, table):
        super().__init__(0, [0] * 64)
        self.device = device
        self.table = table

    def validate(self, address, count=1):
        return 0 <= address and address + count <= 64

    def getValues(self, address, count=1):  # noqa: N802 (pymodbus API)
        if self.table == "ir":
            return self.device.input_registers(address, count)
        return self.device.holding_registers(address, count)

    def setValues(self, address, values):  # noqa: N802 (pymodbus API)
        if self.table == "hr":
            self.device.write(address, values)


async def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("device", choices=["gripper", "conveyor"])
    ap.add_argument("--counts-per-metre", type=float, default=20000.0)
    ap.add_argument("--part-pitch-m", type=float, default=0.0)
    ap.add_argument("--part-length-m", type=float, default=0.0)
    args = ap.parse_args()
    logging.getLogger("pymodbus").setLevel(logging.CRITICAL)  # keep test output clean
    if args.device == "gripper":
        device = Gripper()
    else:
        device = Conveyor(args.counts_per_metre, args.part_pitch_m, args.part_length_m)

    slave = ModbusSlaveContext(hr=DeviceBlock(device, "hr"), ir=DeviceBlock(device, "ir"),
                               zero_mode=True)
    context = ModbusServerContext(slaves=slave, single=True)
    flags = {"malformed": False}

    def manipulate(response):
        if flags["malformed"] and hasattr(response, "registers") and response.registers:
            response.registers = response.registers[:-1]
        return response, False

    loop = asyncio.get_running_loop()
    server = ModbusTcpServer(context, address=("127.0.0.1", 0), response_manipulator=manipulate,
                             loop=loop)
    serving = asyncio.create_task(server.serve_forever())
    await server.serving
    port = server.server.sockets[0].getsockname()[1]
    print(f"PORT {port}", flush=True)

    def on_line(line):
        words = line.split()
        if not words:
            return
        if words[0] == "stall":
            time.sleep(3600)  # blocks the event loop: no more replies
        elif words[0] == "malformed":
            flags["malformed"] = True
        else:
            device.command(words)

    def read_stdin():
        for line in sys.stdin:
            if line.strip() == "exit":
                os._exit(0)
            loop.call_soon_threadsafe(on_line, line)
        os._exit(0)

    threading.Thread(target=read_stdin, daemon=True).start()
    last = time.monotonic()
    while True:
        await asyncio.sleep(TICK_S)
        now = time.monotonic()
        device.tick(now - last)
        last = now
    await serving


if __name__ == "__main__":
    asyncio.run(main())
