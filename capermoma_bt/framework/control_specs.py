"""The built-in node types as catalogue entries: derived from the node classes, never written twice.

Each built-in class declares its own kind, children and ports (:mod:`capermoma_bt.framework.nodes`);
this module only turns that registration into :class:`~capermoma_bt.framework.catalog.NodeSpec`\\ s for
code that needs the framework's catalogue without loading plugins (the tree viewer, tests).
"""

from __future__ import annotations

from capermoma_bt.framework.catalog import NodeCatalog, NodeSpec
from capermoma_bt.framework.nodes import BUILTIN_NODES, NOT_IN_BTCPP
from capermoma_bt.framework.registry import builtin_registry


def _specs() -> tuple[NodeSpec, ...]:
    registry = builtin_registry()
    return tuple(
        claims[0].obj.spec(name, distribution=claims[0].distribution, version=claims[0].version)
        for name, claims in registry.claims.items()
    )


#: Every built-in node type, in the order the documentation lists them.
CONTROL_NODES: tuple[NodeSpec, ...] = _specs()

#: IDs of the node types above.
CONTROL_NODE_IDS: frozenset[str] = frozenset(BUILTIN_NODES)

#: Node types that BehaviorTree.CPP v4 (and so Groot2) knows without a TreeNodesModel entry.
#: ``RecoveryNode`` is Nav2's and ``UtilitySelector`` ours, so an exported TreeNodesModel must describe them.
BTCPP_BUILTIN_IDS: frozenset[str] = CONTROL_NODE_IDS - NOT_IN_BTCPP

#: The ports a SubTree element has besides its remappings.
SUBTREE_RESERVED_ATTRS: frozenset[str] = frozenset({"ID", "_autoremap"})


def control_catalog() -> NodeCatalog:
    """A catalogue of the built-in node types only (no plugins)."""
    return NodeCatalog(CONTROL_NODES)
