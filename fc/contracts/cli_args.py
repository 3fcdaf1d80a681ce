"""Command-line pieces shared by `quadsitl` and the three processes: argparse with one-line errors."""

from __future__ import annotations

import argparse


class OneLineParser(argparse.ArgumentParser):
    """argparse whose usage errors are one line, `PROG: error: MESSAGE`, exit 2 (no usage block).

    Subparsers made with `add_subparsers()` are of the same class, so the rule holds for every subcommand.
    """

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")
