"""Errors meant for people: one clear line, exit code 2, never a traceback (unless --debug)."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class UserError(Exception):
    """Bad input from a person: a file, a flag, a plugin. ``str(err)`` is the one line to show.

    Write it as ``where: what is wrong; what to do``, e.g.
    ``trees/demo.xml:12:5: unknown node 'Explor'; did you mean 'Explore'?``.
    """

    exit_code = 2

    def __init__(self, message: str, *, where: str | None = None) -> None:
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)


class ValidationError(UserError):
    """A tree or world file that is unsound; ``errors`` holds every problem found, one line each."""

    def __init__(self, errors: list[str]) -> None:
        self.errors = list(errors)
        first = self.errors[0] if self.errors else "invalid file"
        more = f" (and {len(self.errors) - 1} more)" if len(self.errors) > 1 else ""
        super().__init__(first + more)


class InputError(UserError):
    """Bytes or syntax in a file that cannot be read at all: ``file:line:col: what; what to do``.

    ``line`` and ``column`` are 1-based; 0 when the problem is the whole file (then only the file
    is named).
    """

    def __init__(self, file: str, line: int, column: int, message: str, hint: str = "") -> None:
        self.file, self.line, self.column = file, line, column
        self.message, self.hint = message, hint
        where = f"{file}:{line}:{column}" if line > 0 else file
        super().__init__(message + (f"; {hint}" if hint else ""), where=where)


def close_match(word: str, candidates: Iterable[str]) -> str | None:
    """The candidate ``word`` was most likely meant to be, or ``None``.

    A candidate equal but for case wins; otherwise the closest by :mod:`difflib` (ratio >= 0.6).
    Every "did you mean" of the project (tree files, world files, flags, plugins) asks here.
    """
    pool = [str(c) for c in candidates]
    lowered = str(word).lower()
    for candidate in pool:
        if candidate.lower() == lowered:
            return candidate
    found = difflib.get_close_matches(str(word), pool, n=1, cutoff=0.6)
    return found[0] if found else None


def did_you_mean(word: str, choices: Iterable[str], *, listing: str = "use one of") -> str:
    """``did you mean 'X'?`` for the closest of ``choices``, else ``use one of a, b, c``."""
    options = sorted({str(c) for c in choices})
    close = close_match(word, options)
    if close is not None:
        return f"did you mean '{close}'?"
    return f"{listing} {', '.join(options)}" if options else "none is available"


class WallClockGuard(BaseException):
    """A wall-clock guard fired: a computation ran far past its work budget (a hung or starved machine).

    A guard on wall time must never change what the robot does, since wall time is not a function
    of the seed: it may only end the run. So this derives from ``BaseException``: a skill's
    ``except Exception`` does not swallow it, the skill node does not turn it into a FAILURE that a
    Fallback could route around; the runner ends the run with outcome TIMEOUT and this reason, and
    a trial records it as an ``error`` (``timeout: wall-clock guard: ...``), which ``--resume``
    runs again.
    """

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.reason = message
