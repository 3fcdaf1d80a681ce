"""The `quadsitl` command line: one console script, a subcommand per job (interfaces.md 1). I/O shell.

Every subcommand has --help, exits 2 with a one-line error on bad input, and with --json prints exactly
one JSON object on stdout (logs go to stderr).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fc.contracts.cli_args import OneLineParser
from fc.contracts.names import APF_VARIANTS, CONTROLLERS, ESTIMATORS
from fc.contracts.schema import ConfigError
from gcs.judge import format_result, format_value

_EST_HELP = "what the fc flies on: ekf (the onboard EKF on the simulated sensors) or truth (the sim's state)"

log = logging.getLogger("quadsitl")


def format_compare(res: dict[str, Any]) -> str:
    """A readable side-by-side table of a compare result."""
    st, nt, ratio = res["controllers"]["st_smc"], res["controllers"]["nt_st_smc"], res["nt_over_st"]
    lines = [f"scenario {res['scenario']}  inner loop {res['inner_loop']}  profile {res['profile']}  "
             f"estimator {res.get('estimator', 'truth')}", ""]
    head = f"{'metric':<34}{'ST-SMC':>12}{'NT-ST-SMC':>12}{'NT/ST':>9}   paper"
    lines += [head, "-" * len(head)]
    paper = res["paper"]

    def paper_of(group: str, key: str | None) -> str:
        out = []
        for c, tag in (("st_smc", "ST"), ("nt_st_smc", "NT")):
            p = paper[c].get(group)
            if isinstance(p, dict) and key is not None:
                if key in p:
                    out.append(f"{tag} {format_value(p[key])}")
            elif p is not None:
                out.append(f"{tag} {p}")
        return "; ".join(out)

    for group, val in st.items():
        if isinstance(val, dict):
            for key in val:
                name = f"{group}.{key}"
                lines.append(f"{name:<34}{format_value(val[key]):>12}{format_value(nt[group][key]):>12}"
                             f"{format_value(ratio[group][key]):>9}   {paper_of(group, key)}")
        else:
            lines.append(f"{group:<34}{format_value(val):>12}{format_value(nt[group]):>12}"
                         f"{format_value(ratio[group]):>9}")
    if res.get("estimator", "truth") != "truth":
        for c, tag in (("st_smc", "ST"), ("nt_st_smc", "NT")):
            e = res["estimate_error"][c]
            lines.append(f"estimate error {tag}: position RMS {e['pos_rms_m']:.3f} m (max {e['pos_max_m']:.3f}), "
                         f"velocity RMS {e['vel_rms_m_s']:.3f} m/s, attitude RMS {e['att_rms_deg']:.2f} deg")
    lines += ["", f"paper: {paper['nt_over_st']}"]
    return "\n".join(lines)


def cmd_compare(args: argparse.Namespace) -> int:
    from sim.app.scenarios import compare

    res = compare(args.scenario, args.inner_loop, args.profile, estimator=args.estimator)
    if args.json:
        print(json.dumps(res))
    else:
        print(format_compare(res))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from sim.app.bench import run_bench

    res = run_bench(quick=args.quick)
    if args.json:
        print(json.dumps(res))
    else:
        print(format_result(res))
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from sim.app.campaign import FlightSetup, VaryClass, plant_hooks, vary_flight
    from sim.app.simulate import load_checked, simulate

    if args.vary is not None and args.seed is None:
        raise ConfigError("--vary: needs --seed N (the campaign flight to re-fly)")
    mission = load_checked(args.mission)
    setup = FlightSetup()
    if args.seed is not None:
        mission, setup, _ = vary_flight(mission, args.seed, VaryClass(args.vary or VaryClass.OBSTACLES.value))
    vehicle_varied = dataclasses.replace(setup, sensor_seed=0) != FlightSetup()
    res = simulate(mission, controller=args.controller, apf_variant=args.apf_variant, profile=args.profile,
                   estimator=args.estimator, sensor_seed=setup.sensor_seed,
                   **(plant_hooks(setup, args.profile) if vehicle_varied else {}))
    if args.seed is not None:
        res["seed"] = args.seed
    print(json.dumps(res) if args.json else format_result(res))
    return 0 if res["success"] or not args.strict else 1


def cmd_campaign(args: argparse.Namespace) -> int:
    from sim.app.campaign import VaryClass, format_campaign
    from sim.app.campaign_run import run_campaign

    if args.seeds < 1:
        raise ConfigError("--seeds: must be >= 1")
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError(f"--jobs: must be >= 1, got {args.jobs}")
    if args.jobs is not None and args.scheduler is not None:
        raise ConfigError("--jobs: not with --scheduler (the cluster's workers are its processes)")
    variants = [v for arg in args.apf_variant for v in arg.split(",") if v]
    for v in variants:
        if v not in APF_VARIANTS:
            raise ConfigError(f"--apf-variant: must be dynamic or khatib, got {v!r}")
    names = [v for arg in args.vary for v in arg.split(",") if v]
    known = {c.value: c for c in VaryClass}
    for v in names:
        if v not in known:
            raise ConfigError(f"--vary: must be among {', '.join(known)}, got {v!r}")
    if args.sitl and {"vehicle", "all"} & set(names):
        raise ConfigError("--sitl: the vehicle variation is not modelled by the sim process (fly it in process)")
    logging.getLogger("quadsitl.campaign").setLevel(logging.INFO)  # progress lines when stderr is no terminal
    res = run_campaign(args.missions, args.seeds, args.jobs, args.controller, variants, progress=True,
                       scheduler=args.scheduler, out=args.out, resume=args.resume,
                       classes=[known[v] for v in names], sitl=args.sitl,
                       estimator=args.estimator)
    if args.json:
        print(json.dumps({"campaign": res}))
    else:
        print(format_campaign(res))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    try:
        import matplotlib  # noqa: F401  (the `plot` extra)
    except ImportError:
        raise ConfigError("report needs matplotlib: install quadsitl[plot] (pip install 'quadsitl[plot]')") from None
    from sim.app.report import DEFAULT_MISSIONS, DEFAULT_OUT, DEFAULT_SCENARIOS, ESTIMATORS_DEFAULT, build_report

    if args.ekf_missions is not None and args.estimator is not None:
        raise ConfigError("--ekf-missions: the EKF's rows are flown beside truth's only without --estimator")

    logging.getLogger("quadsitl.report").setLevel(logging.INFO)  # a progress line per flight on stderr
    res = build_report(Path(args.out) if args.out else DEFAULT_OUT, jobs=args.jobs,
                       scenarios=args.scenarios or DEFAULT_SCENARIOS,
                       missions=DEFAULT_MISSIONS if args.missions is None else args.missions,
                       estimators=ESTIMATORS_DEFAULT if args.estimator is None else (args.estimator,),
                       beside_missions=args.ekf_missions)
    if args.json:
        print(json.dumps(res))
    else:
        print(f"wrote {res['report']} and {len(res['figures'])} figures in {res['wall_time_s']:.1f} s")
    return 0


def cmd_up(args: argparse.Namespace) -> int:
    from sim.app.launcher import run_up

    if args.speed is not None and not (0.0 < args.speed <= 1000.0):
        raise ConfigError(f"--speed: must be in (0, 1000], got {args.speed}")
    if not 0 <= args.instance <= 9:
        raise ConfigError("-i/--instance: must be 0..9")
    if args.mission is not None:
        from sim.app.simulate import load_checked

        load_checked(args.mission)  # a bad file is a one-line error before anything starts
    zenoh_dir = None
    if args.zenoh_config is not None:
        from sim.app.launcher import zenoh_config_files

        if args.mission is None:
            raise ConfigError("--zenoh-config: needs a MISSION (only a mission run streams the world)")
        zenoh_dir = Path(args.zenoh_config)
        files = zenoh_config_files(zenoh_dir)
        missing = [str(f) for f in files.values() if not f.is_file()]
        if missing:
            raise ConfigError(f"--zenoh-config {zenoh_dir}: no {', '.join(missing)}")
        import zenoh

        from fc.contracts.zenoh_config import session_config, session_settings

        for f in files.values():  # a bad file, or a certificate not made yet: one line before anything starts
            try:
                session_config(zenoh, session_settings(None, config_file=f))
            except (ValueError, zenoh.ZError) as exc:
                raise ConfigError(f"--zenoh-config: {exc}") from None
    if args.signing_key is not None:
        from fc.links.signing_keys import KeyFileError, read_key_file

        try:
            if read_key_file(Path(args.signing_key)) is None and args.mission is not None:
                raise ConfigError(f"--signing-key {args.signing_key}: no such file (the gcs needs the key)")
        except KeyFileError as exc:
            raise ConfigError(f"--signing-key {exc}") from None
    extra_fc: list[str] = ["--estimator", args.estimator] if args.estimator else []
    if args.gcs_remote is not None:
        host, _, port = args.gcs_remote.rpartition(":")
        if not host or not port.isdigit() or not 0 < int(port) < 65536:
            raise ConfigError(f"--gcs-remote: expected HOST:PORT, got {args.gcs_remote!r}")
        extra_fc += ["--gcs-remote", args.gcs_remote]
    # a mission flies in lockstep (repeatable, faster than real time); a bare stack is for flying by hand: real time
    # `--lockstep --speed X`: lockstep at most X times wall clock
    lockstep = args.lockstep or (args.speed is None and args.mission is not None)
    speed = args.speed if args.speed is not None else (None if lockstep else 1.0)
    return run_up(args.instance, lockstep, speed, extra_fc=extra_fc, mission=args.mission,
                  run_dir=Path(args.run_dir) if args.run_dir else None, json_out=args.json, zenoh_dir=zenoh_dir,
                  signing_key=args.signing_key)


def cmd_fuzz(args: argparse.Namespace) -> int:
    from sim.app.fuzz.campaign import FULL, QUICK, run_fuzz, sizes_for_frames

    if args.frames is not None and args.frames < 1:
        raise ConfigError(f"--frames: must be >= 1, got {args.frames}")
    key = None
    if args.signing_key is not None:
        try:
            key = bytes.fromhex(args.signing_key)
        except ValueError:
            key = b""
        if len(key) != 32:
            raise ConfigError("--signing-key: must be 64 hex digits (a 32-byte key)")
    sizes = sizes_for_frames(args.frames) if args.frames is not None else QUICK if args.quick else FULL
    logging.getLogger("quadsitl").setLevel(logging.DEBUG if args.verbose else logging.INFO)  # progress on stderr
    res = run_fuzz(args.seed, sizes, Path(args.run_dir) if args.run_dir else None, key=key,
                   fc_extra=tuple(args.fc_arg or ()))
    if args.json:
        print(json.dumps(res))
    else:
        print(format_fuzz(res))
    return 0


def format_fuzz(res: dict[str, Any]) -> str:
    """A readable summary of a fuzz result."""
    lines = [f"crashes {res['crashes']}, state changes {res['state_changes']}, frames {res['frames_tried']}, "
             f"bytes {res['bytes_tried']}, {res['wall_time_s']} s"]
    lines += [f"  {p['phase']:<18} {p['link']:<6} {p['source'] or '-':<9} {p['frames']:>8} frames  "
              f"crashes {p['crashes']}  changes {','.join(p['state_changes']) or '-'}"
              + (f"  ({p['skipped']})" if p["skipped"] else "") for p in res["phases"]]
    lines.append(f"failsafe latency [s]: {res['failsafe_latency_s']}")
    lines.append(f"control period p99 [ms]: flood {res['control_period_ms_p99']}, calm "
                 f"{res['control_period_ms_p99_calm']}; fc period error p99 {res['control_period_error_ms_p99']}")
    lines.append(f"drops: {res['drops']}")
    return "\n".join(lines)


def cmd_process(args: argparse.Namespace) -> int:
    """`quadsitl sim|fc|gcs ...`: the process entry points with their own arguments."""
    if args.command == "gcs":
        from gcs.__main__ import main as gcs_main

        return gcs_main(args.rest, prog="quadsitl gcs")
    if args.command == "sim":
        from sim.__main__ import main as sim_main

        return sim_main(args.rest)
    from fc.__main__ import main as fc_main

    return fc_main(args.rest)


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="quadsitl", description="MAVLink SITL quadrotor: ST-SMC / NT-ST-SMC + APF")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging on stderr")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    c = sub.add_parser("compare", help="ST-SMC vs NT-ST-SMC on a paper scenario, beside the paper's numbers")
    c.add_argument("--scenario", required=True, choices=("S1", "S2", "S3"))
    c.add_argument("--inner-loop", default="physical", choices=("physical", "ideal"))
    c.add_argument("--profile", default="paper", help="vehicle profile: paper, paper_decimal, os4 or a YAML path")
    c.add_argument("--estimator", choices=ESTIMATORS, default="truth",
                   help=_EST_HELP + " (default truth: the paper's full state feedback)")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=cmd_compare)

    s = sub.add_parser("simulate", help="fly one mission in one process (no sockets), print its result")
    s.add_argument("mission", metavar="MISSION.yaml")
    s.add_argument("--controller", choices=CONTROLLERS, help="override the mission's controller")
    s.add_argument("--apf-variant", choices=APF_VARIANTS, help="avoidance field (default dynamic)")
    s.add_argument("--seed", type=int, help="fly campaign variation N of the mission instead of the nominal one "
                                            "(its sensor noise seed too)")
    s.add_argument("--vary", choices=("obstacles", "sensors", "wind", "vehicle", "all"),
                   help="with --seed: the campaign's variation class to re-fly (default obstacles)")
    s.add_argument("--estimator", choices=ESTIMATORS, help=_EST_HELP + " (default ekf)")
    s.add_argument("--profile", default="paper", help="vehicle profile: paper, paper_decimal, os4 or a YAML path")
    s.add_argument("--strict", action="store_true", help="exit 1 when the mission fails")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=cmd_simulate)

    m = sub.add_parser("campaign", help="Monte Carlo over seeded variations of missions")
    m.add_argument("missions", nargs="+", metavar="MISSION.yaml")
    m.add_argument("--seeds", type=int, required=True, help="variations per mission (seeds 0..N-1)")
    m.add_argument("--jobs", type=int, help="parallel processes (default: all cores)")
    m.add_argument("--controller", choices=CONTROLLERS, help="override the missions' controller")
    m.add_argument("--estimator", choices=ESTIMATORS, help=_EST_HELP + " (default ekf; seed N also seeds the noise)")
    m.add_argument("--apf-variant", nargs="+", default=["dynamic"], metavar="V",
                   help="one or more of dynamic, khatib (compared on identical seeds)")
    m.add_argument("--vary", nargs="+", default=["obstacles"], metavar="CLASS",
                   help="variation classes, one summary row each: obstacles (default: obstacle timing, spawn, "
                        "target speed), sensors, wind, vehicle (each on top of obstacles), all (all at once)")
    m.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run the flights on this Dask scheduler's workers (pip install 'quadsitl[cluster]')")
    m.add_argument("--out", metavar="FILE.jsonl", help="stream one flight per line, the summary last (a new file)")
    m.add_argument("--resume", metavar="FILE.jsonl", help="complete this campaign file: skip the flights in it")
    m.add_argument("--sitl", action="store_true",
                   help="fly each flight through the process stack (gcs + sim + fc, lockstep) on a free instance")
    m.add_argument("--json", action="store_true", help="print one JSON object")
    m.set_defaults(func=cmd_campaign)

    u = sub.add_parser("up", help="launch the SITL stack (sim + fc, and with a mission the gcs flying it)")
    u.add_argument("mission", nargs="?", metavar="MISSION.yaml", help="fly this mission and print its result")
    u.add_argument("--run-dir", metavar="DIR", help="run folder (default runs/<mission>-<UTC time>-i<N>)")
    u.add_argument("--json", action="store_true", help="print the mission result as one JSON object")
    u.add_argument("--lockstep", action="store_true",
                   help="the sim waits for the fc every step (the default with a MISSION); with --speed X at most "
                        "X times wall clock (PX4_SIM_SPEED_FACTOR)")
    u.add_argument("--speed", type=float, metavar="X",
                   help="real time at X times wall clock (the default without a MISSION: X = 1); with --lockstep "
                        "its speed limit")
    u.add_argument("-i", "--instance", type=int, default=0, metavar="N", help="instance N shifts every port")
    u.add_argument("--estimator", choices=ESTIMATORS, help=_EST_HELP + " (the fc's --estimator; default ekf)")
    u.add_argument("--gcs-remote", metavar="HOST:PORT",
                   help="where the fc's ground-station link sends (default 127.0.0.1:14550, QGroundControl's port)")
    u.add_argument("--zenoh-config", metavar="DIR", help="Zenoh config files of the gcs, sim and fc: DIR/gcs.json5, "
                   "DIR/sim.json5, DIR/fc.json5 (e.g. examples/zenoh/usrpwd; see examples/zenoh/README.md)")
    u.add_argument("--signing-key", metavar="FILE", help="MAVLink 2 signing key file (32 B + 8 B timestamp) for the fc "
                                                         "and the gcs (README, \"Signing\")")
    u.set_defaults(func=cmd_up)

    for name, what in (("sim", "the simulator process alone (see `quadsitl sim -h`)"),
                       ("fc", "the flight-controller process alone (see `quadsitl fc -h`)"),
                       ("gcs", "the ground station flying MISSION.yaml (see `quadsitl gcs -h`)")):
        pp = sub.add_parser(name, help=what, add_help=False)
        pp.add_argument("rest", nargs=argparse.REMAINDER)
        pp.set_defaults(func=cmd_process)

    r = sub.add_parser("report", help="reproduce the paper's figures (PNG) and tables (report.md)")
    r.add_argument("--out", metavar="DIR", help="output folder (default runs/report; created if missing)")
    r.add_argument("--jobs", type=int, default=1, metavar="J", help="parallel processes (default 1)")
    r.add_argument("--scenarios", nargs="+", metavar="S", choices=("S1", "S2", "S3", "S2:ideal", "S3:ideal"),
                   help="a subset of S1 S2 S3 S2:ideal S3:ideal (default all; Figs 1-12 from S3)")
    r.add_argument("--missions", nargs="*", metavar="MISSION.yaml",
                   help="missions to fly (default missions/paper-m1..m4.yaml; none: no mission section)")
    r.add_argument("--estimator", choices=ESTIMATORS,
                   help="fly everything on this one estimator alone: truth (the paper's full state feedback, as "
                        "the report flew before the EKF's rows) or ekf (figures and tables on the onboard EKF); "
                        "default: figures and tables on truth, and the same scenarios and missions on the EKF, "
                        "its rows and estimate errors beside truth's")
    r.add_argument("--ekf-missions", nargs="*", metavar="MISSION.yaml",
                   help="of the missions, those flown again on the EKF beside truth's (default: all of them; none: "
                        "the EKF's rows cover the scenarios alone); not with --estimator")
    r.add_argument("--json", action="store_true", help="print one JSON object: the files written and the tables")
    r.set_defaults(func=cmd_report)

    b = sub.add_parser("bench", help="performance figures (interfaces.md 7)")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.add_argument("--quick", action="store_true", help="shorter runs (noisier figures)")
    b.set_defaults(func=cmd_bench)

    z = sub.add_parser("fuzz", help="the hostile-input campaign against a live stack (lockstep, loopback)")
    z.add_argument("--quick", action="store_true", help="the CI size (under 2 min); default the full size")
    z.add_argument("--frames", type=int, metavar="N", help="a small run of about N frames per flood (tests)")
    z.add_argument("--seed", type=int, default=0, help="corpus seed (default 0)")
    z.add_argument("--run-dir", metavar="DIR", help="keep the fc's logs and stats here (default: a temporary folder)")
    z.add_argument("--signing-key", metavar="HEX", help="sign what the GCS and API clients send with this 32-byte key")
    z.add_argument("--fc-arg", action="append", metavar="ARG",
                   help="an extra argument for the fc's command line (repeatable; e.g. its signing key option)")
    z.add_argument("--json", action="store_true", help="print one JSON object")
    z.set_defaults(func=cmd_fuzz)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("sim", "fc", "gcs"):  # the process entry points parse their own arguments
        return cmd_process(argparse.Namespace(command=argv[0], rest=argv[1:]))
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING, stream=sys.stderr,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args))
    except ConfigError as exc:
        print(f"quadsitl: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("quadsitl: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
