"""The Zenoh session settings the fc, sim and gcs share, as pure data; each process's link opens zenoh itself. Pure.

`session_settings()` gives the hardened session: multicast and gossip scouting off, only the endpoints
given, 128 KiB rx message cap, 2 s lease (a frozen gcs loses its liveliness token within about 2 s). A shell
applies it in order: `zenoh.Config.from_file(s.config_file)` if a file is given, else `zenoh.Config()`, then
`insert_json5(key, value)` for each of `s.inserts`: `session_config(zenoh, s)` does that, given the zenoh module
(and checks that the files a config file names exist). The topologies this supports are in sim/README.md.
"""

from __future__ import annotations

import argparse
import json
import logging
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fc.contracts.world_codec import MAX_PAYLOAD_BYTES

log = logging.getLogger(__name__)

DEFAULT_PORT = 7447
DEFAULT_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_PORT}"  # interfaces.md 2: the world stream's endpoint (instance 0)
MODES = ("peer", "client", "router")
RX_MAX_MESSAGE_BYTES = 2 * MAX_PAYLOAD_BYTES  # transport cap; the codec's 64 KiB check is the real guard
LEASE_MS = 2000  # liveliness DELETE within one lease of a frozen / partitioned gcs (reliability-notes 4)
KEEP_ALIVE = 4  # keep-alives per lease
RETRY_INIT_MS, RETRY_MAX_MS = 100, 1000  # connect retries (zenoh's 1 s .. 4 s would delay a late listener)
CLIENT_CONNECT_TIMEOUT_MS = 30000  # client mode: zenoh.open waits this long for its router, then fails
MULTICAST_KEY = "scouting/multicast/enabled"
GOSSIP_KEY = "scouting/gossip/enabled"
RX_MAX_KEY = "transport/link/rx/max_message_size"
LEASE_KEY = "transport/link/tx/lease"
LISTEN_KEY = "listen/endpoints"
FILE_KEYS = ("transport/auth/usrpwd/dictionary_file", *(f"transport/link/tls/{k}" for k in (
    "root_ca_certificate", "listen_certificate", "listen_private_key", "connect_certificate", "connect_private_key")))


@dataclass(frozen=True, slots=True)
class ZenohSettings:
    """A session config: the JSON5 file it starts from (None: zenoh's defaults), then (key, JSON5 value) inserts."""

    config_file: str | None
    inserts: tuple[tuple[str, str], ...]


def default_endpoint(instance: int = 0) -> str:
    """The world stream's loopback endpoint of instance i: tcp/127.0.0.1:7447+i (the gcs listens there)."""
    return f"tcp/127.0.0.1:{DEFAULT_PORT + instance}"


def session_settings(mode: str | None = "peer", connect: Sequence[str] = (), listen: Sequence[str] = (),
                     config_file: str | Path | None = None) -> ZenohSettings:
    """The settings of a session with explicit endpoints only and no scouting.

    Without `config_file`: `mode` (default peer), exactly the `connect` and `listen` endpoints given (an
    empty `listen` means no listener at all, not zenoh's default of every interface), multicast and gossip
    scouting off, `transport/link/rx/max_message_size` 128 KiB, lease 2 s with 4 keep-alives.
    With `config_file` (JSON5, zenoh's format, e.g. for TLS / usrpwd / ACL) the file is the base and is
    taken as is; only `mode` (unless None) and non-empty `connect` / `listen` override it.
    Raises ValueError for a bad mode.
    """
    if mode is not None and mode not in MODES:
        raise ValueError(f"zenoh mode must be one of {', '.join(MODES)}, not {mode!r}")
    inserts: list[tuple[str, str]] = []
    if config_file is None:
        mode = mode or "peer"
        retry = {"period_init_ms": RETRY_INIT_MS, "period_max_ms": RETRY_MAX_MS, "period_increase_factor": 2}
        inserts += [(MULTICAST_KEY, "false"), ("scouting/gossip/enabled", "false"),
                    ("transport/link/rx/max_message_size", str(RX_MAX_MESSAGE_BYTES)),
                    ("transport/link/tx/lease", str(LEASE_MS)), ("transport/link/tx/keep_alive", str(KEEP_ALIVE)),
                    ("connect/retry", json.dumps(retry)), ("connect/endpoints", json.dumps(list(connect))),
                    ("listen/endpoints", json.dumps(list(listen)))]
    if mode is not None:
        inserts.append(("mode", json.dumps(mode)))
    if mode == "client" and config_file is None:  # wait for a router that starts after us, within reason
        inserts.append(("connect/timeout_ms", str(CLIENT_CONNECT_TIMEOUT_MS)))
    if config_file is not None:
        if connect:
            inserts.append(("connect/endpoints", json.dumps(list(connect))))
        if listen:
            inserts.append(("listen/endpoints", json.dumps(list(listen))))
    return ZenohSettings(None if config_file is None else str(config_file), tuple(inserts))


HARDENED_FALSE = (MULTICAST_KEY, GOSSIP_KEY)
WILDCARD_HOSTS = ("0.0.0.0", "[::]")


