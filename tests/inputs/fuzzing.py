"""Mutants of our own tree and world files, and the properties every input path must keep.

Used by ``test_fuzz_inputs.py`` (Hypothesis drives the choices, with a fixed seed and a small
budget) and by ``scripts/fuzz_inputs.py`` (a bigger campaign by hand). A mutant is one of our
files with a few random edits: byte flips, truncation, inserted control characters, deep
nesting, numbers replaced by NaN/inf/huge ones, deleted keys or attributes, inserted YAML tags,
duplicated or dropped lines. The property: reading it either

* fails cleanly: a :class:`~capermoma_bt.errors.UserError` whose every line is one line that
  says where (``file:line:col`` when there is a place), or
* succeeds, and then the input really is good: a tree that validates builds (and converts to
  the other format and back to the same tree, or gives a clean error); a world resolves for
  every target pose, holds only finite numbers and, built in PyBullet, has no table inside
  another table or a wall;

and either way within :data:`TIME_LIMIT_S` seconds. Anything else (another exception, a hang,
a wrongly accepted input) is a finding.
"""

from __future__ import annotations

import dataclasses
import math
import random
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
TREE_SEEDS = (
    sorted((REPO / "trees").glob("*.xml"))
    + sorted((REPO / "trees").glob("*.yaml"))
    + sorted((REPO / "tests" / "framework" / "data").glob("*.yaml"))
    + sorted((REPO / "tests" / "framework" / "data").glob("*.xml"))
)
WORLD_SEEDS = sorted((REPO / "sim_worlds").glob("*.yaml"))

#: A case taking longer than this is a hang.
TIME_LIMIT_S = 10.0

_CONTROL = [chr(c) for c in range(0, 32)] + ["\x7f", "\x85", "\ufeff", "\u2028", "\ufffe", "\udcff"]
_NUMBERS = [
    ".nan",
    ".inf",
    "-.inf",
    "nan",
    "inf",
    "1e400",
    "-1e400",
    "9" * 400,
    "-" + "9" * 60,
    "1e9",
    "-1e9",
    "0",
    "-0.0",
    "1e-320",
    "0x7fffffffffffffff",
    "1_000",
    "0o17",
    "1:30",
    "NaN",
    "Infinity",
    "&#1;",
]
_TAGS = [
    "!custom ",
    "!!int abc ",
    "!!python/object:os.system ",
    "!!binary ",
    "!!str ",
    "!!float ",
    "!!map ",
    "!!seq ",
    "!<tag:yaml.org,2002:int> ",
    "&a ",
    "*a ",
    "!!null ",
    "!!bool ",
]
_NUMBER_RE = re.compile(rb"-?\d+(?:\.\d+)?(?:e-?\d+)?")
_KEY_RE = re.compile(rb"(?m)^\s*-?\s*[A-Za-z_][A-Za-z_0-9]*:|[A-Za-z_][A-Za-z_0-9]*=\"[^\"]*\"")


@dataclass
class Mutant:
    """A mutated file: its bytes, the seed file and what was done to it."""

    data: bytes
    seed: Path
    edits: list[str]

    @property
    def suffix(self) -> str:
        return self.seed.suffix


def _pos(rng: random.Random, data: bytes) -> int:
    return rng.randrange(len(data) + 1) if data else 0


