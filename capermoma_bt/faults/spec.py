"""The ``--faults`` syntax: which faults a trial injects, with which parameters.

::

    SPEC  := "none" | FAULT ("," FAULT)*
    FAULT := NAME (":" KEY "=" VALUE)*

e.g. ``detector_miss:p=0.3,depth_noise:scale=3``. Parameters left out take their defaults
(:data:`capermoma_bt.faults.registry.FAULTS`); a fault may appear once. :func:`parse_faults`
turns a spec into :class:`FaultSpec` values and :func:`canonical` writes them back with every
parameter spelled out, which is what trial options, results and ``run_command`` lines record:
the recorded spec keeps its meaning when a default changes.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from capermoma_bt.errors import UserError, did_you_mean
from capermoma_bt.faults.registry import FAULTS, FaultType

#: The spec of no faults.
NO_FAULTS = "none"
#: Longer specs are refused (a spec is a handful of names and numbers).
MAX_SPEC_CHARS = 2000


@dataclass(frozen=True)
class FaultSpec:
    """One fault to inject: its type's name and every parameter's value."""

    name: str
    params: Mapping[str, Any] = field(default_factory=dict)

    @property
    def type(self) -> FaultType:
        return FAULTS[self.name]

    def text(self) -> str:
        """``name:key=value:...``, every parameter in declared order."""
        return ":".join([self.name, *(f"{p.name}={_format(self.params[p.name])}" for p in self.type.params)])


def _format(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def parse_faults(text: str | None, *, where: str = "--faults") -> tuple[FaultSpec, ...]:
    """The faults ``text`` names (``()`` for ``None``, ``""`` or ``"none"``).

    Raises:
        UserError: one line naming ``where``, the column and what to write instead (did you mean ...?).
    """
    if text is None:
        return ()
    if not isinstance(text, str):
        raise UserError(f"a fault spec is text such as 'detector_miss:p=0.3', not {text!r}", where=where)
    if len(text) > MAX_SPEC_CHARS:
        raise UserError(f"a fault spec of {len(text)} characters; at most {MAX_SPEC_CHARS}", where=where)
    if not text.strip() or text.strip() == NO_FAULTS:
        return ()
    out: list[FaultSpec] = []
    column = 1
    for part in text.split(","):
        out.append(_parse_one(part, column, where, text))
        column += len(part) + 1
    seen: set[str] = set()
    for spec in out:
        if spec.name in seen:
            raise UserError(
                f"fault '{spec.name}' is given twice; give each fault once, with all its parameters", where=where
            )
        seen.add(spec.name)
    return tuple(out)


def _parse_one(part: str, column: int, where: str, whole: str) -> FaultSpec:
    def fail(message: str, col: int) -> UserError:
        return UserError(f"{message} (column {col} of {whole!r})", where=where)

    words = part.split(":")
    name = words[0].strip()
    if not name:
        raise fail("an empty fault name; write NAME or NAME:KEY=VALUE, faults separated by ','", column)
    ftype = FAULTS.get(name)
    if ftype is None:
        if name == NO_FAULTS:
            raise fail("'none' cannot be combined with faults", column)
        raise fail(f"unknown fault '{name}'; {did_you_mean(name, FAULTS, listing='known:')}", column)
    params = ftype.defaults()
    given: set[str] = set()
    col = column + len(words[0]) + 1
    for word in words[1:]:
        key, eq, value = word.partition("=")
        key, value = key.strip(), value.strip()
        if not eq or not key:
            raise fail(f"'{word}' is no KEY=VALUE parameter of fault '{name}'", col)
        param = ftype.param(key)
        if param is None:
            names = [p.name for p in ftype.params]
            hint = did_you_mean(key, names, listing="its parameters:") if names else "it has no parameters"
            raise fail(f"fault '{name}' has no parameter '{key}'; {hint}", col)
        if key in given:
            raise fail(f"parameter '{key}' of fault '{name}' is given twice", col)
        given.add(key)
        try:
            params[key] = param.convert(value)
        except ValueError as err:
            raise fail(f"parameter '{key}' of fault '{name}' {err}", col) from None
        col += len(word) + 1
    if name == "target_nudge" and params["far"] < params["near"]:
        raise fail(f"fault 'target_nudge' needs far >= near, not far={params['far']} < near={params['near']}", column)
    return FaultSpec(name, params)


def canonical(faults: Iterable[FaultSpec] | str | None) -> str:
    """The spec text with every parameter written out (``""`` for no faults)."""
    if faults is None or isinstance(faults, str):
        faults = parse_faults(faults)
    return ",".join(f.text() for f in faults)


def fault_names(text: str | None) -> tuple[str, ...]:
    """The fault names a (valid) spec names, in its order."""
    return tuple(f.name for f in parse_faults(text))
