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

__all__ = ["FAULTS", "NO_FAULTS", "FaultSpec", "FaultType", "Param", "canonical", "parse_faults"]
