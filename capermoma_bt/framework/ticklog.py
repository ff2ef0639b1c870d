"""The tick log: every run writes one JSON object per line.

Lines, in order (``type`` tells them apart):

``header``
    ``format`` (1), ``tree_file``, ``main_tree``, ``seed``, ``start`` (ISO wall-clock time),
    ``tick_rate_hz``, ``max_sim_time``, ``watch`` (keys the view shows), ``plugins`` (node ID ->
    ``distribution version``), ``nodes``: every node as ``{path, id, label, kind, depth, parent,
    tree, location}`` in depth-first order.
``tick`` (one per tick)
    ``tick`` (from 1), ``sim_time`` (when the tick ran), ``wall_time`` (since the start),
    ``state`` (only when the simulation fingerprints itself, as a trial's does: 16 hex digits of the
    SHA-256 of the whole trajectory up to this tick, so that two logs compare tick for tick),
    ``root`` (the root's status after the tick),
    ``changes``: ``[{node, from, to}]`` every status change seen during the tick, in order,
    ``writes``: ``[{node, port, key, value}]`` writes to declared output ports (and SetBlackboard),
    ``value`` summarised by :func:`~capermoma_bt.framework.skill.summarize_value` (numbers and short
    strings as they are, arrays as ``{shape, dtype}``); ``key`` is ``""`` for an unbound output,
    ``failures``: ``[{node, reason, exception?}]`` (``exception`` holds the traceback),
    ``messages``: ``[{node, text}]`` from ``Skill.log``,
    ``running``: paths of the leaf skills RUNNING after the tick,
    ``compute_s``: wall seconds spent in each skill's code during the tick (non-zero only).
``end``
    ``outcome`` (SUCCESS, FAILURE, TIMEOUT, INTERRUPTED, ERROR), ``ticks``, ``sim_time``,
    ``wall_time``, ``compute_time_by_skill``, ``compute_time_by_node``, ``sim_time_by_skill``,
    ``halted`` (status changes of the final halt, when the run was cut short), ``wall_guard`` (the
    reason, when a wall-clock guard ended the run).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from capermoma_bt.errors import UserError
from capermoma_bt.framework.skill import summarize_value

FORMAT = 1


def _json_default(obj: Any) -> Any:
    return summarize_value(obj)


class TickLogWriter:
    """Writes a tick log; use as a context manager. Each line is flushed (a crash keeps what ran)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] | None = self.path.open("w", encoding="utf-8")

    def write(self, record: dict[str, Any]) -> None:
        if self._file is None:
            raise ValueError("tick log is closed")
        self._file.write(json.dumps(record, default=_json_default, ensure_ascii=False, allow_nan=False) + "\n")
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> TickLogWriter:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


@dataclass
class TickLog:
    """A tick log read back."""

    header: dict[str, Any]
    ticks: list[dict[str, Any]] = field(default_factory=list)
    end: dict[str, Any] | None = None


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number a tick log holds")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


# What the views read from each kind of line: field -> check (absent fields are fine unless required).
_STR_OR_NONE = (lambda v: v is None or isinstance(v, str), "a string")
_NUMBER = (_is_number, "a number")
_INT = (lambda v: isinstance(v, int) and not isinstance(v, bool), "a whole number")
_STR = (lambda v: isinstance(v, str), "a string")
#: A field's check: (is the value fine, what it must be).
_Check = tuple[Callable[[Any], bool], str]
_ITEM_FIELDS: dict[str, dict[str, _Check]] = {
    "changes": {"node": _STR, "from": _STR, "to": _STR},
    "writes": {"key": _STR},
    "failures": {"node": _STR, "reason": _STR},
    "messages": {"node": _STR, "text": _STR},
}
_NODE_FIELDS = {"path": _STR, "label": _STR, "id": _STR}


def _check_fields(
    record: dict[str, Any], fields: dict[str, _Check], required: tuple[str, ...], what: str
) -> str | None:
    for key in required:
        if key not in record:
            return f"{what} has no '{key}'"
    for key, (ok, kind) in fields.items():
        if key in record and not ok(record[key]):
            return f"'{key}' of {what} is not {kind}"
    return None


