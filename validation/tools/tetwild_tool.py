"""fTetWild through ``pytetwild`` (MPL-2.0), on the shared input surface."""

import time

import numpy as np

LABEL = "pytetwild (fTetWild)"
PACKAGE = "pytetwild"
LICENSE = "MPL-2.0"
PARAMETER = "edge_length_abs"
FACTOR = 1.3  # first ideal edge length, times h
OPTIONS = {"optimize": True, "epsilon": 1e-3, "stop_energy": 10.0, "num_threads": 1, "quiet": True}


def initial(case, target_cells):
    return FACTOR * case.h


def rescale(value, ratio):
    return value * ratio ** (1 / 3)


def mesh(case, value, surface):
    import pytetwild

    v = np.asarray(surface["points"], np.float64)
    f = np.asarray(surface["triangles"], np.int32)
    t0 = time.perf_counter()
    points, cells = pytetwild.tetrahedralize(v, f, edge_length_abs=value, **OPTIONS)
    seconds = time.perf_counter() - t0
    options = {"edge_length_abs": value, **OPTIONS, "epsilon (of bbox diagonal)": OPTIONS["epsilon"]}
    del options["epsilon"]
    return {"points": points, "cells": cells, "seconds": seconds, "options": options}
