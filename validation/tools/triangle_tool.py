"""Shewchuk's Triangle through the ``triangle`` wheel, on the exact boundary polygon.

Switches ``-pq30`` (minimum angle 30°) and maximum area ``-a``.
"""

import time

LABEL = "Triangle"
PACKAGE = "triangle"
LICENSE = "non-free (Triangle: no commercial use without permission); wrapper LGPL-3.0"
PARAMETER = "maxarea (-a)"
QUALITY = "pq30"
FACTOR = 1.4


def initial(case, target_cells):
    from ..cases import exact_volume

    return FACTOR * exact_volume(case) / target_cells


def rescale(value, ratio):
    return value * ratio


def mesh(case, value, surface=None):
    import triangle

    from ..cases import boundary_polygon

    points, segments, holes = boundary_polygon(case)
    data = {"vertices": points, "segments": segments}
    if len(holes):
        data["holes"] = holes
    switches = f"{QUALITY}a{value:.6g}Q"
    t0 = time.perf_counter()
    out = triangle.triangulate(data, switches)
    seconds = time.perf_counter() - t0
    opts = {"switches": switches, "input": "boundary polygon, edge length about h, vertices on the exact boundary"}
    return {"points": out["vertices"], "cells": out["triangles"], "seconds": seconds, "options": opts}