def _record_problem(kind: str, record: dict[str, Any]) -> str | None:
    """What is wrong with a line of ``kind`` for the views that replay it (``None``: nothing)."""
    if kind == "header":
        problem = _check_fields(record, {"tree_file": _STR_OR_NONE, "main_tree": _STR_OR_NONE}, (), "the header")
        if problem:
            return problem
        for key in ("nodes", "watch"):
            if not isinstance(record.get(key, []), list):
                return f"'{key}' of the header is not a list"
        for i, node in enumerate(record.get("nodes", [])):
            if not isinstance(node, dict):
                return f"header node {i} is not an object"
            problem = _check_fields(
                node,
                {**_NODE_FIELDS, "parent": _STR_OR_NONE, "kind": _STR_OR_NONE},
                tuple(_NODE_FIELDS),
                f"header node {i}",
            )
            if problem:
                return problem
        if not all(isinstance(k, str) for k in record.get("watch", [])):
            return "'watch' of the header holds something that is not a key"
        return None
    if kind == "tick":
        problem = _check_fields(
            record, {"tick": _INT, "sim_time": _NUMBER, "wall_time": _NUMBER}, ("tick", "sim_time"), "the tick"
        )
        if problem:
            return problem
        for key, fields in _ITEM_FIELDS.items():
            items = record.get(key, [])
            if not isinstance(items, list):
                return f"'{key}' of the tick is not a list"
            for item in items:
                if not isinstance(item, dict):
                    return f"an entry of '{key}' is not an object"
                problem = _check_fields(item, fields, tuple(fields), f"an entry of '{key}'")
                if problem:
                    return problem
                value = item.get("value")
                if isinstance(value, dict) and "shape" in value and not isinstance(value["shape"], list):
                    return f"an array's shape in '{key}' is not a list"
        return None
    return _check_fields(
        record, {"outcome": _STR_OR_NONE, "ticks": _INT, "sim_time": _NUMBER, "wall_time": _NUMBER}, (), "the end line"
    )


def read_tick_log(path: str | Path) -> TickLog:
    """Read a tick log; a file that is not one (whatever its bytes) is a :class:`UserError` naming file and line."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{path}: is a folder; name a tick log file (runs write theirs under runs/)")
    if not path.is_file():
        raise UserError(f"{path}: no such tick log; runs write theirs under runs/ (see 'capermoma run --log')")
    not_ours = "this is not a tick log written by 'capermoma run', or it is damaged"
    header: dict[str, Any] | None = None
    log: TickLog | None = None
    try:
        handle = path.open("rb")
    except OSError as err:
        raise UserError(f"{path}: cannot be read ({err.strerror or err}); check its permissions") from None
    with handle:
        for lineno, raw in enumerate(handle, start=1):
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as err:
                raise UserError(
                    f"{path}:{lineno}:{err.start + 1}: byte 0x{raw[err.start]:02x} is not UTF-8; {not_ours}"
                ) from None
            if not line.strip():
                continue
            try:
                record = json.loads(line, parse_constant=_refuse_constant)
            except json.JSONDecodeError as err:
                raise UserError(f"{path}:{lineno}:{err.colno}: not a tick log line ({err.msg}); {not_ours}") from None
            except (ValueError, RecursionError) as err:
                raise UserError(f"{path}:{lineno}: not a tick log line ({err}); {not_ours}") from None
            kind = record.get("type") if isinstance(record, dict) else None
            if header is None:
                if kind != "header":
                    raise UserError(f"{path}:{lineno}: a tick log starts with a header line; {not_ours}")
                if record.get("format") != FORMAT:
                    raise UserError(
                        f"{path}:{lineno}: tick log format {record.get('format')!r}, this version reads {FORMAT}"
                    )
            elif kind not in ("tick", "end"):
                raise UserError(f"{path}:{lineno}: unknown tick log line type {kind!r}; {not_ours}")
            problem = _record_problem(kind, record)
            if problem:
                raise UserError(f"{path}:{lineno}: {problem}; {not_ours}")
            if header is None:
                header = record
                log = TickLog(header)
            elif kind == "tick":
                log.ticks.append(record)  # type: ignore[union-attr]
            else:
                log.end = record  # type: ignore[union-attr]
    if log is None:
        raise UserError(f"{path}: empty tick log; {not_ours}")
    return log
