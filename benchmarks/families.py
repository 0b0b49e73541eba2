"""Shape families drawn from seeds: is the mesh valid and sliver-free on the shapes users bring?

Issue 20's benchmark. Each family is a function ``(rng, cells) -> (geometry,
h, facts)`` that draws one member from the generator (``cells`` is the rough
size aimed at); ``facts`` holds what the checks need: ``angle``, the smallest
input dihedral angle in degrees (None if unknown), and ``volume``, the exact
volume (None if unknown). Every member is meshed with the default pipeline
in its own subprocess with a time limit, so a crash, a hang or a MemoryError
is a recorded outcome. Per run the table gives validity (every cell
positively oriented with volume above 1e-10·h^d, no open ridge, every vertex
inside the domain within 0.1·h, every boundary vertex on the surface within
1e-3·h), the minimum dihedral angle, the mean radius ratio, the relative
volume error and the issue's targets: 100 % valid; in 3-D a minimum dihedral
of 25° where every input angle is at least 60°, else min(25°, 0.4 × the
smallest input angle); in 4-D 10°; mean q ≥ 0.90. Where a family knows its
input's corners and sharp edges (``facts["corners"]``, ``facts["edges"]``:
the extrusions and revolutions of :mod:`benchmarks.families_sweeps`, the
``Implicit`` lenses, capped quadrics, cut balls, spindles and cones of
:mod:`benchmarks.families_implicit`), every corner must be a mesh vertex and
every edge sample within 0.05·h of a boundary edge of the mesh (the corner
and edge gaps). Those ``Implicit`` members find their own features (the
default, ``features="auto"``); the ``-plain`` families are the same members
with ``features=None``, the search switched off.

    PYTHONPATH=. python -m benchmarks.families [CORPUS_FOLDER] [--seeds 0 1 2 3]
        [--families slanted csg3 ...] [--quick] [--timeout 240]

Without a folder the corpus family (every closed model in the folder) is
skipped. Output: markdown on stdout and in ``benchmarks/families-results.md``.
"""

import argparse
import itertools
import json
import os
import platform
import subprocess
import sys
import time
import warnings
from functools import partial

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection

import ndmesh
from benchmarks import families_implicit, families_sweeps
from ndmesh import quality
from ndmesh.simplices import boundary_facets, open_ridges, signed_volumes

CELLS = {3: (5_000, 20_000), 4: (5_000, 15_000)}  # the range a member's size is drawn from
QUICK = 1_500
CELLS_PER_VOLUME = {2: 2.3, 3: 6.0, 4: 20.0}  # cells ≈ C·V/h^d for the default pipeline
SURFACES = (".stl", ".ply", ".obj", ".off", ".vtk", ".vtp")
TOL_INSIDE, TOL_SURFACE, TOL_VOLUME = 0.1, 1e-3, 1e-10  # times h, h, h^d
TARGET_Q, TARGET_4D = 0.90, 10.0


def target_angle(d, angle):
    """The issue's minimum dihedral target for a member whose smallest input angle is ``angle``."""
    if d == 4:
        return TARGET_4D
    return 25.0 if angle is None or angle >= 60 else min(25.0, 0.4 * angle)


# -- helpers for facts ------------------------------------------------------------------
def _h(volume, d, cells):
    return float((CELLS_PER_VOLUME[d] * volume / cells) ** (1 / d))


