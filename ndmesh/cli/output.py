"""What a command prints besides its results: ``-v`` and ``-q``, log records, warnings, progress.

The library never prints: it logs (the ``ndmesh`` logger) and warns. While a
command runs, :func:`logged` puts a handler on that logger that prints on
stderr

- every warning, once (``ndmesh: warning: ...``), with or without ``-q``: a
  ``ConvergenceWarning`` is both logged and warned, and shows once;
- with ``-v`` the INFO records too (the stages as they start, what each
  did), with ``-vv`` the DEBUG ones (sizes and timings), each as
  ``ndmesh: <module>: ...``.

``-q`` drops everything else a command prints (the progress bar, the summary)
but never a warning or an error.

:func:`progress` is the bar of ``ndmesh generate``: it follows the loop's
iterations through ``generate(callback=)`` and names every other stage as
it starts through ``generate(stage_callback=)``.
"""

import contextlib
import logging
import sys

LOGGER = "ndmesh"


def add_args(parser):
    """Add ``-v``/``--verbose`` and ``-q``/``--quiet`` (one or the other) to ``parser``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "-v", "--verbose", action="count", default=0,
        help="also print what each stage does (-vv: sizes and timings too)",
    )
    group.add_argument(
        "-q", "--quiet", action="store_true", help="print nothing but warnings and errors"
    )


def level(verbose):
    """The logging level that ``-v`` given ``verbose`` times shows."""
    return logging.WARNING if not verbose else logging.INFO if verbose == 1 else logging.DEBUG


class Handler(logging.Handler):
    """Prints ndmesh's log records on ``sys.stderr`` as the command runs; each
    warning once (the same text logged and warned shows once)."""

    def __init__(self, level=logging.WARNING):
        super().__init__(level)
        self.seen = set()

    def emit(self, record):
        try:
            message = record.getMessage()
        except Exception:  # a malformed record must not end the command
            self.handleError(record)
            return
        if record.levelno >= logging.WARNING:
            if message in self.seen:
                return
            self.seen.add(message)
            line = f"ndmesh: warning: {message}"
        else:
            where = record.name.removeprefix(LOGGER + ".") if record.name != LOGGER else ""
            line = f"ndmesh: {where}: {message}" if where else f"ndmesh: {message}"
        print(line, file=sys.stderr, flush=True)  # sys.stderr now: rich's progress may wrap it


@contextlib.contextmanager
def logged(verbose=0):
    """While inside, ndmesh's records at ``level(verbose)`` and above print on stderr.

    Yields the :class:`Handler`; :func:`warn` prints through it.
    """
    logger = logging.getLogger(LOGGER)
    handler = Handler(level(verbose))
    previous = logger.level
    logger.addHandler(handler)
    logger.setLevel(min(handler.level, previous or logging.WARNING))
    try:
        yield handler
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous)


def warn(message):
    """Print ``message`` as a warning, once, through the command's handler (if any)."""
    logging.getLogger(LOGGER + ".cli").warning("%s", message)


# What the progress bar calls each stage of ndmesh.generate (its stage_callback names).
STAGE_LABELS = {
    "lattice": "starting points",
    "loop": "DistMesh loop",
    "final": "final triangulation",
    "polish2d": "angle polish",
    "odt": "ODT smoothing",
    "slivers": "sliver removal",
    "checks": "validity checks",
    "groups": "boundary groups",
}


def progress(console, *, quiet=False):
    """A rich progress bar on ``console`` if it is a terminal (else a disabled one),
    and the ``callback`` and ``stage_callback`` for :func:`ndmesh.generate` that draw it.

    The bar counts the loop's iterations; every other stage shows its name
    with a pulsing bar and the time so far.
    """
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
        console=console,
        disable=quiet or not console.is_terminal,
        transient=True,
    )
    task = bar.add_task("meshing", total=None, status="")

    def callback(state):
        status = f"{state.iteration}/{state.max_iter}, {state.n_points} points, move {state.max_move:.2g}"
        first = state.iteration == 1  # drawn at once: a short loop shows its count too
        bar.update(task, completed=state.iteration, total=state.max_iter, status=status, refresh=first)

    def stage_callback(name):
        label = f"meshing: {STAGE_LABELS.get(name, name)}"
        bar.update(task, description=label, total=None, completed=0, status="", refresh=True)

    return bar, callback, stage_callback
