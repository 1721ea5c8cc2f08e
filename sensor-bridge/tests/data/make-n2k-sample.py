#!/usr/bin/env python3
"""Writes sample.n2k-plain: a small canboat PLAIN/FAST log of our own, encoded
here independently of the Rust decoder (struct packing, canboat's resolutions),
so that the decoder's test compares against values it did not produce.

The ship: 52.85 N 5.31 E, heading 230 deg true, turning to starboard at
0.5 deg/s, rudder 3.9 deg to port, COG 231 deg at 2.9 m/s; an autopilot orders
5 deg starboard (PGN 127237). Some messages carry "not available" values, one
line is malformed, one PGN is not used by the bridge.

Run: python3 make-n2k-sample.py > sample.n2k-plain
"""
import math
import struct

RAD = 1e-4  # rad per unit of the angle fields


def line(t, pgn, src, data):
    h, m, s = int(t // 3600), int(t % 3600 // 60), t % 60
    cells = ",".join(f"{b:02x}" for b in data)
    return f"2025-06-01T{h:02d}:{m:02d}:{s:06.3f}Z,2,{pgn},{src},255,{len(data)},{cells}"


def heading(sid, hdg_deg, dev_deg, var_deg, ref):
    return struct.pack("<BHhhB", sid, round(math.radians(hdg_deg) / RAD),
                       dev_deg if isinstance(dev_deg, int) else round(math.radians(dev_deg) / RAD),
                       round(math.radians(var_deg) / RAD), 0xFC | ref)


def rot(sid, dps):
    return struct.pack("<BiBBB", sid, round(math.radians(dps) / 3.125e-8), 0xFF, 0xFF, 0xFF)


def position(lat, lon):
    return struct.pack("<ii", round(lat / 1e-7), round(lon / 1e-7))


def cog_sog(sid, cog_deg, sog):
    return struct.pack("<BBHHH", sid, 0xFC, round(math.radians(cog_deg) / RAD), round(sog / 0.01), 0xFFFF)


def rudder(order_deg, pos_deg):
    order = 0x7FFF if order_deg is None else round(math.radians(order_deg) / RAD)
    return struct.pack("<BBhhH", 0, 0xF8, order, round(math.radians(pos_deg) / RAD), 0xFFFF)


def track_control(rudder_deg):
    # Bytes 0-2: flags, modes, reference, direction; 3-4 commanded rudder angle;
    # then heading-to-steer, track, limits, radius, rate, off-track, vessel heading.
    return (bytes([0xFF, 0xFF, 0xFF]) + struct.pack("<h", round(math.radians(rudder_deg) / RAD))
            + b"\xff" * 16)


def main():
    print("# helmsman's own NMEA 2000 sample (canboat PLAIN/FAST); see make-n2k-sample.py")
    t0 = 12 * 3600.0
    for k in range(30):  # 3 s at 10 Hz
        t = t0 + k * 0.1
        hdg = 230.0 + 0.5 * k * 0.1
        print(line(t, 127250, 1, heading(k % 250, hdg, 0x7FFF, 1.3, 0)))
        print(line(t + 0.01, 127251, 1, rot(k % 250, 0.5)))
        print(line(t + 0.02, 127245, 2, rudder(None, -3.9)))
        if k % 10 == 0:
            print(line(t + 0.03, 129025, 3, position(52.85 + k * 1e-6, 5.31 - k * 1e-6)))
            print(line(t + 0.04, 129026, 3, cog_sog(k % 250, 231.0, 2.9)))
            print(line(t + 0.05, 127237, 4, track_control(5.0)))
    # Not available everywhere: must read as no data, not as numbers.
    print(line(t0 + 3.0, 129025, 3, struct.pack("<ii", 0x7FFFFFFF, 0x7FFFFFFF)))
    print(line(t0 + 3.0, 127250, 1, struct.pack("<BHhhB", 0, 0xFFFF, 0x7FFF, 0x7FFF, 0xFC)))
    # A line whose length field does not match its bytes, and a PGN the bridge
    # does not use (130306 wind data).
    print("2025-06-01T12:00:03.100Z,2,127251,1,255,8,00,01,02")
    print(line(t0 + 3.1, 130306, 5, bytes([0, 0x10, 0x02, 0x20, 0x4e, 0xfa, 0xff, 0xff])))


main()