def _rotation(rng, d):
    q, r = np.linalg.qr(rng.standard_normal((d, d)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _cap(r, height):
    """Volume of the cap of height ``height`` of a 3-ball of radius ``r``."""
    return np.pi * height**2 * (3 * r - height) / 3


def _box_volume(domain, boxes):
    """Exact volume of a CSG of axis-aligned boxes ``[(lo, hi), ...]``: its sign at the
    centres of the grid cut by every box face."""
    cuts = [np.unique(c) for c in np.concatenate([np.array(b) for b in boxes], axis=0).T]
    mids = np.stack(np.meshgrid(*[(c[1:] + c[:-1]) / 2 for c in cuts], indexing="ij"), -1)
    sizes = np.prod(np.stack(np.meshgrid(*[np.diff(c) for c in cuts], indexing="ij"), -1), -1)
    inside = domain(mids.reshape(-1, len(cuts))) < 0
    return float(sizes.ravel()[inside].sum())


def _polytope_volume(normals, offsets):
    """Exact volume of ``{x : normals·x <= offsets}`` (bounded, non-empty)."""
    A, b = np.asarray(normals, float), np.asarray(offsets, float)
    norm = np.linalg.norm(A, axis=1)
    d = A.shape[1]
    res = linprog(np.r_[np.zeros(d), -1], A_ub=np.c_[A, norm], b_ub=b,
                  bounds=[(None, None)] * d + [(0, None)])  # Chebyshev centre
    hs = HalfspaceIntersection(np.c_[A, -b], res.x[:d])
    return float(ConvexHull(hs.intersections).volume)


def _unit(g):
    return g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-300)


def crease_angle(domain, leaves, rng, n=300, probes=720):
    """Smallest interior angle (degrees) of ``domain`` where two ``leaves`` (the CSG's
    primitives) cross on its boundary, or None when no two cross there.

    Crease points come from Gauss-Newton onto both leaves' surfaces from random
    starts in the bbox; the angle is the share of a tiny circle in the plane of
    the two normals that lies inside, times 360°. Any dimension.
    """
    lo, hi = domain.bbox
    scale = float(np.linalg.norm(hi - lo))
    best = None
    for a, b in itertools.combinations(leaves, 2):
        x = lo + rng.random((n, len(lo))) * (hi - lo)
        for _ in range(40):
            F = np.stack([a.distance(x), b.distance(x)], 1)
            J = np.stack([a.gradient(x), b.gradient(x)], 1)  # (n, 2, d)
            JJ = J @ J.transpose(0, 2, 1) + 1e-14 * np.eye(2)
            x = x - (J.transpose(0, 2, 1) @ np.linalg.solve(JJ, F[:, :, None]))[:, :, 0]
        on = np.abs(np.stack([a.distance(x), b.distance(x), domain.distance(x)])).max(0)
        x = x[on < 1e-9 * scale]
        if not len(x):
            continue
        n1, n2 = _unit(a.gradient(x)), _unit(b.gradient(x))
        v = n2 - (n1 * n2).sum(1, keepdims=True) * n1
        keep = np.linalg.norm(v, axis=1) > 1e-3  # transversal crossings only
        x, n1, v = x[keep], n1[keep], _unit(v[keep])
        if not len(x):
            continue
        t = np.linspace(0, 2 * np.pi, probes, endpoint=False)[None, :, None]
        ring = x[:, None] + 1e-5 * scale * (np.cos(t) * n1[:, None] + np.sin(t) * v[:, None])
        share = (domain(ring.reshape(-1, len(lo))) < 0).reshape(len(x), probes).mean(1)
        # Two surfaces alone make a wedge of phi, 180° ± phi or 360° - phi (phi: the angle
        # of the normals); other rings met a third surface or a leaf's own edge: dropped.
        phi = np.degrees(np.arccos(np.clip((n1 * n2[keep]).sum(1), -1, 1)))[:, None]
        wedges = np.hstack([phi, 180 - phi, 180 + phi, 360 - phi])
        angle = 360 * share
        fits = (np.abs(wedges - angle[:, None]).min(1) < 2) & (share > 0) & (share < 1)
        if fits.any():
            low = float(angle[fits].min())
            best = low if best is None else min(best, low)
    return best


def _min_angle(*angles):
    known = [a for a in angles if a is not None]
    return min(known) if known else None


# -- 3-D families --------------------------------------------------------------------------
def coincident(rng, cells=None):
    """Box with a second box, cylinder or ball whose face is coplanar with, or 0.01–0.3·h
    from, one of the box's faces: union step, notch leaving a thin wall, stacked cylinder,
    ball nearly tangent inside or poking through."""
    a = rng.uniform(1, 2, 3)
    h = _h(a.prod(), 3, cells or rng.uniform(*CELLS[3]))
    A = ndmesh.Box(np.zeros(3), a)
    delta = 0.0 if rng.random() < 0.25 else rng.uniform(0.01, 0.3) * h
    sign = rng.choice([-1.0, 1.0])
    kind = int(rng.integers(4))
    if kind < 2:  # 0: union with a step of ±delta; 1: notch whose y-face sits delta off A's
        lo = np.array([rng.uniform(0.3, 0.7) * a[0], sign * delta, rng.uniform(0.2, 0.5) * a[2]])
        hi = np.array([a[0] + rng.uniform(0.3, 0.8), rng.uniform(0.4, 0.8) * a[1], a[2] + sign * delta])
        if kind == 1:
            hi[2] = a[2] + 1
        B = ndmesh.Box(lo, hi)
        geom = A | B if kind == 0 else A - B
        facts = {"angle": 90.0, "volume": _box_volume(geom, [(np.zeros(3), a), (lo, hi)])}
        name = ["union step", "notch"][kind]
    elif kind == 2:  # a cylinder standing on the top face, sunk delta into it
        r = rng.uniform(0.2, 0.4) * a[:2].min()
        c = rng.uniform(r, a[:2] - r)
        height = rng.uniform(0.5, 1.0)
        cyl = ndmesh.Cylinder([*c, a[2] - delta + height / 2], [0, 0, 1], r, height)
        geom = A | cyl
        facts = {"angle": 90.0, "volume": a.prod() + np.pi * r * r * (height - delta)}
        name = "stacked cylinder"
    else:  # a ball inside, its surface delta from the top face (sign < 0: poking through)
        r = rng.uniform(0.25, 0.45) * a.min()
        r = min(r, 0.4999 * (a[:2].min() - 0.2))  # the centre's range below is not empty
        s = r + sign * delta  # depth of the centre under the top face
        c = [*rng.uniform(r + 0.1, a[:2] - r - 0.1), a[2] - s]
        ball = ndmesh.Ball(c, r)
        geom = A - ball
        inside = 4 / 3 * np.pi * r**3 - (_cap(r, r - s) if s < r else 0.0)
        angle = np.degrees(np.arccos(np.clip(s / r, -1, 1))) if s < r else None
        facts = {"angle": _min_angle(90.0, angle), "volume": a.prod() - inside}
        name = "ball near face"
    facts["member"] = f"{name}, offset {delta / h:.2f}·h" + ("" if kind == 2 else f" ({sign:+.0f})")
    return geom, h, facts


def reentrant(rng, cells=None):
    """Block with one to three corner or edge notches cut out and a box stacked on
    top: re-entrant edges and corners, every input angle 90° or 270°."""
    a = rng.uniform(1, 2, 3)
    h = _h(a.prod(), 3, cells or rng.uniform(*CELLS[3]))
    boxes = [(np.zeros(3), a)]
    geom = ndmesh.Box(*boxes[0])
    for _ in range(int(rng.integers(1, 4))):
        corner = rng.integers(0, 2, 3).astype(float)
        depth = rng.uniform(0.25, 0.5, 3) * a
        lo = np.where(corner, a - depth, -0.5)
        hi = np.where(corner, a + 0.5, depth)
        through = rng.integers(-1, 3)  # an axis the notch runs through (an edge notch), or none
        if through >= 0:
            lo[through], hi[through] = -0.5, a[through] + 0.5
        boxes.append((lo, hi))
        geom = geom - ndmesh.Box(lo, hi)
    lo = np.r_[rng.uniform(0.1, 0.4, 2) * a[:2], a[2] - rng.uniform(0.1, 0.3)]
    hi = np.r_[lo[:2] + rng.uniform(0.3, 0.6, 2) * a[:2], a[2] + rng.uniform(0.3, 0.6)]
    boxes.append((lo, hi))
    geom = geom | ndmesh.Box(lo, hi)
    return geom, h, {"angle": 90.0, "volume": _box_volume(geom, boxes),
                         "member": f"{len(boxes) - 2} notches"}


def slab(rng, cells=None):
    """Slab 1–3·h thick, optionally with a cylindrical hole 0.3–1.5·h from an edge, in a
    random orientation."""
    L = rng.uniform(1.5, 3, 2)
    k = rng.uniform(1, 3)
    h = float(np.sqrt(CELLS_PER_VOLUME[3] * L.prod() * k / (cells or rng.uniform(*CELLS[3]))))
    t = k * h
    geom = ndmesh.Box([0, 0, 0], [L[0], L[1], t])
    volume, member = L.prod() * t, f"{k:.2f}·h thick"
    if rng.random() < 0.6:
        r, w = rng.uniform(0.1, 0.25) * L.min(), rng.uniform(0.3, 1.5) * h
        c = [r + w, rng.uniform(r + w, L[1] - r - w)]
        geom = geom - ndmesh.Cylinder([*c, t / 2], [0, 0, 1], r, 3 * t)
        volume -= np.pi * r * r * t
        member += f", hole {w / h:.2f}·h from an edge"
    geom = geom.translated(-np.r_[L, t] / 2).rotated(_rotation(rng, 3))
    return geom, h, {"angle": 90.0, "volume": volume, "member": member}


def _within(rng, length, margin):
    """A uniform point of [margin, length - margin], the midpoint if that is empty."""
    return length / 2 + rng.uniform(-1, 1) * max(0.0, length / 2 - margin)


def _holes(rng, h_of):
    """Box, a cylinder through it 0.3–1.5·h from an edge, and a ball cutting its top face
    (centre 0.7·r below to 0.7·r above it) 0.3–1.5·h from another face."""
    a = np.r_[rng.uniform(1.6, 2.4), rng.uniform(1.2, 2, 2)]
    h = h_of(a.prod())
    box = ndmesh.Box(np.zeros(3), a)
    r, w = rng.uniform(0.15, 0.3) * a.min(), rng.uniform(0.3, 1.5) * h
    cyl = ndmesh.Cylinder([r + w, _within(rng, a[1], r + 2 * h), a[2] / 2], [0, 0, 1], r, a[2] + 1)
    rb, wb, s = rng.uniform(0.2, 0.3) * a.min(), rng.uniform(0.3, 1.5) * h, rng.uniform(-0.7, 0.7)
    ball = ndmesh.Ball([a[0] - rb - wb, _within(rng, a[1], rb + h), a[2] - s * rb], rb)
    geom = box - cyl - ball
    volume = a.prod() - np.pi * r * r * a[2] - (4 / 3 * np.pi * rb**3 - _cap(rb, rb - s * rb))
    angle = float(np.degrees(np.arccos(s)))  # the ball's rim on the top face
    return geom, h, {"angle": min(90.0, angle), "volume": volume,
                         "member": f"walls {w / h:.2f}·h, {wb / h:.2f}·h; rim angle {angle:.0f}°"}


def holes(rng, cells=None):
    n = cells or rng.uniform(*CELLS[3])
    return _holes(rng, lambda v: _h(v, 3, n))


def _lblock(rng, h_of, d=3):
    """L-block: a corner box and two legs, each overlapping it by 0.1·h; in 4-D times [0, T]."""
    t, D, Lx, Ly = rng.uniform(0.4, 0.8), rng.uniform(0.5, 1.5), rng.uniform(1, 2), rng.uniform(1, 2)
    T = rng.uniform(0.5, 1.0)
    h = h_of((Lx * t + (Ly - t) * t) * D * (T if d == 4 else 1))
    o = 0.1 * h
    boxes = [([0, 0, 0], [t, t, D]), ([t - o, 0, 0], [Lx, t, D]), ([0, t - o, 0], [t, Ly, D])]
    if d == 4:
        boxes = [(lo + [0], hi + [T]) for lo, hi in boxes]
    boxes = [(np.array(lo, float), np.array(hi, float)) for lo, hi in boxes]
    geom = ndmesh.Box(*boxes[0]) | ndmesh.Box(*boxes[1]) | ndmesh.Box(*boxes[2])
    return geom, h, {"angle": 90.0, "volume": _box_volume(geom, boxes), "member": f"arm {t:.2f} thick"}


def lblock(rng, cells=None):
    n = cells or rng.uniform(*CELLS[3])
    return _lblock(rng, lambda v: _h(v, 3, n))


def _planes(rng):
    """Two slanted planes meeting above the box [-1,1]x[-1,1]x[0,1] (random normals)."""
    while True:
        n1 = np.array([rng.uniform(0.2, 2), rng.uniform(1, 3), rng.uniform(-1, 1)])
        n2 = np.array([-rng.uniform(0.2, 2), rng.uniform(1, 3), rng.uniform(-1, 1)])
        p = np.array([rng.uniform(-0.3, 0.3), rng.uniform(0.1, 0.6), 0.5])
        normals = np.vstack([np.eye(3), -np.eye(3), n1, n2])
        offsets = np.r_[1, 1, 1, 1, 1, 0, n1 @ p, n2 @ p]
        volume = _polytope_volume(normals, offsets)
        if volume > 0.3:
            return n1, n2, n1 @ p, n2 @ p, volume


def _slanted(rng, h_of, d=3):
    """``Box([-1,-1,0],[1,1,1]) & HalfSpace(n1, o1) & HalfSpace(n2, o2)``; in 4-D times [0, T]."""
    n1, n2, o1, o2, volume = _planes(rng)
    T = rng.uniform(0.5, 1.0)
    pad = [0] * (d - 3)
    box = ndmesh.Box([-1, -1, 0] + pad, [1, 1, 1] + [T] * (d - 3))
    h = h_of(volume * (T if d == 4 else 1))
    leaves = [box, ndmesh.HalfSpace([*n1, *pad], o1), ndmesh.HalfSpace([*n2, *pad], o2)]
    geom = leaves[0] & leaves[1] & leaves[2]
    angle = crease_angle(geom, leaves, rng)
    return geom, h, {"angle": angle, "volume": volume * (T if d == 4 else 1),
                         "member": f"smallest input angle {angle:.1f}°"}


def slanted(rng, cells=None):
    n = cells or rng.uniform(*CELLS[3])
    return _slanted(rng, lambda v: _h(v, 3, n))


def _random_csg(rng, d, cells):
    """A random CSG tree of 3–5 balls, boxes (rotated half the time) and ellipsoids in
    [-1, 1]^d, kept only if it fills 5–90 % of its bbox."""
    def leaf():
        c, s = rng.uniform(-0.7, 0.7, d), rng.uniform(0.35, 0.9, d)
        kind = rng.integers(3)
        if kind == 0:
            return ndmesh.Ball(c, s[0])
        if kind == 1:
            return ndmesh.Ellipsoid(c, s)
        box = ndmesh.Box(-s, s)
        return (box.rotated(_rotation(rng, d)) if rng.random() < 0.5 else box).translated(c)

    while True:
        leaves, ops = [leaf()], ""
        geom = leaves[0]
        for _ in range(int(rng.integers(2, 5))):
            leaves.append(leaf())
            op = rng.choice(["|", "&", "-"], p=[0.45, 0.2, 0.35])
            if op == "&" and (np.minimum(geom.bbox[1], leaves[-1].bbox[1])
                              <= np.maximum(geom.bbox[0], leaves[-1].bbox[0])).any():
                op = "|"  # the bboxes do not overlap: the intersection would be empty
            geom = geom | leaves[-1] if op == "|" else geom & leaves[-1] if op == "&" else geom - leaves[-1]
            ops += op
        lo, hi = geom.bbox
        x = lo + rng.random((20_000, d)) * (hi - lo)
        share = float((geom(x) < 0).mean())
        if 0.05 < share < 0.9:
            break
    volume = share * np.prod(hi - lo)  # Monte Carlo: for h only, not a fact
    h = _h(volume, d, cells or rng.uniform(*CELLS[d]))
    return geom, h, {"angle": crease_angle(geom, leaves, rng), "volume": None,
                         "member": f"leaves {len(leaves)}, ops {ops}"}


def csg3(rng, cells=None):
    return _random_csg(rng, 3, cells)


def csg4(rng, cells=None):
    return _random_csg(rng, 4, cells)


def implicit_sharp(rng, cells=None, *, kinds=(0, 1, 2, 3), features="auto"):
    """``Implicit`` max of planes and quadrics: (0) a lens of two spheres, (1) a capped
    elliptic cylinder, (2) a capped hyperboloid, (3) a ball cut by 2–4 random planes.
    ``features`` is passed to ``Implicit`` (``"auto"``: it finds its sharp features)."""
    kind = int(rng.choice(kinds))
    bbox = np.array([[-1.8] * 3, [1.8] * 3])
    if kind == 0:
        r, e = rng.uniform(0.8, 1.2), rng.uniform(0.3, 1.5)
        parts = [lambda p, s=s: ((p - [s * e / 2, 0, 0]) ** 2).sum(1) - r * r for s in (-1, 1)]
        volume, name = 2 * _cap(r, r - e / 2), f"lens, separation {e / r:.2f}·r"
        sharp = partial(families_implicit.lens, r, e)
    elif kind == 1:
        ax, ay, c = rng.uniform(0.5, 1.4), rng.uniform(0.5, 1.4), rng.uniform(0.3, 1.2)
        parts = [lambda p: (p[:, 0] / ax) ** 2 + (p[:, 1] / ay) ** 2 - 1,
                 lambda p: p[:, 2] - c, lambda p: -p[:, 2] - c]
        volume, name = np.pi * ax * ay * 2 * c, "capped elliptic cylinder"
        sharp = partial(families_implicit.capped_cylinder, ax, ay, c)
    elif kind == 2:
        r, k, c = rng.uniform(0.4, 0.8), rng.uniform(0.7, 1.5), rng.uniform(0.5, 1.0)
        parts = [lambda p: p[:, 0] ** 2 + p[:, 1] ** 2 - (p[:, 2] / k) ** 2 - r * r,
                 lambda p: p[:, 2] - c, lambda p: -p[:, 2] - c]
        volume = np.pi * (2 * c * r * r + 2 * c**3 / (3 * k * k))
        name = "capped hyperboloid"
        sharp = partial(families_implicit.capped_hyperboloid, r, k, c)
    else:
        m = int(rng.integers(2, 5))
        normals = _unit(rng.standard_normal((m, 3)))
        offsets = rng.uniform(0.2, 0.8, m)
        parts = [lambda p: (p**2).sum(1) - 1.0] + [
            lambda p, nn=nn, o=o: p @ nn - o for nn, o in zip(normals, offsets)
        ]
        volume, name = None, f"ball cut by {m} planes"
        sharp = partial(families_implicit.cut_ball, normals, offsets)
    leaves = [ndmesh.Implicit(f, bbox) for f in parts]
    geom = ndmesh.Implicit(lambda p: np.max([f(p) for f in parts], axis=0), bbox, features=features)
    if volume is None:
        x = bbox[0] + rng.random((20_000, 3)) * np.ptp(bbox, axis=0)
        estimate = float((geom(x) < 0).mean() * np.prod(np.ptp(bbox, axis=0)))
    h = _h(volume or estimate, 3, cells or rng.uniform(*CELLS[3]))
    angle = crease_angle(geom, leaves, rng)
    corners, edges = sharp(h)
    return geom, h, {"angle": angle, "volume": volume, "member": f"{name}, input angle {angle:.0f}°",
                     "corners": corners, "edges": edges}


def cusp(rng, cells=None, *, kinds=(0, 1, 2, 3), features="auto"):
    """``Implicit`` solids with cusps (input angle 0): (0) a spindle with two cusp points,
    (1) a prism over y² < k²x³, (2) a prism over the astroid; and (3) a cone (apex 2·atan k).
    ``features`` as for :func:`implicit_sharp`; the spindle's tips and the cone's apex and
    rim are its known features (the prisms' are not listed)."""
    kind = int(rng.choice(kinds))
    k, L = rng.uniform(0.4, 1.0), rng.uniform(0.4, 1.0)
    angle = 0.0
    if kind == 0:
        f = lambda p: p[:, 0] ** 2 + p[:, 1] ** 2 - k * k * (1 - p[:, 2] ** 2) ** 3
        bbox, volume, name = [[-k, -k, -1], [k, k, 1]], np.pi * k * k * 32 / 35, "spindle"
    elif kind == 1:
        f = lambda p: np.maximum.reduce(
            [p[:, 1] ** 2 - k * k * p[:, 0] ** 3, p[:, 0] - 1, np.abs(p[:, 2]) - L])
        bbox, volume, name = [[0, -k, -L], [1, k, L]], 0.8 * k * 2 * L, "cusp prism y² < k²x³"
    elif kind == 2:
        f = lambda p: np.maximum(
            np.abs(p[:, 0]) ** (2 / 3) + np.abs(p[:, 1]) ** (2 / 3) - 1, np.abs(p[:, 2]) - L)
        bbox, volume, name = [[-1, -1, -L], [1, 1, L]], 3 * np.pi / 8 * 2 * L, "astroid prism"
    else:
        f = lambda p: np.maximum.reduce(
            [p[:, 0] ** 2 + p[:, 1] ** 2 - (k * p[:, 2]) ** 2, -p[:, 2], p[:, 2] - 1])
        bbox, volume, name = [[-k, -k, 0], [k, k, 1]], np.pi * k * k / 3, "cone"
        angle = float(np.degrees(min(2 * np.arctan(k), np.pi / 2 - np.arctan(k))))
    bbox = np.array(bbox, float) + [[-0.05], [0.05]]
    h = _h(volume, 3, cells or rng.uniform(*CELLS[3]))
    facts = {"angle": angle, "volume": volume, "member": name}
    if kind in (0, 3):
        sharp = families_implicit.spindle(h) if kind == 0 else families_implicit.cone(k, h)
        facts.update(corners=sharp[0], edges=sharp[1])
    return ndmesh.Implicit(f, bbox, features=features), h, facts


def extrusion(rng, cells=None):
    n = cells or rng.uniform(*CELLS[3])
    return families_sweeps.extrusion(rng, lambda v: _h(v, 3, n))


def revolution(rng, cells=None):
    n = cells or rng.uniform(*CELLS[3])
    return families_sweeps.revolution(rng, lambda v: _h(v, 3, n))


# -- 4-D families ----------------------------------------------------------------------------
def st_lblock(rng, cells=None):
    """The L-block times an interval (space-time, 4-D boxes)."""
    n = cells or rng.uniform(*CELLS[4])
    return _lblock(rng, lambda v: _h(v, 4, n), d=4)


def st_slanted(rng, cells=None):
    """The slanted-plane corner times an interval (4-D box and half-spaces)."""
    n = cells or rng.uniform(*CELLS[4])
    return _slanted(rng, lambda v: _h(v, 4, n), d=4)


def st_holes(rng, cells=None):
    """The holes block times [0, T], written as a user would: ``Implicit`` of the 3-D
    distance, intersected with a 4-D box (the 3-D features are not known to the mesher)."""
    n, T = cells or rng.uniform(*CELLS[4]), rng.uniform(0.5, 1.0)
    g3, h, facts = _holes(rng, lambda v: _h(v * T, 4, n))
    lo, hi = g3.bbox
    prism = ndmesh.Implicit(lambda p: g3.distance(p[:, :3]), [[*lo, -0.1], [*hi, T + 0.1]])
    geom = prism & ndmesh.Box([*lo - 0.1, 0], [*hi + 0.1, T])
    return geom, h, dict(facts, volume=facts["volume"] * T)


def corpus_member(path):
    def model(rng, cells=None):
        """A closed surface model from the corpus, at a size drawn from the range."""
        surface = ndmesh.Surface.from_file(path)
        v, f = surface.vertices, surface.faces
        n = surface.normals
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        order = np.lexsort(edges.T[::-1])
        pairs = order.reshape(-1, 2)  # a closed manifold: each edge in exactly two faces
        f1, f2 = pairs[:, 0] % len(f), pairs[:, 1] % len(f)
        theta = np.arccos(np.clip((n[f1] * n[f2]).sum(1), -1, 1))
        apex = v[f[f2]].sum(1) - v[edges[pairs[:, 1]]].sum(1)  # f2's vertex off the edge
        convex = ((apex - v[edges[pairs[:, 0], 0]]) * n[f1]).sum(1) < 0
        angles = np.degrees(np.where(convex, np.pi - theta, np.pi + theta))
        h = _h(surface.volume, 3, cells or rng.uniform(4_000, 8_000))
        return surface, h, {"angle": float(angles.min()), "volume": surface.volume,
                                "member": f"{len(f)} triangles"}

    return model


FAMILIES = {  # name: (dimension, family)
    "coincident": (3, coincident),
    "reentrant": (3, reentrant),
    "slab": (3, slab),
    "holes": (3, holes),
    "lblock": (3, lblock),
    "slanted": (3, slanted),
    "csg3": (3, csg3),
    "implicit-lens": (3, partial(implicit_sharp, kinds=(0,))),
    "implicit-quadric": (3, partial(implicit_sharp, kinds=(1, 2))),
    "implicit-planes": (3, partial(implicit_sharp, kinds=(3,))),
    "cusp-point": (3, partial(cusp, kinds=(0,))),
    "cusp-edge": (3, partial(cusp, kinds=(1, 2))),
    "cone": (3, partial(cusp, kinds=(3,))),
    "implicit-lens-plain": (3, partial(implicit_sharp, kinds=(0,), features=None)),
    "implicit-quadric-plain": (3, partial(implicit_sharp, kinds=(1, 2), features=None)),
    "implicit-planes-plain": (3, partial(implicit_sharp, kinds=(3,), features=None)),
    "cusp-point-plain": (3, partial(cusp, kinds=(0,), features=None)),
    "cusp-edge-plain": (3, partial(cusp, kinds=(1, 2), features=None)),
    "cone-plain": (3, partial(cusp, kinds=(3,), features=None)),
    "extrusion": (3, extrusion),
    "revolution": (3, revolution),
    "st-lblock": (4, st_lblock),
    "st-slanted": (4, st_slanted),
    "st-holes": (4, st_holes),
    "csg4": (4, csg4),
}


def family(name):
    if name.startswith("corpus:"):
        return 3, corpus_member(name.split(":", 1)[1])
    return FAMILIES[name]


# -- one run (in the subprocess) -------------------------------------------------------------
def measure(name, seed, quick=False):
    """Draw member ``seed`` of family ``name``, mesh it and check it: a dict for the table."""
    d, make = family(name)
    rng = np.random.default_rng(seed)
    tic = time.perf_counter()
    geom, h, facts = make(rng, QUICK if quick else None)
    setup = time.perf_counter() - tic
    tic = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mesh = ndmesh.generate(geom, h, seed=seed)
    seconds = time.perf_counter() - tic
    p, c = mesh.points, mesh.cells
    vol = signed_volumes(p, c)
    dist = geom.distance(p)
    on = np.unique(boundary_facets(c))
    lo, _ = quality.min_max_dihedral(p, c)
    gaps = (None, None)
    if "corners" in facts:  # the input's corners and sharp edges are known (families_sweeps)
        gaps = tuple(g / h for g in families_sweeps.feature_gaps(p, c, facts["corners"], facts["edges"]))
    return {
        "member": facts.get("member", ""), "h": h, "angle": facts.get("angle"), "setup": setup,
        "seconds": seconds, "cells": len(c), "warnings": len(caught),
        "flat": int((vol <= TOL_VOLUME * h**d).sum()), "open": len(open_ridges(c)),
        "outside": float(dist.max() / h), "off": float(np.abs(dist[on]).max() / h) if len(on) else 0.0,
        "min_dihedral": float(lo.min()), "q": float(quality.radius_ratio(p, c).mean()),
        "volume_error": None if facts.get("volume") is None else float(vol.sum() / facts["volume"] - 1),
        "lost": int(mesh.info.get("features", {}).get("lost", 0)),
        "corner_gap": gaps[0], "edge_gap": gaps[1],
    }


def _worker(name, seed, quick):
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (8 << 30, 8 << 30))  # a runaway is a MemoryError
    except (ImportError, ValueError):
        pass
    try:
        out = dict(status="ok", **measure(name, seed, quick))
    except Exception as exc:  # noqa: BLE001 (an error is a finding: report it)
        first = (str(exc).splitlines() or [""])[0]
        out = {"status": "error", "error": f"{type(exc).__name__}: {first}"[:200]}
    print("RESULT " + json.dumps(out))
    return 0


