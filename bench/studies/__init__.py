"""The benchmark's studies: each module registers its studies in
:data:`bench.studies.registry.STUDIES` when imported; :func:`register_all` imports them all
(the one list of study modules)."""

from __future__ import annotations

import importlib

#: every module that registers studies, in the order the benchmark runs them
MODULES = ("bench.studies.arms", "bench.studies.fair_tuning", "bench.studies.tar",
           "bench.studies.inputs", "bench.studies.tuning", "bench.studies.convergence",
           "bench.studies.sensitivity",
           "bench.studies.identification")


def register_all() -> None:
    """Import every study module (registering its studies); idempotent."""
    for m in MODULES:
        importlib.import_module(m)
