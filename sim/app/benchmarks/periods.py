"""CPU time of one lockstep period on each side, in process, with real sockets but no waiting: min over runs.

Run as `python -m sim.app.benchmarks.periods [--periods N] [--runs R]`.
Load-robust (best of R runs) figures for the work a period costs, which the end-to-end steps/s (see
sim.app.benchmarks.sitl) cannot isolate on a busy machine:
- sim: receive + parse one HIL_ACTUATOR_CONTROLS, two plant steps, sensors, encode and send the frames;
- fc: receive + parse the frames, estimator, FlightController.step (hovering), encode and send the answer,
  plus the ground-station tick every 10th period (as at ~5000 steps/s with GCS_PERIOD_S = 2 ms).
The peer is a socketpair end whose bytes are written before each period and drained after it.
"""

from __future__ import annotations

import argparse
import math
import os
import socket
import sys
import time

from fc.contracts.hil_codec import encode_hil_actuator_controls

HOVER = (1.0 / math.sqrt(2.0),) * 4 + (0.0,) * 12


def _drain(s: socket.socket) -> None:
    try:
        while s.recv(65536, socket.MSG_DONTWAIT):
            pass
    except BlockingIOError:
        pass


def sim_period_us(periods: int, runs: int) -> float:
    from sim.__main__ import SimSetup, build_parser, build_world
    from sim.links.sim_link import SimServer

    setup = SimSetup(build_parser().parse_args(["--spawn", "0", "0", "-10", "--no-noise"]))
    world = build_world(setup)
    link = SimServer("127.0.0.1", 0, 1)
    fc_end = socket.create_connection(link.address)
    link.accept(1.0)
    best = math.inf
    for _ in range(runs):
        frames = world.frames(link)
        cpu = 0.0
        for _ in range(periods):
            t0 = time.process_time()
            link.send(frames, world.t_us)
            t1 = time.process_time()
            fc_end.sendall(encode_hil_actuator_controls(0, 1, 1, world.t_us, HOVER, 129, 1))
            t2 = time.process_time()
            ans = link.wait_answer(None)
            assert ans is not None
            world.advance(ans.motors, ans.armed)
            frames = world.frames(link)
            cpu += time.process_time() - t2 + t1 - t0
            _drain(fc_end)
        best = min(best, cpu / periods)
    link.close()
    fc_end.close()
    return best * 1e6


def fc_period_us(periods: int, runs: int) -> float:
    from fc.estimation.estimator import HomeOrigin, TruthEstimator
    from fc.links.loop import FcLoop
    from fc.links.sim_link import SimClient
    from fc.links.udp import MavUdpLink
    from fc.mavlink.server import GcsServer
    from sim.app.bench import hovering_fc
    from sim.links.sim_link import SimServer
    from sim.plant.sensors import SensorConfig, Sensors

    fc, sim = hovering_fc()
    plant = sim.plant
    sensors = Sensors(SensorConfig(enabled=False), 500.0)
    server = SimServer("127.0.0.1", 0, 1)
    sinks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
    for s in sinks:
        s.bind(("127.0.0.1", 0))
    links = [MavUdpLink("gcs", ("127.0.0.1", 0), sinks[0].getsockname(), 1),
             MavUdpLink("api", ("127.0.0.1", 0), sinks[1].getsockname(), 1, onboard=True)]
    client = SimClient(*server.address, 1)
    assert client.try_connect(1.0) and server.accept(1.0)
    loop = FcLoop(fc, client, TruthEstimator(HomeOrigin()), GcsServer(fc, links, HomeOrigin(), 1))
    loop._link_was_up = True
    loop.gcs.sim_link_ok = True
    conn = server._conn
    serve = loop._serve_sim
    spin = (loop.spin,) if hasattr(loop, "spin") else ()  # (older builds: no spin policy)
    assert conn is not None
    k = 10**6
    best = math.inf
    for _ in range(runs):
        cpu = 0.0
        for i in range(periods):
            x = plant.raw_state
            f = plant.specific_force_frd()
            p, v, q, w = (x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]), (x[10], x[11], x[12])
            data = server.encode(k * 2000, sensors.truth(p, v, q, w, f), None, sensors.imu(q, w, f, 488.0 - x[2]))
            conn.sendall(data)
            t0 = time.process_time()
            serve(0.002, *spin)
            if i % 10 == 0:
                loop.gcs.tick(loop.est.state())
            cpu += time.process_time() - t0
            ans = conn.recv(65536)
            fields = server._parser.feed(ans)[-1].fields
            assert fields is not None
            for _ in range(2):
                plant.step(fields[1][:4], 0.001)
            k += 1
            for s in sinks:
                _drain(s)
        best = min(best, cpu / periods)
    client.close()
    server.close()
    return best * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=5000)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    sim_us = sim_period_us(a.periods, a.runs)
    fc_us = fc_period_us(a.periods, a.runs)
    sys.stdout.write(f"sim {sim_us:.1f} us CPU per period, fc {fc_us:.1f} us (load {os.getloadavg()[0]:.2f})\n")


if __name__ == "__main__":
    main()
