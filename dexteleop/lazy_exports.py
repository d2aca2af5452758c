"""Package attributes imported on first use (PEP 562 module ``__getattr__``).

A package names its public classes in its ``__init__`` without importing the modules that
define them, so importing a light submodule (a config, the headset server) does not load
LeRobot, torch or MuJoCo.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_attributes(package: str, exports: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package`` that imports ``exports[name]`` (a module
    path) on first access of ``name`` and returns that module's attribute."""

    def module_getattr(name: str) -> Any:
        if name in exports:
            return getattr(importlib.import_module(exports[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return module_getattr
