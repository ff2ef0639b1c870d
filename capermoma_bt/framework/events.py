"""What the runner collects while a tick runs: failures, blackboard writes, value summaries."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any


@dataclass
class FailureRecord:
    node: str
    reason: str
    exception: str | None = None  # the formatted traceback, when an exception caused it
    sim_time: float | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"node": self.node, "reason": self.reason}
        if self.exception:
            out["exception"] = self.exception
        if self.sim_time is not None:
            out["sim_time"] = self.sim_time
        return out


@dataclass
class EventSink:
    """Failures, compute time and messages of the nodes of one tree, drained by the runner per tick."""

    failures: list[FailureRecord] = field(default_factory=list)
    compute_s: dict[str, float] = field(default_factory=dict)
    messages: list[tuple[str, str]] = field(default_factory=list)

    def failure(self, node: str, reason: str, exception: str | None = None, sim_time: float | None = None) -> None:
        self.failures.append(FailureRecord(node, reason, exception, sim_time))

    def add_compute(self, node: str, seconds: float) -> None:
        self.compute_s[node] = self.compute_s.get(node, 0.0) + seconds

    def message(self, node: str, text: str) -> None:
        self.messages.append((node, text))

    def drain(self) -> tuple[list[FailureRecord], dict[str, float], list[tuple[str, str]]]:
        out = (self.failures, self.compute_s, self.messages)
        self.failures, self.compute_s, self.messages = [], {}, []
        return out


def summarize_value(value: Any, max_len: int = 80) -> Any:
    """A short JSON-safe summary: numbers, bools and short strings as they are; arrays as shape and dtype."""
    if value is None or isinstance(value, (bool, int)):
        return value
    if isinstance(value, float):
        return value if value == value and abs(value) != float("inf") else str(value)
    if isinstance(value, str):
        return value if len(value) <= max_len else value[: max_len - 1] + "…"
    shape = getattr(value, "shape", None)
    dtype = getattr(value, "dtype", None)
    if shape is not None and dtype is not None:
        if len(shape) == 0:
            return summarize_value(value.item())
        if len(shape) == 1 and shape[0] <= 6 and getattr(dtype, "kind", "") in "fiub":
            # a point or a pose: its values say more than its shape
            return [
                round(float(v), 4) if getattr(dtype, "kind", "") == "f" else summarize_value(v.item()) for v in value
            ]
        return {"shape": list(shape), "dtype": str(dtype)}
    if isinstance(value, (list, tuple)):
        if len(value) <= 6 and all(isinstance(v, (int, float, bool, str)) or v is None for v in value):
            return [summarize_value(v) for v in value]
        return {"type": type(value).__name__, "len": len(value)}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
        if all(isinstance(v, (int, float, str, bool)) for v in fields.values()) and len(fields) <= 8:
            return {
                "type": type(value).__name__,
                **{k: round(v, 4) if isinstance(v, float) else v for k, v in fields.items()},
            }
    if isinstance(value, dict):
        return {"type": "dict", "keys": [str(k) for k in list(value)[:6]], "len": len(value)}
    text = repr(value)
    return {"type": type(value).__name__, "repr": text if len(text) <= max_len else text[: max_len - 1] + "…"}
