"""Fault injection: named, seeded, documented faults at the boundaries where real ones arise.

``capermoma run ... --faults SPEC``, ``capermoma bench CAMPAIGN --faults SPEC`` and
``capermoma bench faults`` use it; docs/faults.md describes every fault. The pieces:

* :mod:`~capermoma_bt.faults.registry`: the fault types, their parameters and defaults;
* :mod:`~capermoma_bt.faults.spec`: the ``--faults`` syntax (parse, write back);
* :mod:`~capermoma_bt.faults.inject`: building the faults of a trial and installing them;
* :mod:`~capermoma_bt.faults.camera`, :mod:`~capermoma_bt.faults.detector`,
  :mod:`~capermoma_bt.faults.world`, :mod:`~capermoma_bt.faults.program`: the faults themselves;
* :mod:`~capermoma_bt.faults.campaign`, :mod:`~capermoma_bt.faults.report`: ``bench faults`` and its table.
"""

from capermoma_bt.faults.registry import FAULTS, FaultType, Param
from capermoma_bt.faults.spec import NO_FAULTS, FaultSpec, canonical, parse_faults
from capermoma_bt.lazy_modules import lazy_module

#: The injection machinery needs the simulator: named here, imported on first use.
_inject = lazy_module("capermoma_bt.faults.inject")

__all__ = [
    "FAULTS",
    "FaultType",
    "Param",
    "NO_FAULTS",
    "FaultSpec",
    "canonical",
    "parse_faults",
    "install_faults",
    "planner_fails",
    "wrap_detector",
]


def install_faults(*args, **kwargs):
    """See :func:`capermoma_bt.faults.inject.install_faults` (imported on use: it needs the simulator)."""
    return _inject.install_faults(*args, **kwargs)


def wrap_detector(context, detector):
    """See :func:`capermoma_bt.faults.inject.wrap_detector`."""
    services = getattr(context, "services", None) or {}
    if "faults" not in services:
        return detector
    return _inject.wrap_detector(context, detector)


def planner_fails(services, planner: str = "arm") -> bool:
    """See :func:`capermoma_bt.faults.inject.planner_fails`."""
    injector = (services or {}).get("faults")
    return bool(injector is not None and injector.planner_fails(planner))
