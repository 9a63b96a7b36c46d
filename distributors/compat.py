"""The modules' former places, kept importable: ``import distributors.cones`` still gives :mod:`distributors.geometry.cones`.

Issue 33 gave the package folders that show its layers (``core``, ``checks``, ``geometry``, ``methods``,
``prepared``, ``backends``, ``kernels``). Users' code that imports a module from its former, flat place keeps
working: :class:`MovedModules`, a finder on :data:`sys.meta_path`, answers such an import with the module at its
new place (the same module object, so classes and their ``isinstance`` checks are shared). The documentation
shows only the new places; nothing in this project imports a former one.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
from collections.abc import Callable, Mapping
from types import ModuleType
from typing import Any

MOVED: dict[str, str] = {
    "distributors.base": "distributors.core.distributor",
    "distributors.problem": "distributors.core.problem",
    "distributors.distribution": "distributors.core.distribution",
    "distributors.errors": "distributors.core.errors",
    "distributors.solve_output": "distributors.core.solve_output",
    "distributors.output_pool": "distributors.core.output_pool",
    "distributors.chunking": "distributors.core.chunking",
    "distributors.rows": "distributors.core.rows",
    "distributors.verification": "distributors.checks.verification",
    "distributors.residuals": "distributors.checks.residuals",
    "distributors.pipeline": "distributors.checks.pipeline",
    "distributors.rank_deficient": "distributors.checks.rank_deficient",
    "distributors.instance_clock": "distributors.checks.instance_clock",
    "distributors.primary_sets": "distributors.geometry.primary_sets",
    "distributors.zonotope": "distributors.geometry.zonotope",
    "distributors.cones": "distributors.geometry.cones",
    "distributors.weighted_average": "distributors.methods.paper.weighted_average",
    "distributors.switching": "distributors.methods.paper.switching",
    "distributors.force_form": "distributors.methods.paper.force_form",
    "distributors.min_norm": "distributors.methods.baselines.min_norm",
    "distributors.qp": "distributors.methods.baselines.qp",
    "distributors.qp_cvxpy": "distributors.methods.baselines.qp_cvxpy",
    "distributors.batched_qp": "distributors.methods.baselines.batched_qp",
    "distributors.min_max": "distributors.methods.baselines.min_max",
    "distributors.smooth_qp": "distributors.methods.baselines.smooth_qp",
    "distributors.tension": "distributors.methods.tension.closed_forms",
    "distributors.centres": "distributors.methods.tension.centres",
    "distributors.socp": "distributors.methods.contact.socp",
    "distributors.pyramid": "distributors.methods.contact.pyramid",
    "distributors.single": "distributors.prepared.call",
    # the kernels, grouped by family
    "distributors.kernels.d2_common": "distributors.kernels.d2_blocks",
    "distributors.kernels.averages": "distributors.kernels.paper.averages_d2",
    "distributors.kernels.single_set": "distributors.kernels.paper.single_set_d2",
    "distributors.kernels.mu_any": "distributors.kernels.paper.mu_any",
    "distributors.kernels.adjugate": "distributors.kernels.paper.adjugate",
    "distributors.kernels.instance_sets": "distributors.kernels.paper.instance_sets",
    "distributors.kernels.min_norm_d2": "distributors.kernels.baselines.min_norm_d2",
    "distributors.kernels.min_peak": "distributors.kernels.baselines.min_peak",
    "distributors.kernels.box_qp": "distributors.kernels.baselines.box_qp",
    "distributors.kernels.barrier": "distributors.kernels.tension.barrier",
    "distributors.kernels.polygon": "distributors.kernels.tension.polygon",
    "distributors.kernels.singular_values": "distributors.kernels.geometry.singular_values",
    "distributors.kernels.zonotope": "distributors.kernels.geometry.zonotope",
}
"""Former module → the module that now holds its code."""


class MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """A finder and loader that import a module's former name as the module at its new place.

    Parameters
    ----------
    moved : mapping of str to str
        Former fully qualified module name → current one.
    """

    def __init__(self, moved: Mapping[str, str]) -> None:
        self.moved = dict(moved)
        self._specs: dict[str, importlib.machinery.ModuleSpec | None] = {}

    def find_spec(self, fullname: str, path: object = None, target: object = None) -> importlib.machinery.ModuleSpec | None:
        if fullname not in self.moved:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        module = importlib.import_module(self.moved[spec.name])
        self._specs[module.__name__] = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run: the module was executed at its new place. The import system has just given it the former
        name's spec; its own is put back, so that it stays the module of its new place in every respect."""
        module.__spec__ = self._specs.pop(module.__name__, module.__spec__)


def forwarded_names(package: str, module: str) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package``, a package that was once a module: the names of that former module,
    now in ``module``, imported on first use (so that the package's other submodules load without it)."""

    def __getattr__(name: str) -> Any:
        try:
            return getattr(importlib.import_module(module), name)
        except AttributeError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None

    return __getattr__


def install(moved: Mapping[str, str]) -> None:
    """Make every former name in ``moved`` importable (once per interpreter, whatever the number of calls)."""
    for finder in sys.meta_path:
        if isinstance(finder, MovedModules):
            finder.moved.update(moved)
            return
    sys.meta_path.append(MovedModules(moved))


install(MOVED)
