"""The 4-D box's boundary layer: where the slab [0,1]^4 loses its mean quality.

Issue 24 aims at a mean radius ratio q >= 0.80 on the box [0,1]^4 at
h = 0.25 with the 15° minimum dihedral angle. This meshes it at the given
seeds (with the default settings, or with ``--settings`` as JSON keywords of
``ndmesh.Settings.for_dim(4).replace``) and prints, per seed and in all:

* the mean q and the smallest dihedral angle;
* the cells by the lowest-dimensional face of the box they touch (a corner,
  an edge, a 2-face, a 3-face, none), their share and mean q;
* the edge segments (two consecutive vertices on one edge of the box) by
  the number of cells they lie in, and those cells' mean q;
* the triangles on the 2-faces by the number of cells they lie in.

    PYTHONPATH=. python benchmarks/box4d.py                       # about 10 s
    PYTHONPATH=. python benchmarks/box4d.py --settings '{"slide_edges": true}'
"""

import argparse
import itertools
import json
import sys

import numpy as np

import ndmesh
from ndmesh import quality
from ndmesh.settings import Settings

KINDS = ("interior", "3-face", "2-face", "edge", "corner")  # by the number of box faces a vertex is on


def faces_on(points, lo, hi, tol=1e-9):
    """``(n, d) int``: per coordinate, -1 where a point sits at ``lo``, +1 at ``hi``, else 0 (its 3-faces)."""
    return np.where(np.abs(points - lo) < tol, -1, np.where(np.abs(points - hi) < tol, 1, 0))


def _shared(side, rows):
    """``(r,)`` int: how many 3-faces all the vertices of each of ``rows (r, k)`` lie on."""
    s = side[rows]  # (r, k, d)
    return ((s[:, 0] != 0) & (s == s[:, :1]).all(axis=1)).sum(axis=1)


def _sub_faces(cells, size):
    """Every ``size``-vertex face of ``cells`` (sorted rows) and the cell it comes from."""
    combos = np.array(list(itertools.combinations(range(cells.shape[1]), size)))
    rows = np.sort(cells[:, combos].reshape(-1, size), axis=1)
    return rows, np.repeat(np.arange(len(cells)), len(combos))


def _star_counts(rows, owner, keep, q):
    """For the faces ``rows[keep]``: ``{cells per face: (faces, mean q of those cells)}``."""
    rows, owner = rows[keep], owner[keep]
    if len(rows) == 0:
        return {}
    _, inverse, counts = np.unique(rows, axis=0, return_inverse=True, return_counts=True)
    per_row = counts[inverse.ravel()]
    return {int(k): (int((counts == k).sum()), float(q[owner[per_row == k]].mean())) for k in np.unique(counts)}


def layer(mesh, lo, hi):
    """The boundary-layer breakdown of a mesh of the box ``[lo, hi]`` (see the module)."""
    p, c = mesh.points, mesh.cells
    q = quality.radius_ratio(p, c)
    side = faces_on(p, lo, hi)
    kind = (side != 0).sum(axis=1)
    cell_kind = kind[c].max(axis=1)
    classes = {KINDS[k]: (float((cell_kind == k).mean()), float(q[cell_kind == k].mean()))
               for k in range(len(KINDS)) if (cell_kind == k).any()}
    d = p.shape[1]
    pairs, owner2 = _sub_faces(c, 2)
    segment = _shared(side, pairs) >= d - 1  # both on one edge: a segment of it
    triples, owner3 = _sub_faces(c, 3)
    on_2face = _shared(side, triples) >= d - 2
    return dict(
        q=float(q.mean()),
        min_dihedral=float(quality.min_max_dihedral(p, c)[0].min()),
        classes=classes,
        segments=_star_counts(pairs, owner2, segment, q),
        triangles=_star_counts(triples, owner3, on_2face, q),
    )


def _counts(stats):
    return ", ".join(f"{k}: {n} ({mq:.3f})" for k, (n, mq) in sorted(stats.items()))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--h", type=float, default=0.25)
    parser.add_argument("--settings", default="{}", help="JSON keywords for Settings.for_dim(4).replace")
    args = parser.parse_args(argv)
    settings = Settings.for_dim(4).replace(**json.loads(args.settings))
    lo, hi = np.zeros(4), np.ones(4)
    print(f"box [0,1]^4, h = {args.h}, settings {args.settings}\n")
    print("| seed | mean q | min dihedral | cells: share (mean q) by the lowest face they touch |")
    print("|---|---|---|---|")
    results = []
    for seed in args.seeds:
        mesh = ndmesh.generate(ndmesh.Box(lo, hi), args.h, seed=seed, settings=settings)
        r = layer(mesh, lo, hi)
        results.append(r)
        classes = ", ".join(f"{name} {share:.0%} ({mq:.3f})" for name, (share, mq) in r["classes"].items())
        print(f"| {seed} | {r['q']:.4f} | {r['min_dihedral']:.2f}° | {classes} |")
    print(f"\nmean q over the seeds: {np.mean([r['q'] for r in results]):.4f}; "
          f"smallest dihedral {min(r['min_dihedral'] for r in results):.2f}°\n")
    for seed, r in zip(args.seeds, results):
        print(f"seed {seed}: edge segments by cells around them, count (mean q of those cells): {_counts(r['segments'])}")
        print(f"seed {seed}: 2-face triangles by cells on them: {_counts(r['triangles'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
