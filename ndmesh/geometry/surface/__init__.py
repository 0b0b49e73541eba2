"""A closed triangle surface (STL, PLY, OBJ, OFF, VTK, VTP) as a geometry.

The signed distance is sampled once onto a background :class:`Grid` (exact
unsigned distances near the surface, sign by ray parity) and interpolated;
when ray parity and the surface normals disagree (self-intersections,
overlapping shells, non-manifold edges), the solid is the region of winding
number ≥ 1/2: the faces with that region on neither side or both sides are
dropped, and the sign comes from the winding number;
points within a few grid cells of the surface get the exact distance to the
triangles instead, so the engine's Newton projection lands on the true
surface and the final boundary vertices lie on the input triangles.
"""

from __future__ import annotations

import logging
import os
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import GeometryError
from ..base import Geometry
from ..features import _h_values
from ..points import distinct, kd_tree
from .distance import triangle_samples
from .features import (
    absorbed,
    feature_curves,
    patches,
    polylines,
    resampled,
    sharp_edges,
    vertex_normals,
)
from .read import read_triangles
from .solid import enclosed, note
from .topology import checked, face_areas, raw_arrays, signed_volume

log = logging.getLogger(__name__)

_PAD = 0.02  # bbox margin, times the box size
_GRID_PAD = 4  # grid cells beyond the bbox on each side
_RESOLUTION = (64, 160)  # default range of grid cells along the longest side
_THIN = (400, 2e7)  # a thin part's grid: cells along the longest side, nodes in all
MERGE = 0.5  # times the local h: a corner absorbs the feature points this close (features.absorbed)


