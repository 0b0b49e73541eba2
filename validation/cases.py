"""The validation cases: shapes, sizes, exact volumes and exact surfaces.

A :class:`Case` names a shape and a target edge length ``h``. Everything a
tool or a metric needs about the shape comes from here, in plain numpy:

* :func:`domain` — the ndmesh geometry (signed distance, negative inside);
* :func:`exact_volume` — the analytic volume (the nut: the volume enclosed by
  the input surface);
* :func:`exact_surface_samples` — points on the exact boundary, corners and
  feature edges included, for the exact-surface-to-mesh half of the
  Hausdorff distance;
* :func:`boundary_polygon` — the 2-D input boundary (segments) for Triangle.

The 3-D input surface of the surface tools is made in
:mod:`validation.tools.surface`.
"""

import math
import os
from dataclasses import asdict, dataclass

import numpy as np

TOOLS_3D = ("ndmesh", "tetgen", "pytetwild", "gmsh-netgen", "gmsh-hxt")
TOOLS_2D = ("ndmesh", "gmsh-frontal", "triangle")
TOOLS_4D = ("ndmesh", "ndmesh-baseline")
SHAPES = ("ball", "cube", "cube-minus-ball", "torus", "nut", "disk", "square-hole", "ball4", "ball4-minus-ball")
TITLES = {
    "ball": "unit ball",
    "cube": "unit cube [0,1]^3",
    "cube-minus-ball": "cube [-1,1]^3 minus ball r=0.5",
    "torus": "torus R=1, r=0.4",
    "nut": "nut.ply (pyvista example)",
    "disk": "unit disk (2-D)",
    "square-hole": "square [-1,1]^2 minus disk r=0.5 (2-D)",
    "ball4": "unit ball (4-D)",
    "ball4-minus-ball": "unit ball minus ball r=0.5 (4-D)",
}
TORUS_R, TORUS_r = 1.0, 0.4
HOLE_R = 0.5


@dataclass(frozen=True)
class Case:
    """One shape at one target edge length.

    Attributes
    ----------
    shape : str
        One of :data:`SHAPES`.
    h : float
        Target edge length given to ndmesh (in the shape's units).
    """

    shape: str
    h: float

    @property
    def name(self):
        return f"{self.shape}-h{self.h:g}"

    @property
    def title(self):
        return f"{TITLES[self.shape]}, h={self.h:g}"

    @property
    def dim(self):
        return {"disk": 2, "square-hole": 2, "ball4": 4, "ball4-minus-ball": 4}.get(self.shape, 3)

    @property
    def tools(self):
        return {2: TOOLS_2D, 3: TOOLS_3D, 4: TOOLS_4D}[self.dim]

    def to_dict(self):
        return {**asdict(self), "name": self.name, "title": self.title, "dim": self.dim}


FULL = (
    Case("ball", 0.1),
    Case("ball", 0.05),
    Case("cube", 0.1),
    Case("cube-minus-ball", 0.1),
    Case("torus", 0.1),
    Case("nut", 2.5),
    Case("disk", 0.05),
    Case("square-hole", 0.05),
    Case("ball4", 0.2),
    Case("ball4-minus-ball", 0.2),
)
QUICK = (Case("ball", 0.2), Case("cube", 0.25), Case("disk", 0.1), Case("ball4", 0.4))


def select(names, *, quick=False):
    """The cases to run: by name (``ball-h0.1``, any h) or by shape (``ball``), else all."""
    pool = QUICK if quick else FULL
    if not names:
        return list(pool)
    chosen = []
    for n in names:
        shape, _, h = n.rpartition("-h")
        if n in SHAPES:
            chosen.extend(c for c in pool if c.shape == n)
        elif shape in SHAPES and _positive_number(h):
            chosen.append(Case(shape, float(h)))
        else:
            raise ValueError(f"unknown case {n!r}: give a shape {SHAPES} or SHAPE-hSIZE such as ball-h0.1")
    return chosen


