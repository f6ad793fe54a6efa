"""Test doubles shared by the study tests."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from bench.studies.registry import Job


class FakeRunner:
    """A study runner that records the jobs and returns one row per job from ``row(job)``."""

    def __init__(self, row: Any) -> None:
        self.jobs: list[Job] = []
        self.row = row

    def __call__(self, jobs: Sequence[Job], /) -> list[dict[str, Any]]:
        self.jobs += jobs
        return [self.row(j) for j in jobs]
