"""Input errors that name the field, the bad value and what is allowed."""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable

#: A name that becomes (part of) a file name: no folder separators, no drive or URI colon, no
#: control characters, not hidden or relative (leading '.'), at most 128 characters.
FILE_NAME = re.compile(r"[^./\\:\x00-\x1f\x7f][^/\\:\x00-\x1f\x7f]{0,127}")


class ScenarioError(ValueError):
    """Bad scenario input. The message names the field, the value and what is allowed."""


class SolverDivergenceError(RuntimeError):
    """The time integration blew up (non-finite or absurd contact forces); the message says
    which setting to change."""


#: Errors the user can fix from their message: the command line prints the message, no traceback.
USER_ERRORS = (ScenarioError, SolverDivergenceError)


def closest(name: str, valid: Iterable[str]) -> str | None:
    """Closest valid name to ``name`` (case-insensitive), or None if nothing is close."""
    valid = list(valid)
    lowered = {v.lower(): v for v in valid}
    match = difflib.get_close_matches(name.lower(), list(lowered), n=1, cutoff=0.5)
    return lowered[match[0]] if match else None


def unknown_name(field: str, name: str, valid: Iterable[str]) -> ScenarioError:
    """Error for a name that is not in ``valid``, suggesting the closest valid one."""
    valid = sorted(valid)
    guess = closest(name, valid)
    hint = f" Did you mean {guess!r}?" if guess else ""
    return ScenarioError(f"{field}: unknown name {name!r}.{hint} Valid names: {', '.join(valid)}.")


def check_keys(field: str, given: Iterable[str], allowed: Iterable[str]) -> None:
    """Raise if ``given`` holds a key not in ``allowed``, suggesting the closest allowed key."""
    allowed = sorted(allowed)
    for key in given:
        if key not in allowed:
            guess = closest(key, allowed)
            hint = f" Did you mean {guess!r}?" if guess else ""
            raise ScenarioError(
                f"{field}: unknown key {key!r}.{hint} Allowed keys: {', '.join(allowed)}."
            )


def require(condition: bool, field: str, value: object, allowed: str) -> None:
    """Raise a ScenarioError naming ``field`` and ``value`` unless ``condition`` holds."""
    if not condition:
        raise ScenarioError(f"{field}: got {value!r}; allowed: {allowed}.")


def file_name(field: str, value: object) -> str:
    """``value`` if it is safe as a file name inside the output folder (`FILE_NAME`), else a
    ScenarioError: names of scenarios, splits and recordings become paths."""
    require(isinstance(value, str) and FILE_NAME.fullmatch(value) is not None and value.strip() == value,
            field, value, "a file name: 1-128 characters, no '/', '\\', ':' or control characters, "
            "not starting with '.' or a space (it names the output files)")
    return value
