"""`python -m fc`: the flight-controller process (PX4's simulator API to the sim, MAVLink to ground stations).

Composition root: parse the command line, load the config strictly, build the FlightController, the
estimator (the onboard EKF; the truth with --estimator truth), the sim client, both ground-station links and
a .tlog of each (on the sim clock), and run the loop until SIGINT or SIGTERM. Ports follow PX4
(interfaces.md 2): sim TCP 4560+i, GCS UDP 18570+i -> 14550, API UDP 14580+i -> 14540+i; system id i+1.
With --world, the Zenoh world stream of vehicle i+1: without endpoint flags the fc connects to
tcp/127.0.0.1:7447+i (where that instance's gcs listens), so instances never share a stream; its counters
go to the ground stations (NAMED_VALUE_INT WD_*, WORLD_OK) and --stats-out.
With --signing-key FILE the links sign and check MAVLink 2 signatures (fc/mavlink/README.md, "Signing").
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import signal
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import FrameType
from typing import Any

from fc.config.tree import load_config
from fc.contracts.cli_args import OneLineParser
from fc.contracts.estimator_status import Sensor
from fc.contracts.names import CONTROLLERS, ESTIMATORS
from fc.contracts.schema import ConfigError
from fc.contracts.tlog import SimClock, TlogWriter
from fc.contracts.types import WorldSnapshot
from fc.contracts.zenoh_config import add_zenoh_arguments, default_endpoint
from fc.estimation.ekf import Ekf
from fc.estimation.estimator import HomeOrigin, TruthEstimator
from fc.flight.controller import FlightController
from fc.links.loop import FcLoop
from fc.links.signing_keys import KeyFileError, KeyStore, read_key_file
from fc.links.sim_link import SimClient
from fc.links.udp import MavUdpLink
from fc.links.world_link import DEFAULT_PACE_LAG_S, WorldLink, config_from_args
from fc.mavlink.server import GcsServer

log = logging.getLogger("fc")
SIGNING_POLICIES = ("auto", "required", "off")


def _loopback(host: str) -> bool:
    return host.startswith("127.") or host == "localhost"


def _hostport(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    try:
        return host or "127.0.0.1", int(port)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}") from None


def build_parser(add_help: bool = True) -> argparse.ArgumentParser:
    p = OneLineParser(prog="python -m fc", add_help=add_help,
                       description="quadsitl flight controller: ST-SMC / NT-ST-SMC + APF, PX4-compatible MAVLink")
    p.add_argument("-i", "--instance", type=int, default=0, metavar="N", help="instance N shifts every port")
    p.add_argument("--config", help="YAML overrides of fc/config/default.yaml")
    p.add_argument("--controller", choices=CONTROLLERS, help="override the config's controller")
    p.add_argument("--estimator", choices=ESTIMATORS,
                   help="what to fly on: ekf (the onboard EKF on HIL_SENSOR + HIL_GPS) or truth "
                        "(HIL_STATE_QUATERNION); default the config's (EKF2_EN), ekf")
    p.add_argument("--sim", type=_hostport, help="simulator HOST:PORT (default 127.0.0.1:4560+i)")
    p.add_argument("--gcs-bind", type=int, help="GCS link local UDP port (default 18570+i)")
    p.add_argument("--gcs-remote", type=_hostport, default=("127.0.0.1", 14550),
                   help="GCS HOST:PORT (default 127.0.0.1:14550)")
    p.add_argument("--api-bind", type=int, help="API/offboard link local UDP port (default 14580+i)")
    p.add_argument("--api-remote", type=_hostport, help="API HOST:PORT (default 127.0.0.1:14540+i)")
    p.add_argument("--api-host", help="API link local address (default 0.0.0.0; 127.0.0.1 with --signing-key while "
                                      "the API link is unsigned, which must stay on this machine)")
    p.add_argument("--signing-key", metavar="FILE",
                   help="MAVLink 2 signing key file (32 B key + 8 B timestamp, mode 0600; PX4's format); a missing "
                        "file is created by the first SETUP_SIGNING")
    for name in ("gcs", "api"):
        p.add_argument(f"--{name}-signing", choices=SIGNING_POLICIES,
                       help=f"{name.upper()} link signing: auto (signed-only once a key exists), required, off "
                            f"(default: the config's link.{name}_signing)")
    clock = p.add_mutually_exclusive_group()
    clock.add_argument("--lockstep", action="store_true", help="the sim drives time and waits for us (default)")
    clock.add_argument("--realtime", action="store_true", help="the sim runs on the wall clock")
    p.add_argument("--home", type=float, nargs=3, metavar=("LAT", "LON", "ALT"),
                   help="NED origin (default PX4 SITL 47.397742 8.545594 488.0); must match the sim's")
    p.add_argument("--tlog", metavar="PATH", help="MAVLink .tlog of each link on the sim clock, PATH's stem + -gcs / "
                                               "-api (default runs/fc-<i>.tlog: runs/fc-<i>-gcs.tlog, ...-api.tlog)")
    p.add_argument("--world", action="store_true",
                   help="subscribe to the Zenoh world stream (target and obstacles) of vehicle i+1")
    p.add_argument("--world-lag-s", type=float, default=DEFAULT_PACE_LAG_S, metavar="S",
                   help="lockstep: hold the sim while the world stream is more than S of sim time behind and the "
                        f"gcs is alive (default {DEFAULT_PACE_LAG_S:g}; 0: never wait)")
    add_zenoh_arguments(p)
    p.add_argument("--stats-out", help="write the loop's counters and control-period jitter as JSON here at exit")
    p.add_argument("--log-level", default="info", choices=("debug", "info", "warning", "error"))
    return p


def world_config(args: argparse.Namespace) -> Any:
    """The fc's Zenoh session config: the flags, else connect to default_endpoint(instance) and listen nowhere."""
    return config_from_args(args, default_connect=(default_endpoint(args.instance),))


