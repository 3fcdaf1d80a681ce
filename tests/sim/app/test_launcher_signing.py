"""`quadsitl up --signing-key FILE`: the key goes to the fc (with a mission, to the gcs too); bad keys: one line."""

from pathlib import Path

from sim.app.cli import main
from sim.app.launcher import child_argv, mission_argv, signing_argv

ROOT = Path(__file__).resolve().parents[3]
M1 = str(ROOT / "missions" / "paper-m1.yaml")


def test_without_a_mission_only_the_fc_gets_the_key_and_the_api_link_stays_unsigned():
    fc, gcs = signing_argv("k.key", gcs_flies=False)
    assert fc == ["--signing-key", "k.key"] and gcs == []
    assert signing_argv(None, gcs_flies=True) == ([], [])


def test_with_a_mission_the_gcs_signs_and_so_does_the_api_link_it_flies_on(tmp_path):
    argv = mission_argv(M1, 0, True, None, tmp_path, signing_key="k.key")
    fc, gcs = argv["fc"], argv["gcs"]
    assert fc[fc.index("--signing-key") + 1] == "k.key" and fc[fc.index("--api-signing") + 1] == "auto"
    assert gcs[gcs.index("--signing-key") + 1] == "k.key"
    assert "--signing-key" not in child_argv(0, True, None)["fc"]


def test_a_bad_or_missing_key_file_is_a_one_line_error(tmp_path, capsys):
    bad = tmp_path / "bad.key"
    bad.write_bytes(b"123")
    assert main(["up", M1, "--signing-key", str(bad)]) == 2
    assert main(["up", M1, "--signing-key", str(tmp_path / "missing.key")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("quadsitl: error: --signing-key") for line in err)