def hardening_gaps(get_json: Callable[[str], str]) -> list[tuple[str, str]]:
    """Where a config departs from the hardened session: (key, why) pairs, [] when it keeps every default.

    `get_json(key)` gives the config's JSON value of a key (`zenoh.Config.get_json`). Checked: multicast and
    gossip scouting off, the rx message cap at most 128 KiB, the lease at most 2 s, no listener on every
    interface (0.0.0.0 or [::]). Authentication and ACLs are the file's choice and are not judged here.
    """
    gaps: list[tuple[str, str]] = []
    for key in HARDENED_FALSE:
        if json.loads(get_json(key)) is not False:
            gaps.append((key, f"{key.split('/')[1]} scouting is on (it is by default)"))
    for key, limit, unit in ((RX_MAX_KEY, RX_MAX_MESSAGE_BYTES, "bytes"), (LEASE_KEY, LEASE_MS, "ms")):
        value = json.loads(get_json(key))
        if not isinstance(value, int) or value > limit:
            gaps.append((key, f"{key} is {value} {unit}, above the hardened {limit} {unit}"))
    listen = json.loads(get_json(LISTEN_KEY))
    endpoints = [e for v in listen.values() for e in v] if isinstance(listen, dict) else list(listen or [])
    for e in endpoints:
        if any(f"/{host}:" in str(e) for host in WILDCARD_HOSTS):
            gaps.append((LISTEN_KEY, f"listens on every interface ({e})"))
    return gaps


def check_file_scouting(settings: ZenohSettings, multicast_json: str) -> None:
    """Warn when the config file leaves multicast scouting on (`multicast_json`: the file's MULTICAST_KEY value)."""
    if settings.config_file is not None and json.loads(multicast_json) is not False:
        log.warning("zenoh config %s does not turn multicast scouting off (it is on by default)", settings.config_file)


def check_file_hardening(settings: ZenohSettings, get_json: Callable[[str], str]) -> None:
    """Warn once per hardening gap (hardening_gaps) of a config built from a file; silent without a file."""
    if settings.config_file is None:
        return
    for key, why in hardening_gaps(get_json):
        if key == MULTICAST_KEY:
            check_file_scouting(settings, get_json(key))
        else:
            log.warning("zenoh config %s: %s", settings.config_file, why)


def referenced_files(get_json: Callable[[str], str]) -> list[tuple[str, str]]:
    """The (key, path) of every file a config names (the usrpwd dictionary, the TLS certificates and keys)."""
    found = []
    for key in FILE_KEYS:
        value = json.loads(get_json(key))
        if isinstance(value, str):
            found.append((key, value))
    return found


def one_line(exc: BaseException) -> str:
    """An exception's message on one line, without zenoh's source location (`at /.../lib.rs:1484.`)."""
    return re.sub(r"\s+at \S+\.rs:\d+\.?", "", " ".join(str(exc).split())).strip() or type(exc).__name__


def session_config(zenoh_module: Any, settings: ZenohSettings) -> Any:
    """The `zenoh_module.Config` of `settings` (the caller's imported zenoh, so this module stays pure).

    Starts from the config file if one is given, applies the inserts in order, then warns of each way the
    result departs from the hardened session (hardening_gaps: multicast scouting left on, ...). A file that
    does not load, or names a dictionary / certificate / key that is not there (a connecting session would
    only find out when its link opens, and retry for ever), raises ValueError("zenoh config FILE: why")
    on one line.
    Raises zenoh.ZError for a bad endpoint.
    """
    file = settings.config_file
    if file is None:
        conf = zenoh_module.Config()
    else:
        try:
            conf = zenoh_module.Config.from_file(file)
        except Exception as exc:  # zenoh.ZError: missing file, JSON5 syntax, unknown key, bad value
            raise ValueError(f"zenoh config {file}: {one_line(exc)}") from None
    for key, value in settings.inserts:
        conf.insert_json5(key, value)
    if file is not None:
        missing = [f"{key} {path}" for key, path in referenced_files(conf.get_json) if not Path(path).is_file()]
        if missing:
            raise ValueError(f"zenoh config {file}: no such file: {'; '.join(missing)}")
    check_file_hardening(settings, conf.get_json)
    return conf


def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    """Add --zenoh-mode, --zenoh-connect / --zenoh-listen ENDPOINT (repeatable) and --zenoh-config FILE."""
    g = parser.add_argument_group("zenoh world stream")
    g.add_argument("--zenoh-mode", choices=MODES, default=None, help="session mode (default: peer)")
    g.add_argument("--zenoh-connect", metavar="ENDPOINT", action="append", default=None,
                   help="endpoint to connect to (repeatable; the fc's default: tcp/127.0.0.1:7447+i)")
    g.add_argument("--zenoh-listen", metavar="ENDPOINT", action="append", default=None,
                   help=f"endpoint to listen on, e.g. {DEFAULT_ENDPOINT} (repeatable)")
    g.add_argument("--zenoh-config", metavar="FILE", default=None,
                   help="zenoh JSON5 config file taken as the base (TLS, auth, ACL); the flags above override it")


def settings_from_args(args: argparse.Namespace, default_connect: Sequence[str] = (),
                       default_listen: Sequence[str] = ()) -> ZenohSettings:
    """The settings from add_zenoh_arguments' flags; the defaults apply when neither endpoint flag is given.

    Which side listens by default is the caller's choice (the gcs of instance i listens on
    default_endpoint(i) and that instance's fc connects to it). With --zenoh-config and no endpoint flags,
    the file's endpoints are kept.
    """
    connect, listen = args.zenoh_connect or [], args.zenoh_listen or []
    if not connect and not listen and args.zenoh_config is None:
        connect, listen = list(default_connect), list(default_listen)
    mode = args.zenoh_mode if args.zenoh_mode is not None or args.zenoh_config is not None else "peer"
    return session_settings(mode, connect, listen, args.zenoh_config)