def run(name, seed, *, quick=False, timeout=240.0):
    """Run :func:`measure` in a subprocess; a timeout or a crash is a result too."""
    cmd = [sys.executable, "-m", "benchmarks.families", "--worker", name, str(seed)]
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")])
    tic = time.perf_counter()
    try:
        proc = subprocess.run(cmd + (["--quick"] if quick else []), capture_output=True,
                              text=True, timeout=timeout, env=env, cwd=root, check=False)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "error": f"no result in {timeout:g} s", "wall": timeout}
    wall = time.perf_counter() - tic
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    if not lines:
        tail = (proc.stderr.strip().splitlines() or [""])[-1]
        return {"status": "crash", "error": f"exit code {proc.returncode}: {tail}"[:200], "wall": wall}
    return dict(json.loads(lines[-1][7:]), wall=wall)


def verdict(d, r):
    """The checks a run failed, as short strings (empty: it passes every target)."""
    if r["status"] != "ok":
        return [r["status"]]
    bad = [f"{r['flat']} flat/inverted"] if r["flat"] else []
    bad += [f"{r['open']} open ridges"] if r["open"] else []
    bad += [f"vertex {r['outside']:.2f}·h outside"] if r["outside"] > TOL_INSIDE else []
    bad += [f"boundary vertex {r['off']:.0e}·h off"] if r["off"] > TOL_SURFACE else []
    if r["min_dihedral"] < target_angle(d, r["angle"]):
        bad.append(f"dihedral {r['min_dihedral']:.2f}° < {target_angle(d, r['angle']):.2f}°")
    if r["q"] < TARGET_Q:
        bad.append(f"q {r['q']:.3f}")
    if r.get("lost"):  # the input's corners and edge samples must be mesh vertices
        bad.append(f"{r['lost']} feature points lost")
    if (r.get("corner_gap") or 0) > families_sweeps.CORNER_GAP:
        bad.append(f"a corner {r['corner_gap']:.1e}·h from a vertex")
    if (r.get("edge_gap") or 0) > families_sweeps.EDGE_GAP:
        bad.append(f"sharp edges {r['edge_gap']:.3f}·h from the boundary edges")
    return bad


