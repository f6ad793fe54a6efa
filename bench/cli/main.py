"""Command line: ``python -m bench {list,run,config,suite,tune,mc,perf,video,show,compare,
identify,excite}``.

Bad input (unknown scenario, controller or key; a value out of range; a path that cannot be
read or written) exits with status 2 and one line on stderr naming it and the valid choices or
range; output paths are checked before any simulation starts. Ctrl-C exits with status 130 and
one line. An unexpected failure is one line with status 1 (``ADAPTIVE_BENCH_DEBUG=1`` shows
the traceback). No traceback reaches the user otherwise.
"""

from __future__ import annotations

import argparse
import os
import sys

from bench.blas import one_blas_thread
from bench.cli import streams
from bench.cli.commands import COMMANDS
from bench.cli.parser import build_parser, one_line, program_name
from bench.cli.robot_file import apply_robot_file
from bench.errors import AdaptiveBenchError

__all__ = ["COMMANDS", "DEBUG_ENV", "build_parser", "main"]

#: set (to anything but "" or "0") to re-raise unexpected errors with their traceback
DEBUG_ENV = "ADAPTIVE_BENCH_DEBUG"


def _controller_names(args: argparse.Namespace) -> None:
    """Resolve every ``--controller``/``--compare`` value, a name or a reference to a user's
    class (``MODULE:CLASS``, ``FILE.py:CLASS``), to its registered name before anything reads
    a configuration (the class's keys ``<name>.<key>`` exist from then on). Worker processes
    resolve the name through :data:`controllers.external.ENV`."""
    for attr in ("controller", "compare"):
        value = getattr(args, attr, None)
        if value is None:
            continue
        import controllers

        setattr(args, attr, [controllers.get(v).name for v in value] if isinstance(value, list)
                else controllers.get(value).name)


def _os_error(exc: OSError) -> str:
    """One line for a failed file operation: the file(s) and the system's reason."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    files = [str(f) for f in (exc.filename, exc.filename2) if f is not None]
    return f"{' -> '.join(files)}: {reason}" if files else reason


def _debug() -> bool:
    return os.environ.get(DEBUG_ENV, "") not in ("", "0")


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (0, 1 internal error, 2 bad input, 130).
    Without any argument it prints the help on stdout and returns 2 (no command given)."""
    prog = program_name()

    def fail(message: str) -> None:
        sys.stderr.write(f"{prog}: {one_line(message)}\n")
        sys.stderr.flush()

    streams.prepare()
    one_blas_thread()  # the workers forked later inherit it (bench/blas.py)
    try:
        if not (sys.argv[1:] if argv is None else argv):
            build_parser(prog).print_help(sys.stdout)
            return 2
        args = build_parser(prog).parse_args(argv)
        prog = f"{prog} {args.cmd}"
        _controller_names(args)
        apply_robot_file(args)  # before any key is read: the file's robot owns keys
        rc = COMMANDS[args.cmd](args)
        streams.flush()  # a write that failed late is an error, not status 0
        return rc
    except AdaptiveBenchError as exc:
        fail(f"error: {exc}")
        return 2
    except KeyboardInterrupt:
        fail("interrupted")
        return 130
    except BrokenPipeError:  # stdout closed early (`... | head`): nothing more to say
        streams.discard()
        return 1
    except OSError as exc:
        if _debug():
            raise
        fail(f"error: {_os_error(exc)}")
        return 2
    except Exception as exc:
        if _debug():
            raise
        fail(f"internal error: {type(exc).__name__}: {exc} (set {DEBUG_ENV}=1 for the traceback)")
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
