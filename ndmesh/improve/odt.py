"""Optimal Delaunay triangulation (ODT) smoothing: sweeps of vertex moves.

Chen and Xu's ODT update moves a vertex to the volume-weighted mean of the
circumcentres of its cells, ``x* = Σ|τ| c_τ / Σ|τ|``, the minimiser over
``x`` of the interpolation error of ``|x|²`` on its star. With a Delaunay
retriangulation after each sweep (the caller's) the iteration lifts the mean
cell quality. Each vertex moves as its :class:`~ndmesh.constraints.Constraint`
allows: interior vertices relax toward ``x*``; boundary vertices on a smooth
part of the surface move by the tangential part of the same update and are
projected back, those beside flat features within their faces (and, with
``Settings.slide_edges``, the samples of straight sharp edges along them);
crease and fixed vertices stay.
:func:`rounds` is what ``generate`` runs after the loop: rounds of sweeps,
each round ending with the final triangulation again (4-D) or not (3-D).
"""

import time

import numpy as np

from .. import linalg
from ..constraints import FRAME, FREE, SLIDE, classified, moved
from ..distmesh import final as finish
from ..distmesh.delaunay import no_cells
from ..simplices import signed_volumes
from ..sizing import as_size_function


def circumcentres(points, cells):
    """Circumcentres ``(m, d)`` of the non-degenerate ``cells``.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    """
    X = points[cells]
    E = X[:, 1:] - X[:, :1]
    with np.errstate(divide="ignore", invalid="ignore"):  # flat cells: inf, then NaN targets
        offset = np.einsum("mij,mj->mi", linalg.inv(E), 0.5 * (E**2).sum(axis=2))
    return X[:, 0] + offset


def targets(points, cells):
    """ODT positions ``(n, d)``: volume-weighted circumcentre mean per vertex (NaN if unused)."""
    n, d = points.shape
    vol = np.abs(signed_volumes(points, cells))
    c = circumcentres(points, cells)
    flat = cells.ravel()
    with np.errstate(invalid="ignore"):
        weight = np.bincount(flat, np.repeat(vol, d + 1), n)
        sums = np.stack(
            [np.bincount(flat, np.repeat(vol * c[:, k], d + 1), n) for k in range(d)], axis=1
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        return sums / weight[:, None]


def sweep(points, cells, domain, constraint, *, omega):
    """One ODT sweep; returns new points ``(n, d)`` (the input is not changed).

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
        Positively oriented, non-degenerate cells.
    domain : Geometry
    constraint : ndmesh.constraints.Constraint
        What each vertex may do. The sweep moves the free vertices, slides
        the ``SLIDE`` ones whose facets are not tilted (``untilted``: a whole
        star moves at once here) and moves the ``FRAME`` ones, and the tilted
        ``SLIDE`` ones that have a frame, within their flat faces
        (:func:`ndmesh.constraints.moved`); crease and fixed vertices stay.
    omega : float
        Relaxation factor in (0, 1].
    """
    goal = targets(points, cells)
    step = omega * (goal - points)
    c = constraint
    tilted = c.of(SLIDE) & ~c.untilted  # they move within their flat faces, or stay
    c = c.replace(kind=np.where(tilted & c.framed, np.int8(FRAME), c.kind))
    movers = c.of(FREE) | (c.of(SLIDE) & c.untilted) | c.of(FRAME)
    verts = np.flatnonzero(movers & np.isfinite(step).all(axis=1))
    return moved(points, verts, step[verts], c, domain)


def without_inversions(old, new, cells):
    """``new (n, d)`` with the vertices of cells it would invert kept at ``old`` (a new array).

    Reverting a vertex can flip a neighbouring cell in turn, so this repeats
    until every cell of ``cells`` is positively oriented, as it is at ``old``.
    """
    p = np.array(new, dtype=np.float64, copy=True)
    while True:
        bad = signed_volumes(p, cells) <= 0
        if not bad.any():
            return p
        back = np.unique(cells[bad])
        back = back[(p[back] != old[back]).any(axis=1)]
        if len(back) == 0:  # the inverted cells were inverted at ``old`` too
            return p
        p[back] = old[back]


def rounds(domain, p, t, labels, size, geps, h0, settings, deadline=None, edges=None):
    """ODT smoothing after the loop: ``settings.odt_rounds`` rounds of :func:`sweep`.

    Within a round the triangulation stays fixed; after it the points are
    triangulated again (:func:`ndmesh.distmesh.final.finished`) or, without that, a
    sweep never inverts a cell (:func:`without_inversions`). Interior vertices move,
    boundary vertices on smooth parts of the surface slide along it, fixed
    and sharp-feature vertices stay; the fixed points remain the first ones.
    The sliding changes the volume error a little; sliver removal, told the
    volume from before, wins it back first. No round starts after
    ``deadline`` (a ``time.perf_counter()`` value). ``p`` starts with the
    ``len(labels)`` fixed points; those whose label is marked in ``edges``
    (``(f,) bool`` by feature id: samples of sharp curves) move along their
    edge where it is straight. Returns ``(p, t, labels, rounds done)``.
    """
    count, sweeps, again = settings.odt_rounds, settings.odt_sweeps, settings.odt_retriangulate
    done = 0
    for _ in range(count):
        if deadline is not None and time.perf_counter() > deadline:
            break
        done += 1
        along = np.zeros(len(p), dtype=bool)
        if edges is not None:
            along[: len(labels)] = edges[labels]
        c = classified(p, t, domain, np.arange(len(p)) < len(labels), size, along=along)
        for _ in range(sweeps):
            new = sweep(p, t, domain, c, omega=settings.odt_omega)
            p = new if again else without_inversions(p, new, t)
        if again:
            p, t, labels = finish.finished(domain, p, t, labels, geps, h0, backend=settings.delaunay_backend)
            if len(t) == 0:
                raise no_cells(h0)
    return p, t, labels, done


def stage(state, domain, h, settings):
    """The improvement stage: :func:`rounds`; records the volume sliver removal must keep."""
    tic = time.perf_counter()
    p, t = state.points, state.cells
    volume = float(signed_volumes(p, t).sum()) if state.volume is None else state.volume
    size, h0 = state.size, state.h0
    if size is None:
        size, h0, _ = as_size_function(h, domain, geps=settings.geps)
    edges = state.edge_ids() if settings.slide_edges else None
    p, t, labels, done = rounds(
        domain, p, t, state.labels, size, settings.geps * h0, h0, settings, deadline=state.deadline,
        edges=edges,
    )
    seconds = time.perf_counter() - tic
    info = {**state.info, "n_fixed": len(labels)}
    info["timings"]["odt"] = seconds
    info["odt"] = {
        "rounds": settings.odt_rounds, "sweeps": settings.odt_rounds * settings.odt_sweeps,
        "retriangulated": settings.odt_retriangulate, "omega": settings.odt_omega, "seconds": seconds,
        "rounds_done": done,
    }
    return state.replace(points=p, cells=t, labels=labels, volume=volume, info=info)
