"""The ``ndmesh`` command line: ``generate | info | convert | quality | compare | slice``.

Each subcommand lives in its own module with ``add_args(parser)`` and
``run(args) -> int``; :data:`COMMANDS` maps names to module paths. A module
that is not there (yet) is left out, the others keep working.

:func:`main` is the entry point and never calls ``sys.exit``; tests call it
directly. Bad input (an :class:`~ndmesh.errors.NdmeshError` or a usage
error) prints one line on stderr and returns 2. Warnings always print on
stderr, the library's log records with ``-v`` (:mod:`ndmesh.cli.output`).
SIGINT and SIGTERM end the command through an exception, so a file being
written loses only its temp file (see :mod:`ndmesh.io.atomic`).
"""

import argparse
import contextlib
import importlib
import signal
import sys
import threading

from ..errors import NdmeshError

COMMANDS = {
    "generate": "ndmesh.cli.generate",
    "info": "ndmesh.cli.info",
    "convert": "ndmesh.cli.convert",
    "quality": "ndmesh.cli.quality",
    "compare": "ndmesh.cli.compare",
    "slice": "ndmesh.cli.slice",
}


class _Exit(Exception):
    """argparse wanted to exit (``--help``, a usage error) with this status."""

    def __init__(self, status):
        super().__init__(status)
        self.status = status


class _Parser(argparse.ArgumentParser):
    # argparse exits the process on --help and on usage errors; main must not.
    def exit(self, status=0, message=None):
        if message:
            sys.stderr.write(message)
        raise _Exit(status)

    def error(self, message):
        # One line, like every input error (argparse prints the usage first).
        self.exit(2, f"{self.prog}: error: {message} (usage: {self.prog} --help)\n")


class _Terminated(BaseException):
    """SIGTERM arrived; raised in the main thread so ``finally`` blocks and
    :func:`ndmesh.io.atomic.atomic_path` clean up (the temp file is removed)."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def _terminate(signum, frame):
    raise _Terminated(signum)


@contextlib.contextmanager
def _sigterm_raises():
    """While inside, SIGTERM raises :class:`_Terminated` (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _modules():
    """The importable subcommand modules, by name."""
    found = {}
    for name, path in COMMANDS.items():
        try:
            found[name] = importlib.import_module(path)
        except ModuleNotFoundError as exc:
            if exc.name != path:  # the module exists but something it needs does not
                raise
    return found


def build_parser(modules=None):
    """The argparse parser with one subparser per available subcommand."""
    from .. import __version__

    modules = _modules() if modules is None else modules
    parser = _Parser(
        prog="ndmesh", description="DistMesh-style simplex meshes in 2-D, 3-D and 4-D."
    )
    parser.add_argument("--version", action="version", version=f"ndmesh {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module in modules.items():
        doc = (module.__doc__ or "").strip().splitlines()
        p = sub.add_parser(name, help=doc[0] if doc else None, description=module.__doc__)
        module.add_args(p)
    return parser


def _one_line(exc):
    """The message on one line (e.g. InvalidMeshError lists its failed checks on several)."""
    return " ".join(line.strip() for line in str(exc).splitlines() if line.strip())


def main(argv=None):
    """Run the ``ndmesh`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; ``sys.argv[1:]`` by default.

    Returns
    -------
    int
        0 on success, 2 for bad input or usage (one line on stderr), 130 when
        interrupted (SIGINT), 143 when terminated (SIGTERM); a file being
        written is then left as it was and its temp file removed.

    Examples
    --------
    >>> main(["info", "ball.vtu"])  # doctest: +SKIP
    0
    """
    from .output import logged

    modules = _modules()
    parser = build_parser(modules)
    try:
        with _sigterm_raises():
            args = parser.parse_args(argv)
            with logged(getattr(args, "verbose", 0)):
                return int(modules[args.command].run(args) or 0)
    except _Exit as exc:
        return exc.status
    except NdmeshError as exc:
        print(f"ndmesh: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ndmesh: interrupted", file=sys.stderr)
        return 130
    except _Terminated as exc:
        print("ndmesh: terminated", file=sys.stderr)
        return 128 + exc.signum
