"""Inside and outside of real surfaces: ndmesh's own code against libraries.

For every surface file in DIR it times the background signed-distance grid
of :class:`ndmesh.Surface` (ray parity, and the winding number), and the
same queries through the optional libraries that are installed: libigl's
``fast_winding_number`` (at the grid nodes near the surface, the ones whose
sign ndmesh computes) and ``signed_distance`` with the fast winding number
(exact distance and sign at every grid node), fcpw's closest points and
``contains``, and embreex's ray casts (one ray per node: a lower bound of
ray parity). It then checks the sign of each method on points whose answer
is known: random points in the box and points at 1 % of the box size on
either side of the surface, against the exact winding number summed over
every triangle (inside when ≥ 1/2).

    python -m benchmarks.surface_sign ../shared/corpus            # a table
    python -m benchmarks.surface_sign DIR --points 1000 --json out.json
"""

import argparse
import glob
import json
import os
import time

import numpy as np

import ndmesh
from ndmesh.errors import NdmeshError
from ndmesh.geometry.surface.topology import winding_numbers

SUFFIXES = (".stl", ".ply", ".obj", ".off", ".vtk", ".vtp")


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def _known_points(s, n, rng):
    """Random points in the box and points just off the surface, with the truth."""
    lo, hi = s.vertices.min(axis=0), s.vertices.max(axis=0)
    box = lo + (hi - lo) * rng.random((n, 3))
    t = s.vertices[s.faces]
    pick = rng.integers(0, len(t), n // 2)
    bary = rng.dirichlet(np.ones(3), n // 2)
    on = np.einsum("kc,kcx->kx", bary, t[pick])
    step = 0.01 * float(np.ptp(s.vertices, axis=0).max()) * s.normals[pick]
    pts = np.vstack([box, on + step, on - step])
    return pts, winding_numbers(pts, s.vertices, s.faces) >= 0.5


def _grid_nodes(s):
    sg = s._grid
    axes = [sg.lower[k] + sg.dx * np.arange(sg.shape[k]) for k in range(3)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    corners = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T
    near = np.unique(np.ravel_multi_index(
        (sg.band_ijk[:, None, :] + corners[None]).reshape(-1, 3).T, sg.shape))
    return nodes, nodes[near]


def _libraries(v, f, nodes, near, pts):
    """Time and inside flags of each installed library: name -> (seconds, inside)."""
    out = {}
    try:
        import igl
    except ImportError:
        igl = None
    if igl is not None:
        fi = np.ascontiguousarray(f, dtype=np.int64)
        _, t = _timed(lambda: igl.fast_winding_number(v, fi, near))
        out["libigl fast_winding_number (near nodes)"] = (t, igl.fast_winding_number(v, fi, pts)
                                                           >= 0.5)
        kind = igl.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER
        _, t = _timed(lambda: igl.signed_distance(nodes, v, fi, kind))
        out["libigl signed_distance FWN (all nodes)"] = (t, igl.signed_distance(pts, v, fi, kind)[0]
                                                          < 0)
    try:
        import fcpw
    except ImportError:
        fcpw = None
    if fcpw is not None:
        scene = fcpw.scene_3D()
        scene.set_object_count(1)
        scene.set_object_vertices(np.asarray(v, np.float32), 0)
        scene.set_object_triangles(np.asarray(f, np.int32), 0)
        scene.build(fcpw.aggregate_type.bvh_surface_area, True)

        def closest(q):
            hits = fcpw.interaction_3D_list()
            scene.find_closest_points(np.asfortranarray(q, np.float32),
                                      np.full(len(q), np.inf, np.float32), hits)
            return hits

        def contains(q):
            res = np.zeros(len(q), np.int32)
            scene.contains(np.asfortranarray(q, np.float32), res)
            return res.astype(bool)

        _, t1 = _timed(lambda: closest(nodes))
        _, t2 = _timed(lambda: contains(nodes))
        # The batch contains() of fcpw 1.2 returned all zeros here; check point by point.
        one = np.array([scene.contains(np.asarray(q, np.float32)) for q in pts])
        out["fcpw closest + contains (all nodes)"] = (t1 + t2, one)
    try:
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh
    except ImportError:
        rtcore_scene = None
    if rtcore_scene is not None:
        scene = rtcore_scene.EmbreeScene()
        TriangleMesh(scene, np.asarray(v[f], np.float32))
        d = np.tile(np.array([[0.5773, 0.5774, 0.5775]], np.float32), (len(nodes), 1))
        _, t = _timed(lambda: scene.run(np.asarray(nodes, np.float32), d))
        out["embreex one ray (all nodes; parity needs one per crossing)"] = (t, None)
    return out


def measure(path, n_points, seed=0):
    """One model's row: grid sizes, times and sign errors per method."""
    row = {"model": os.path.basename(path)}
    rng = np.random.default_rng(seed)
    try:
        opts = {}
        base = ndmesh.Surface.from_file(path, winding=True)
    except NdmeshError as exc:  # open: measure the repaired surface
        if "repair=True" not in str(exc):
            raise
        opts = {"repair": True}
        base = ndmesh.Surface.from_file(path, winding=True, **opts)
        row["repaired"] = True
    row["triangles"] = len(base.faces)
    pts, truth = _known_points(base, n_points, rng)
    row["known points"] = len(pts)
    methods = {}
    for name, winding in (("ndmesh, ray parity only (before)", False),
                          ("ndmesh, default (parity, else winding number)", None),
                          ("ndmesh, winding number always", True)):
        s = ndmesh.Surface.from_file(path, winding=winding, **opts)
        try:
            _, t = _timed(lambda s=s: s._solid)
            sign = s.report["sign"]
            if sign == "winding number":
                sign += f" ({s._grid.winding.backend})"
            methods[name] = (t, s(pts) < 0, f"[{sign}]")
        except NdmeshError as exc:
            methods[name] = (None, None, "[refused: ambiguous]" if "ambiguous" in str(exc)
                             else f"[refused: {str(exc)[:40]}]")
    s = ndmesh.Surface.from_file(path, **opts)
    nodes, near = _grid_nodes(s)
    row["grid nodes"], row["near nodes"] = len(nodes), len(near)
    for name, (t, inside) in _libraries(s.vertices, s.faces, nodes, near, pts).items():
        methods[name] = (t, inside, "")
    row["methods"] = {
        name: {"seconds": None if t is None else round(t, 3),
               "sign errors": None if inside is None else int((inside != truth).sum()),
               "note": note}
        for name, (t, inside, *rest) in methods.items() for note in [rest[0] if rest else ""]
    }
    return row


def table(rows):
    """A Markdown table: one line per model and method."""
    lines = ["| model | triangles | grid nodes (near) | method | seconds | sign errors |",
             "|---|---:|---:|---|---:|---:|"]
    for r in rows:
        for name, m in r["methods"].items():
            sec = "—" if m["seconds"] is None else f"{m['seconds']:.2f}"
            err = "—" if m["sign errors"] is None else f"{m['sign errors']} / {r['known points']}"
            lines.append(f"| {r['model']} | {r['triangles']} | {r['grid nodes']} "
                         f"({r['near nodes']}) | {name} {m['note']} | {sec} | {err} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder")
    ap.add_argument("--points", type=int, default=1000, help="random points in the box")
    ap.add_argument("--json", help="also write the rows here")
    args = ap.parse_args(argv)
    files = sorted(p for p in glob.glob(os.path.join(args.folder, "*"))
                   if p.lower().endswith(SUFFIXES))
    rows = []
    for path in files:
        try:
            rows.append(measure(path, args.points))
        except NdmeshError as exc:
            print(f"{os.path.basename(path)}: {exc}")
    print(table(rows))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
