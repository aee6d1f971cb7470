"""One exception family for everything a user can get wrong.

Every message names the field, the value that was given and what is allowed, so that the CLI can
print it as one line (exit status 2) and a notebook user can fix the call without reading source.
"""

from __future__ import annotations

import contextlib


class DipcError(ValueError):
    """Base class of all errors raised by dipc for bad input."""


class ParameterError(DipcError):
    """A physical parameter is missing, not finite or outside its allowed range."""


class StateError(DipcError):
    """A state vector has the wrong shape or a non-finite entry."""


class ConfigError(DipcError):
    """A controller, simulator, scenario or study setting is invalid."""


class SimulationError(DipcError):
    """A simulation could not be set up (the run itself reports failures as a stop reason)."""


class DipcWarning(UserWarning):
    """Input that is allowed but probably a mistake (the CLI prints it as one line on stderr)."""


#: the longest value an error line echoes [characters]; a longer one is cut, with its length
MAX_ECHO = 120


def shown(value: object) -> str:
    """``repr(value)`` for an error line, cut to :data:`MAX_ECHO` characters (a 100 MB key of a
    params file was echoed whole into its one line)."""
    return cut(repr(value))


def cut(text: str) -> str:
    """``text`` on one line, cut to :data:`MAX_ECHO` characters with its length."""
    if "\n" in text:     # (a 2-D array's repr): one line
        text = " ".join(text.split())
    if len(text) <= MAX_ECHO:
        return text
    return f"{text[:MAX_ECHO - 40]}… ({len(text):,} characters)"


def field_error(cls: type[DipcError], field: str, value: object, allowed: str) -> DipcError:
    """Build an error whose message reads ``field = value: must be allowed`` (the field and
    the value each cut to :data:`MAX_ECHO` characters)."""
    return cls(f"{cut(field)} = {shown(value)}: must be {allowed}")


@contextlib.contextmanager
def prefixed(prefix: str):
    """A :class:`DipcError` raised inside as a :class:`ConfigError` with ``prefix`` in front of
    its field (a scenario's ``sim.``, ``params.``; a batch's ``plant_``), the error its cause."""
    try:
        yield
    except DipcError as exc:
        raise ConfigError(prefix + str(exc)) from exc
