"""Checks that a file's own declarations are possible before a reader trusts them.

A hostile or broken file may declare more data than it holds: a zip member
that inflates to gigabytes, a ``.npy`` header with a huge shape, a PLY header
that claims 10⁹ vertices in 250 bytes. The readers call these checks first,
so such a file is a :class:`~ndmesh.errors.MeshIOError` within a second and
with little memory, instead of a hang or a ``MemoryError``. The checks after
reading (:func:`checked_points`, :func:`checked_cells`,
:func:`checked_surface`) refuse NaN, infinite or absurd (beyond
:data:`COORDINATE_LIMIT`) coordinates, non-integer cells and indices out of
range. Compressed VTU data is checked by :mod:`ndmesh.io.vtu_check`.

Limits
------
``.npz``
    The sizes declared by the zip directory must add up to at most
    ``max(INFLATED_FLOOR, INFLATION_RATIO × file size)`` bytes (256 MiB, or
    50 times the file: real meshes deflate 1.1-5 times), and every member's
    ``.npy`` header must declare exactly the bytes the member holds.
PLY
    The header must end (``end_header``) within :data:`PLY_HEADER_BYTES`.
    In a binary file every element row takes at least the sizes of its scalar
    properties plus the count of each list (and at least one byte), so the
    declared counts times these sizes must fit in the bytes after the header.
    In an ASCII file every property of a row is at least one character and a
    separator, so a row of p properties takes at least ``2p - 1`` bytes, and
    the counts times these must fit in the bytes after the header.
OFF
    See :func:`check_off_header`.
"""

import os

import numpy as np

from ..errors import MeshIOError

INFLATION_RATIO = 50
INFLATED_FLOOR = 256 * 2**20
NPY_HEADER_BYTES = 10_000  # numpy's own default limit on a .npy header
PLY_HEADER_BYTES = 64 * 2**10
# Coordinates beyond this are refused: a cube of one would overflow float64.
COORDINATE_LIMIT = 1e100

# PLY scalar types (those meshio reads) and their sizes in bytes.
PLY_SIZES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1,
    "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
    "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8, "int64": 8, "uint64": 8,
}
PLY_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")


def inflation_limit(file_size):
    """The most bytes an ``.npz`` of ``file_size`` bytes may declare: see the module notes."""
    return max(INFLATED_FLOOR, INFLATION_RATIO * int(file_size))


def check_zip_sizes(archive, path):
    """Refuse a zip whose directory declares more inflated bytes than :func:`inflation_limit`.

    Parameters
    ----------
    archive : zipfile.ZipFile
    path : str
        The file, for its size and the message.
    """
    declared = sum(info.file_size for info in archive.infolist())
    limit = inflation_limit(os.path.getsize(path))
    if declared > limit:
        raise MeshIOError(
            f"{path}: the archive declares {declared / 2**20:.1f} MiB of data in a "
            f"{os.path.getsize(path) / 2**20:.2f} MiB file, above the limit of "
            f"{limit / 2**20:.0f} MiB (ndmesh.io.guards.INFLATION_RATIO x the file size, "
            "at least INFLATED_FLOOR); refused as a likely zip bomb"
        )


def read_npy_member(archive, name, path):
    """One ``.npy`` member of an open zip, after checking its header against its size.

    Parameters
    ----------
    archive : zipfile.ZipFile
    name : str
        The member's name without ``.npy``.
    path : str
        For messages.

    Returns
    -------
    numpy.ndarray
        Never an object array (nothing is unpickled).
    """
    member = name + ".npy"
    info = archive.getinfo(member)
    fmt = np.lib.format
    with archive.open(member) as f:
        version = fmt.read_magic(f)
        header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        shape, _fortran, dtype = header(f, max_header_size=NPY_HEADER_BYTES)
        offset = f.tell()
        if dtype.hasobject:
            raise MeshIOError(f"{path}: array {name!r} holds Python objects; ndmesh never unpickles")
        need = int(np.prod(shape, dtype=object)) * dtype.itemsize
        if need != info.file_size - offset:
            raise MeshIOError(
                f"{path}: array {name!r} declares shape {shape} of {dtype} ({need} bytes) "
                f"but the archive holds {info.file_size - offset} bytes for it"
            )
        f.seek(0)
        return fmt.read_array(f, allow_pickle=False, max_header_size=NPY_HEADER_BYTES)


