"""The node types the framework itself provides: control nodes, decorators, leaf utilities, SubTree.

These are specifications only (kind, how many children, ports); the runtime implements their
behaviour. Names and ports follow BehaviorTree.CPP v4, so a tree written for BT.CPP (or edited in
Groot2) loads unchanged; ``RecoveryNode`` follows Nav2. docs/tree-files.md describes what each one
does, and where BT.CPP and py_trees differ.
"""

from __future__ import annotations

from capermoma_bt.framework.catalog import NodeCatalog, NodeSpec, PortSpec


def _ports(*ports: PortSpec) -> dict[str, PortSpec]:
    return {p.name: p for p in ports}


def _composite(node_id: str, description: str, *ports: PortSpec) -> NodeSpec:
    return NodeSpec(id=node_id, kind="Control", ports=_ports(*ports), min_children=1, max_children=None,
                    description=description)


def _decorator(node_id: str, description: str, *ports: PortSpec) -> NodeSpec:
    return NodeSpec(id=node_id, kind="Decorator", ports=_ports(*ports), min_children=1, max_children=1,
                    description=description)


def _leaf(node_id: str, kind: str, description: str, *ports: PortSpec) -> NodeSpec:
    return NodeSpec(id=node_id, kind=kind, ports=_ports(*ports), min_children=0, max_children=0,
                    description=description)


#: Every built-in node type, in the order the documentation lists them.
CONTROL_NODES: tuple[NodeSpec, ...] = (
    _composite("Sequence",
               "Tick children in order; remembers a RUNNING child and resumes there; "
               "any FAILURE restarts from the first child next time."),
    _composite("ReactiveSequence",
               "Tick children in order from the first one on every tick; a FAILURE or RUNNING "
               "stops the pass and halts the children after it."),
    _composite("SequenceWithMemory",
               "Like Sequence, but after a FAILURE it resumes at the failed child instead of the first."),
    _composite("Fallback",
               "Try children in order until one succeeds; remembers a RUNNING child and resumes there."),
    _composite("ReactiveFallback",
               "Try children in order from the first one on every tick; a SUCCESS or RUNNING "
               "stops the pass and halts the children after it."),
    _composite("Parallel",
               "Tick all children every tick; SUCCESS once success_count succeeded, FAILURE once "
               "failure_count failed (or success_count can no longer be reached).",
               PortSpec("success_count", "input", int, default=-1,
                        description="children that must succeed; -1 means all of them"),
               PortSpec("failure_count", "input", int, default=1,
                        description="children that must fail for the Parallel to fail; -1 means all")),
    _decorator("RetryUntilSuccessful",
               "Run the child again after each FAILURE, up to num_attempts attempts in all.",
               PortSpec("num_attempts", "input", int, required=True,
                        description="attempts in all (the first one included); -1 means forever")),
    _decorator("Repeat",
               "Run the child num_cycles times while it succeeds; a FAILURE stops and fails.",
               PortSpec("num_cycles", "input", int, required=True,
                        description="successful runs needed; -1 means forever")),
    _decorator("Timeout",
               "Halt the child and fail when it is still RUNNING msec milliseconds of sim time after it started.",
               PortSpec("msec", "input", int, required=True,
                        description="time limit in milliseconds of simulated time")),
    _decorator("Delay",
               "Wait delay_msec milliseconds of sim time (RUNNING), then tick the child and return its status.",
               PortSpec("delay_msec", "input", int, required=True,
                        description="delay in milliseconds of simulated time before the child starts")),
    _decorator("Inverter", "SUCCESS becomes FAILURE and FAILURE becomes SUCCESS; RUNNING passes through."),
    _decorator("ForceSuccess", "Return SUCCESS whenever the child finishes; RUNNING passes through."),
    _decorator("ForceFailure", "Return FAILURE whenever the child finishes; RUNNING passes through."),
    _decorator("KeepRunningUntilFailure",
               "Return RUNNING while the child succeeds (restarting it); FAILURE when it fails."),
    _leaf("AlwaysSuccess", "Action", "Return SUCCESS."),
    _leaf("AlwaysFailure", "Action", "Return FAILURE."),
    _leaf("SetBlackboard", "Action",
          "Write value to the blackboard entry output_key and return SUCCESS.",
          PortSpec("value", "input", str, required=True,
                   description="the value to write: a literal or a {key} to copy"),
          PortSpec("output_key", "output", str, required=True,
                   description="the entry to write, as {key} (a bare key name is accepted, as in BT.CPP)")),
    NodeSpec(id="RecoveryNode", kind="Control",
             ports=_ports(PortSpec("number_of_retries", "input", int, default=1,
                                   description="how many times the recovery (second child) may run")),
             min_children=2, max_children=2,
             description="Nav2: run the first child; on FAILURE run the second (the recovery) and, "
                         "if it succeeds, the first again, at most number_of_retries times."),
    NodeSpec(id="UtilitySelector", kind="Control",
             ports=_ports(PortSpec("hysteresis", "input", float, default=0.1,
                                   description="how much better another child must score to halt the running one"),
                          PortSpec("min_utility", "input", float, default=0.0,
                                   description="children scoring this or less are not run (unscored ones score this)")),
             min_children=1, max_children=None,
             description="Every tick, run the child with the highest utility (its skill's utility()); "
                         "SUCCESS when the chosen child succeeds, FAILURE when none is worth running."),
    NodeSpec(id="SubTree", kind="SubTree",
             ports=_ports(PortSpec("ID", "input", str, required=True,
                                   description="the BehaviorTree to include"),
                          PortSpec("_autoremap", "input", bool, default=False,
                                   description="map every key of the subtree to the same-named key here")),
             min_children=0, max_children=0,
             description="Include another BehaviorTree of the file, with its own blackboard scope; "
                         "every other attribute remaps one of its keys."),
)

#: IDs of the node types above.
CONTROL_NODE_IDS: frozenset[str] = frozenset(spec.id for spec in CONTROL_NODES)

#: Node types that BehaviorTree.CPP v4 (and so Groot2) knows without a TreeNodesModel entry.
#: ``RecoveryNode`` is Nav2's and ``UtilitySelector`` ours, so an exported TreeNodesModel must describe them.
BTCPP_BUILTIN_IDS: frozenset[str] = CONTROL_NODE_IDS - {"RecoveryNode", "UtilitySelector"}

#: The ports a SubTree element has besides its remappings.
SUBTREE_RESERVED_ATTRS: frozenset[str] = frozenset({"ID", "_autoremap"})


def control_catalog() -> NodeCatalog:
    """A catalogue of the built-in node types only (no skills)."""
    return NodeCatalog(CONTROL_NODES)
