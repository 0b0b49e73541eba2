"""Atomic file replacement: write a temp file beside the target, then rename.

A failed write leaves neither a partial file nor a temp file, and a file that
was already at the target path is kept as it was.
"""

import contextlib
import os
import secrets


def _temp_path(path):
    folder, name = os.path.split(os.path.abspath(path))
    stem, suffix = os.path.splitext(name)
    # Keep the suffix last, so a writer that looks at it picks the right format.
    return os.path.join(folder, f".{stem}.tmp{secrets.token_hex(4)}{suffix}")


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temp path beside ``path``; move it onto ``path`` if the block succeeds.

    The temp file is created empty (mode ``0o666`` less the umask, like any
    new file) and named ``.<stem>.tmpXXXXXXXX<suffix>``. If the block raises,
    the temp file is removed and ``path`` is untouched.

    Examples
    --------
    >>> with atomic_path("out.txt") as tmp:  # doctest: +SKIP
    ...     open(tmp, "w").write("all or nothing")
    """
    for _ in range(100):
        tmp = _temp_path(path)
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            break
        except FileExistsError:
            continue
    else:  # pragma: no cover - 100 collisions of 32 random bits
        raise FileExistsError(f"could not create a temp file beside {path}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise
