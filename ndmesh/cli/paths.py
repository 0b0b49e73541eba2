"""Checks on the command line's file arguments, shared by the subcommands."""

import os

from ..errors import NdmeshError


def same_file(a, b):
    """True if paths ``a`` and ``b`` name one file (through links, or both to be created)."""
    a, b = os.fspath(a), os.fspath(b)
    if os.path.exists(a) and os.path.exists(b):
        return os.path.samefile(a, b)
    return os.path.normcase(os.path.realpath(a)) == os.path.normcase(os.path.realpath(b))


def check_not_an_input(output, inputs, *, force):
    """Refuse to write ``output`` over one of ``inputs`` unless ``force``.

    Parameters
    ----------
    output : str
    inputs : dict of str to str or None
        Option name (for the message) to the path it gave; None is skipped.
    force : bool
    """
    if force:
        return
    for option, path in inputs.items():
        if path is not None and same_file(output, path):
            raise NdmeshError(
                f"the output {output} is the {option} file {path}: writing would replace "
                "the input; choose another -o, or pass --force to overwrite it"
            )
