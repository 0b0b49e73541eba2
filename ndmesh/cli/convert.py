"""Convert a mesh file to another format; the suffixes pick the formats.

Example: ``ndmesh convert ball.npz ball.vtu`` (4-D meshes only to .npz).
The input's other cell arrays are carried over where the output format has them;
quality arrays are recomputed. The boundary groups are kept (.vtu .vtk .msh
.xdmf .npz); where the output cannot hold them, a warning says so.
"""

from . import output as cli_output

QUALITY_KEYS = ("radius_ratio", "mean_ratio", "min_dihedral_deg", "max_dihedral_deg", "volume")


def add_args(parser):
    """Add the ``convert`` arguments to ``parser``."""
    parser.add_argument("input", help="mesh file to read")
    parser.add_argument("output", help="mesh file to write (.stl/.obj: the boundary surface)")
    parser.add_argument(
        "--force", action="store_true", help="allow the output to replace the input file"
    )
    parser.add_argument(
        "--no-quality", action="store_true", help="do not store per-cell quality arrays"
    )
    cli_output.add_args(parser)


def run(args):
    """Read ``args.input`` and write it to ``args.output``; returns 0."""
    from .. import io
    from .info import MSH_NOTE, groups_text
    from .paths import check_not_an_input

    check_not_an_input(args.output, {"input": args.input}, force=args.force)
    mesh, cell_data = io.read(args.input, with_cell_data=True)
    # Quality arrays are recomputed (or left out), never copied stale.
    cell_data = {k: v for k, v in cell_data.items() if k not in QUALITY_KEYS}
    suffix = io.check_writable(args.output, mesh.dim)
    io.write(args.output, mesh, quality=not args.no_quality, cell_data=cell_data)
    kept = bool(mesh.boundary_groups) and suffix in io.GROUPS
    if mesh.boundary_groups and not kept:  # said even with --quiet
        cli_output.warn(
            f"{suffix} files hold no boundary groups; "
            f"{len(mesh.boundary_groups)} not written (write "
            f"{', '.join(sorted(io.GROUPS))} to keep them)"
        )
    if not args.quiet:
        print(
            f"{args.input} -> {args.output}: {mesh.dim}-D, {len(mesh.points)} vertices, "
            f"{len(mesh.cells)} cells"
            + (f", boundary groups {groups_text(mesh)}" if kept else "")
        )
        if kept and suffix == ".msh" and (cell_data or not args.no_quality):
            print(MSH_NOTE)
    return 0