def valid(r):
    return r["status"] == "ok" and not (r["flat"] or r["open"] or r["outside"] > TOL_INSIDE
                                        or r["off"] > TOL_SURFACE)


# -- the table -------------------------------------------------------------------------------
HEAD = ("| family | seed | member | status | cells | valid | min dihedral (target) | mean q "
        "| volume error | time (s) | failed |")


def row(name, seed, d, r):
    fail = ", ".join(verdict(d, r)) or "—"
    if r["status"] != "ok":
        return f"| {name} | {seed} | | {r['status']}: {r['error']} | | ✗ | | | | {r['wall']:.1f} | {fail} |"
    vol = "—" if r["volume_error"] is None else f"{r['volume_error']:+.1e}"
    angle = "?" if r["angle"] is None else f"{r['angle']:.0f}°"
    warned = f" ({r['warnings']} warnings)" if r["warnings"] else ""
    if r.get("edge_gap") is not None:
        angle += f"; corner gap {r['corner_gap']:.0e}·h, edge gap {r['edge_gap']:.3f}·h"
    return (
        f"| {name} | {seed} | {r['member']}; h {r['h']:.3g}; input {angle} | ok{warned} | {r['cells']} "
        f"| {'✓' if valid(r) else '✗'} | {r['min_dihedral']:.1f}° ({target_angle(d, r['angle']):.0f}°) "
        f"| {r['q']:.3f} | {vol} | {r['seconds']:.1f} | {fail} |"
    )


