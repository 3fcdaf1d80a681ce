"""The wire's strict JSON (fc.contracts.strict_json): what Python's json would let through is refused."""

import pytest

from fc.contracts.strict_json import DuplicateKeyError, NonFiniteError, strict_loads


def test_plain_json_parses_as_the_json_module_does():
    assert strict_loads('{"a": [1, 2.5, null, true], "b": "x"}') == {"a": [1, 2.5, None, True], "b": "x"}


@pytest.mark.parametrize("text", ["NaN", '{"x": Infinity}', "[-Infinity]"])
def test_non_finite_literals_are_refused(text):
    with pytest.raises(NonFiniteError):
        strict_loads(text)


def test_a_repeated_key_is_refused_even_nested():
    with pytest.raises(DuplicateKeyError):
        strict_loads('{"a": {"k": 1, "k": 2}}')


def test_every_refusal_is_a_value_error():
    for text in ("NaN", '{"k": 1, "k": 1}', "{", ""):
        with pytest.raises(ValueError):
            strict_loads(text)