def checked_points(points, path, *, dims=None):
    """``(n, d)`` float64 points, or :class:`MeshIOError` for anything else.

    Parameters
    ----------
    points : array
    path : str
        For messages.
    dims : tuple of int, optional
        Allowed dimensions d (any d ≥ 1 if None).
    """
    points = np.asarray(points)
    if points.dtype.kind not in "iuf":
        raise MeshIOError(f"{path}: points must be real numbers, the file has {points.dtype}")
    if points.ndim != 2 or points.shape[1] < 1 or (dims and points.shape[1] not in dims):
        raise MeshIOError(f"{path}: points must be an (n, d) array, the file has shape {points.shape}")
    points = points.astype(np.float64)
    bad = ~(np.abs(points) <= COORDINATE_LIMIT).all(axis=1)  # NaN fails too
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshIOError(
            f"{path}: {int(bad.sum())} points are NaN, infinite or beyond "
            f"±{COORDINATE_LIMIT:g} (the first is point {i}: {points[i].tolist()}); "
            "a mesh needs finite coordinates whose products do not overflow"
        )
    return points


def checked_surface(vertices, faces, path):
    """``(vertices (n, 3) float64, faces (m, 3) int64)`` of a surface file, or MeshIOError.

    For the end of the surface reader: coordinates finite and within
    ±:data:`COORDINATE_LIMIT` (beyond it norms and volumes overflow), faces
    integer indices of existing vertices.
    """
    vertices = checked_points(vertices, path, dims=(3,))
    return vertices, checked_cells(faces, len(vertices), 2, path)


def checked_cells(cells, n_points, dim, path):
    """``(m, dim + 1)`` int64 cells indexing ``n_points`` points, or :class:`MeshIOError`.

    Cells must have an integer dtype: floats are refused even when integral,
    since ndmesh and meshio write integers and a float index means a broken file.
    """
    cells = np.asarray(cells)
    if cells.dtype.kind not in "iu":
        raise MeshIOError(
            f"{path}: cells must be integer point indices, the file has {cells.dtype}"
        )
    if cells.ndim != 2 or cells.shape[1] != dim + 1:
        raise MeshIOError(
            f"{path}: cells of a {dim}-D mesh must be an (m, {dim + 1}) array, "
            f"the file has shape {cells.shape}"
        )
    if cells.size and (cells.min() < 0 or cells.max() >= n_points):
        lo, hi = int(cells.min()), int(cells.max())
        raise MeshIOError(
            f"{path}: cells refer to points {lo}..{hi} but the file has {n_points} points "
            f"(indices 0..{n_points - 1})"
        )
    return cells.astype(np.int64)


