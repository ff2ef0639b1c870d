"""How a node class declares itself (kind, ports, children, stage) and the catalogue entry made of it."""

from __future__ import annotations

from typing import Any, ClassVar

from capermoma_bt.framework.catalog import NodeSpec, PortSpec, first_doc_line
from capermoma_bt.framework.port_docs import doc_ports


class NodeDeclaration:
    """What a node class declares about itself, and the :class:`NodeSpec` made of it: one way for skills
    (:class:`~capermoma_bt.framework.skill.Skill`) and for the framework's own node types
    (:class:`~capermoma_bt.framework.nodetype.TreeNode`) alike.

    Class attributes:
        kind: ``"Control"``, ``"Decorator"``, ``"Action"`` or ``"Condition"``.
        ports: the declared ports; a class whose docstring has a ``Ports:`` section gets them from it
            (:mod:`~capermoma_bt.framework.port_docs`) and sets no ``ports`` of its own.
        shared_ports: the shared port templates (``capermoma_bt.skilllib.ports``) its ``Ports:``
            section names with the type ``shared``.
        min_children / max_children: how many children it takes (``None``: no upper bound).
        children_help: what the children are and what to do about a wrong number of them, for the
            validator's message, when the count alone does not say (``None``: the count says it).
        stage: the experiment stage the node's time counts for (skills declare one), or ``None``.
    """

    kind: ClassVar[str] = "Action"
    ports: ClassVar[tuple[PortSpec, ...]] = ()
    shared_ports: ClassVar[tuple[Any, ...]] = ()
    min_children: ClassVar[int] = 0
    max_children: ClassVar[int | None] = 0
    children_help: ClassVar[tuple[str, str] | None] = None
    stage: ClassVar[str | None] = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        declared = doc_ports(cls)
        if declared is None:
            return
        if "ports" in cls.__dict__:
            raise TypeError(f"{cls.__qualname__} declares ports twice: in its docstring and in 'ports'; keep one")
        cls.ports = declared

    @classmethod
    def all_ports(cls) -> dict[str, PortSpec]:
        return {p.name: p for p in cls.ports}

    @classmethod
    def description(cls) -> str:
        """The first line of the class's docstring."""
        return first_doc_line(cls)

    @classmethod
    def spec(cls, node_id: str | None = None, *, distribution: str = "", version: str = "") -> NodeSpec:
        """The node type this class provides under ``node_id`` (default: the class name)."""
        return NodeSpec(
            id=node_id or cls.__name__,
            kind=cls.kind,
            ports=cls.all_ports(),
            min_children=cls.min_children,
            max_children=cls.max_children,
            children_help=cls.children_help,
            description=cls.description(),
            distribution=distribution,
            version=version,
            stage=cls.stage,
            cls=cls,
        )

    @classmethod
    def check_ports(cls, node_id: str, *, reserved_names: bool = False) -> None:
        """Raise ``TypeError`` for a declared port that is no port, is declared twice, or has a reserved
        name (``name``, ``ID``, ``_...``; only SubTree, ``reserved_names``, may use them)."""
        names: set[str] = set()
        for port in cls.ports:
            if not isinstance(port, PortSpec):
                raise TypeError(f"'{node_id}' declares {port!r} as a port; use InputPort/OutputPort/InOutPort")
            if port.name in names:
                raise TypeError(f"'{node_id}' declares port '{port.name}' twice")
            if not reserved_names and (port.name in ("name", "ID") or port.name.startswith("_")):
                raise TypeError(f"'{node_id}' declares reserved port name '{port.name}'")
            names.add(port.name)
