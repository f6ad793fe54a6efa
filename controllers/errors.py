"""The exception root of the benchmark (shared by ``controllers`` and ``bench``)."""

from __future__ import annotations


class AdaptiveBenchError(Exception):
    """Root of every error raised on purpose by this project."""


class ControllerError(AdaptiveBenchError):
    """A controller was configured or called inconsistently."""
