"""Ports: how a node declares what it reads and writes, and the blackboard store they bind to.

A port is declared with :func:`InputPort`, :func:`OutputPort` or :func:`InOutPort` (a
:class:`~capermoma_bt.framework.catalog.PortSpec`); in a tree it is bound to a blackboard key
(:class:`KeyRef`, written ``{key}``) or a literal (:class:`Constant`). :class:`Ports` reads and
writes a node's ports on the :class:`TreeBlackboard`, converting values to the declared types.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from capermoma_bt.framework.catalog import CONVERTERS, PortSpec, convert_literal, type_name

#: The input port every skill has: a sim-time budget in seconds (0: none).
BUDGET_PORT = "budget_s"
#: Root blackboard key holding the latest failure ``{"node": path, "reason": text}``.
LAST_FAILURE_KEY = "/_last_failure"

#: The default of a read that has no default (a missing value raises).
MISSING: Any = object()


class PortError(RuntimeError):
    """A port read or write that cannot be carried out (unset input, wrong type, undeclared port).

    Raised inside a tick, it fails the node like any other exception, with this message as reason.
    """


# ------------------------------------------------------------------------------------------------
# declaring ports
# ------------------------------------------------------------------------------------------------


def InputPort(
    name: str,
    type: Any = str,
    default: Any = None,
    description: str = "",  # noqa: N802
    required: bool | None = None,
) -> PortSpec:
    """An input port: read with ``self.read(name)``.

    Args:
        name: the attribute name in tree files.
        type: the value type (``float``, ``int``, ``bool``, ``str``, ``list[float]``, ``list[str]``
            have literal forms; any other type must come through the blackboard as ``{key}``).
        default: used when the tree file does not set the port (``None``: no default).
        description: one line, shown by ``capermoma plugins list`` and in Groot2.
        required: whether the tree file must set it; by default, when there is no default.
    """
    return PortSpec(
        name=name,
        direction="input",
        type=type,
        default=default,
        required=(default is None) if required is None else required,
        description=description,
    )


def OutputPort(name: str, type: Any = object, description: str = "") -> PortSpec:  # noqa: N802
    """An output port: written with ``self.write(name, value)`` to the key the tree file names."""
    return PortSpec(name=name, direction="output", type=type, default=None, required=False, description=description)


def InOutPort(
    name: str,
    type: Any = object,
    description: str = "",  # noqa: N802
    required: bool = False,
) -> PortSpec:
    """A port both read and written (it must name a blackboard key)."""
    return PortSpec(name=name, direction="inout", type=type, default=None, required=required, description=description)


# ------------------------------------------------------------------------------------------------
# the store and the bindings of ports to it
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class KeyRef:
    """A port bound to a blackboard entry (absolute key)."""

    key: str


@dataclass(frozen=True)
class Constant:
    """A port bound to a literal of the tree file, already converted to the port's type."""

    value: Any


Binding = KeyRef | Constant


@dataclass(frozen=True)
class WriteRecord:
    """One write to the blackboard, for the tick log."""

    key: str
    value: Any
    node: str | None
    port: str | None


class TreeBlackboard:
    """The blackboard of one built tree: absolute keys to values, and a record of writes."""

    def __init__(self) -> None:
        self._values: dict[str, Any] = {}
        self._writes: list[WriteRecord] = []
        self._versions: dict[str, int] = {}

    def get(self, key: str, default: Any = MISSING) -> Any:
        if key in self._values:
            return self._values[key]
        if default is MISSING:
            raise KeyError(key)
        return default

    def set(
        self, key: str, value: Any, *, node: str | None = None, port: str | None = None, record: bool = True
    ) -> None:
        """Write ``key``; ``record=False`` for values seeded while the tree is built."""
        self._values[key] = value
        self._versions[key] = self._versions.get(key, 0) + 1
        if record:
            self._writes.append(WriteRecord(key, value, node, port))

    def unset(self, key: str) -> bool:
        """Remove ``key`` (BT.CPP's UnsetBlackboard); whether it was there."""
        self._versions[key] = self._versions.get(key, 0) + 1
        return self._values.pop(key, MISSING) is not MISSING

    def version(self, key: str) -> int | None:
        """How many times ``key`` was written (BT.CPP's entry sequence id); ``None`` when it holds nothing."""
        return self._versions.get(key, 0) if key in self._values else None

    def __contains__(self, key: object) -> bool:
        return key in self._values

    def keys(self) -> list[str]:
        return list(self._values)

    def items(self) -> list[tuple[str, Any]]:
        return list(self._values.items())

    def drain_writes(self) -> list[WriteRecord]:
        """The writes since the last call (the runner calls this once per tick)."""
        writes, self._writes = self._writes, []
        return writes

    @staticmethod
    def resolve(key: str) -> str:
        """A user-given key as an absolute key: ``target`` and ``/target`` are both the root's."""
        return key if key.startswith("/") else "/" + key


