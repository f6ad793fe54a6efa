"""Options shared by the subcommands of the command line (used by :mod:`bench.cli` only)."""

from __future__ import annotations

import argparse
from typing import Any


def _robot_file_entry(path: Any) -> dict[str, Any]:
    """A ``robot_file`` entry of a configuration file (relative to the file's folder)."""
    import tomllib
    from pathlib import Path

    try:
        data = tomllib.loads(Path(path).read_text("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return {}  # load_toml reports it
    rf = data.get("robot_file")
    if rf is None:
        return {}
    if not isinstance(rf, str):
        from bench.errors import ConfigError

        raise ConfigError(f"--config: {path}: robot_file must be a path string")
    return {"robot_file": str(Path(path).parent / rf)}


def override_layers(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``--config`` file's keys and the ``--set`` overrides, apart (both checked).

    Raises:
        ConfigError: an unreadable or invalid file, a bad ``--set``.
    """
    import tomllib

    from bench.errors import ConfigError
    from bench.experiments.config import load_toml, parse_sets
    from bench.paths import input_file

    cfg: dict[str, Any] = {}
    config = getattr(args, "config", None)
    if config is not None:
        path = input_file(config, "--config")
        try:
            cfg.update(_robot_file_entry(path))
            cfg.update(load_toml(path, ignore=("robot_file",)))
        except UnicodeDecodeError:
            raise ConfigError(f"--config: {path} is not UTF-8 text (TOML)") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"--config: {path} is not valid TOML: {exc}") from None
    return cfg, parse_sets(getattr(args, "set", None) or [])


def config_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The ``--config`` file's keys, then the ``--set`` overrides (both checked)."""
    cfg, sets = override_layers(args)
    return {**cfg, **sets}
