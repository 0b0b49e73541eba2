"""The validity gate: checks that a simplex mesh is a mesh of its domain.

:func:`validity` runs four checks on ``points (n, d) float64`` and
``cells (m, d + 1) int`` and returns a :class:`Checks` record:

1. ``oriented``: every cell has a positive volume that is not negligible;
2. ``closed``: the boundary is a closed manifold (no open ridges);
3. ``inside``: with a domain, every vertex is inside it, to a tolerance;
4. ``on_surface``: with a domain, every boundary vertex is on its surface.

:func:`gate` turns a failed record into an
:class:`~ndmesh.errors.InvalidMeshError` (``strict=True``) or an
:class:`~ndmesh.errors.InvalidMeshWarning`. Nothing here prints or changes
its input.
"""

import logging
import warnings
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from . import simplices
from .errors import InvalidMeshError, InvalidMeshWarning, NdmeshError

log = logging.getLogger(__name__)

# A cell is flat when volume <= VOLUME_TOL * regular_volume(d) * rms_edge**d.
# That ratio is scale-free, 1 for the regular simplex and below 1 otherwise.
# The rounding noise of the determinant is about d * eps * |x| / L relative
# (|x| the coordinates' size, L the edge), ~1e-15 for a mesh near the unit
# box, so a cell under 1e-12 has no trustworthy sign; it also has a condition
# number above 1e12, the end of double precision. Meshes of the fingerprint
# cases have a smallest ratio of 0.10 (4-D) to 0.80 (2-D): 11 orders above.
VOLUME_TOL = 1e-12
# Distances over the local size h(x) (benchmarks/validity_tolerances-results.md):
# on the 14 fingerprint cases and 8 others (non-SDF implicit, Grid, curved STL,
# graded, 3 iterations, no sliver stage), seeds 0-2, the largest vertex distance
# and the largest |distance| of a boundary vertex are both 3.1e-15 h: the final
# Newton steps are exact. An Implicit with a wrong user gradient (1.5x, or tilted
# by 0.3) leaves 1.0e-6 h. 1e-3 h is 1000x that and 50x below constraints.SNAP = 0.05
# h, the depth under which points are snapped onto the boundary, so a boundary
# vertex off the surface by more is one the finish never put there.
INSIDE_TOL = 1e-3
SURFACE_TOL = 1e-3
SHOWN = 3  # offenders whose coordinates a failure line names

RIDGE_NAMES = {1: "vertex", 2: "edge", 3: "triangle"}


@dataclass(frozen=True, eq=False)
class Check:
    """The outcome of one check.

    Attributes
    ----------
    name : str
        ``"oriented"``, ``"closed"``, ``"inside"`` or ``"on_surface"``.
    offenders : (k,) int or (k, d - 1) int
        Indices of the failing cells or vertices, or the open ridges.
    total : int
        How many cells, ridges or vertices were checked (0 for ridges).
    where : (min(k, SHOWN), d) float
        Coordinates of the first offenders (centroids of cells and ridges).
    detail : str
        Completes the failure line: what is wrong, by how much.
    worst : float or None
        The largest excess for the distance checks, over h.
    """

    name: str
    offenders: np.ndarray
    total: int
    where: np.ndarray
    detail: str = ""
    worst: float = None

    def __post_init__(self):
        for key in ("offenders", "where"):
            a = np.array(getattr(self, key), copy=True)
            a.setflags(write=False)
            object.__setattr__(self, key, a)

    @property
    def count(self):
        """Number of offenders."""
        return len(self.offenders)

    @property
    def ok(self):
        """True when nothing failed."""
        return self.count == 0

    def line(self):
        """One line naming the check, how many failed and where; ``None`` if ok."""
        if self.ok:
            return None
        at = ", ".join("(" + ", ".join(f"{x:.4g}" for x in w) + ")" for w in self.where)
        more = ", ..." if self.count > len(self.where) else ""
        return f"{self.name}: {self.detail}; first at {at}{more}"

    def as_dict(self):
        """``{"ok", "count", "first"[, "worst"]}`` in plain JSON types."""
        out = {
            "ok": self.ok,
            "count": self.count,
            "first": self.offenders[:SHOWN].tolist(),
        }
        if self.worst is not None:
            out["worst"] = float(self.worst)
        return out