def _coerce(value: Any, spec: PortSpec, where: str) -> Any:
    """A value read from the blackboard, in the port's type where that is cheap to ensure.

    Strings are converted when the port's type has a literal form (BT.CPP stores what
    ``SetBlackboard`` writes as a string and converts on read); ``int`` passes as ``float``;
    any other mismatch with a plain class is an error. Generic and unknown types pass as they are.
    """
    tname = spec.type_name
    if tname in ("any", "object"):
        return value
    if isinstance(value, str) and tname not in ("str", "any") and tname in CONVERTERS:
        try:
            return convert_literal(value, spec.type)
        except ValueError as err:
            raise PortError(f"port '{spec.name}' ({where}): {err}") from None
    tp = spec.type
    if isinstance(tp, type) and tp is not object and not getattr(tp, "__args__", None):
        if tp is float and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        if not isinstance(value, tp):
            raise PortError(f"port '{spec.name}' wants a {type_name(tp)} but {where} holds a {type(value).__name__}")
    return value


class Ports:
    """The ports of one node instance, bound to the tree's blackboard."""

    def __init__(
        self, specs: Mapping[str, PortSpec], bindings: Mapping[str, Binding], blackboard: TreeBlackboard, node_path: str
    ) -> None:
        self.specs = dict(specs)
        self.bindings = dict(bindings)
        self.blackboard = blackboard
        self.node_path = node_path

    def _spec(self, name: str, directions: tuple[str, ...]) -> PortSpec:
        spec = self.specs.get(name)
        if spec is None:
            raise PortError(f"no port '{name}' is declared (declared: {', '.join(self.specs) or 'none'})")
        if spec.direction not in directions:
            raise PortError(f"port '{name}' is an {spec.direction} port")
        return spec

    def is_set(self, name: str) -> bool:
        """Whether reading ``name`` would give a value from the tree file or the blackboard."""
        spec = self._spec(name, ("input", "inout", "output"))
        binding = self.bindings.get(name)
        if isinstance(binding, Constant):
            return True
        if isinstance(binding, KeyRef):
            return binding.key in self.blackboard
        return spec.default is not None

    def key_of(self, name: str) -> str | None:
        """The blackboard key a port is bound to, or ``None`` (literal or unset)."""
        binding = self.bindings.get(name)
        return binding.key if isinstance(binding, KeyRef) else None

    def read(self, name: str, default: Any = MISSING) -> Any:
        spec = self._spec(name, ("input", "inout"))
        binding = self.bindings.get(name)
        if isinstance(binding, Constant):
            return binding.value
        if isinstance(binding, KeyRef):
            if binding.key in self.blackboard:
                return _coerce(self.blackboard.get(binding.key), spec, f"blackboard key '{binding.key}'")
            if default is not MISSING:
                return default
            raise PortError(f"input port '{name}' reads blackboard key '{binding.key}', which holds no value yet")
        if default is not MISSING:
            return default
        if spec.default is not None:
            value = spec.default
            if isinstance(value, str) and spec.type_name not in ("str", "any"):
                value = convert_literal(value, spec.type)
            return value
        raise PortError(f"input port '{name}' is not set in the tree file and has no default")

    def write(self, name: str, value: Any) -> str | None:
        """Write an output port; returns the key written, ``None`` when the tree file left it unbound."""
        self._spec(name, ("output", "inout"))
        binding = self.bindings.get(name)
        if isinstance(binding, KeyRef):
            self.blackboard.set(binding.key, value, node=self.node_path, port=name)
            return binding.key
        # An unbound output: nobody reads it. Keep a record for the tick log all the same.
        self.blackboard._writes.append(WriteRecord("", value, self.node_path, name))  # noqa: SLF001
        return None
