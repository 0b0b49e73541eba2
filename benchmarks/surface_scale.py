"""How a surface's cost grows with its triangle count (issue 22: 100k triangles in 60 s).

Each model is split 1, 4, 16, ... times by its edge midpoints: the same
solid, four times the triangles each time, so only the triangle count
changes. For each count it meshes the model at the size that gives about
``--cells`` tetrahedra, ``h = (6 V / cells)^(1/3)``, in a subprocess, and
records the time to build the ``Surface`` and its distance grid (the first
``volume`` query builds it), the time of ``generate`` with its stages, the
cells, the validity, the minimum dihedral angle and the peak RSS.

    python -m benchmarks.surface_scale ../shared/corpus/bunny.off --splits 0 1 2
    python -m benchmarks.surface_scale MODEL --cells 100000 --json out.json
"""

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

import ndmesh

STAGES = ("delaunay", "projection", "forces", "finish", "odt", "slivers")


def split(vertices, faces):
    """Each triangle into four by its edge midpoints: ``(vertices, faces)`` of the same surface."""
    edges = np.sort(np.vstack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mid = len(vertices) + inverse.reshape(3, -1).T
    a, b, c = faces.T
    ab, bc, ca = mid.T
    return (np.vstack([vertices, vertices[unique].mean(axis=1)]),
            np.vstack([np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]]))


def worker(path, splits, cells, seed):
    source = ndmesh.Surface.from_file(path)
    v, f = np.asarray(source.vertices), np.asarray(source.faces)
    for _ in range(splits):
        v, f = split(v, f)
    tic = time.perf_counter()
    surface = ndmesh.Surface(v, f)
    h = (6 * surface.volume / cells) ** (1 / 3)
    built = time.perf_counter() - tic
    out = {"triangles": len(f), "h": h, "surface_s": built}
    try:
        tic = time.perf_counter()
        mesh = ndmesh.generate(surface, h, seed=seed)
        out.update(generate_s=time.perf_counter() - tic, cells=len(mesh.cells), valid=True,
                   min_dihedral=float(mesh.info["slivers"]["min_dihedral_after"]),
                   stages={k: mesh.info["timings"].get(k) for k in STAGES})
    except ndmesh.NdmeshError as exc:
        out.update(generate_s=time.perf_counter() - tic, error=f"{type(exc).__name__}: {exc}"[:160])
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print("RESULT " + json.dumps(out))


def run(path, splits, cells, seed, timeout):
    cmd = [sys.executable, "-m", "benchmarks.surface_scale", "--worker", path, str(splits),
           str(cells), str(seed)]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout} s"}
    for line in done.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    return {"error": (done.stderr.strip().splitlines() or ["no result"])[-1][:160]}


def table(path, rows):
    head = ["triangles", "h", "Surface (s)", "generate (s)"] + [f"{s} (s)" for s in STAGES]
    head += ["cells", "min dihedral", "peak RSS (MB)", "status"]
    lines = [f"`{path}`", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        if "triangles" not in r:
            lines.append("| " + " | ".join(["—"] * (len(head) - 1) + [r["error"]]) + " |")
            continue
        stages = r.get("stages") or {}
        cols = [str(r["triangles"]), f"{r['h']:.4g}", f"{r['surface_s']:.1f}", f"{r['generate_s']:.1f}"]
        cols += [f"{stages[s]:.1f}" if stages.get(s) is not None else "" for s in STAGES]
        cols += [str(r.get("cells", "")), f"{r['min_dihedral']:.1f}°" if "min_dihedral" in r else "",
                 f"{r['peak_rss_mb']:.0f}", r.get("error", "valid")]
        lines.append("| " + " | ".join(cols) + " |")
    return "\n".join(lines)


def main(argv=None):
    if argv and argv[0] == "--worker":
        path, splits, cells, seed = argv[1:5]
        return worker(path, int(splits), float(cells), int(seed))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model")
    ap.add_argument("--splits", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--cells", type=float, default=1e5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=1800)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    rows = [run(args.model, k, args.cells, args.seed, args.timeout) for k in args.splits]
    print(table(args.model, rows))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main(sys.argv[1:])
