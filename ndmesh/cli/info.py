"""Describe a mesh file (counts, bbox, volume, boundary, checks, quality) or a surface file.

A surface file (.stl .obj .ply .off .vtp) gets what the surface checks find:
closed or open with its holes, shells, overlaps and self-intersections, the
feature edges, curves and corners, the enclosed volume.

Examples: ``ndmesh info ball.vtu``, ``ndmesh info part.stl``.
"""

import numpy as np

CELL_NAMES = {2: "triangles", 3: "tetrahedra"}


def add_args(parser):
    """Add the ``info`` arguments to ``parser``."""
    parser.add_argument(
        "file",
        help="a mesh file (.vtu .vtk .msh .xdmf .mesh .npz) or a surface (.stl .obj .ply .off .vtp)",
    )
    parser.add_argument(
        "--feature-angle", type=float, default=30.0, metavar="DEG",
        help="surfaces: edges sharper than this are feature edges (default 30)",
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


SURFACES = (".stl", ".obj", ".ply", ".off", ".vtp")  # surface files: described as surfaces


def describe_surface(path, *, feature_angle=30.0):
    """The ``info`` report of a triangle surface file as a list of lines.

    What :class:`ndmesh.Surface` finds: closed or open (with its holes),
    shells, overlaps, self-intersections and non-manifold edges, how the
    sign is found, the feature edges, curves and corners at
    ``feature_angle``, and the enclosed volume. A surface the mesher refuses
    is described as ``repair=True`` would make it, when it can.
    """
    from ..errors import GeometryError
    from ..geometry.surface import Surface
    from ..geometry.surface.read import read_triangles

    v, f = read_triangles(path)
    used = v[np.unique(f)]
    lines = [
        f"file:      {path}",
        f"surface:   {len(f)} triangles, {len(np.unique(used, axis=0))} distinct vertices",
        f"bbox:      {_vec(used.min(axis=0))} .. {_vec(used.max(axis=0))}",
        f"closed:    {_closedness(v, f)}",
    ]
    try:
        surface = Surface(v, f, feature_angle=feature_angle)
    except GeometryError as exc:
        lines.append(f"refused:   {exc}")
        try:
            surface = Surface(v, f, feature_angle=feature_angle, repair=True)
        except GeometryError as again:
            return lines + [f"repair:    does not help: {again}"]
        lines.append("repair:    with repair=True (generate --repair) it bounds a solid; below, after repair")
    r = surface.report
    if r["vertices_merged"] or r["faces_dropped"] or r["holes_closed"]:
        lines.append(f"repaired:  merged {r['vertices_merged']} vertices, dropped "
                     f"{r['faces_dropped']} faces, closed {r['holes_closed']} holes")
    return lines + [
        f"checks:    {r['note']}",
        f"shells:    {r['shells']} ({r['overlapping']} overlapping pairs), "
        f"{r['non_manifold_edges']} non-manifold edges",
        f"crossing:  {_crossing(r)}",
        f"sign:      {r['sign']}" + (f" ({r['interior_faces']} faces inside the solid dropped)"
                                      if r["sign"] == "winding number" else ""),
        f"features:  {len(surface.feature_edges)} feature edges in {len(surface.feature_curves)} "
        f"curves, {len(surface.corners())} corners (feature angle {surface.feature_angle:g}°)",
        f"encloses:  {surface.volume:.6g} (the solid's faces, divergence theorem), "
        f"area {surface.area:.6g}",
    ]


def _closedness(vertices, faces):
    """``"yes, ..."`` or ``"no: N boundary edges in K holes ..."`` (exact duplicates merged)."""
    from ..errors import GeometryError
    from ..geometry.surface.defects import boundary_loops
    from ..geometry.surface.topology import edge_table, merged_vertices, oriented_consistently

    v, f = merged_vertices(vertices, faces)
    count = edge_table(f, len(v))[2]
    more = int((count > 2).sum())
    extra = f"; {more} edges in more than two faces" if more else ""
    if not (count == 1).any():
        return "yes, every edge in two or more faces" + extra if more else "yes, every edge in two faces"
    try:
        f = oriented_consistently(v, f)  # the loops follow oriented boundary edges
    except GeometryError:
        pass
    sizes = sorted((len(loop) for loop in boundary_loops(f)), reverse=True)
    largest = ", ".join(map(str, sizes[:3])) + (", ..." if len(sizes) > 3 else "")
    holes = f"{len(sizes)} hole" + ("" if len(sizes) == 1 else "s")
    return f"no: {int((count == 1).sum())} boundary edges in {holes} (of {largest} edges){extra}"


def _crossing(report):
    """Self-intersections as ray parity saw them, when it was tried."""
    if "ambiguous_nodes" not in report:
        return "not tested by ray parity (overlapping shells or non-manifold edges: winding number)"
    if report["ambiguous_nodes"] or report["odd_rays"]:
        return (f"self-intersecting: ray parity and the normals disagree at "
                f"{report['ambiguous_nodes']} grid nodes ({report['odd_rays']} odd rays)")
    return "none found (ray parity and the normals agree at every grid node)"


def _vec(a):
    return "[" + ", ".join(f"{x:.6g}" for x in a) + "]"


def run(args):
    """Print the description of ``args.file``; returns 0."""
    from .. import io

    if str(args.file).lower().endswith(SURFACES):
        print("\n".join(describe_surface(args.file, feature_angle=args.feature_angle)))
        return 0
    mesh = io.read(args.file)
    if len(mesh.cells) == 0:
        print(f"file:      {args.file}")
        print(f"mesh:      {mesh.dim}-D, {len(mesh.points)} vertices, no cells")
        return 0
    print("\n".join(describe(mesh, args.file)))
    return 0