@dataclass(frozen=True, eq=False)
class Checks:
    """The outcomes of :func:`validity`; the distance checks are ``None`` without a domain.

    Examples
    --------
    >>> import numpy as np
    >>> c = validity([[0, 0], [1, 0], [0, 1]], [[0, 2, 1]])
    >>> c.valid
    False
    >>> c.failures()[0].split(":")[0]
    'oriented'
    """

    oriented: Check
    closed: Check
    inside: Check = None
    on_surface: Check = None

    def ran(self):
        """The checks that ran, in order, as a list of :class:`Check`."""
        return [c for c in (self.oriented, self.closed, self.inside, self.on_surface) if c]

    @property
    def valid(self):
        """True when every check that ran passed."""
        return all(c.ok for c in self.ran())

    def failures(self):
        """One human-readable line per failed check (an empty list when valid)."""
        return [c.line() for c in self.ran() if not c.ok]

    def as_dict(self):
        """``{"valid": bool, "oriented": {"ok", "count", ...}, ...}`` for ``mesh.info["checks"]``.

        Only the checks that ran appear. All values are plain bool, int,
        float and lists, so ``json.dumps`` takes the result.
        """
        return {"valid": self.valid, **{c.name: c.as_dict() for c in self.ran()}}


def reference_volumes(points, cells):
    """Volume of the regular simplex with each cell's rms edge length, ``(m,)``.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    """
    p, c = np.asarray(points, dtype=np.float64), np.asarray(cells)
    d = p.shape[1]
    sq = np.zeros(len(c))
    for i, j in combinations(range(c.shape[1]), 2):
        sq += ((p[c[:, i]] - p[c[:, j]]) ** 2).sum(axis=1)
    rms = np.sqrt(sq / (d * (d + 1) / 2))
    return simplices.regular_volume(d) * rms**d


def local_size(points, h, cells=None):
    """The size ``(n,)`` at each point: ``h``, ``h(points)``, or, for ``h=None``,
    the mean length of the edges at each vertex of ``cells``.

    Parameters
    ----------
    points : (n, d) float
    h : float, callable ``(n, d) -> (n,)`` or None
    cells : (m, d + 1) int, needed when ``h`` is None
    """
    p = np.asarray(points, dtype=np.float64)
    if callable(h):
        return np.broadcast_to(np.asarray(h(p), dtype=np.float64), (len(p),))
    if h is not None:
        return np.full(len(p), float(h))
    e = simplices.edges(cells)
    length = np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1)
    total = np.bincount(e.ravel(), np.repeat(length, 2), minlength=len(p))
    used = np.bincount(e.ravel(), minlength=len(p))
    return np.where(used > 0, total / np.maximum(used, 1), np.inf)


def validity(points, cells, domain=None, *, h=None):
    """Check that ``cells`` make a valid mesh of ``domain``.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    domain : Geometry, optional
        ``domain.distance(p)`` negative inside. Without it only checks 1 and 2 run.
    h : float or callable, optional
        The target size that scales the distance tolerances; without it, the
        mean edge length at each vertex.

    Returns
    -------
    Checks
        ``oriented``: cells whose volume is at most ``VOLUME_TOL`` times the
        regular simplex volume of their rms edge (negative, zero or NaN).
        ``closed``: ridges of the boundary in other than two boundary facets.
        ``inside``: vertices with ``distance > INSIDE_TOL * h``.
        ``on_surface``: boundary vertices with ``|distance| > SURFACE_TOL * h``.

    Examples
    --------
    >>> import ndmesh
    >>> ball = ndmesh.Ball([0, 0], 1.0)
    >>> m = ndmesh.generate(ball, 0.3)
    >>> validity(m.points, m.cells, ball, h=0.3).valid
    True
    """
    p, c = np.asarray(points, dtype=np.float64), np.asarray(cells)
    if p.ndim != 2 or c.ndim != 2 or c.shape[1] != p.shape[1] + 1:
        raise NdmeshError(f"validity needs points (n, d) and cells (m, d + 1), got "
                          f"{p.shape} and {c.shape}")
    out = {"oriented": _oriented(p, c), "closed": _closed(p, c)}
    if domain is not None:
        dist = np.asarray(domain.distance(p), dtype=np.float64) / local_size(p, h, c)
        out["inside"] = _inside(p, dist)
        out["on_surface"] = _on_surface(p, c, dist)
    return Checks(**out)


