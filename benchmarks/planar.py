"""2-D benchmark (issue 21): a sweep of h over the planar families, gmsh side by side.

Cases: the unit disk, a square minus a disk, an L-shape, a quarter annulus, a
rectangle with a graded refinement spot; triangles with 5, 15, 30 and 60
degree tips; and the paper's 2-D examples with their size functions as
written (unit circle, rectangle with a hole graded from it, polygon, ellipse,
square with point and line sources, NACA0012 in a circle). Each row is one
case and h over the seeds; targets (issue 21) are checked per row. gmsh's
Frontal-Delaunay (GPL: imported here only) meshes the shapes it can build at
the same h.

    PYTHONPATH=. python -m benchmarks.planar            # full sweep, seeds 0-3
    PYTHONPATH=. python -m benchmarks.planar --quick    # h 0.2 and 0.05, seed 0
    PYTHONPATH=. python -m benchmarks.planar --cases tip-5 paper-polygon   # some rows

The full sweep goes to h = 0.005 on the disk and the L-shape only (the cases
with targets there); the other families stop at 0.0125.
"""

import argparse
import time
import warnings

import numpy as np

import ndmesh
from ndmesh.geometry.tips import corner_angles
from ndmesh.improve.polish2d import min_angles
from ndmesh.quality.measures import radius_ratio

L_SHAPE = [[0, 0], [1, 0], [1, 1], [-1, 1], [-1, -1], [0, -1]]


def _r(p, c=(0.0, 0.0)):
    return np.linalg.norm(p - np.asarray(c), axis=1)


def _wedge(alpha):
    a = np.radians(alpha) / 2
    return ndmesh.Polygon([[0, 0], [np.cos(a), -np.sin(a)], [np.cos(a), np.sin(a)]])


def _quarter_annulus():
    return ndmesh.Ball([0, 0], 1.0) - ndmesh.Ball([0, 0], 0.5) & ndmesh.Box([0, 0], [1, 1])


def _naca():
    """The paper's NACA0012 in a circle of radius 4 about (2, 0): domain, size, fixed points."""
    hlead, htrail, hmax, circx, circr = 0.01, 0.04, 2.0, 2.0, 4.0
    a = 0.12 / 0.2 * np.array([0.2969, -0.1260, -0.3516, 0.2843, -0.1036])
    poly = np.array([a[4], a[3], a[2], a[1], 0.0])

    def fd(p):
        foil = (np.abs(p[:, 1]) - np.polyval(poly, p[:, 0])) ** 2 - a[0] ** 2 * p[:, 0]
        return np.maximum(_r(p, (circx, 0)) - circr, -foil)

    def fh(p):
        return np.minimum(np.minimum(hlead + 0.3 * _r(p), htrail + 0.3 * _r(p, (1, 0))), hmax)

    fixx = 1 - htrail * np.cumsum(1.3 ** np.arange(5))
    fixy = a[0] * np.sqrt(fixx) + np.polyval(poly, fixx)
    fix = np.vstack([[[circx - circr, 0], [circx + circr, 0], [0, 0], [1, 0]],
                     np.column_stack([fixx, fixy]), np.column_stack([fixx, -fixy])])
    box = [[circx - circr, -circr], [circx + circr, circr]]
    return ndmesh.Implicit(fd, box), fh, fix


def _square_sources(p):
    """The paper's point and line sources on the unit square."""
    a, b = np.array([0.3, 0.7]), np.array([0.7, 0.5])
    t = np.clip(((p - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
    line = np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1)
    return np.minimum(np.minimum(0.01 + 0.3 * _r(p), 0.025 + 0.3 * line), 0.15)


PAPER_POLYGON = [[-0.4, -0.5], [0.4, -0.2], [0.4, -0.7], [1.5, -0.4], [0.9, 0.1], [1.6, 0.8],
                 [0.5, 0.5], [0.2, 1.0], [0.1, 0.4], [-0.7, 0.7]]

# name -> (domain factory, size(h), exact area or None, sharp corners (x, angle), gmsh builder name)
FAMILIES = {
    "disk": (lambda: ndmesh.Ball([0, 0], 1.0), None, np.pi, "disk"),
    "square-disk": (lambda: ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0, 0], 0.5), None,
                    4 - np.pi / 4, "square-disk"),
    "L-shape": (lambda: ndmesh.Polygon(L_SHAPE), None, 3.0, "polygon"),
    "quarter-annulus": (_quarter_annulus, None, 3 * np.pi / 16, "quarter-annulus"),
    "spot": (lambda: ndmesh.Box([0, 0], [2, 1]), lambda h: (
        lambda p: np.minimum(h, h / 4 + 0.3 * _r(p, (0.6, 0.4)))), 2.0, "box-spot"),
    **{f"tip-{a}": ((lambda a=a: _wedge(a)), None, np.sin(np.radians(a)) / 2, "polygon")
       for a in (5, 15, 30, 60)},
}
# The paper's examples: (domain factory, size as written, fixed points, exact area)
PAPER = {
    "paper-circle": (lambda: ndmesh.Ball([0, 0], 1.0), 0.2, None, np.pi),
    "paper-hole": (lambda: ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0, 0], 0.5),
                   lambda p: 0.05 + 0.3 * (_r(p) - 0.5), [[-1, -1], [-1, 1], [1, -1], [1, 1]],
                   4 - np.pi / 4),
    "paper-polygon": (lambda: ndmesh.Polygon(PAPER_POLYGON), 0.1, None, None),
    "paper-ellipse": (lambda: ndmesh.Ellipsoid([0, 0], [2, 1]), 0.2, None, 2 * np.pi),
    "paper-sources": (lambda: ndmesh.Box([0, 0], [1, 1]), _square_sources, None, 1.0),
    "paper-naca": (lambda: _naca()[0], lambda p: _naca()[1](p), lambda: _naca()[2], None),
}


