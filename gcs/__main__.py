"""`python -m gcs MISSION.yaml` (`quadsitl gcs`): fly a mission file through a running fc + sim. I/O shell.

Exit codes: 0 mission flown and passed, 1 flown and failed, 2 bad input or the mission could not be flown;
the defaults and the run folder are in gcs/README.md.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from fc.contracts.cli_args import OneLineParser
from fc.contracts.mission_file import load_mission
from fc.contracts.names import CONTROLLERS
from fc.contracts.schema import ConfigError
from fc.contracts.zenoh_config import add_zenoh_arguments, default_endpoint, session_config, settings_from_args

if TYPE_CHECKING:
    from gcs.links.runner import MissionRunner

log = logging.getLogger("gcs")


def build_parser(prog: str = "python -m gcs") -> argparse.ArgumentParser:
    p = OneLineParser(prog=prog, description="quadsitl ground station: fly a mission file through a MAVLink fc, "
                                              "streaming the mission's target and obstacles over Zenoh")
    p.add_argument("mission", metavar="MISSION.yaml")
    p.add_argument("-i", "--instance", type=int, default=0, metavar="N",
                   help="vehicle instance: system id N+1, MAVLink udpin port 14540+N, Zenoh port 7447+N")
    p.add_argument("--mavlink", metavar="URL", help="pymavlink connection (default udpin:0.0.0.0:14540+N)")
    p.add_argument("--controller", choices=CONTROLLERS, help="override the mission's controller")
    p.add_argument("--referee", choices=("auto", "required", "off"), default="auto",
                   help="use the sim's truth referee: auto (fall back to telemetry with a warning), required, off")
    p.add_argument("--signing-key", metavar="FILE",
                   help="sign MAVLink 2 with this key file (the fc's --signing-key file) and accept only signed frames")
    p.add_argument("--connect-timeout", type=float, default=30.0, metavar="S",
                   help="wall seconds to wait for the fc's heartbeat (default 30)")
    p.add_argument("--run-dir", metavar="DIR", help="run folder (default runs/<mission>-<UTC time>-i<N>)")
    p.add_argument("--no-plot", action="store_true", help="do not draw the PNG plots")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    p.add_argument("--log-level", default="info", choices=("debug", "info", "warning", "error"))
    add_zenoh_arguments(p)
    return p


def main(argv: Sequence[str] | None = None, prog: str = "python -m gcs") -> int:
    args = build_parser(prog).parse_args(argv)
    logging.basicConfig(level=getattr(logging, args.log_level.upper()), stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    if not 0 <= args.instance <= 254:
        print(f"{prog}: error: --instance must be 0..254, got {args.instance}", file=sys.stderr)
        return 2
    if not (math.isfinite(args.connect_timeout) and 0.0 < args.connect_timeout <= 3600.0):
        print(f"{prog}: error: --connect-timeout must be in (0, 3600] s, got {args.connect_timeout}", file=sys.stderr)
        return 2
    from gcs.params import MissionParamError, mission_params

    try:
        mission = load_mission(args.mission)
        mission_params(mission, args.controller)  # every override is an fc parameter: fail before connecting
    except (ConfigError, MissionParamError, OSError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    signing_key = None
    if args.signing_key:
        from fc.contracts.signing import decode_key_file

        try:
            signing_key, _ = decode_key_file(Path(args.signing_key).read_bytes())
        except (OSError, ValueError) as exc:
            print(f"{prog}: error: --signing-key {args.signing_key}: {getattr(exc, 'strerror', None) or exc}",
                  file=sys.stderr)
            return 2
    i = args.instance
    import zenoh

    from gcs.links.mav_link import MavClient
    from gcs.links.runner import (
        GcsError,
        MissionRunner,
        Options,
        RefereeUse,
        default_run_dir,
        install_interrupt,
        write_run,
    )

    run_dir = Path(args.run_dir) if args.run_dir else default_run_dir(mission.name, i)

    try:
        conf = session_config(zenoh, settings_from_args(args, default_listen=(default_endpoint(i),)))
        session = zenoh.open(conf)
    except Exception as exc:
        print(f"{prog}: error: cannot open the Zenoh session ({exc})", file=sys.stderr)
        return 2
    url = args.mavlink or f"udpin:0.0.0.0:{14540 + i}"
    try:
        client = MavClient(url, target_system=i + 1, tlog=run_dir / "gcs.tlog", signing_key=signing_key)
    except (OSError, ValueError) as exc:
        session.close()
        print(f"{prog}: error: cannot open {url} ({exc})", file=sys.stderr)
        return 2
    client.keep_seen = False
    opts = Options(vehicle=i + 1, connect_timeout_s=args.connect_timeout, referee=RefereeUse(args.referee),
                   controller=args.controller)
    runner = MissionRunner(mission, client, session, opts)
    old = install_interrupt()
    code = 2
    result: dict[str, object] | None = None
    try:
        log.info("mission %s (%s): MAVLink %s, Zenoh %s, run folder %s", mission.name, mission.source, url,
                 ", ".join(args.zenoh_listen or args.zenoh_connect or [default_endpoint(i)]), run_dir)
        runner.connect()
        result = runner.fly()
        code = 0 if result["success"] else 1
    except GcsError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        code = 2
        result = _land_after_abort(runner, "error")
    except KeyboardInterrupt:
        log.warning("interrupted: landing the vehicle")
        code = 130
        result = _land_after_abort(runner, "interrupted")
    finally:
        import signal

        for s, h in old.items():
            signal.signal(s, h)
        runner.close()
        client.close()
        session.close()
    if result is not None:
        result["run_dir"] = str(run_dir)
        from gcs.judge import format_result

        print(json.dumps(result) if args.json else format_result(result), flush=True)
        files = write_run(run_dir, result, runner.track, mission, plot=not args.no_plot)
        log.info("run folder %s: %s", run_dir, ", ".join(f.name for f in [run_dir / "gcs.tlog", *files]))
    return code


def _land_after_abort(runner: MissionRunner, why: str) -> dict[str, object] | None:
    """After an error or Ctrl-C: land an armed vehicle (best effort); the partial result once the mission began."""
    from gcs.links.runner import GcsError

    try:
        if runner.armed:
            if why == "error":
                log.warning("landing the vehicle after the error")
            runner.land()
    except (GcsError, KeyboardInterrupt) as exc:
        log.error("could not land: %s", exc or "interrupted again")
    if runner.t_start_fc_s is None:
        return None
    return runner.result() | {"success": False, why: True}


if __name__ == "__main__":
    sys.exit(main())
