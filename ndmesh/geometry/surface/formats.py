"""Plain-text surface formats read directly: Wavefront OBJ and ASCII STL.

meshio reads an OBJ file's texture coordinates and normals as point data,
which fails when their count differs from the vertex count (the usual case:
``f 1/4/2 ...`` indexes three separate arrays), and it reads only the first
solid of a multi-solid ASCII STL file. These two readers keep what a
surface needs, the positions and the faces, and skip everything else
(texture coordinates, normals, groups, materials, lines, points).
"""

import re

import numpy as np

from ...errors import MeshIOError

_FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_STL_VERTEX = re.compile(rf"vertex\s+({_FLOAT})\s+({_FLOAT})\s+({_FLOAT})".encode())


def is_ascii_stl(path):
    """True when the file starts with ``solid`` and says ``facet`` early on.

    Binary STL files may also start with ``solid`` in their 80-byte header;
    an ASCII one has a ``facet`` keyword in its first kilobyte.
    """
    with open(path, "rb") as fh:
        head = fh.read(1024)
    return head.lstrip().lower().startswith(b"solid") and b"facet" in head.lower()


def read_ascii_stl(path):
    """All solids of an ASCII STL file as one triangle soup.

    Returns
    -------
    vertices : (3k, 3) float
        Three per facet, in file order (the caller merges duplicates).
    faces : (k, 3) int
    """
    with open(path, "rb") as fh:
        text = fh.read()
    coords = _STL_VERTEX.findall(text)
    if len(coords) == 0 or len(coords) % 3:
        raise MeshIOError(
            f"{path}: an ASCII STL file needs three 'vertex' lines per facet, "
            f"found {len(coords)}"
        )
    v = np.array(coords, dtype=np.float64)
    return v, np.arange(len(v), dtype=np.int64).reshape(-1, 3)


def _index(token, n):
    """The position index of an OBJ face token ``v``, ``v/t``, ``v//n`` or ``v/t/n``."""
    i = int(token.split("/", 1)[0])
    return i - 1 if i > 0 else n + i  # negative: relative to the vertices so far


def read_obj(path):
    """Positions and faces of a Wavefront OBJ file; polygons split into fans.

    Returns
    -------
    vertices : (n, 3) float
    faces : (m, 3) int
    """
    verts, faces = [], []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for number, line in enumerate(fh, 1):
            words = line.split()
            if not words:
                continue
            try:
                if words[0] == "v":
                    verts.append([float(x) for x in words[1:4]])
                    if len(verts[-1]) != 3:
                        raise ValueError("a vertex needs three coordinates")
                elif words[0] == "f":
                    idx = [_index(t, len(verts)) for t in words[1:]]
                    if len(idx) < 3:
                        raise ValueError("a face needs three or more vertices")
                    faces.extend([idx[0], idx[j], idx[j + 1]] for j in range(1, len(idx) - 1))
            except ValueError as exc:
                raise MeshIOError(f"{path}, line {number}: {exc}: {line.strip()[:80]!r}") from None
    v = np.array(verts, dtype=np.float64).reshape(-1, 3)
    f = np.array(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) and (f.min() < 0 or f.max() >= len(v)):
        raise MeshIOError(
            f"{path}: a face refers to vertex {int(f.max() + 1 if f.max() >= len(v) else f.min() + 1)}"
            f" (1-based), but the file has {len(v)} vertices"
        )
    return v, f
