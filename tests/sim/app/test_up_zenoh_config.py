"""`quadsitl up MISSION --zenoh-config DIR`: each process gets its DIR/<name>.json5, and bad use is a one-line error.

The command lines are parsed by the processes' own parsers and turned into their session settings, so the
pass-through is checked down to the config each process opens (no process is started here).
"""

from pathlib import Path

import pytest

from fc.__main__ import build_parser as fc_parser
from fc.contracts.zenoh_config import settings_from_args
from gcs.__main__ import build_parser as gcs_parser
from sim.__main__ import build_parser as sim_parser
from sim.app.cli import main as quadsitl
from sim.app.launcher import mission_argv, zenoh_config_files

REPO = Path(__file__).resolve().parents[3]
EXAMPLES = REPO / "examples" / "zenoh"
MISSION = str(REPO / "missions" / "paper-m4.yaml")
PARSERS = {"gcs": gcs_parser, "sim": sim_parser, "fc": fc_parser}


@pytest.mark.parametrize("kind", ["usrpwd", "tls"])
def test_each_process_opens_its_own_example_file_with_the_file_s_endpoints(tmp_path, kind):
    files = zenoh_config_files(EXAMPLES / kind)
    argvs = mission_argv(MISSION, 0, True, None, tmp_path, zenoh_configs=files)
    assert list(argvs) == ["gcs", "sim", "fc"]  # the gcs, which listens, starts first
    for name, argv in argvs.items():
        assert argv[1:3] == ["-m", name]
        args = PARSERS[name]().parse_args(argv[3:])
        s = settings_from_args(args, default_connect=("tcp/127.0.0.1:7447",), default_listen=("tcp/127.0.0.1:7447",))
        assert s.config_file == str(EXAMPLES / kind / f"{name}.json5")
        assert s.inserts == ()  # the file's mode and endpoints are kept


def test_without_zenoh_configs_the_command_lines_are_unchanged(tmp_path):
    argvs = mission_argv(MISSION, 0, True, None, tmp_path)
    assert not any("--zenoh-config" in argv for argv in argvs.values())


def test_zenoh_config_needs_a_mission(capsys):
    assert quadsitl(["up", "--zenoh-config", str(EXAMPLES / "usrpwd")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("quadsitl: error: --zenoh-config") and "MISSION" in err and "\n" not in err


def test_a_directory_without_the_three_files_is_a_one_line_error_naming_them(tmp_path, capsys):
    (tmp_path / "gcs.json5").write_text("{}")
    assert quadsitl(["up", MISSION, "--zenoh-config", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(tmp_path / "sim.json5") in err and str(tmp_path / "fc.json5") in err
    assert str(tmp_path / "gcs.json5") not in err.split(": no ")[1]


def test_a_config_naming_missing_certificates_is_a_one_line_error_before_anything_starts(tmp_path, monkeypatch,
                                                                                          capsys):
    monkeypatch.chdir(tmp_path)  # the TLS files name certs/ relative to here, and make-certs.sh has not run
    assert quadsitl(["up", MISSION, "--zenoh-config", str(EXAMPLES / "tls")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(EXAMPLES / "tls" / "gcs.json5") in err
    assert "no such file" in err and "examples/zenoh/tls/certs/ca.pem" in err
