"""Describe a mesh file: dimension, counts, bounding box, volume, boundary, groups, checks, quality.

Example: ``ndmesh info ball.vtu``.
"""

import numpy as np

CELL_NAMES = {2: "triangles", 3: "tetrahedra"}


def add_args(parser):
    """Add the ``info`` arguments to ``parser``."""
    parser.add_argument(
        "file", help="a mesh file (.vtu .vtk .msh .xdmf .mesh .npz) or a surface (.stl .obj)"
    )


def quality_line(mesh):
    """One line of quality statistics, or ``None`` without ``ndmesh.quality.summary``.

    ``q min/mean`` of the radius ratio and the minimum and maximum dihedral
    angle (plain angles in 2-D).
    """
    try:
        from ..quality import summary
    except ImportError as exc:  # not written yet, or no summary in it
        if exc.name != "ndmesh.quality":
            raise
        return None
    if len(mesh.cells) == 0:
        return None
    report = summary(mesh)
    line = getattr(report, "line", None)
    if callable(line):
        return line()
    try:
        m = report.to_dict()["metrics"]
        q, lo, hi = m["radius_ratio"], m["min_dihedral_deg"], m["max_dihedral_deg"]
    except (AttributeError, KeyError, TypeError):
        return None
    angle = "angle" if mesh.dim == 2 else "dihedral"
    return (
        f"q min {q['min']:.3f} mean {q['mean']:.3f} | {angle} min {lo['min']:.1f}° "
        f"max {hi['max']:.1f}°"
    )


MSH_NOTE = "cell arrays not written: Gmsh 2.2 files with boundary groups hold none"


def groups_text(mesh, limit=12):
    """``mesh.boundary_groups`` as ``"3 (inlet 12, wall 40, hole 9 facets)"``, or ``None``."""
    groups = mesh.boundary_groups
    if not groups:
        return None
    shown = [f"{name} {len(idx)}" for name, idx in list(groups.items())[:limit]]
    more = f", {len(groups) - limit} more" if len(groups) > limit else ""
    return f"{len(groups)} ({', '.join(shown)}{more} facets)"


def file_checks(mesh):
    """The validity checks of ``mesh`` as it is in the file: orientation and a
    closed boundary (no domain is known here), an :class:`ndmesh.checks.Checks`."""
    from ..checks import validity

    return validity(mesh.points, mesh.cells)


def measured(mesh):
    """The mesh as ``info`` and ``quality`` measure it, and what they say about its orientation.

    When most cells are negatively oriented (some tools write them so), every
    cell is reversed (its first two vertices swapped), and the cells that
    were positively oriented are the inverted ones after; else the mesh is
    measured as it is.

    Returns
    -------
    mesh : Mesh
    note : str or None
        Said by both commands when the cells were reversed.
    """
    from ..mesh import Mesh

    vol = mesh.volumes()
    negative, positive = int((vol < 0).sum()), int((vol > 0).sum())
    if negative <= positive:
        return mesh, None
    cells = np.array(mesh.cells)
    cells[:, [0, 1]] = cells[:, [1, 0]]
    note = (
        f"most cells ({negative} of {len(vol)}) are negatively oriented: measured with "
        f"every cell reversed, which leaves {positive} inverted"
    )
    return Mesh(mesh.points, cells, mesh.info), note


def check_lines(checks):
    """``checks`` as lines: ``checks:    ok (...)``, or a head line and one
    indented line per failed check."""
    names = ", ".join(c.name for c in checks.ran())
    failures = checks.failures()
    if not failures:
        return [f"checks:    ok ({names})"]
    head = f"checks:    INVALID, {len(failures)} of {len(checks.ran())} failed ({names})"
    return [head] + ["  " + line for line in failures]


def describe(mesh, path):
    """The ``info`` report of ``mesh`` as a list of lines."""
    vol = mesh.volumes()
    lo, hi = mesh.points.min(axis=0), mesh.points.max(axis=0)
    kind = CELL_NAMES.get(mesh.dim, f"{mesh.dim}-simplices")
    lines = [
        f"file:      {path}",
        f"mesh:      {mesh.dim}-D, {len(mesh.points)} vertices, {len(mesh.cells)} {kind}",
        f"bbox:      {_vec(lo)} .. {_vec(hi)}",
        f"volume:    {np.abs(vol).sum():.6g} ({int((vol < 0).sum())} negatively oriented cells)",
        f"boundary:  {len(mesh.boundary_facets())} facets",
        *check_lines(file_checks(mesh)),
    ]
    groups = groups_text(mesh)
    if groups:
        lines.insert(5, f"groups:    {groups}")
    shown, note = measured(mesh)
    if note:
        lines.append(f"note:      {note}")
    q = quality_line(shown)
    if q:
        lines.append(f"quality:   {q}")
    scalars = {
        k: v for k, v in mesh.info.items() if isinstance(v, (bool, int, float, str)) and v != ""
    }
    if scalars:
        shown = (f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in scalars.items())
        lines.append("run:       " + ", ".join(shown))
    return lines


def describe_surface(points, triangles, path):
    """The ``info`` report of an STL/OBJ triangle surface as a list of lines."""
    from ..simplices import boundary_facets

    a, b, c = (points[triangles[:, i]] for i in range(3))
    enclosed = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)
    open_edges = len(boundary_facets(triangles))  # edges used by one triangle only
    lo, hi = points.min(axis=0), points.max(axis=0)
    return [
        f"file:      {path}",
        f"surface:   {len(points)} vertices, {len(triangles)} triangles, "
        + ("closed" if open_edges == 0 else f"{open_edges} open edges"),
        f"bbox:      {_vec(lo)} .. {_vec(hi)}",
        f"encloses:  {enclosed:.6g} (divergence theorem; positive for outward triangles)",
    ]


def _vec(a):
    return "[" + ", ".join(f"{x:.6g}" for x in a) + "]"


def run(args):
    """Print the description of ``args.file``; returns 0."""
    from .. import io

    if str(args.file).lower().endswith((".stl", ".obj")):
        print("\n".join(describe_surface(*io.read_surface(args.file), args.file)))
        return 0
    mesh = io.read(args.file)
    if len(mesh.cells) == 0:
        print(f"file:      {args.file}")
        print(f"mesh:      {mesh.dim}-D, {len(mesh.points)} vertices, no cells")
        return 0
    print("\n".join(describe(mesh, args.file)))
    return 0
