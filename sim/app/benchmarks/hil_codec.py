"""Micro-benchmark of fc.contracts.hil_codec against pymavlink: microseconds per encode and per parse.

Run as `python -m sim.app.benchmarks.hil_codec [--number N]`.
"""

from __future__ import annotations

import argparse
import os
import sys
import timeit
from collections.abc import Callable

os.environ["MAVLINK20"] = "1"

from fc.contracts import hil_codec as hc
from fc.contracts.mav import mav as mavlink2

SYSID, COMPID = 1, 1

SENSOR = (1_234_567_890, 0.12, -0.05, -9.79, 0.001, -0.002, 0.0003, 0.21, 0.01, 0.42,
          1013.2, 0.0, 12.5, 25.0, 0x1DFF, 0)  # fmt: skip
GPS = (1_234_567_890, 3, 473_977_420, 85_455_940, 488_000, 30, 40, 120, 100, -50, 5, 9000, 12, 0, 0)
STATE = (1_234_567_890, [0.99, 0.01, -0.02, 0.1], 0.01, -0.02, 0.03, 473_977_420, 85_455_940, 488_000,
         100, -50, 5, 0, 0, 10, -20, -1000)  # fmt: skip
ACT = (1_234_567_890, [0.61, 0.62, 0.6, 0.59] + [0.0] * 12, 129, 1)

CASES: list[tuple[str, Callable[..., bytes], type, tuple]] = [
    ("HIL_SENSOR", hc.encode_hil_sensor, mavlink2.MAVLink_hil_sensor_message, SENSOR),
    ("HIL_GPS", hc.encode_hil_gps, mavlink2.MAVLink_hil_gps_message, GPS),
    ("HIL_STATE_QUATERNION", hc.encode_hil_state_quaternion,
     mavlink2.MAVLink_hil_state_quaternion_message, STATE),
    ("HIL_ACTUATOR_CONTROLS", hc.encode_hil_actuator_controls,
     mavlink2.MAVLink_hil_actuator_controls_message, ACT),
]  # fmt: skip


def _us(fn: Callable[[], object], number: int) -> float:
    """Best of 5 runs, microseconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6


def run(number: int) -> dict[str, dict[str, float]]:
    mav = mavlink2.MAVLink(None, SYSID, COMPID)
    mav.robust_parsing = True
    parser = hc.HilStreamParser()
    res: dict[str, dict[str, float]] = {}
    for name, enc, cls, args in CASES:
        frame = enc(7, SYSID, COMPID, *args)
        mav.seq = 7
        assert cls(*args).pack(mav) == frame, name
        assert parser.feed(frame)[0].fields is not None, name
        res[name] = {
            "ours_encode": _us(lambda enc=enc, args=args: enc(7, SYSID, COMPID, *args), number),
            "pymavlink_encode": _us(lambda cls=cls, args=args: cls(*args).pack(mav), number // 5),
            "ours_parse": _us(lambda frame=frame: parser.feed(frame), number),
            "pymavlink_parse": _us(lambda frame=frame: mav.parse_buffer(frame), number // 5),
        }
    sensor = hc.encode_hil_sensor(0, SYSID, COMPID, *SENSOR)
    act = hc.encode_hil_actuator_controls(0, SYSID, COMPID, *ACT)

    def step_ours() -> None:  # one lockstep step as both ends see it
        hc.encode_hil_sensor(0, SYSID, COMPID, *SENSOR)
        parser.feed(sensor)
        hc.encode_hil_actuator_controls(0, SYSID, COMPID, *ACT)
        parser.feed(act)

    def step_pymavlink() -> None:
        mavlink2.MAVLink_hil_sensor_message(*SENSOR).pack(mav)
        mav.parse_buffer(sensor)
        mavlink2.MAVLink_hil_actuator_controls_message(*ACT).pack(mav)
        mav.parse_buffer(act)

    res["step: sensor+actuator encode+parse"] = {
        "ours": _us(step_ours, number // 2),
        "pymavlink": _us(step_pymavlink, number // 10),
    }
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--number", type=int, default=50_000, help="calls per timing run (default 50000)")
    n = ap.parse_args().number
    print(f"CRC backend: {hc.CRC_BACKEND}; Python {sys.version.split()[0]}; best of 5, us per call")
    print(f"{'message':24s} {'enc ours':>9s} {'enc pymav':>9s} {'x':>5s} {'parse ours':>10s} "
          f"{'parse pymav':>11s} {'x':>5s}")  # fmt: skip
    res = run(n)
    for name, r in res.items():
        if "ours_encode" in r:
            print(
                f"{name:24s} {r['ours_encode']:9.2f} {r['pymavlink_encode']:9.2f} "
                f"{r['pymavlink_encode'] / r['ours_encode']:5.1f} {r['ours_parse']:10.2f} "
                f"{r['pymavlink_parse']:11.2f} {r['pymavlink_parse'] / r['ours_parse']:5.1f}"
            )
    for name, r in res.items():
        if "ours" in r:
            print(f"{name}: ours {r['ours']:.2f} us, pymavlink {r['pymavlink']:.2f} us "
                  f"({r['pymavlink'] / r['ours']:.1f}x)")  # fmt: skip


if __name__ == "__main__":
    main()
