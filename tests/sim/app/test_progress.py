"""The progress display: a tqdm bar with the live success rate and worst clearance on a terminal, a line otherwise."""

import io
import logging

from sim.app.progress import Progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _flight(success: bool, clearance: float) -> dict:
    return {"kind": "flight", "success": success, "min_clearance_m": clearance}


def test_the_bar_shows_count_rate_success_and_worst_clearance_on_a_terminal():
    out = Terminal()
    bar = Progress(3, "campaign", logging.getLogger("test"), stream=out)
    bar.update(_flight(True, 0.5))
    bar.update(_flight(False, 0.1))
    bar.close()
    text = out.getvalue()
    assert "campaign" in text and "2/3" in text and "success 50.0 %, worst clearance 0.10 m" in text


def test_without_a_terminal_a_plain_line_is_logged_and_nothing_written(caplog):
    out = io.StringIO()
    caplog.set_level(logging.INFO, logger="test")
    bar = Progress(2, "campaign", logging.getLogger("test"), stream=out, initial=1, every_s=0.0)
    bar.update(_flight(True, 0.25))
    bar.close()
    assert out.getvalue() == ""
    (line,) = [r.getMessage() for r in caplog.records]
    assert line.startswith("campaign: 2/2, ") and "ETA 0 s" in line and "worst clearance 0.25 m" in line
