"""`python -m gcs --signing-key FILE`: it takes off a signed fc (signed-only API link); a bad key file is a one-line
error before anything connects."""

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


def test_the_gcs_script_takes_off_a_signed_fc_on_its_signed_api_link(tmp_path):
    import os
    import signal
    import subprocess
    import sys

    from fc.links.signing_keys import write_key_file
    from sim.app.harness import ROOT, LineReader, Stack, free_port

    key_file = tmp_path / "signing.key"
    write_key_file(key_file, bytes(range(3, 35)), 0)
    zport = free_port()
    z = ("--world", "--zenoh-connect", f"tcp/127.0.0.1:{zport}")
    stack = Stack(tmp_path, sim_args=("--mission", M1, *z), fc_args=(*z, "--api-signing", "auto"),
                  signing_key=key_file)
    gcs = None
    try:
        stack.start_sim()
        stack.start_fc()
        url = f"udpin:127.0.0.1:{stack.ports.api_remote}"
        gcs = subprocess.Popen([sys.executable, "-m", "gcs", M1, "--mavlink", url, "--zenoh-listen",
                                f"tcp/127.0.0.1:{zport}", "--run-dir", str(tmp_path / "run"),
                                "--signing-key", str(key_file), "--no-plot"],
                               cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"})
        LineReader(gcs.stderr).wait_line("mission clock started", 240.0)  # armed and took off, every frame signed
    except BaseException:
        sys.stderr.write(stack.logs())
        raise
    finally:
        if gcs is not None and gcs.poll() is None:
            gcs.send_signal(signal.SIGKILL)
            gcs.wait()
        stack.stop()
