"""Skills: the leaves of a tree, written by plugin authors, and the ports they talk through.

A skill author writes a small class::

    class Explore(Skill):
        \"\"\"Explore until the target is seen.\"\"\"          # first line = description
        ports = (InputPort("target_label", str, description="label to find"),
                 InputPort("min_score", float, default=0.6, description="lowest detection score"),
                 OutputPort("target_point", object, description="first 3-D estimate"))

        def setup(self, context): ...        # once, when the tree is built: robot, clock, rng, services
        def start(self): ...                 # first tick of each run (py_trees ``initialise``)
        def step(self) -> Status: ...        # every tick (py_trees ``update``)
        def stop(self, new_status): ...      # finished or halted (py_trees ``terminate``)

and registers it under an entry point of the group ``capermoma_bt.skills``.

How this relates to py_trees 2.6
--------------------------------
The tree is a py_trees tree: every skill runs inside a :class:`SkillNode`, a plain
``py_trees.behaviour.Behaviour`` whose ``initialise``/``update``/``terminate`` call the skill's
``start``/``step``/``stop``. The skill is *held* by the behaviour rather than *being* one because
``Behaviour`` already owns ``setup(**kwargs)``, ``stop(new_status)``, ``name`` and ``status`` with
meanings the framework relies on; a skill author's ``stop()`` must not replace py_trees' ``stop()``.

``py_trees.ports.PortsMixin`` was read and not used, for these reasons:

* it stores port data in ``py_trees.blackboard.Blackboard``, whose storage is a class attribute
  shared by every tree in the process (two trials, or two tests, in one process would see each
  other's keys), where this project allows no globals;
* it registers every concrete class by class name in a process-wide registry and warns on clashes,
  where our node IDs come from entry-point names (two plugins may both have a class ``Grasp``);
* it refuses ``None`` values (``NotImplementedError``) and type-checks only plain types and ``list``;
* it encodes literal values as ``__const_`` keys on the blackboard.

What we keep from it is the idea and the vocabulary: typed ports with defaults and descriptions,
remapping of a port to a blackboard key at build time, and literals converted to the port's type
once, when the tree is built (with :func:`capermoma_bt.framework.catalog.convert_literal`, the same
conversion the validator checks). The store is :class:`TreeBlackboard`, one per built tree; keys are
absolute names (``/key`` at the root, ``/Path/To/SubTree/key`` inside a SubTree's scope), as
py_trees' own blackboard names keys.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Iterable
from typing import Any, ClassVar

import py_trees
from py_trees.common import Status

from capermoma_bt.framework.catalog import PortSpec
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.framework.declaration import NodeDeclaration
from capermoma_bt.framework.events import EventSink, summarize_value
from capermoma_bt.framework.ports import (
    BUDGET_PORT,
    LAST_FAILURE_KEY,
    MISSING,
    Constant,
    InOutPort,
    InputPort,
    KeyRef,
    OutputPort,
    PortError,
    Ports,
    TreeBlackboard,
)

#: The names skills and the framework take from here (ports and events live in their own modules).
__all__ = [
    "Status",
    "Skill",
    "InputPort",
    "OutputPort",
    "InOutPort",
    "PortError",
    "SkillNode",
    "TreeBlackboard",
    "KeyRef",
    "Constant",
    "Ports",
    "EventSink",
    "summarize_value",
    "check_skill_class",
    "BUDGET_PORT",
    "LAST_FAILURE_KEY",
]


# ------------------------------------------------------------------------------------------------
# the skill base class
# ------------------------------------------------------------------------------------------------


class Skill(NodeDeclaration):
    """Base class of every skill (a leaf of the tree). See the module docstring for the pattern.

    Class attributes a subclass may set:
        ports: the declared ports (:func:`InputPort`, :func:`OutputPort`, :func:`InOutPort`), or
            instead a ``Ports:`` section in the class docstring (:mod:`~capermoma_bt.framework.port_docs`).
        kind: ``"Action"`` (default) or ``"Condition"`` (a condition never returns RUNNING).
        budget_s: default of the ``budget_s`` input port every skill has: after this much sim time
            in one run, the skill fails with reason ``timeout`` (0: no budget).
        stage: the experiment stage the skill's time counts for (the catalogue's ``stage``).

    Attributes available once the tree is built:
        name: the instance name (the tree file's ``name``, else the node ID).
        path: where the node sits in the tree (``Root/Patrol/MoveBase``), as the tick log names it.
        context: the :class:`~capermoma_bt.framework.context.SkillContext` given to :meth:`setup`.
    """

    ports: ClassVar[tuple[PortSpec, ...]] = ()
    kind: ClassVar[str] = "Action"
    budget_s: ClassVar[float] = 0.0
    #: the experiment stage this skill's time counts for (``exploration``, ``mapping``, ``placement``,
    #: ``navigation``, ``grasp``, ``place``), shown in the catalogue; ``None``: none
    stage: ClassVar[str | None] = None

    def __init__(self) -> None:
        self.name: str = type(self).__name__
        self.path: str = self.name
        self.context: SkillContext | None = None
        self._ports: Ports | None = None
        self._events: EventSink | None = None
        self._started_at: float | None = None
        self.failure_reason: str | None = None

    # ---- declaration ------------------------------------------------------------------------
    @classmethod
    def all_ports(cls) -> dict[str, PortSpec]:
        """The declared ports plus ``budget_s``."""
        out = {p.name: p for p in cls.ports}
        if BUDGET_PORT not in out:
            out[BUDGET_PORT] = InputPort(
                BUDGET_PORT,
                float,
                default=float(cls.budget_s),
                description="sim-time budget in seconds; the skill fails with "
                "'timeout' when it runs longer (0: no budget)",
            )
        return out

    # ---- the life cycle a skill author fills in --------------------------------------------------
    def setup(self, context: SkillContext) -> None:
        """Once, when the tree is built: keep what you need from ``context`` (already in ``self.context``)."""

    def start(self) -> None:
        """On the first tick of each run (after SUCCESS, FAILURE or a halt, the next tick starts anew)."""

    def step(self) -> Status:
        """Every tick while running: do a little, return RUNNING, SUCCESS or FAILURE."""
        raise NotImplementedError(f"{type(self).__name__}.step() is not written")

    def stop(self, new_status: Status) -> None:
        """When the run ends: ``new_status`` is SUCCESS or FAILURE, or INVALID when halted while RUNNING."""

    def utility(self) -> float | None:
        """How worthwhile running this skill is right now, for a ``UtilitySelector`` above it.

        Called every tick whether or not the skill is running (after :meth:`setup`, perhaps before any
        :meth:`start`); it must be cheap and have no side effects. ``None`` (the default): not scored.
        Scores are usually in [0, 1].
        """
        return None

    # ---- helpers for skill authors --------------------------------------------------------------
    def read(self, port: str, default: Any = MISSING) -> Any:
        """The value of an input port (literal, blackboard entry or declared default).

        Raises :class:`PortError` (which fails the node) when there is none and no ``default`` is given.
        """
        return self._bound_ports().read(port, default)

    def write(self, port: str, value: Any) -> None:
        """Write an output port to the blackboard entry the tree file names."""
        self._bound_ports().write(port, value)

    def is_set(self, port: str) -> bool:
        """Whether :meth:`read` would find a value."""
        return self._bound_ports().is_set(port)

    def fail(self, reason: str) -> Status:
        """Record why this skill failed (blackboard, tick log, terminal view) and return FAILURE."""
        self._record_failure(reason)
        return Status.FAILURE

    def _record_failure(self, reason: str, exception: str | None = None) -> None:
        self.failure_reason = reason
        if self._events is not None:
            self._events.failure(self.path, reason, exception=exception, sim_time=self._now_or_none())
        if self._ports is not None:
            self._ports.blackboard.set(
                LAST_FAILURE_KEY, {"node": self.path, "reason": reason}, node=self.path, port=None
            )

    def log(self, message: str) -> None:
        """A message for people (terminal view and tick log)."""
        if self._events is not None:
            self._events.message(self.path, message)
        if self.context is not None:
            self.context.log(f"{self.path}: {message}")

    def now(self) -> float:
        """Sim time, seconds."""
        return self._context().clock.now()

    def elapsed(self) -> float:
        """Sim seconds since this run of the skill started."""
        return self.now() - (self._started_at if self._started_at is not None else self.now())

    @property
    def robot(self) -> Any:
        return self._context().robot

    @property
    def rng(self) -> Any:
        return self._context().rng

    @property
    def services(self) -> dict[str, Any]:
        return self._context().services

    # ---- plumbing ---------------------------------------------------------------------------------
    def _context(self) -> SkillContext:
        if self.context is None:
            raise RuntimeError(f"{type(self).__name__}: no context yet (the tree is not built)")
        return self.context

    def _bound_ports(self) -> Ports:
        if self._ports is None:
            raise RuntimeError(f"{type(self).__name__}: ports are not bound (the tree is not built)")
        return self._ports

    def _now_or_none(self) -> float | None:
        try:
            return self.now()
        except Exception:  # noqa: BLE001 - only for annotating a record
            return None

    def bind(self, *, name: str, path: str, ports: Ports, events: EventSink, context: SkillContext) -> None:
        """Called by the builder before :meth:`setup`; skill authors do not call it."""
        self.name, self.path = name, path
        self._ports, self._events, self.context = ports, events, context


def check_skill_class(obj: Any, node_id: str) -> None:
    """Raise ``TypeError`` with a reason when ``obj`` cannot serve as skill ``node_id``."""
    if not (isinstance(obj, type) and issubclass(obj, Skill)):
        raise TypeError(f"'{node_id}' is {obj!r}, not a subclass of capermoma_bt.framework.skill.Skill")
    if obj.step is Skill.step:
        raise TypeError(f"'{node_id}' ({obj.__qualname__}) does not define step()")
    if obj.kind not in ("Action", "Condition"):
        raise TypeError(f"'{node_id}' has kind {obj.kind!r}; a skill is an 'Action' or a 'Condition'")
    obj.check_ports(node_id)


# ------------------------------------------------------------------------------------------------
# the py_trees behaviour that runs a skill
# ------------------------------------------------------------------------------------------------


class SkillNode(py_trees.behaviour.Behaviour):
    """A py_trees leaf that runs a :class:`Skill`: ``initialise`` -> ``start``, ``update`` -> ``step``,
    ``terminate`` -> ``stop``.

    An exception raised by the skill fails this node (status FAILURE, reason and traceback recorded),
    never the program, so a Fallback above can act. The wall time spent inside the skill's code is
    measured with ``time.perf_counter`` and reported as compute time.
    """

    def __init__(self, name: str, skill: Skill, events: EventSink) -> None:
        super().__init__(name=name)
        self.skill = skill
        self.events = events
        self._start_failed = False

    # The skill's own path (node names need not be unique; paths are).
    @property
    def path(self) -> str:
        return self.skill.path

    def _call(self, method: str, *args: Any) -> tuple[bool, Any]:
        t0 = time.perf_counter()
        try:
            return True, getattr(self.skill, method)(*args)
        except Exception as exc:  # noqa: BLE001 - a skill's bug fails its node, not the program
            reason = f"{method}() raised {type(exc).__name__}: {exc}" if not isinstance(exc, PortError) else str(exc)
            self.feedback_message = reason
            self.skill._record_failure(  # noqa: SLF001
                reason, exception=None if isinstance(exc, PortError) else traceback.format_exc()
            )
            return False, None
        finally:
            self.events.add_compute(self.path, time.perf_counter() - t0)

    def initialise(self) -> None:
        self.skill.failure_reason = None
        self.feedback_message = ""
        self.skill._started_at = self.skill._now_or_none()  # noqa: SLF001
        ok, _ = self._call("start")
        self._start_failed = not ok

    def update(self) -> Status:
        if self._start_failed:
            return Status.FAILURE
        try:
            budget = float(self.skill.read(BUDGET_PORT))
        except Exception as exc:  # noqa: BLE001
            return self.skill.fail(f"budget_s: {exc}")
        if budget > 0 and self.skill.elapsed() >= budget - 1e-9:
            self.feedback_message = "timeout"
            return self.skill.fail("timeout")
        ok, result = self._call("step")
        if not ok:
            return Status.FAILURE
        if not isinstance(result, Status) or result == Status.INVALID:
            return self.skill.fail(f"step() returned {result!r}; return Status.RUNNING, SUCCESS or FAILURE")
        if result == Status.RUNNING and self.skill.kind == "Condition":
            return self.skill.fail("a Condition must not return RUNNING")
        if result == Status.FAILURE and self.skill.failure_reason:
            self.feedback_message = self.skill.failure_reason
        status: Status = result  # checked above: one of the three
        return status

    def terminate(self, new_status: Status) -> None:
        # py_trees also "stops" idle or finished nodes when it resets a branch (new_status INVALID);
        # the skill only hears of the end of a run it is in: a finish, or a halt while RUNNING.
        if new_status == Status.INVALID and self.status != Status.RUNNING:
            return
        self._call("stop", new_status)


def iter_skill_nodes(root: py_trees.behaviour.Behaviour) -> Iterable[SkillNode]:
    for node in root.iterate():
        if isinstance(node, SkillNode):
            yield node


#: A callable that gives the current sim time (used by control nodes on the sim clock).
NowFn = Callable[[], float]
