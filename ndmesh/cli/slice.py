"""Slice a 3-D or 4-D mesh into a ParaView time series (.pvd of .vtu files).

Example: ``ndmesh slice spacetime.npz --axis 3 --n 40 -o slices.pvd`` writes
40 slices at evenly spaced values of x3 over the mesh's extent, each at its
value as the time, with the boundary of each slice as a second block;
``--at 0.1,0.5,0.9`` chooses the values instead.
"""

import numpy as np

from ..errors import NdmeshError
from . import output as cli_output


def add_args(parser):
    """Add the ``slice`` arguments to ``parser``."""
    parser.add_argument("input", help="mesh file to read (3-D or 4-D, e.g. .npz)")
    parser.add_argument(
        "--axis", type=int, default=None, help="the axis to slice across (default: the last)"
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--n", type=int, default=None, help="number of evenly spaced slices (default 20)"
    )
    where.add_argument(
        "--at",
        default=None,
        help="comma-separated slice values, e.g. 0,0.5,1 (--at=-1,0 if negative)",
    )
    parser.add_argument(
        "-o", "--output", default=None, help="the .pvd to write (default: INPUT_slices.pvd)"
    )
    parser.add_argument(
        "--split", action="store_true", help="cut wedges and pyramids into tetrahedra"
    )
    parser.add_argument("--force", action="store_true", help="allow replacing the input file")
    cli_output.add_args(parser)


def slice_values(mesh, axis, *, n=None, at=None):
    """The slice values: ``at`` parsed, or ``n`` evenly spaced over the mesh's extent.

    Parameters
    ----------
    mesh : Mesh
    axis : int
    n : int, optional
    at : str, optional
        Comma-separated floats.

    Returns
    -------
    (s,) float
    """
    if at is not None:
        try:
            values = np.array([float(v) for v in at.split(",") if v.strip()])
        except ValueError:
            raise NdmeshError(f"--at takes comma-separated numbers, got {at!r}") from None
        if len(values) == 0 or not np.isfinite(values).all():
            raise NdmeshError(f"--at takes finite comma-separated numbers, got {at!r}")
        return values
    n = 20 if n is None else n
    if n < 1:
        raise NdmeshError(f"--n must be at least 1, got {n}")
    lo, hi = mesh.points[:, axis].min(), mesh.points[:, axis].max()
    return np.array([(lo + hi) / 2]) if n == 1 else np.linspace(lo, hi, n)


def run(args):
    """Read ``args.input``, slice it and write the collection; returns 0."""
    from .. import io
    from ..io.pvd import write_slices
    from .paths import check_not_an_input

    output = args.output or f"{args.input.rsplit('.', 1)[0]}_slices.pvd"
    if not output.endswith(".pvd"):
        raise NdmeshError(f"the output of slice is a .pvd collection, got {output}")
    check_not_an_input(output, {"input": args.input}, force=args.force)
    mesh = io.read(args.input)
    if mesh.dim not in (3, 4):
        raise NdmeshError(f"slice takes 3-D and 4-D meshes, {args.input} is {mesh.dim}-D")
    axis = mesh.dim - 1 if args.axis is None else args.axis
    if not 0 <= axis < mesh.dim:
        raise NdmeshError(f"--axis must be in 0..{mesh.dim - 1}, got {axis}")
    values = slice_values(mesh, axis, n=args.n, at=args.at)
    slices = [mesh.slice(axis, v, split=args.split) for v in values]
    write_slices(output, slices)
    if not args.quiet:
        kinds = sorted({k for s in slices for k in s.cells})
        print(
            f"{args.input} -> {output}: {len(slices)} slices across x{axis} from "
            f"{values.min():g} to {values.max():g} ({', '.join(kinds) or 'all empty'})"
        )
    return 0