def isosceles_q(alpha):
    """Radius ratio of the isosceles triangle with apex ``alpha`` degrees."""
    a = np.radians(alpha)
    base, area = 2 * np.sin(a / 2), 0.5 * np.sin(a)
    return 2 * (area / (1 + base / 2)) / (base / (4 * area))


def measured(points, cells, domain, area):
    """Metrics of one mesh: triangles, min angle, min/mean q, area error, tip figures."""
    q, ang = radius_ratio(points, cells), min_angles(points, cells)
    row = dict(n=len(cells), min_angle=float(ang.min()), min_q=float(q.min()),
               mean_q=float(q.mean()),
               area_err=abs(float(np.abs(_areas(points, cells)).sum()) - area) if area else np.nan)
    verts = getattr(domain, "vertices", None)
    if verts is not None:
        sharp = corner_angles(verts) < 60 - 1e-6
        touch = np.zeros(len(cells), dtype=bool)
        ratio = np.inf
        for x, alpha in zip(verts[sharp], corner_angles(verts)[sharp]):
            at = (np.linalg.norm(points[cells] - x, axis=2) < 1e-9).any(axis=1)
            touch |= at
            if at.any():
                ratio = min(ratio, float(q[at].min()) / isosceles_q(alpha))
        row["sharp"] = bool(sharp.any())
        row["away_angle"] = float(ang[~touch].min()) if (~touch).any() else 180.0
        row["tip_ratio"] = ratio if sharp.any() else np.nan
    return row


def _areas(p, t):
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def ndmesh_run(domain, h, seed, fixed=None):
    tic = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = ndmesh.generate(domain, h, seed=seed, fixed_points=fixed)
    return m.points, m.cells, time.perf_counter() - tic


def gmsh_run(kind, domain, h, size=None):
    """gmsh Frontal-Delaunay (Mesh.Algorithm 6) of the same shape; None if gmsh is missing."""
    try:
        import gmsh
    except ImportError:
        return None
    tic = time.perf_counter()
    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        occ = gmsh.model.occ
        if kind == "disk":
            occ.addDisk(0, 0, 0, 1, 1)
        elif kind == "square-disk":
            occ.cut([(2, occ.addRectangle(-1, -1, 0, 2, 2))], [(2, occ.addDisk(0, 0, 0, 0.5, 0.5))])
        elif kind == "quarter-annulus":
            ring = occ.cut([(2, occ.addDisk(0, 0, 0, 1, 1))], [(2, occ.addDisk(0, 0, 0, 0.5, 0.5))])[0]
            occ.intersect(ring, [(2, occ.addRectangle(0, 0, 0, 1, 1))])
        elif kind == "box-spot":
            occ.addRectangle(0, 0, 0, 2, 1)
        else:  # a polygon
            pts = [occ.addPoint(x, y, 0) for x, y in domain.vertices]
            lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
            occ.addPlaneSurface([occ.addCurveLoop(lines)])
        occ.synchronize()
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        for key in ("MeshSizeFromPoints", "MeshSizeFromCurvature", "MeshSizeExtendFromBoundary"):
            gmsh.option.setNumber(f"Mesh.{key}", 0)
        if size is None:
            gmsh.option.setNumber("Mesh.MeshSizeMin", h)
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        else:
            gmsh.model.mesh.setSizeCallback(lambda dim, tag, x, y, z, lc: float(size(np.array([[x, y]]))[0]))
        gmsh.model.mesh.generate(2)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        _, _, conn = gmsh.model.mesh.getElements(2)
        index = np.zeros(int(tags.max()) + 1, dtype=np.int64)
        index[tags.astype(np.int64)] = np.arange(len(tags))
        p = xyz.reshape(-1, 3)[:, :2]
        t = index[np.concatenate(conn).astype(np.int64).reshape(-1, 3)]
    finally:
        gmsh.finalize()
    neg = _areas(p, t) < 0
    t[neg] = t[neg][:, [0, 2, 1]]
    return p, t, time.perf_counter() - tic


