"""Strict JSON for the wire: no NaN / Infinity literals, no duplicate keys. Pure.

`strict_loads` raises `NonFiniteError` for a NaN / Infinity literal and `DuplicateKeyError` for a repeated
key; both are ValueErrors, as are the json module's own errors, so one `except ValueError` rejects all.
"""

from __future__ import annotations

import json
from typing import Any


class NonFiniteError(ValueError):
    """A NaN, Infinity or -Infinity literal (not JSON, although Python's json accepts it)."""


class DuplicateKeyError(ValueError):
    """An object with the same key twice (Python's json would keep the last one silently)."""


def _reject_constant(name: str) -> float:
    raise NonFiniteError(name)


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d = dict(pairs)
    if len(d) != len(pairs):
        raise DuplicateKeyError("duplicate key")
    return d


_DECODER = json.JSONDecoder(parse_constant=_reject_constant, object_pairs_hook=_unique_pairs)


def strict_loads(text: str) -> Any:
    """`text` parsed as strict JSON; ValueError (NonFiniteError, DuplicateKeyError, JSONDecodeError) if it is not."""
    return _DECODER.decode(text)
