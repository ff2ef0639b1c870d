"""Heavy third-party modules imported at first use, so that tree tooling stays fast.

``capermoma tree validate`` loads every plugin's skill classes (their ports are class attributes) and
with them the algorithm modules the skills call: mapping, perception, planning, grasping. Those
stand on heavy libraries (open3d ~1 s to import, pinocchio, OpenCV, scipy's spatial, sparse and
ndimage packages) that no tree tool uses. An algorithm module therefore names such a library with
:func:`lazy_module` instead of ``import``::

    o3d = lazy_module("open3d")        # instead of: import open3d as o3d
    spatial = lazy_module("scipy.spatial")  # then spatial.cKDTree(...)

The name behaves like the module in code (``o3d.t.geometry.VoxelBlockGrid(...)``): the real import
happens at the first attribute access, that is when a skill runs its algorithm; each attribute is
then kept on the proxy, so later accesses cost a plain attribute lookup. A library that is missing
or broken raises its ``ImportError`` there, which fails the node that needed it, not the tool.

Only third-party libraries go through here; project modules are imported normally (they are cheap
once their heavy dependencies are lazy). ``tests/framework/test_lazy_imports.py`` checks that
loading the catalogue and validating a tree imports none of them.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

#: Heavy libraries that tree tooling must not import (checked by the tests).
HEAVY_MODULES = (
    "pybullet",
    "open3d",
    "torch",
    "ompl",
    "pinocchio",
    "cv2",
    "scipy.spatial",
    "scipy.sparse",
    "scipy.ndimage",
)


class LazyModule:
    """A stand-in for a module, imported at the first access to one of its attributes.

    Args:
        name: the module's dotted import name (``"open3d.core"``).
    """

    def __init__(self, name: str, cache: bool = True) -> None:
        object.__setattr__(self, "_lazy_name", name)
        object.__setattr__(self, "_lazy_cache", cache)

    def __getattr__(self, attr: str) -> Any:
        # Called only for attributes not yet on the proxy. Dunder probes (copy, pickle, inspect,
        # mock) must not import a heavy library; a module's real dunders are rarely needed here.
        if attr.startswith("__") and attr.endswith("__") and attr not in ("__version__", "__file__"):
            raise AttributeError(attr)
        value = getattr(self.load(), attr)
        if self._lazy_cache:
            object.__setattr__(self, attr, value)  # next time: a plain instance attribute
        return value

    def __setattr__(self, attr: str, value: Any) -> None:
        raise AttributeError(f"lazy module {self._lazy_name!r} is read-only")

    def load(self) -> ModuleType:
        """Import the module now (a no-op once imported) and return it."""
        return importlib.import_module(self._lazy_name)

    def __repr__(self) -> str:
        return f"<lazy module {self._lazy_name!r}>"


def lazy_module(name: str, *, cache: bool = True) -> Any:
    """A module-level stand-in for the heavy module ``name``, imported at its first use.

    Typed ``Any`` so that calls through it read like calls on the module itself.

    Args:
        name: the module's dotted import name.
        cache: keep each attribute on the proxy after its first access (fast); ``False`` looks it up
            on the module every time, as ``module.attr`` does, so that a test's monkeypatch of the
            module is seen (what the application layer uses for project modules).

    Returns:
        A :class:`LazyModule` for ``name``.
    """
    return LazyModule(name, cache=cache)
