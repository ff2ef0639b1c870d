"""The terminal view of a running (or replayed) tree, with rich.

A view is fed the same records the tick log holds (:mod:`capermoma_bt.framework.ticklog`): the header,
one record per tick, the end record. So a replay shows exactly what the run showed.

* ``live``: the whole tree redrawn every tick (``rich.live.Live``): status symbols and colours
  (RUNNING yellow ⟳, SUCCESS green ✓, FAILURE red ✗, INVALID dim ○), the running branch in bold, a
  header with sim time, tick and wall time, the watched blackboard entries and the last failure.
* ``changes``: one line per status change, for CI logs and pipes. Resets of finished nodes back to
  INVALID (a Sequence starting over) are not printed; a halt of a RUNNING node is. Colour only on a
  terminal and never with ``NO_COLOR`` set (rich's own rules).
* ``none``: nothing.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import Any, Protocol

from rich.console import Console, Group
from rich.live import Live
from rich.panel import Panel
from rich.table import Table
from rich.text import Text
from rich.tree import Tree

VIEWS = ("live", "changes", "none")

SYMBOLS = {"RUNNING": "⟳", "SUCCESS": "✓", "FAILURE": "✗", "INVALID": "○"}
STYLES = {"RUNNING": "yellow", "SUCCESS": "green", "FAILURE": "red", "INVALID": "dim"}


class View(Protocol):
    def start(self, header: dict[str, Any]) -> None: ...

    def tick(self, record: dict[str, Any]) -> None: ...

    def end(self, record: dict[str, Any]) -> None: ...


class NullView:
    """``--viz none``."""

    def start(self, header: dict[str, Any]) -> None:
        pass

    def tick(self, record: dict[str, Any]) -> None:
        pass

    def end(self, record: dict[str, Any]) -> None:
        pass


def _watch_keys(keys: Iterable[str]) -> list[str]:
    return [k if k.startswith("/") else "/" + k for k in (k.strip() for k in keys) if k]


def _fmt_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict) and "shape" in value and "dtype" in value:
        return f"array{tuple(value['shape'])} {value['dtype']}"
    if isinstance(value, dict) and "repr" in value:
        return str(value["repr"])
    if (
        isinstance(value, dict)
        and "type" in value
        and all(isinstance(v, (int, float, str, bool)) for v in value.values())
    ):
        fields = ", ".join(f"{k}={_fmt_value(v)}" for k, v in value.items() if k != "type")
        return f"{value['type']}({fields})"
    return str(value)


def outcome_line(record: dict[str, Any]) -> str:
    return (
        f"{record.get('outcome')} after {record.get('ticks')} ticks, "
        f"{record.get('sim_time', 0.0):.2f} s sim time, {record.get('wall_time', 0.0):.2f} s wall time"
    )


class _State:
    """What both views track: statuses by path, watched values, the last failure."""

    def __init__(self, watch: Iterable[str]) -> None:
        self.watch = _watch_keys(watch)
        self.nodes: list[dict[str, Any]] = []
        self.status: dict[str, str] = {}
        self.values: dict[str, Any] = {}
        self.last_failure: str | None = None
        self.last_message: str | None = None
        self.tick = 0
        self.sim_time = 0.0
        self.wall_time = 0.0
        self.title = ""

    def start(self, header: dict[str, Any]) -> None:
        self.nodes = list(header.get("nodes", []))
        self.status = {n["path"]: "INVALID" for n in self.nodes}
        self.title = str(header.get("tree_file") or header.get("main_tree") or "tree")
        if not self.watch:
            self.watch = _watch_keys(header.get("watch", []))

    def update(self, record: dict[str, Any]) -> None:
        self.tick = record.get("tick", self.tick)
        self.sim_time = record.get("sim_time", self.sim_time)
        self.wall_time = record.get("wall_time", self.wall_time)
        for change in record.get("changes", []):
            self.status[change["node"]] = change["to"]
        for write in record.get("writes", []):
            if write.get("key"):
                self.values[write["key"]] = write.get("value")
        for failure in record.get("failures", []):
            self.last_failure = f"{failure['node']}: {failure['reason']}"
        for message in record.get("messages", []):
            self.last_message = f"{message['node']}: {message['text']}"


class ChangesView:
    """``--viz changes``: one line per status change."""

    def __init__(self, console: Console | None = None, watch: Iterable[str] = ()) -> None:
        self.console = console or Console(highlight=False, soft_wrap=True)
        self.state = _State(watch)

    def start(self, header: dict[str, Any]) -> None:
        self.state.start(header)
        self.console.print(
            Text(
                f"running {self.state.title} (seed {header.get('seed')}, {header.get('tick_rate_hz')} Hz)", style="bold"
            )
        )

    def tick(self, record: dict[str, Any]) -> None:
        stamp = f"[{record['sim_time']:8.2f} s #{record['tick']:>5}]"
        for change in record.get("changes", []):
            before, after = change["from"], change["to"]
            if after == "INVALID" and before != "RUNNING":
                continue  # a finished node reset for its next run: noise in a log
            line = Text(stamp + " ", style="dim")
            line.append(f"{SYMBOLS[after]} ", style=STYLES[after])
            line.append(change["node"])
            line.append(f"  {before} -> {'halted' if after == 'INVALID' else after}", style=STYLES[after])
            self.console.print(line)
        for failure in record.get("failures", []):
            line = Text(stamp + " ", style="dim")
            line.append(f"  reason: {failure['node']}: {failure['reason']}", style="red")
            self.console.print(line)
        for message in record.get("messages", []):
            self.console.print(Text(f"{stamp}   » {message['node']}: {message['text']}"))
        self.state.update(record)
        for write in record.get("writes", []):
            if write.get("key") in self.state.watch:
                self.console.print(Text(f"{stamp}   {write['key']} = {_fmt_value(write.get('value'))}", style="cyan"))

    def end(self, record: dict[str, Any]) -> None:
        style = "bold green" if record.get("outcome") == "SUCCESS" else "bold red"
        self.console.print(Text(outcome_line(record), style=style))


def render_tree(nodes: list[dict[str, Any]], status: dict[str, str], collapse: bool = False) -> Tree:
    """The tree as a rich Tree, each node with its status symbol; RUNNING nodes (the running branch) bold.

    With ``collapse``, the insides of SubTrees that are neither RUNNING nor FAILURE are hidden (their
    node count is shown), so that a large tree fits the terminal.
    """
    branches: dict[str, Tree] = {}
    root: Tree | None = None
    has_children = {n.get("parent") for n in nodes}
    hidden: set[str] = set()
    for node in nodes:
        if node.get("parent") in hidden:
            hidden.add(node["path"])
            continue
        st = status.get(node["path"], "INVALID")
        label = Text()
        label.append(f"{SYMBOLS[st]} ", style=STYLES[st])
        running = st == "RUNNING"
        name_style = "bold yellow" if running else ("dim" if st == "INVALID" else "")
        label.append(node["label"], style=name_style)
        if node["label"] != node["id"]:
            label.append(f"  {node['id']}", style="dim")
        if running and node["path"] not in has_children:
            label.append("  ◀ running", style="yellow")
        if (
            collapse
            and node.get("kind") == "SubTree"
            and st not in ("RUNNING", "FAILURE")
            and node["path"] in has_children
        ):
            hidden.add(node["path"])
            inside = sum(1 for n in nodes if n["path"].startswith(node["path"] + "/"))
            label.append(f"  (+{inside})", style="dim")
        parent = branches.get(node.get("parent") or "")
        if parent is None:
            root = Tree(label, guide_style="dim")
            branches[node["path"]] = root
        else:
            branches[node["path"]] = parent.add(label, guide_style="bold yellow" if running else "dim")
    return root or Tree(Text("(empty tree)", style="dim"))


class LiveView:
    """``--viz live``: the tree redrawn every tick."""

    #: Redraws are limited to this rate (wall clock) when the run is faster than real time.
    MAX_FPS = 25.0

    def __init__(self, console: Console | None = None, watch: Iterable[str] = ()) -> None:
        self.console = console or Console(highlight=False)
        self.state = _State(watch)
        self.live: Live | None = None
        self.outcome: dict[str, Any] | None = None
        self._last_draw = 0.0

    def renderable(self) -> Group:
        s = self.state
        head = Text()
        head.append(f"{s.title}", style="bold")
        head.append(f"   sim {s.sim_time:7.2f} s   tick {s.tick:5d}   wall {s.wall_time:6.2f} s")
        if self.outcome is not None:
            ok = self.outcome.get("outcome") == "SUCCESS"
            head.append(f"   {self.outcome.get('outcome')}", style="bold green" if ok else "bold red")
        # Collapse idle SubTrees when the whole tree would not fit next to the header and panels.
        room = self.console.size.height - 6 - (len(s.watch) + 2 if s.watch else 0)
        parts: list[Any] = [Panel(head, padding=(0, 1)), render_tree(s.nodes, s.status, collapse=len(s.nodes) > room)]
        if s.watch:
            table = Table(show_header=False, box=None, padding=(0, 1))
            for key in s.watch:
                table.add_row(Text(key, style="cyan"), Text(_fmt_value(s.values[key]) if key in s.values else "—"))
            parts.append(Panel(table, title="blackboard", title_align="left", padding=(0, 1)))
        if s.last_message:
            parts.append(Text(f"» {s.last_message}"))
        if s.last_failure:
            parts.append(Text(f"last failure: {s.last_failure}", style="red"))
        return Group(*parts)

    def start(self, header: dict[str, Any]) -> None:
        self.state.start(header)
        self.live = Live(self.renderable(), console=self.console, auto_refresh=False, vertical_overflow="ellipsis")
        self.live.start()

    def tick(self, record: dict[str, Any]) -> None:
        self.state.update(record)
        now = time.perf_counter()
        if self.live is not None and now - self._last_draw >= 1.0 / self.MAX_FPS:
            self.live.update(self.renderable(), refresh=True)
            self._last_draw = now

    def end(self, record: dict[str, Any]) -> None:
        self.outcome = record
        if self.live is not None:
            self.live.update(self.renderable(), refresh=True)
            self.live.stop()
            self.live = None


def make_view(kind: str, *, console: Console | None = None, watch: Iterable[str] = ()) -> View:
    """A view by name: ``live``, ``changes`` or ``none``."""
    if kind == "live":
        return LiveView(console, watch)
    if kind == "changes":
        return ChangesView(console, watch)
    if kind == "none":
        return NullView()
    raise ValueError(f"unknown view {kind!r}; use one of {', '.join(VIEWS)}")
