"""Registers yaks' Gymnasium environments (``yaks/Khepera-v0``, ``yaks/KheperaMaze-v0``) the
moment Gymnasium is imported, so ``gymnasium.make("yaks/Khepera-v0")`` works without ``import
yaks.gym``: Gymnasium 1.x reads no entry points of its own (its plugin entry points were
removed in 1.0), so the wheel's ``yaks-gymnasium.pth`` imports this module at interpreter
start. It imports nothing itself (neither Gymnasium nor yaks): it waits on ``sys.meta_path``
for Gymnasium's import, registers after it, and steps aside.
"""

import importlib.abc
import importlib.machinery
import importlib.util
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any

ENTRY_POINT = "yaks.gym:KheperaEnv"
VECTOR_ENTRY_POINT = "yaks.gym:KheperaVectorEnv"
# id -> the environment's keywords: the paper's two experiments in the shipped worlds.
ENVS: dict[str, dict[str, Any]] = {"yaks/Khepera-v0": {}, "yaks/KheperaMaze-v0": {"world": "maze"}}


def register() -> None:
    """Register the ids not yet registered (so registering twice warns of nothing)."""
    import gymnasium

    for env_id, kwargs in ENVS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                               kwargs=kwargs)


class _AfterGymnasium(importlib.abc.MetaPathFinder):
    """Finds ``gymnasium`` as the other finders do, and runs ``register`` once it is loaded."""

    def find_spec(self, name: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        load = spec.loader.exec_module

        def exec_module(module: ModuleType) -> None:
            load(module)
            register()

        spec.loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def install() -> None:
    """Register now if Gymnasium is already imported, else when it is."""
    if "gymnasium" in sys.modules:
        register()
    elif not any(isinstance(f, _AfterGymnasium) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterGymnasium())