def _positive_number(text):
    try:
        return float(text) > 0
    except ValueError:
        return False


def nut_path():
    """Path of ``nut.ply`` shipped in the pyvista wheel (found without importing pyvista)."""
    import importlib.util

    spec = importlib.util.find_spec("pyvista")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("nut.ply comes with pyvista: pip install pyvista")
    path = os.path.join(spec.submodule_search_locations[0], "examples", "nut.ply")
    if not os.path.exists(path):
        raise FileNotFoundError(f"nut.ply not found at {path}")
    return path


def read_nut():
    """The nut's closed triangle surface: ``points (n, 3)``, ``triangles (m, 3)``."""
    import meshio

    m = meshio.read(nut_path())
    tri = np.concatenate([c.data for c in m.cells if c.type == "triangle"])
    return np.asarray(m.points, dtype=np.float64), np.asarray(tri, dtype=np.int64)


def domain(case):
    """The ndmesh geometry of ``case`` (imports ndmesh)."""
    import ndmesh

    s = case.shape
    if s == "ball":
        return ndmesh.Ball([0, 0, 0], 1.0)
    if s == "cube":
        return ndmesh.Box([0, 0, 0], [1, 1, 1])
    if s == "cube-minus-ball":
        return ndmesh.Box([-1, -1, -1], [1, 1, 1]) - ndmesh.Ball([0, 0, 0], HOLE_R)
    if s == "torus":
        return ndmesh.Torus([0, 0, 0], TORUS_R, TORUS_r)
    if s == "disk":
        return ndmesh.Ball([0, 0], 1.0)
    if s == "square-hole":
        return ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0, 0], HOLE_R)
    if s == "ball4":
        return ndmesh.Ball(np.zeros(4), 1.0)
    if s == "ball4-minus-ball":
        return ndmesh.Ball(np.zeros(4), 1.0) - ndmesh.Ball(np.zeros(4), HOLE_R)
    if s == "nut":
        surface = getattr(ndmesh, "Surface", None)
        if surface is None or not hasattr(surface, "from_file"):
            raise RuntimeError("Surface not available")
        return surface.from_file(nut_path())
    raise ValueError(f"unknown shape {s!r}")


def enclosed_volume(points, triangles):
    """Volume enclosed by a closed triangle surface (divergence theorem), ``> 0``."""
    a, b, c = (points[triangles[:, k]] for k in range(3))
    return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)


def exact_volume(case):
    """The exact volume (area in 2-D) of the case's domain."""
    s = case.shape
    ball3 = 4.0 / 3.0 * math.pi
    return {
        "ball": ball3,
        "cube": 1.0,
        "cube-minus-ball": 8.0 - ball3 * HOLE_R**3,
        "torus": 2.0 * math.pi**2 * TORUS_R * TORUS_r**2,
        "disk": math.pi,
        "square-hole": 4.0 - math.pi * HOLE_R**2,
        "ball4": math.pi**2 / 2.0,
        "ball4-minus-ball": math.pi**2 / 2.0 * (1 - HOLE_R**4),
    }.get(s) or enclosed_volume(*read_nut())


def _sphere(n, dim, radius=1.0):
    """About ``n`` well-spread points on the sphere of ``radius`` in ``dim`` dimensions."""
    if dim == 2:
        t = np.linspace(0, 2 * math.pi, max(int(n), 8), endpoint=False)
        return radius * np.column_stack([np.cos(t), np.sin(t)])
    if dim == 3:  # Fibonacci lattice
        k = np.arange(max(int(n), 16)) + 0.5
        z = 1 - 2 * k / len(k)
        phi = math.pi * (1 + 5**0.5) * k
        rho = np.sqrt(1 - z**2)
        return radius * np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])
    x = np.random.default_rng(0).standard_normal((max(int(n), 16), dim))
    return radius * x / np.linalg.norm(x, axis=1, keepdims=True)


