"""Measure mesh quality: a table of radius ratio, mean ratio and dihedral angles.

Several files are compared side by side, e.g. meshes of the same domain made
by different tools: ``ndmesh quality ours.vtu tetgen.vtu --plot hist.png``.
"""

import json
import os

from ..errors import NdmeshError, require


def add_args(parser):
    """Add the ``quality`` arguments to ``parser``."""
    parser.add_argument(
        "files", nargs="+", metavar="FILE", help="mesh files (.vtu .msh .npz ...)"
    )
    parser.add_argument(
        "--h",
        type=float,
        help="the mesh size h that edge lengths are divided by (default: the h stored in "
        "the file, as ndmesh writes .npz and .vtu files, else the mean edge length)",
    )
    parser.add_argument("--json", metavar="OUT.json", help="write the reports as JSON")
    parser.add_argument(
        "--plot",
        metavar="HIST.png",
        help="histograms of q and of the min and max dihedral angles",
    )
    parser.add_argument(
        "--vtu",
        metavar="OUT.vtu",
        help="write the mesh with per-cell quality arrays (.npz in 4-D)",
    )
    parser.add_argument(
        "--picture",
        metavar="OUT.png",
        help="off-screen picture, clipped and coloured by radius ratio",
    )


def _labels(files):
    """Short unique labels: base names, or the paths when base names repeat."""
    names = [os.path.basename(os.fspath(f)) for f in files]
    return names if len(set(names)) == len(names) else [os.fspath(f) for f in files]


def _per_file(path, labels, i):
    """``path`` itself for one input file, else ``path`` with ``-<label>`` inserted."""
    if len(labels) == 1:
        return path
    stem, suffix = os.path.splitext(path)
    tag = os.path.splitext(os.path.basename(labels[i]))[0]
    return f"{stem}-{tag}{suffix}"


def _load(path, notes, checked):
    """Read a mesh, append its validity lines (as in ``ndmesh info``, for the
    file as it is) to ``checked``, and reverse its cells when most of them
    are negatively oriented, saying so as ``ndmesh info`` does."""
    from .. import io
    from .info import file_checks, measured

    mesh = io.read(path)
    if len(mesh.cells) == 0:
        raise NdmeshError(f"{path} has no cells; there is no quality to measure")
    checked.append(file_checks(mesh))
    mesh, note = measured(mesh)
    if note:
        notes.append(f"{path}: {note}")
    return mesh


def _h_notes(args, meshes, notes):
    """Say which files store no mesh size h, so edge length / h is over their mean edge."""
    import math
    from numbers import Real

    if args.h is not None:
        return
    for path, mesh in zip(args.files, meshes):
        h = mesh.info.get("h")
        if not (isinstance(h, Real) and not isinstance(h, bool) and math.isfinite(h) and h > 0):
            notes.append(
                f"{path} stores no mesh size h (ndmesh keeps it in every format but .mesh): "
                "edge length / h is over its mean edge length; pass --h to set it"
            )


def _check_outputs(args, meshes, labels):
    """Fail before the work when an output cannot be written."""
    from .. import io

    for opt in ("json", "plot", "picture"):
        path = getattr(args, opt)
        if path and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
            raise NdmeshError(f"--{opt} {path}: the folder does not exist")
    if args.picture and any(m.dim not in (2, 3) for m in meshes):
        raise NdmeshError("--picture draws 2-D and 3-D meshes only")
    if args.plot:  # what the outputs need, before the table is printed
        require("matplotlib", "viz")
    if args.picture:
        require("pyvista", "viz")
    for i, mesh in enumerate(meshes):
        if args.vtu:
            io.check_writable(_per_file(args.vtu, labels, i), mesh.dim)


def _console():
    from rich.console import Console

    console = Console()
    return console if console.is_terminal else Console(width=120)


def run(args):
    """Print the quality table of every file and write the requested outputs."""
    from .. import io
    from ..quality import cell_arrays, report, summary
    from .info import check_lines

    if args.h is not None and not args.h > 0:
        raise NdmeshError(f"--h must be a positive mesh size, got {args.h}")
    notes, checked, labels = [], [], _labels(args.files)
    meshes = [_load(f, notes, checked) for f in args.files]
    _h_notes(args, meshes, notes)
    _check_outputs(args, meshes, labels)
    reports = [summary(m, h=args.h) for m in meshes]
    console = _console()
    console.print(report.rich_table(reports, labels))
    lines = []
    for label, checks in zip(labels, checked):  # as ndmesh info prints them
        head, *failures = check_lines(checks)
        lines += [f"checks: {label}: {head.removeprefix('checks:').strip()}", *failures]
    for line in lines + [f"note: {note}" for note in notes]:
        console.print(line, markup=False, soft_wrap=True, highlight=False)
    written = []
    if args.json:
        data = {
            "reports": [
                {"file": os.fspath(f), "label": lab, **r.to_dict(), "checks": c.as_dict()}
                for f, lab, r, c in zip(args.files, labels, reports, checked)
            ]
        }
        report.write_text(
            args.json, json.dumps(data, indent=2, ensure_ascii=False) + "\n"
        )
        written.append(args.json)
    arrays = [cell_arrays(m) for m in meshes] if (args.plot or args.picture) else None
    if args.plot:
        report.histograms(args.plot, arrays, labels)
        written.append(args.plot)
    for i, mesh in enumerate(meshes):
        if args.vtu:
            io.write(_per_file(args.vtu, labels, i), mesh)
            written.append(_per_file(args.vtu, labels, i))
        if args.picture:
            report.picture(_per_file(args.picture, labels, i), mesh, arrays[i])
            written.append(_per_file(args.picture, labels, i))
    for path in written:
        console.print(f"wrote {path}")
    return 0