def gate(points, cells, domain=None, *, h=None, strict=True):
    """Run :func:`validity`; on failure raise (``strict``) or warn.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    domain : Geometry, optional
    h : float or callable, optional
        As for :func:`validity`.
    strict : bool
        Raise on failure; else warn and return the record.

    Returns
    -------
    Checks
        For ``mesh.info["checks"] = gate(...).as_dict()``.

    Raises
    ------
    InvalidMeshError
        When a check fails and ``strict`` is true; else an
        :class:`~ndmesh.errors.InvalidMeshWarning` is issued.
    """
    checks = validity(points, cells, domain, h=h)
    if checks.valid:
        log.debug("validity: %d checks passed", len(checks.ran()))
    elif strict:
        raise InvalidMeshError(checks)
    else:
        warnings.warn(InvalidMeshWarning(checks), stacklevel=2)
    return checks


def _oriented(p, c):
    vol = simplices.signed_volumes(p, c)
    flat = ~(vol > VOLUME_TOL * reference_volumes(p, c))  # NaN counts as flat
    bad = np.flatnonzero(flat)
    neg = int((vol[bad] < 0).sum())
    detail = (f"{len(bad)} of {len(c)} cells not positively oriented "
              f"({neg} inverted, {len(bad) - neg} flat: volume <= {VOLUME_TOL:g} x regular)")
    if len(bad) == len(c) == neg:
        detail += "; all are inverted: the file may use the opposite orientation"
    return Check("oriented", bad, len(c), _centroids(p, c[bad[:SHOWN]]), detail)


def _closed(p, c):
    ridges = simplices.open_ridges(c)
    d = p.shape[1]
    name = RIDGE_NAMES.get(d - 1, f"{d - 2}-face")
    plural = "" if len(ridges) == 1 else ("es" if name == "vertex" else "s")
    detail = f"{len(ridges)} boundary {name}{plural} not in exactly 2 boundary facets"
    if len(ridges):
        bf = simplices.boundary_facets(c)
        all_r = np.sort(np.concatenate([np.delete(bf, i, axis=1) for i in range(d)]), axis=1)
        seen = [int((all_r == r).all(axis=1).sum()) for r in ridges[:SHOWN]]
        detail += f" (the first in {', '.join(map(str, seen))}; 4 or more is a pinch)"
    return Check("closed", ridges, 0, _centroids(p, ridges[:SHOWN]), detail)


def _inside(p, dist):
    bad = np.flatnonzero(~(dist <= INSIDE_TOL))
    worst = float(np.nanmax(dist)) if len(p) else 0.0
    detail = (f"{len(bad)} of {len(p)} vertices outside the domain by more than "
              f"{INSIDE_TOL:g} h (up to {worst:.3g} h)")
    return Check("inside", bad, len(p), p[bad[:SHOWN]], detail, worst)


def _on_surface(p, c, dist):
    bnd = np.unique(simplices.boundary_facets(c))
    off = np.abs(dist[bnd])
    bad = bnd[~(off <= SURFACE_TOL)]
    worst = float(np.nanmax(off)) if len(bnd) else 0.0
    detail = (f"{len(bad)} of {len(bnd)} boundary vertices off the surface by more than "
              f"{SURFACE_TOL:g} h (up to {worst:.3g} h)")
    return Check("on_surface", bad, len(bnd), p[bad[:SHOWN]], detail, worst)


def _centroids(p, rows):
    return p[rows].mean(axis=1) if len(rows) else np.zeros((0, p.shape[1]))