class Surface(Geometry):
    """The solid bounded by a closed triangle surface.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        Triangles; exactly coincident vertices are merged (STL stores each
        face's vertices separately). The surface must be closed (or made
        closed by ``repair``) and orientable; it is re-oriented outward when
        needed. Self-intersecting, overlapping or nested shells and
        non-manifold edges are accepted: the solid is then where the winding
        number is at least 1/2, and :attr:`report` says what was found.
    feature_angle : float
        Edges whose two faces' normals differ by more than this many degrees
        are sharp features, kept in the mesh.
    repair : bool
        Also merge vertices closer than ``tol``, drop degenerate and
        duplicate faces, and close small holes (each with a fan of triangles
        round its centroid) before checking.
    tol : float, optional
        Merge distance for ``repair`` (default 1e-6 of the box diagonal).
    resolution : int, optional
        Background grid cells along the longest side of the box; by default
        the box size over two median edge lengths, clipped to 64 to 160,
        and finer for a thin part: two cells across its thickness
        (estimated as ``2 · volume / area``, a plate's), up to 400 cells and
        2·10⁷ nodes.
    winding : bool, optional
        True: take inside and outside from the winding number whatever the
        surface; False: refuse a surface on which ray parity is ambiguous.
        By default, the winding number is used where ray parity cannot be.

    Examples
    --------
    >>> v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    >>> f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> s = Surface(v, f)
    >>> round(s.volume, 6)
    0.166667
    >>> bool(s(np.array([[0.1, 0.1, 0.1]]))[0] < 0)
    True
    """

    dim = 3
    merges_close_features = True  # at MERGE·h (point_features): a scan's own creases

    def __init__(self, vertices: ArrayLike, faces: ArrayLike, *, feature_angle: float = 30.0,
                 repair: bool = False, tol: float | None = None, resolution: int | None = None,
                 winding: bool | None = None) -> None:
        v, f = raw_arrays(vertices, faces)
        self.vertices, self.faces, self._checks = checked(v, f, repair=repair, tol=tol)
        self.n_shells = self._checks["shells"]
        self.vertices.flags.writeable = False
        self.faces.flags.writeable = False
        self.feature_angle = float(feature_angle)
        if not 0 <= self.feature_angle <= 180:
            raise GeometryError(f"feature_angle must be in [0, 180] degrees, got {feature_angle}")
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        if resolution is None:  # cells of about two median edges, within limits
            corner = self.vertices[self.faces]
            e = np.linalg.norm(corner[:, 1] - corner[:, 0], axis=1)
            resolution = np.clip(float((hi - lo).max()) / (2 * np.median(e)), *_RESOLUTION)
            resolution = max(resolution, _thin_resolution(self.vertices, self.faces))
        if not 8 <= int(resolution) <= 1024:
            raise GeometryError(f"resolution must be 8 to 1024 grid cells, got {resolution}")
        self.resolution = int(resolution)
        margin = _PAD * float((hi - lo).max())
        self.bbox = np.array([lo - margin, hi + margin])
        self.spacing = float((hi - lo).max()) / self.resolution
        t = self.vertices[self.faces]
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        self.normals = n / np.linalg.norm(n, axis=1)[:, None]
        self.winding = None if winding is None else bool(winding)
        self._cache = None
        self._merge_memo = None  # (constant h, _merged at it)

    @classmethod
    def from_file(cls, path: str | os.PathLike, *, repair: bool = False, **options: Any) -> Surface:
        """Read a triangle surface: .stl (ASCII or binary), .ply, .obj, .off, .vtk, .vtp.

        Parameters
        ----------
        path : str or os.PathLike
        repair : bool
            See :class:`Surface`.
        **options
            ``feature_angle``, ``tol``, ``resolution``, ``winding``: see :class:`Surface`.
        """
        vertices, faces = read_triangles(path)
        try:
            return cls(vertices, faces, repair=repair, **options)
        except GeometryError as exc:
            raise GeometryError(f"{path}: {exc}") from exc

    # -- measures --------------------------------------------------------------
    @property
    def volume(self):
        """Enclosed volume (of the solid's boundary faces: see :attr:`report`)."""
        return signed_volume(self.vertices, self._solid[0])

    @property
    def area(self):
        """Surface area."""
        return float(face_areas(self.vertices, self.faces).sum())

    @property
    def solid_faces(self):
        """The faces that bound the solid, ``(k, 3) int``: all of :attr:`faces` for a clean
        surface; without those the winding number finds inside or outside it otherwise."""
        return self._solid[0]

    # -- distance ---------------------------------------------------------------
    @cached_property
    def _solid(self):
        """``(faces, normals, closest, grid, report)`` of the boundary of the solid."""
        dx = self.spacing
        lower = self.bbox[0] - _GRID_PAD * dx
        shape = np.ceil(np.ptp(self.bbox, axis=0) / dx).astype(np.int64) + 1 + 2 * _GRID_PAD
        return enclosed(self.vertices, self.faces, self.normals, self._checks,
                        grid=(lower, dx, shape), winding=self.winding)

    @property
    def _exact(self):
        return self._solid[2]

    @property
    def _grid(self):
        return self._solid[3]

    @property
    def report(self):
        """What was found and done: a dict, with a sentence under ``"note"``.

        Keys: ``shells``, ``overlapping`` (pairs of shells),
        ``non_manifold_edges``, ``holes_closed``, ``vertices_merged``,
        ``faces_dropped``, ``sign`` ("ray parity" or "winding number"),
        ``interior_faces`` (faces inside the solid, dropped), and how many
        grid nodes made ray parity ambiguous.
        """
        r = dict(self._solid[4])
        r["note"] = note(r)
        return r

    def _near(self, p):
        """Signed distance, and the exact answer for the points near the surface."""
        c = self._cache
        if c is not None and c[0].shape == p.shape and np.array_equal(c[0], p):
            return c[1]
        sg = self._grid
        band = sg.band_of(p)
        near = np.flatnonzero(band >= 0)
        far = np.flatnonzero(band < 0)
        d = np.empty(len(p))
        d[far] = sg.grid.distance(p[far])
        dist, q, _, sign, normal = sg.exact(p[near], band[near])
        d[near] = sign * dist
        out = (d, near, far, dist, q, sign, normal)
        self._cache = (p.copy(), out)
        return out

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._near(p)[0].copy()

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        _, near, far, dist, q, sign, normal = self._near(p)
        g = np.empty_like(p)
        g[far] = self._grid.grid.gradient(p[far])
        tiny = dist <= 1e-12 * self.spacing
        with np.errstate(divide="ignore", invalid="ignore"):
            exact = sign[:, None] * (p[near] - q) / dist[:, None]
        unit = normal / np.linalg.norm(normal, axis=1)[:, None]
        g[near] = np.where(tiny[:, None], unit, exact)
        return g

    def closest_points(self, p):
        """Exact closest points on the triangles and their faces.

        Parameters
        ----------
        p : (n, 3) float

        Returns
        -------
        q : (n, 3) float
        face : (n,) int
        """
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        sg = self._grid
        band = sg.band_of(p)
        near = band >= 0
        q, face = np.empty_like(p), np.empty(len(p), dtype=np.int64)
        q[near], face[near] = sg.exact(p[near], band[near])[1:3]
        q[~near], face[~near] = self._exact.query(p[~near])[1:3]
        return q, face

    def project(self, p, *, steps=None):
        """Exact projection onto the surface (``steps`` is ignored), ``(n, 3)``."""
        return self.closest_points(p)[0]

    # -- features and patches ---------------------------------------------------
    @cached_property
    def _features(self):
        faces, normals = self._solid[:2]
        edges, pairs, sharp = sharp_edges(self.vertices, faces, normals, angle=self.feature_angle)
        curves, corners = feature_curves(self.vertices, edges[sharp], angle=self.feature_angle)
        return edges[sharp], curves, corners, patches(faces, pairs, sharp)

    @property
    def feature_edges(self):
        """Sharp edges as vertex pairs, ``(k, 2) int``."""
        return self._features[0]

    @property
    def feature_curves(self):
        """Chains of sharp edges, a list of vertex index arrays (closed ones repeat the start)."""
        return self._features[1]

    def corners(self):
        return self.vertices[self._features[2]]

    def feature_points(self, h):
        """Corners, plus points along every feature curve at spacing about ``h``.

        A corner absorbs the feature points closer than ``MERGE`` times the
        local ``h`` (see :meth:`point_features`).

        Parameters
        ----------
        h : float or callable
            Spacing, or ``h(points (n, 3)) -> (n,)``.

        Returns
        -------
        (k, 3) float
        """
        return self._merged(h)[0]

    def sharp_curves(self, h):
        """The feature curves as polylines (:func:`.surface_features.polylines`)."""
        return polylines(self.vertices, self.feature_curves)

    def point_features(self, h):
        """The corners and the end points of the open feature curves, merged at scale ``h``.

        A scanned or finely tessellated surface has sharp edges between its
        own triangles, far closer together than the mesh size; fixed points
        that close would make flat cells. Greedily, in order, each kept corner
        absorbs the feature points within ``MERGE`` times the local ``h`` along
        the surface (not those across a thin wall, see :func:`.features.absorbed`).
        """
        return self._merged(h)[1]

    def _merged(self, h):
        """``(feature points, point features)`` at spacing ``h``, merged (see MERGE)."""
        key = None if callable(h) else float(h)
        if key is not None and self._merge_memo is not None and self._merge_memo[0] == key:
            return self._merge_memo[1]
        ends = [c.at(np.array([0.0, 1.0])) for c in self.sharp_curves(h) if not c.closed]
        corners = self._distinct(np.vstack([self._ranked_corners(), *ends]))
        own = self._distinct(np.vstack([corners, resampled(self.vertices, self.feature_curves, h)]))
        keep = absorbed(own, len(corners), MERGE * _h_values(h, own), self.distance, self._normals_at)
        out = (own[keep], own[keep[keep < len(corners)]])
        if key is not None:
            self._merge_memo = (key, out)
        return out

    def _normals_at(self, x):
        """Unit normals at surface points ``x (k, 3)``: the area-weighted mean of the faces
        round a vertex, else the normal of the nearest face, ``(k, 3)``."""
        dist, v = kd_tree(self.vertices).query(x)
        n = self._vertex_normals[v]
        off = dist > 1e-12 * self.spacing
        n[off] = self._solid[1][self.closest_points(x[off])[1]]
        return n / np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]

    @cached_property
    def _vertex_normals(self):
        return vertex_normals(self.vertices, *self._solid[:2])

    def _ranked_corners(self):
        """The corners, those where more feature edges meet first (they absorb the others)."""
        idx = self._features[2]
        degree = np.bincount(self.feature_edges.ravel(), minlength=len(self.vertices))[idx]
        return self.vertices[idx[np.argsort(-degree, kind="stable")]]

    def _distinct(self, pts):
        """``pts (k, 3)`` without repeats (to 1e-9 of the extent), in first-seen order."""
        if len(pts) == 0:
            return pts
        return pts[distinct(pts, float(np.ptp(self.bbox, axis=0).max()))]

    @property
    def face_patches(self):
        """Patch id of each face of the solid's boundary: regions between sharp edges."""
        return self._features[3]

    @property
    def n_patches(self):
        """Number of patches."""
        return int(self.face_patches.max()) + 1

    def patch_ids(self, p):
        """Patch of the face nearest to each point ``p (n, 3)``, ``(n,) int``."""
        return self.face_patches[self.closest_points(p)[1]]

    def sample_points(self, spacing):
        """Points on the surface, every surface point within ``spacing`` of one.

        The vertices are included, and the edges are sampled at ``spacing``.

        Returns
        -------
        (k, 3) float
        """
        s = float(spacing)
        if not s > 0:
            raise GeometryError(f"spacing must be positive, got {spacing}")
        faces = self._solid[0]
        inner = triangle_samples(self.vertices[faces], s)[0]
        e = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
        p0, p1 = self.vertices[e[:, 0]], self.vertices[e[:, 1]]
        n = np.ceil(np.linalg.norm(p1 - p0, axis=1) / s).astype(np.int64)
        k = np.repeat(np.arange(len(e)), n)
        t = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
        along = p0[k] + t[:, None] * (p1[k] - p0[k])
        return np.vstack([self.vertices, along, inner])

    def __repr__(self):
        return f"Surface(vertices={len(self.vertices)}, faces={len(self.faces)})"


def _thin_resolution(vertices, faces):
    """Cells along the longest side that put two across a thin part, within ``_THIN``."""
    ext = np.ptp(vertices, axis=0)
    thick = 2 * abs(signed_volume(vertices, faces)) / face_areas(vertices, faces).sum()
    if not thick > 0:
        return 0
    res = min(float(ext.max()) / (thick / 2), _THIN[0])
    nodes = np.prod(ext / ext.max() * res + 1)
    if nodes > _THIN[1]:
        res *= (_THIN[1] / nodes) ** (1 / 3)
    if res > _RESOLUTION[1]:
        log.info("thin part (about %.3g thick): %d grid cells along the longest side",
                 thick, int(res))
    return res
