"""TetGen 1.6 through the pyvista ``tetgen`` wrapper (AGPL-3.0).

Quality switches ``-pq1.2/10`` (radius–edge ratio 1.2, min dihedral 10°),
maximum volume ``-a``, and the strongest mesh optimization ``-O7/7``
(flip level 7, all schemes: flips, smoothing, vertex deletion). The input
surface is the shared one; TetGen keeps its vertices and may split facets.

This module is the only place in the project that imports ``tetgen``; it
runs in the worker subprocess only.
"""

import contextlib
import os
import time

import numpy as np

LABEL = "TetGen"
PACKAGE = "tetgen"
LICENSE = "AGPL-3.0"
PARAMETER = "maxvolume (-a)"
QUALITY = "pq1.2/10"
OPTIMIZE = "O7/7"
FACTOR = 1.9  # first -a, times the mean cell volume of the target count


def initial(case, target_cells):
    from ..cases import exact_volume

    return FACTOR * exact_volume(case) / target_cells


def rescale(value, ratio):
    return value * ratio


@contextlib.contextmanager
def _quiet_stdout():
    """TetGen's C++ code prints to file descriptor 1; send it to /dev/null."""
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def mesh(case, value, surface, *, holes=None):
    """``holes``: a point in each cavity, ``(k, 3)``; by default the case's."""
    import tetgen

    from ..cases import hole_points

    switches = f"{QUALITY}a{value:.6g}{OPTIMIZE}Q"
    tg = tetgen.TetGen(np.asarray(surface["points"], float), np.asarray(surface["triangles"], np.int32))
    holes = hole_points(case) if holes is None else np.asarray(holes, float).reshape(-1, 3)
    for point in holes:  # TetGen fills enclosed cavities unless told where the holes are
        tg.add_hole(point.tolist())
    with _quiet_stdout():
        t0 = time.perf_counter()
        out = tg.tetrahedralize(switches=switches)
        seconds = time.perf_counter() - t0
    points, cells = out[0], out[1]
    return {"points": points, "cells": cells, "seconds": seconds, "options": {"switches": switches, "holes": holes.tolist()}}