def _ply_header(path):
    """``(format, [(name, count, [property sizes or ('list', count size)])], header bytes)``."""
    with open(path, "rb") as f:
        head = f.read(PLY_HEADER_BYTES)
    lines, at = [], 0
    while True:
        end = head.find(b"\n", at)
        if end < 0:
            raise MeshIOError(
                f"{path}: no PLY 'end_header' line in the first {PLY_HEADER_BYTES} bytes "
                "(truncated or not a PLY file)"
            )
        try:
            line = head[at:end].decode("ascii").strip()
        except UnicodeDecodeError:
            raise MeshIOError(f"{path}: the PLY header is not ASCII text") from None
        at = end + 1
        if line == "end_header":
            break
        lines.append(line)
    if not lines or lines[0] != "ply":
        raise MeshIOError(f"{path}: a PLY file must start with the line 'ply'")
    fmt, elements = None, []
    for line in lines[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and words[1:] in ([f, "1.0"] for f in PLY_FORMATS):
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            elements[-1][2].append(_ply_property(words, path))
        else:
            raise MeshIOError(f"{path}: unexpected PLY header line {line[:80]!r}")
    if fmt is None:
        raise MeshIOError(
            f"{path}: the PLY header has no line 'format ascii|binary_little_endian|"
            "binary_big_endian 1.0'"
        )
    return fmt, elements, at


def _ply_property(words, path):
    if words[1] == "list" and len(words) == 5:
        count, item = words[2], words[3]
        if count not in PLY_SIZES or count.startswith(("float", "double")) or item not in PLY_SIZES:
            raise MeshIOError(f"{path}: bad PLY list property types {count!r} {item!r}")
        return ("list", PLY_SIZES[count])
    if len(words) == 3 and words[1] in PLY_SIZES:
        return PLY_SIZES[words[1]]
    raise MeshIOError(f"{path}: bad PLY property line {' '.join(words)[:80]!r}")


def check_ply_header(path):
    """Refuse a PLY file whose header declares more elements than the file can hold.

    Parameters
    ----------
    path : str or os.PathLike

    Raises
    ------
    MeshIOError
        No ``end_header`` in the first :data:`PLY_HEADER_BYTES`, a malformed
        header line, or element counts that do not fit in the file (see the
        module notes).

    Examples
    --------
    >>> check_ply_header("bunny.ply")  # doctest: +SKIP
    """
    path = os.fspath(path)
    fmt, elements, header = _ply_header(path)
    body = os.path.getsize(path) - header
    need = 0
    for name, count, props in elements:
        if fmt == "ascii":
            row = 2 * max(1, len(props)) - 1  # "a b c": a character per property, spaces between
        else:
            row = max(1, sum(p[1] if isinstance(p, tuple) else p for p in props))
        need += count * row
        if need > body:
            raise MeshIOError(
                f"{path}: the PLY header declares {count} {name!r} elements, which need at "
                f"least {need} bytes, but only {body} bytes follow the header "
                "(truncated or corrupt file)"
            )


def check_off_header(path):
    """Refuse an OFF file without a counts line, or whose counts cannot fit in it.

    A vertex row holds at least 3 numbers (6 bytes with separators) and a face
    row at least 4 (8 bytes): ``6 × vertices + 8 × faces - 1`` must not exceed
    the bytes after the counts line, which must come within
    :data:`PLY_HEADER_BYTES` (meshio's reader loops forever without one).
    """
    path = os.fspath(path)
    with open(path, "rb") as f:
        head = f.read(PLY_HEADER_BYTES)
    lines = head.split(b"\n")
    if lines[0].strip() != b"OFF":
        raise MeshIOError(f"{path}: an OFF file must start with the line 'OFF'")
    at = len(lines[0]) + 1
    for raw in lines[1:-1]:  # the last piece has no newline: maybe cut by the read
        at += len(raw) + 1
        line = raw.strip()
        if line and not line.startswith(b"#"):
            break
    else:
        raise MeshIOError(
            f"{path}: no OFF counts line ('vertices faces edges') in the first "
            f"{PLY_HEADER_BYTES} bytes (truncated or not an OFF file)"
        )
    words = line.split()
    if len(words) != 3 or not all(w.isdigit() for w in words):
        raise MeshIOError(
            f"{path}: the OFF counts line must be three integers 'vertices faces edges', "
            f"got {line[:80].decode('ascii', 'replace')!r}"
        )
    n_vertices, n_faces = int(words[0]), int(words[1])
    body = os.path.getsize(path) - at
    need = 6 * n_vertices + 8 * n_faces - 1
    if need > body:
        raise MeshIOError(
            f"{path}: the OFF header declares {n_vertices} vertices and {n_faces} faces, "
            f"which need at least {need} bytes, but only {body} bytes follow it "
            "(truncated or corrupt file)"
        )


def check_surface_file(path):
    """Run the header check for the file's suffix (``.ply``, ``.off``); other suffixes pass.

    Binary STL needs none: meshio reads a file as binary STL only when its
    size is exactly what its triangle count says.
    """
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    check = {".ply": check_ply_header, ".off": check_off_header}.get(suffix)
    if check is not None:
        check(path)


__all__ = [
    "COORDINATE_LIMIT",
    "INFLATED_FLOOR",
    "INFLATION_RATIO",
    "PLY_HEADER_BYTES",
    "check_off_header",
    "check_ply_header",
    "check_surface_file",
    "check_zip_sizes",
    "checked_cells",
    "checked_points",
    "checked_surface",
    "inflation_limit",
    "read_npy_member",
]