def _box_surface(lo, hi, spacing):
    """Grid points on every face of the box ``[lo, hi]`` (edges and corners included)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    d = len(lo)
    axes = [np.linspace(lo[k], hi[k], int(math.ceil((hi[k] - lo[k]) / spacing)) + 1) for k in range(d)]
    out = []
    for k in range(d):
        others = [axes[j] for j in range(d) if j != k]
        grid = np.stack(np.meshgrid(*others, indexing="ij"), axis=-1).reshape(-1, d - 1)
        for value in (lo[k], hi[k]):
            out.append(np.insert(grid, k, value, axis=1))
    return np.concatenate(out)


def exact_surface_samples(case, spacing):
    """Points on the exact boundary, about ``spacing`` apart ``(k, dim)``."""
    s, d = case.shape, case.dim
    if s in ("ball", "disk", "ball4"):
        area = {2: 2 * math.pi, 3: 4 * math.pi, 4: 2 * math.pi**2}[d]
        return _sphere(area / spacing ** (d - 1), d)
    if s == "cube":
        return _box_surface([0, 0, 0], [1, 1, 1], spacing)
    if s == "ball4-minus-ball":
        return np.concatenate([_sphere(2 * math.pi**2 * r**3 / spacing**3, 4, r) for r in (1.0, HOLE_R)])
    if s in ("cube-minus-ball", "square-hole"):
        hole_area = (2 * math.pi if d == 2 else 4 * math.pi) * HOLE_R ** (d - 1)
        hole = _sphere(hole_area / spacing ** (d - 1), d, HOLE_R)
        return np.concatenate([_box_surface(-np.ones(d), np.ones(d), spacing), hole])
    if s == "torus":
        nu = int(math.ceil(2 * math.pi * (TORUS_R + TORUS_r) / spacing))
        nv = int(math.ceil(2 * math.pi * TORUS_r / spacing))
        u, v = np.meshgrid(*(np.linspace(0, 2 * math.pi, n, endpoint=False) for n in (nu, nv)))
        rho = TORUS_R + TORUS_r * np.cos(v)
        return np.column_stack([(rho * np.cos(u)).ravel(), (rho * np.sin(u)).ravel(), (TORUS_r * np.sin(v)).ravel()])
    if s == "nut":
        from .fidelity import facet_samples

        points, tri = read_nut()
        return facet_samples(points, tri, spacing=spacing)
    raise ValueError(f"unknown shape {s!r}")


def hole_points(case):
    """A point inside each hole of the domain ``(k, dim)`` (for TetGen's and Triangle's carving)."""
    if case.shape in ("cube-minus-ball", "square-hole"):
        return np.zeros((1, case.dim))
    return np.zeros((0, case.dim))


def boundary_polygon(case):
    """The 2-D input boundary at edge length about ``h``.

    Returns
    -------
    points : (n, 2) float
        On the exact boundary (corners included).
    segments : (n, 2) int
    holes : (k, 2) float
        A point inside each hole.
    """
    h = case.h

    def loop(pts, start):
        n = len(pts)
        return np.column_stack([np.arange(n), (np.arange(n) + 1) % n]) + start

    if case.shape == "disk":
        circle = _sphere(2 * math.pi / h, 2)
        return circle, loop(circle, 0), np.zeros((0, 2))
    if case.shape == "square-hole":
        m = int(math.ceil(2 / h))
        t = np.linspace(-1, 1, m + 1)[:-1]
        one = np.ones_like(t)
        square = np.concatenate([np.column_stack(c) for c in ((t, -one), (one, t), (-t, one), (-one, -t))])
        circle = _sphere(2 * math.pi * HOLE_R / h, 2, HOLE_R)
        segs = np.concatenate([loop(square, 0), loop(circle, len(square))])
        return np.concatenate([square, circle]), segs, hole_points(case)
    raise ValueError(f"{case.shape} is not a 2-D case")