def write_stats(path: str, loop: FcLoop, world: Mapping[str, int] | None = None,
                links: Sequence[MavUdpLink] = ()) -> None:
    """Loop counters, the control-period error |interval - period| percentiles [ms], the world counters, the links'
    drop counters by class."""
    st = loop.stats
    period = loop.fc.cfg.control_dt_s
    err = sorted(abs(dt - period) * 1e3 for dt in list(st.intervals_s)[50:])  # skip the start-up

    def pct(q: float) -> float | None:
        return err[min(len(err) - 1, int(q * len(err)))] if err else None

    Path(path).write_text(json.dumps({
        "steps": st.steps, "overruns": st.overruns, "late": st.late, "no_state": st.no_state,
        "sim_connects": st.sim_connects, "sim_losses": st.sim_losses,
        "period_error_ms_p50": pct(0.5), "period_error_ms_p99": pct(0.99), "intervals": len(err),
        "world_errors": st.world_errors, "world": dict(world) if world is not None else None,
        "links": {lk.name: {"rx": lk.rx, "drops": lk.drop_counts()} for lk in links},
        "estimator": ekf_counters(loop.ekf) if loop.ekf is not None else None,
    }))


def ekf_counters(ekf: Ekf) -> dict[str, object]:
    """The EKF's counters: filter cycles and restarts, and per sensor the measurements fused and rejected by
    their gate, the non-finite and the stuck samples skipped, the states reset to a measurement."""
    def per_sensor(counts: Mapping[Sensor, int]) -> dict[str, int]:
        return {s.value: n for s, n in counts.items()}

    return {"cycles": ekf.cycles, "restarts": ekf.restarts, "fused": per_sensor(ekf.fused),
            "rejected": per_sensor(ekf.rejected), "bad_samples": per_sensor(ekf.bad_samples),
            "stuck_samples": per_sensor(ekf.stuck_samples), "resets": per_sensor(ekf.resets)}


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s fc[%(process)d] %(levelname)s %(message)s")
    i = args.instance
    if not 0 <= i <= 9:
        print("python -m fc: error: --instance must be 0..9", file=sys.stderr)
        return 2
    if not (math.isfinite(args.world_lag_s) and 0.0 <= args.world_lag_s <= 10.0):
        print(f"python -m fc: error: --world-lag-s must be in [0, 10], got {args.world_lag_s}", file=sys.stderr)
        return 2
    try:
        overrides = {k: v for k, v in (("controller", args.controller), ("estimator", args.estimator)) if v}
        cfg = load_config(args.config, overrides or None)
    except ConfigError as exc:
        print(f"python -m fc: error: {exc}", file=sys.stderr)
        return 2
    sysid = i + 1
    home = HomeOrigin(*args.home) if args.home else HomeOrigin()
    sim_host, sim_port = args.sim or ("127.0.0.1", 4560 + i)
    lc = cfg.link
    gcs_policy = args.gcs_signing or lc.gcs_signing
    api_policy = args.api_signing or lc.api_signing
    api_remote = args.api_remote or ("127.0.0.1", 14540 + i)
    api_unsigned = args.signing_key is not None and api_policy == "off"
    api_host = args.api_host or ("127.0.0.1" if api_unsigned else "0.0.0.0")
    if api_unsigned and not (_loopback(api_host) and _loopback(api_remote[0])):
        print("python -m fc: error: an unsigned API link of a signing fc must stay on 127.0.0.1 "
              "(--api-host / --api-remote), or sign it (--api-signing auto)", file=sys.stderr)
        return 2
    key_path = Path(args.signing_key) if args.signing_key else None
    try:
        if key_path is not None:
            read_key_file(key_path)  # a bad file is a one-line error before anything binds
    except KeyFileError as exc:
        print(f"python -m fc: error: --signing-key {exc}", file=sys.stderr)
        return 2
    fc = FlightController(cfg, home)
    tlog_base = Path(args.tlog) if args.tlog else Path("runs") / f"fc-{i}.tlog"

    def last_sim_time_s() -> float | None:
        st = fc.last_state
        return st.t_s if st is not None else None

    clock = SimClock(last_sim_time_s)  # one clock for both logs: their records interleave in sim time
    tlogs = {name: TlogWriter(tlog_base.with_name(f"{tlog_base.stem}-{name}{tlog_base.suffix or '.tlog'}"), clock)
             for name in ("gcs", "api")}
    policy = {"accept_mavlink1": lc.mavlink1 == "accept", "accept_unknown": lc.unknown_msgs == "accept"}
    try:
        gcs_link = MavUdpLink("gcs", ("0.0.0.0", args.gcs_bind or 18570 + i), args.gcs_remote, sysid, tlog=tlogs["gcs"],
                              peer_sysid=lambda: int(fc.cfg.link.gcs_sysid), **policy)  # MAV_GCS_SYSID, live
        api_link = MavUdpLink("api", (api_host, args.api_bind or 14580 + i), api_remote, sysid, tlog=tlogs["api"],
                              onboard=True, peer_sysid=lambda: int(fc.cfg.link.api_sysid), **policy)
    except OSError as exc:
        print(f"python -m fc: error: cannot bind the MAVLink ports ({exc.strerror})", file=sys.stderr)
        return 2
    keys = KeyStore(key_path, [(gcs_link, gcs_policy), (api_link, api_policy)])
    try:
        keys.load()
    except KeyFileError as exc:  # the file changed since the check above
        print(f"python -m fc: error: --signing-key {exc}", file=sys.stderr)
        gcs_link.close()
        api_link.close()
        return 2
    world_link: WorldLink | None = None
    session = None
    if args.world:
        import zenoh

        try:
            session = zenoh.open(world_config(args))
        except Exception as exc:
            print(f"python -m fc: error: cannot open the Zenoh session ({exc})", file=sys.stderr)
            return 2
        world_link = WorldLink(session, vehicle=sysid)

    lag_s = args.world_lag_s if not args.realtime else 0.0

    def world(t_s: float) -> WorldSnapshot | None:
        assert world_link is not None
        world_link.pace(t_s, lag_s)
        return world_link.snapshot(t_s)

    server = GcsServer(fc, [gcs_link, api_link], home, sysid,
                       world_counters=world_link.counters if world_link is not None else None, signing=keys)
    estimator = Ekf(cfg.ekf, home, cfg.control_rate_hz) if cfg.estimator == "ekf" else TruthEstimator(home)
    loop = FcLoop(fc, SimClient(sim_host, sim_port, sysid), estimator, server,
                  lockstep=not args.realtime, world=world if world_link is not None else None,
                  record_intervals=args.stats_out is not None, sensor=server.view.sensor)

    def _stop(_sig: int, _frame: FrameType | None) -> None:
        loop.stop()

    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    log.info("fc %d up: sim %s:%d, GCS udp %d -> %s:%d, API udp %s:%d -> %s:%d, tlog %s, signing %s", i, sim_host,
             sim_port, args.gcs_bind or 18570 + i, *args.gcs_remote, api_host, args.api_bind or 14580 + i,
             *api_remote, ", ".join(str(t.path) for t in tlogs.values()),
             "off" if keys.key is None and not keys.can_store else
             f"{'keyed' if keys.key is not None else 'no key yet'} (gcs {gcs_policy}, api {api_policy})")
    try:
        loop.run()
    finally:
        loop.sim.close()
        keys.save()
        gcs_link.close()
        api_link.close()
        for t in tlogs.values():
            t.close()
        if world_link is not None:
            world_link.close()
        if session is not None:
            session.close()
        if args.stats_out:
            write_stats(args.stats_out, loop, world_link.counters() if world_link is not None else None,
                        (gcs_link, api_link))
        log.info("fc %d stopped after %d steps", i, loop.stats.steps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