def targets(case, h, row):
    """The issue's targets for this row, as (name, met) pairs."""
    out = []
    if row.get("sharp"):
        out += [("away>=30", row["away_angle"] >= 30), ("tip>=0.8", row["tip_ratio"] >= 0.8)]
    else:
        out.append(("angle>=30", row["min_angle"] >= 30))
    if case in ("disk", "L-shape") and h <= 0.025:
        out.append(("meanq>=0.997", row["mean_q"] >= 0.997))
    if case == "disk":
        out.append(("area<=h2", row["area_err"] <= h * h))
    return out


def _agg(rows):
    """Worst over seeds (min angle, min q, tip figures, area error), mean of mean q."""
    keys = rows[0].keys()
    out = {}
    for k in keys:
        v = [r[k] for r in rows]
        if k in ("mean_q", "n", "time"):
            out[k] = float(np.mean(v))
        elif k in ("area_err",):
            out[k] = float(np.max(v))
        elif k == "sharp":
            out[k] = v[0]
        else:
            out[k] = float(np.min(v))
    return out


def sweep(quick, cases=None):
    hs = (0.2, 0.05) if quick else (0.2, 0.1, 0.05, 0.025, 0.0125, 0.005)
    seeds = (0,) if quick else (0, 1, 2, 3)
    lines = []
    for case, (make, grade, area, kind) in FAMILIES.items():
        if cases and case not in cases:
            continue
        for h in hs:
            if h < 0.01 and case not in ("disk", "L-shape"):
                continue
            domain = make()
            size = h if grade is None else grade(h)
            rows = []
            for seed in seeds:
                p, t, sec = ndmesh_run(domain, size, seed)
                rows.append({**measured(p, t, domain, area), "time": sec})
            row = _agg(rows)
            g = gmsh_run(kind, domain, h, None if grade is None else size)
            grow = None if g is None else {**measured(g[0], g[1], domain, area), "time": g[2]}
            lines.append((case, h, row, grow, targets(case, h, row)))
            yield lines[-1]
    for case, (make, size, fixed, area) in PAPER.items():
        if cases and case not in cases:
            continue
        domain = make()
        fix = fixed() if callable(fixed) else fixed
        rows = []
        for seed in seeds:
            p, t, sec = ndmesh_run(domain, size, seed, fix)
            rows.append({**measured(p, t, domain, area), "time": sec})
        row = _agg(rows)
        h = size if not callable(size) else float("nan")
        yield case, h, row, None, targets(case, h, row)


def _fmt(row):
    if row is None:
        return "| | | | | |"
    tip = "" if np.isnan(row.get("tip_ratio", np.nan)) else f"{row['tip_ratio']:.2f}"
    away = "" if not row.get("sharp") else f"{row['away_angle']:.1f}"
    err = "" if np.isnan(row["area_err"]) else f"{row['area_err']:.1e}"
    return (f"| {row['n']:.0f} | {row['min_angle']:.1f} | {row['min_q']:.3f} | {row['mean_q']:.4f} "
            f"| {err} | {away} | {tip} | {row['time']:.2f} |")


HEADER = ("| case | h | ndmesh triangles | min angle | min q | mean q | area err | angle away "
          "from tips | tip q / isosceles q | s | gmsh triangles | min angle | min q | mean q "
          "| area err | angle away | tip ratio | s | targets missed |\n" + "|---" * 20 + "|")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="h 0.2 and 0.05, seed 0")
    parser.add_argument("--cases", nargs="+", choices=[*FAMILIES, *PAPER], metavar="CASE",
                        help="only these cases (default: all): " + ", ".join([*FAMILIES, *PAPER]))
    args = parser.parse_args(argv)
    print(HEADER, flush=True)
    missed = 0
    for case, h, row, grow, tg in sweep(args.quick, args.cases):
        bad = [name for name, ok in tg if not ok]
        missed += len(bad)
        gm = _fmt(grow) if grow is not None else "| " + " | ".join([""] * 8) + " |"
        hs = "as written" if np.isnan(h) else f"{h:g}"
        print(f"| {case} | {hs} " + _fmt(row) + gm[1:] + f" {', '.join(bad) or '-'} |", flush=True)
    print(f"\n{missed} target(s) missed", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
