"""Options shared by the subcommands of the command line (used by :mod:`bench.cli` only)."""

from __future__ import annotations

import argparse
from typing import Any


def config_robot_file(args: argparse.Namespace) -> str | None:
    """The ``robot_file`` entry of the ``--config`` file (relative to the file's folder), or
    None (no file, no entry, or a file that cannot be read: :func:`override_layers` says why).

    Raises:
        ConfigError: ``robot_file`` is not a string.
    """
    import tomllib
    from pathlib import Path

    config = getattr(args, "config", None)
    if config is None:
        return None
    if not Path(config).is_file():  # os.stat + S_ISREG: never open a FIFO or a device here
        return None  # load_toml reports it
    try:
        data = tomllib.loads(Path(config).read_text("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return None  # load_toml reports it
    rf = data.get("robot_file")
    if rf is None:
        return None
    if not isinstance(rf, str) or not rf.strip():
        from bench.errors import ConfigError

        raise ConfigError(f"--config: {config}: robot_file must be a path string")
    return str(Path(config).parent / rf)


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
            # robot_file is read by apply_robot_file; the [mc] table is the mc command's (one
            # file may hold a study and its run keys: run --config then runs one episode of it)
            cfg.update(load_toml(path, ignore=("robot_file", "mc")))
        except UnicodeDecodeError:
            raise ConfigError(f"--config: {path} is not UTF-8 text (TOML)") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"--config: {path} is not valid TOML: {exc}") from None
    return cfg, parse_sets(getattr(args, "set", None) or [])


def config_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The ``--config`` file's keys, then the ``--set`` overrides (both checked)."""
    cfg, sets = override_layers(args)
    return {**cfg, **sets}