def _flip(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    if not data:
        return data, "flip (empty)"
    i = rng.randrange(len(data))
    b = rng.randrange(1, 256)
    return data[:i] + bytes([data[i] ^ b]) + data[i + 1 :], f"flip byte {i} ^ 0x{b:02x}"


def _truncate(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    i = _pos(rng, data)
    return data[:i], f"truncate at {i}"


def _control(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    i = _pos(rng, data)
    char = rng.choice(_CONTROL)
    return data[:i] + char.encode("utf-8", "surrogatepass") + data[i:], f"insert U+{ord(char):04X} at {i}"


def _nest(rng: random.Random, data: bytes, xml: bool) -> tuple[bytes, str]:
    depth = rng.choice([50, 99, 101, 160, 400, 600, 3000, 20000])
    if xml:
        at = data.find(b"<BehaviorTree")
        end = data.find(b">", at) + 1 if at >= 0 else _pos(rng, data)
        inner = b"<Sequence>" * depth + b"<AlwaysSuccess/>" + b"</Sequence>" * depth
        return data[:end] + inner + data[end:], f"nest {depth} Sequences"
    i = _pos(rng, data)
    if rng.random() < 0.5:
        inner = b"[" * depth + b"]" * depth
    else:
        inner = b"".join(b"\n" + b"  " * k + b"- Sequence:" for k in range(min(depth, 400))) + b"\n"
    return data[:i] + inner + data[i:], f"nest {depth} at {i}"


def _number(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    spans = [m.span() for m in _NUMBER_RE.finditer(data)]
    if not spans:
        return data, "number (none)"
    a, b = rng.choice(spans)
    new = rng.choice(_NUMBERS).encode()
    return data[:a] + new + data[b:], f"number {data[a:b]!r} -> {new!r}"


def _delete_key(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    spans = [m.span() for m in _KEY_RE.finditer(data)]
    if not spans:
        return data, "delete key (none)"
    a, b = rng.choice(spans)
    if data[a:b].rstrip().endswith(b":"):  # a YAML key: drop its whole line
        start = data.rfind(b"\n", 0, a) + 1
        end = data.find(b"\n", b)
        end = len(data) if end < 0 else end + 1
        return data[:start] + data[end:], f"delete line {data[start:end][:40]!r}"
    return data[:a] + data[b:], f"delete attribute {data[a:b][:40]!r}"


def _tag(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    colons = [m.end() for m in re.finditer(rb": ", data)]
    i = rng.choice(colons) if colons else _pos(rng, data)
    tag = rng.choice(_TAGS).encode()
    return data[:i] + tag + data[i:], f"insert tag {tag!r} at {i}"


def _lines(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    lines = data.split(b"\n")
    if len(lines) < 2:
        return data, "lines (one)"
    i = rng.randrange(len(lines))
    if rng.random() < 0.5:
        lines.insert(i, lines[rng.randrange(len(lines))])
        return b"\n".join(lines), f"duplicate a line at {i + 1}"
    del lines[i]
    return b"\n".join(lines), f"drop line {i + 1}"


def _encoding(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    text = data.decode("utf-8", "replace")
    choice = rng.choice(["utf-16-le", "utf-16", "utf-32", "latin-1-bytes"])
    if choice == "latin-1-bytes":
        i = _pos(rng, data)
        return data[:i] + bytes([rng.randrange(0x80, 0x100)]) + data[i:], f"insert a non-UTF-8 byte at {i}"
    return text.encode(choice), f"re-encode as {choice}"


def mutate(rng: random.Random, seed: Path, *, edits: int | None = None) -> Mutant:
    """One mutant of ``seed``: 1-3 random edits."""
    data = seed.read_bytes()
    xml = seed.suffix == ".xml"
    done = []
    ops: list[Callable[[random.Random, bytes], tuple[bytes, str]]] = [
        _flip,
        _truncate,
        _control,
        _number,
        _delete_key,
        _tag,
        _lines,
        _encoding,
        lambda r, d: _nest(r, d, xml),
    ]
    weights = [3, 1, 2, 3, 3, 2, 2, 1, 1]
    for _ in range(edits or rng.choice([1, 1, 2, 3])):
        op = rng.choices(ops, weights)[0]
        data, what = op(rng, data)
        done.append(what)
    return Mutant(data, seed, done)


# -------------------------------------------------------------------------------------- checking


class Finding(AssertionError):
    """Something an input did that it must not. ``kind``: ``traceback`` (an exception that is no
    UserError), ``message`` (a UserError that is not one line saying where), ``accepted`` (a bad
    input taken as good) or ``hang`` (over :data:`TIME_LIMIT_S`)."""

    def __init__(self, kind: str, detail: str) -> None:
        self.kind = kind
        super().__init__(f"{kind}: {detail}")


def _refusal(err: BaseException, names: tuple[str, ...], doing: str) -> Finding | None:
    from capermoma_bt.errors import UserError

    problem = clean_error(err, names)
    if problem is None:
        return None
    return Finding("message" if isinstance(err, UserError) else "traceback", f"{doing} raised {problem}")


def clean_error(err: BaseException, names: tuple[str, ...] = ()) -> str | None:
    """Why ``err`` is not a clean input error (``None``: it is a UserError of one-line messages,
    each starting with ``NAME:line:col: `` or ``NAME: `` for one of ``names`` when given)."""
    from capermoma_bt.errors import UserError, ValidationError

    if not isinstance(err, UserError):
        return f"{type(err).__name__}: {err}"
    lines = err.errors if isinstance(err, ValidationError) and err.errors else [str(err)]
    for line in lines:
        if "\n" in line or not line.strip():
            return f"not one line: {line!r}"
        if names and not any(re.match(re.escape(n) + r"(?::\d+:\d+)?: \S", line) for n in names):
            return f"does not start with where ({' or '.join(names)}): {line!r}"
    return None


def _names(path: Path) -> tuple[str, ...]:
    from capermoma_bt.sim.world_file import _display_path

    return (str(path), _display_path(path))


class TreeOracle:
    """Loads, validates, builds and converts trees, with one shared catalogue and skill context."""

    def __init__(self) -> None:
        from capermoma_bt.framework.registry import load_plugins
        from capermoma_bt.testing import standin_context

        plugins = load_plugins()
        self.catalog, self.skills = plugins.catalog(), plugins.skill_classes()
        self.context, _ = standin_context(seed=0)
        self.context.params["target_label"] = "apple"
        for seed in TREE_SEEDS:  # warm up the skills' shared services (kinematics, maps) once
            try:
                self.check_file(seed)
            except Exception:  # noqa: BLE001 - a seed that is bad on purpose
                pass

    def check_file(self, path: Path, out_dir: Path | None = None) -> str:
        """Load ``path``; return ``"refused"`` or ``"accepted"``; raise on a finding (AssertionError)."""
        from capermoma_bt.framework.builder import build_tree
        from capermoma_bt.framework.treefile import load_tree, save_tree
        from capermoma_bt.framework.validate import validate

        try:
            doc = load_tree(path)
            diagnostics = validate(doc, self.catalog, [])
        except Exception as err:  # noqa: BLE001 - the property is about every exception
            finding = _refusal(err, _names(path), "loading")
            if finding:
                raise finding from err
            return "refused"
        for d in diagnostics:
            if "\n" in str(d):
                raise Finding("message", f"a diagnostic of several lines: {str(d)!r}")
        if diagnostics:
            return "refused"
        try:
            build_tree(doc, self.catalog, self.skills, self.context)
        except Exception as err:  # noqa: BLE001
            from capermoma_bt.errors import UserError

            kind = "accepted" if isinstance(err, UserError) else "traceback"
            raise Finding(kind, f"validated, but building raised {type(err).__name__}: {err}") from err
        if out_dir is not None:  # a sound tree converts to the other format and back, or fails cleanly
            other = out_dir / ("converted.yaml" if path.suffix == ".xml" else "converted.xml")
            try:
                save_tree(doc, other)
                back = load_tree(other)
            except Exception as err:  # noqa: BLE001
                finding = _refusal(err, (str(path),), "converting")
                if finding:
                    raise finding from err
                if str(other) in str(err):
                    raise Finding("message", f"converting blames the output file: {err}") from err
                return "accepted"
            if back != doc:
                raise Finding("traceback", "converted, the tree loads back different")
        return "accepted"


def _numbers(value: Any, where: str = "spec"):
    """Every float/int in a world spec's dataclasses, with where it is."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return
    if isinstance(value, (int, float)):
        yield where, value
    elif dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            yield from _numbers(getattr(value, f.name), f"{where}.{f.name}")
    elif isinstance(value, dict) or hasattr(value, "items"):
        for k, v in value.items():
            yield from _numbers(v, f"{where}[{k}]")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            yield from _numbers(v, f"{where}[{i}]")


class WorldOracle:
    """Loads worlds; an accepted one must resolve, hold finite numbers and build without overlaps."""

    def __init__(self) -> None:
        import pybullet

        self.p = pybullet
        self.client = pybullet.connect(pybullet.DIRECT)

    def close(self) -> None:
        self.p.disconnect(self.client)

    def check_file(self, path: Path) -> str:
        from capermoma_bt.sim.layout import resolve_world
        from capermoma_bt.sim.world_build import build_world
        from capermoma_bt.sim.world_file import load_world

        try:
            spec = load_world(path)
        except Exception as err:  # noqa: BLE001
            finding = _refusal(err, _names(path), "loading")
            if finding:
                raise finding from err
            return "refused"
        for where, number in _numbers(spec):
            if not math.isfinite(number) or abs(number) > 1e4:
                raise Finding("accepted", f"{where} = {number}")
        try:
            resolved = [resolve_world(spec, pose=k) for k in range(len(spec.target.poses))]
            resolve_world(spec, pose=0, seed=1)
        except Exception as err:  # noqa: BLE001
            raise Finding("accepted", f"resolving raised {type(err).__name__}: {err}") from err
        p, c = self.p, self.client
        p.resetSimulation(physicsClientId=c)
        built = build_world(p, c, resolved[0])
        xmin, ymin, xmax, ymax = spec.bounds()
        if not (xmin < spec.start[0] < xmax and ymin < spec.start[1] < ymax):
            raise Finding("accepted", f"a start {spec.start[:2]} outside the walls")
        tables = list(built.tables.items())
        for i, (name, body) in enumerate(tables):
            for other_name, other in tables[i + 1 :]:
                if (
                    p.getClosestPoints(body, other, 0.0, physicsClientId=c)
                    and min(cp[8] for cp in p.getClosestPoints(body, other, 0.0, physicsClientId=c)) < -2e-3
                ):
                    raise Finding("accepted", f"tables '{name}' and '{other_name}' inside each other")
            for wall in built.walls:
                points = p.getClosestPoints(body, wall, 0.0, physicsClientId=c)
                if points and min(cp[8] for cp in points) < -2e-3:
                    raise Finding("accepted", f"table '{name}' inside a wall")
        return "accepted"


def timed(check: Callable[[], str]) -> tuple[str, float]:
    """Run ``check``; its verdict and seconds; a :class:`Finding` when it took longer than the limit."""
    t0 = time.perf_counter()
    verdict = check()
    seconds = time.perf_counter() - t0
    if seconds > TIME_LIMIT_S:
        raise Finding("hang", f"took {seconds:.1f} s (more than {TIME_LIMIT_S:g} s)")
    return verdict, seconds
