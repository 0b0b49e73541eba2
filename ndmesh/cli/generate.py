"""Generate a mesh of a built-in shape or of a Geometry defined in a Python file.

Examples: ``ndmesh generate ball --dim 2 --h 0.1 -o disk.vtu``,
``ndmesh generate --geometry shapes.py:domain --h 0.05``,
``ndmesh generate --surface part.stl --h auto --feature-angle 30 -o part.vtu``.
"""

import argparse
import importlib.util
import math
import os
import time
import traceback
import warnings

import numpy as np

from ..errors import NdmeshError
from . import output as cli_output
from .paths import check_not_an_input


def _ball(dim):
    from ..geometry import Ball

    return Ball(np.zeros(dim), 1.0)


def _box(dim):
    from ..geometry import Box

    return Box(np.zeros(dim), np.ones(dim))


def _torus(dim):
    from ..geometry.primitives import Torus

    return Torus([0.0, 0.0, 0.0], 1.0, 0.4)


def _cylinder(dim):
    from ..geometry.primitives import Cylinder

    return Cylinder([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.5, 1.0)


# name: (builder(dim) -> Geometry, dimensions it exists in, what it is)
SHAPES = {
    "ball": (_ball, (2, 3, 4), "unit ball centered at the origin"),
    "box": (_box, (2, 3, 4), "unit box [0, 1]^dim"),
    "torus": (_torus, (3,), "torus around z, R = 1, r = 0.4"),
    "cylinder": (_cylinder, (3,), "cylinder along z, radius 0.5, height 1, centered"),
}


def add_args(parser):
    """Add the ``generate`` options to ``parser``."""
    shapes = ", ".join(f"{k} ({v[2]})" for k, v in SHAPES.items())
    parser.add_argument("shape", nargs="?", choices=sorted(SHAPES), help=f"one of: {shapes}")
    parser.add_argument(
        "--geometry",
        metavar="FILE.py:NAME",
        help="a Geometry object, or a zero-argument function returning one, from a Python "
        "file; this RUNS the file's Python code (with your permissions), so use only files "
        "you trust",
    )
    parser.add_argument(
        "--surface",
        metavar="FILE",
        help="a closed triangle surface to mesh the inside of (.stl .ply .obj .off .vtk .vtp)",
    )
    parser.add_argument(
        "--feature-angle",
        type=_angle,
        default=30.0,
        metavar="DEG",
        help="with --surface: edges sharper than this are kept (default 30)",
    )
    parser.add_argument(
        "--repair", action="store_true", help="with --surface: merge near-duplicate vertices"
    )
    parser.add_argument(
        "--graded",
        action="store_true",
        help="with --surface: grade the size from creases, sharp edges and thin parts",
    )
    parser.add_argument(
        "--boundary-tags",
        action="store_true",
        help="write one group per patch, boundary_<id>, instead of the named boundary groups "
        "that are written by default (.vtu, .vtk, .msh, .xdmf)",
    )
    parser.add_argument("--dim", type=int, help="space dimension, 2 to 4 (default 3)")
    parser.add_argument(
        "--h",
        "--size",
        dest="h",
        type=_h_arg,
        required=True,
        help="the mesh size h: the spacing of the starting points, so edges come out about "
        "h long in 2-D, 1.2*h in 3-D, 1.4*h in 4-D; or 'auto' for the box diagonal / 30 "
        "(with --surface, finer across thin parts)",
    )
    parser.add_argument(
        "-o",
        "--output",
        help="output file; the suffix picks the format (default <shape>.vtu, .npz in 4-D)",
    )
    parser.add_argument(
        "--seed", type=_integer(0), default=0, help="random seed, an integer >= 0 (default 0)"
    )
    parser.add_argument(
        "--max-iter", type=_integer(1), help="force-iteration budget, an integer >= 1"
    )
    parser.add_argument(
        "--force", action="store_true", help="allow the output to replace an input file"
    )
    parser.add_argument("--no-slivers", action="store_true", help="skip sliver removal")
    parser.add_argument(
        "--allow-invalid", action="store_true",
        help="write the mesh even when it fails a validity check (flagged in its info, with a "
        "warning); by default such a mesh is an error and nothing is written",
    )
    cli_output.add_args(parser)


def _h_arg(text):
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or 'auto', got {text!r}") from None


def _integer(low):
    """An argparse type: an integer of at least ``low``."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {value}")
        return value

    return parse


def _angle(text):
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 <= value <= 180:
        raise argparse.ArgumentTypeError(f"expected an angle from 0 to 180 degrees, got {text!r}")
    return value


AUTO_DIVISOR = 30  # --h auto: the bounding-box diagonal over this
AUTO_THIN = 10  # --h auto on a surface: the smallest size across thin parts, h over this


def _thin_parts(surface, h):
    """``--h auto``'s size on a surface: ``h``, and at least three sizes across every part
    thinner than 3·h (so two cells or more), down to ``h / AUTO_THIN``."""
    from ..sizing import surface_size

    return surface_size(surface, h, tolerance=math.inf, sharp=1.0, h_min=h / AUTO_THIN)


def _user_frame(exc, path):
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if f.filename == path]
    return f"{path}:{frames[-1].lineno}" if frames else path


def _candidates(module):
    from ..geometry import Geometry

    return sorted(
        k
        for k, v in vars(module).items()
        if not k.startswith("_")
        and (isinstance(v, Geometry) or getattr(v, "__module__", None) == module.__name__)
    )


def load_geometry(spec):
    """The Geometry named by ``"file.py:name"`` (an object or a zero-argument callable).

    Returns
    -------
    geometry : Geometry
    name : str
    """
    from ..geometry import Geometry

    path, sep, name = spec.rpartition(":")
    if not sep or not path or not name.isidentifier():
        raise NdmeshError(f"--geometry needs FILE.py:NAME, e.g. shapes.py:domain; got {spec!r}")
    path = os.path.abspath(path)
    if not os.path.isfile(path):
        raise NdmeshError(f"--geometry: no such file {path}")
    module_spec = importlib.util.spec_from_file_location(f"_ndmesh_user_{name}", path)
    if module_spec is None:
        raise NdmeshError(f"--geometry: cannot load {path} as Python (does it end in .py?)")
    module = importlib.util.module_from_spec(module_spec)
    try:
        module_spec.loader.exec_module(module)
        obj = getattr(module, name)
        if not isinstance(obj, Geometry) and callable(obj):
            obj = obj()
    except AttributeError as exc:
        if not hasattr(module, name):
            raise NdmeshError(
                f"--geometry: {path} defines no {name!r}; it defines {_candidates(module)}"
            ) from exc
        raise NdmeshError(f"--geometry: {_user_frame(exc, path)}: {exc}") from exc
    except NdmeshError:
        raise
    except SystemExit as exc:  # the user's file must not end ndmesh, with any status
        raise NdmeshError(
            f"--geometry: {_user_frame(exc, path)} called sys.exit({exc.code!r}) while being "
            f"loaded; the file must define {name} without exiting"
        ) from exc
    except Exception as exc:  # the user's file failed: say where, without our traceback
        raise NdmeshError(
            f"--geometry: {_user_frame(exc, path)}: {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(obj, Geometry):
        raise NdmeshError(
            f"--geometry: {name} in {path} is a {type(obj).__name__}, not an ndmesh Geometry"
        )
    return obj, name


def _domain(args):
    given = [x is not None for x in (args.shape, args.geometry, args.surface)]
    if sum(given) != 1:
        raise NdmeshError(
            "give either a SHAPE (ball, box, torus, cylinder), --geometry FILE.py:NAME "
            "or --surface FILE"
        )
    if args.surface is not None:
        from ..geometry.surface import Surface

        if args.dim not in (None, 3):
            raise NdmeshError(f"--surface meshes 3-D solids, not --dim {args.dim}")
        surface = Surface.from_file(
            args.surface, feature_angle=args.feature_angle, repair=args.repair
        )
        return surface, os.path.splitext(os.path.basename(args.surface))[0]
    if args.graded:
        raise NdmeshError("--graded grades the size from a surface: use it with --surface")
    if args.geometry is not None:
        geometry, name = load_geometry(args.geometry)
        if args.dim is not None and args.dim != geometry.dim:
            raise NdmeshError(
                f"--dim {args.dim} does not match the {geometry.dim}-D geometry {name}"
            )
        return geometry, name
    build, dims, _ = SHAPES[args.shape]
    dim = 3 if args.dim is None else args.dim
    if dim not in dims:
        raise NdmeshError(
            f"{args.shape} exists in {' or '.join(map(str, dims))} dimensions, not --dim {dim}"
        )
    return build(dim), args.shape


def _console():
    from rich.console import Console

    return Console(stderr=True)


def _check_numbers(args):
    if args.h != "auto" and not (math.isfinite(args.h) and args.h > 0):
        raise NdmeshError(f"--h must be a positive mesh size, got {args.h}")
    if args.max_iter is not None and args.max_iter < 1:
        raise NdmeshError(f"--max-iter must be at least 1, got {args.max_iter}")


def run(args):
    """Mesh the domain, write the file, print a summary; returns 0."""
    from .. import io
    from ..pipeline import generate
    from .info import MSH_NOTE, groups_text, quality_line

    _check_numbers(args)
    domain, name = _domain(args)
    output = args.output or f"{name}.{'npz' if domain.dim > 3 else 'vtu'}"
    geometry_file = args.geometry.rpartition(":")[0] if args.geometry else None
    check_not_an_input(
        output, {"--surface": args.surface, "--geometry": geometry_file}, force=args.force
    )
    suffix = io.check_writable(output, domain.dim)  # fail now, not after meshing
    if args.boundary_tags and suffix not in io.BOUNDARY_TAGS:
        raise NdmeshError(
            f"--boundary-tags needs a {', '.join(sorted(io.BOUNDARY_TAGS))} file, not {suffix}"
        )
    h = size = args.h
    if h == "auto":
        h = size = float(np.linalg.norm(np.ptp(domain.bbox, axis=0))) / AUTO_DIVISOR
        thin = ""
        if args.surface is not None and not args.graded:
            size = _thin_parts(domain, h)
            thin = f", {size.values.min():.4g} across thin parts"
        if not args.quiet:
            print(f"h auto: {h:.4g} (bounding-box diagonal / {AUTO_DIVISOR}){thin}")
    if args.graded:
        from ..sizing import surface_size

        size = surface_size(domain, h)
    progress, callback, stage_callback = cli_output.progress(_console(), quiet=args.quiet)
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught, progress:
        warnings.simplefilter("always")
        mesh = generate(
            domain,
            size,
            seed=args.seed,
            max_iter=args.max_iter,
            callback=callback,
            stage_callback=stage_callback,
            slivers=not args.no_slivers,
            strict=not args.allow_invalid,
        )
    elapsed = time.perf_counter() - start
    tags = None
    if args.boundary_tags:
        from ..tags import boundary_tags

        tags = boundary_tags(mesh, domain)
    io.write(output, mesh, boundary_tags=tags)
    for w in caught:  # printed even with --quiet, once (a ConvergenceWarning is logged too)
        cli_output.warn(w.message)
    if args.quiet:
        return 0
    converged = mesh.info.get("converged")
    verdict = {True: "yes", False: "no", None: "unknown"}.get(converged, str(converged))
    print(
        f"{name}: {len(mesh.points)} vertices, {len(mesh.cells)} cells ({mesh.dim}-D), "
        f"{elapsed:.2f} s, converged: {verdict}, iterations: {mesh.info.get('iterations', '?')} "
        f"-> {output}"
    )
    sl = mesh.info.get("slivers")
    if sl:
        print(
            f"slivers: min dihedral {sl['min_dihedral_before']:.1f}° -> "
            f"{sl['min_dihedral_after']:.1f}° (aim {sl['target']:g}°, {sl['below_target']} cells "
            f"below) in {sl['passes']} passes: {sl['flips']} flips, {sl['collapses']} collapses, "
            f"{sl['peeled']} peeled, {sl['moves']} vertex moves, {sl['seconds']:.2f} s"
        )
    line = quality_line(mesh)
    if line:
        print(f"quality: {line}")
    groups = groups_text(mesh) if suffix in io.GROUPS and tags is None else None
    if groups:
        print(f"boundary groups: {groups}")
        if suffix == ".msh":
            print(MSH_NOTE)
    return 0
