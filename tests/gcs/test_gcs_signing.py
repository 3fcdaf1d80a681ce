"""`python -m gcs --signing-key FILE`: a bad key file is a one-line error before anything connects."""

from pathlib import Path

from gcs.__main__ import main

M1 = str(Path(__file__).resolve().parents[2] / "missions" / "paper-m1.yaml")


def test_a_bad_or_missing_key_file_is_a_one_line_error(tmp_path, capsys):
    bad = tmp_path / "bad.key"
    bad.write_bytes(b"abc")
    assert main([M1, "--signing-key", str(bad)]) == 2
    assert main([M1, "--signing-key", str(tmp_path / "missing.key")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "32 or 40 bytes, got 3" in err[0] and "No such file" in err[1]