def summary(name, d, results):
    ok = [r for r in results if r["status"] == "ok"]
    n_valid = sum(valid(r) for r in results)
    n_pass = sum(not verdict(d, r) for r in results)
    n_angle = sum(r["min_dihedral"] >= target_angle(d, r["angle"]) for r in ok)
    n_q = sum(r["q"] >= TARGET_Q for r in ok)
    dih = f"{min(r['min_dihedral'] for r in ok):.1f}–{max(r['min_dihedral'] for r in ok):.1f}°" if ok else "—"
    q = f"{min(r['q'] for r in ok):.3f}–{max(r['q'] for r in ok):.3f}" if ok else "—"
    errors = [r["volume_error"] for r in ok if r["volume_error"] is not None]
    vol = f"{max(errors, key=abs):+.1e}" if errors else "—"
    failures = sorted({r["error"] for r in results if r["status"] != "ok"})
    return (f"| {name} | {len(results)} | {len(ok)} | {n_valid} | {n_angle} | {n_q} | {n_pass} | {dih} | {q} | {vol} "
            f"| {'; '.join(failures) or '—'} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", nargs="?", help="folder of closed surface models (optional)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--families", nargs="+", help=f"among {', '.join(FAMILIES)}, corpus")
    parser.add_argument("--quick", action="store_true", help=f"one member of about {QUICK} cells per family")
    parser.add_argument("--timeout", type=float, default=240.0, help="seconds per mesh")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "families-results.md"))
    parser.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        return _worker(args.worker[0], int(args.worker[1]), args.quick)
    chosen = args.families or [*FAMILIES, "corpus"]
    unknown = set(chosen) - set(FAMILIES) - {"corpus"}
    if unknown:
        parser.error(f"unknown families: {', '.join(sorted(unknown))}")
    names = [n for n in chosen if n != "corpus"]
    if "corpus" in chosen and args.corpus:
        models = sorted(f for f in os.listdir(args.corpus) if f.lower().endswith(SURFACES))
        names += [f"corpus:{os.path.join(args.corpus, f)}" for f in models]
    seeds = args.seeds[:1] if args.quick else args.seeds
    command = "PYTHONPATH=. python -m benchmarks.families " + " ".join(
        a for a in (argv if argv is not None else sys.argv[1:]))
    lines = [
        "# ndmesh shape families (issue 20): valid and sliver-free on the shapes users bring",
        "",
        (f"`{command.strip()}` on {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, numpy {np.__version__}; one mesh at a time, each in a "
        "subprocess. Valid: every cell positively oriented with volume > 1e-10·h^d, no open "
        "ridge, every vertex inside within 0.1·h, every boundary vertex within 1e-3·h of the "
        "surface. Targets: valid; min dihedral ≥ 25° in 3-D where every input angle ≥ 60°, else "
        "≥ min(25°, 0.4 × the smallest input angle) (input angles of CSG creases are measured, "
        "'?' when none crosses); ≥ 10° in 4-D; mean radius ratio q ≥ 0.90. Time: the mesh only."),
        "",
        HEAD,
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    results = {}
    for name in names:
        d = family(name)[0]
        label = f"corpus:{os.path.basename(name[7:])}" if name.startswith("corpus:") else name
        for seed in seeds:
            r = run(name, seed, quick=args.quick, timeout=args.timeout)
            results.setdefault((label, d), []).append(r)
            lines.append(row(label, seed, d, r))
            print(lines[-1], flush=True)
    lines += [
        "",
        "## Per family",
        "",
        ("| family | runs | ok | valid | angle target met | q ≥ 0.90 | pass (all) | min dihedral "
        "| mean q | worst volume error | failures |"),
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [summary(label, d, rs) for (label, d), rs in results.items()]
    print("\n".join(lines[-len(results) - 5:]), flush=True)
    with open(args.out, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
