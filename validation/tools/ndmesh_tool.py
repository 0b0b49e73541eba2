"""ndmesh with its defaults: ``ndmesh.generate(domain, h)``."""

import time
import warnings

LABEL = "ndmesh"
PACKAGE = None
LICENSE = "MIT"
PARAMETER = "h"
OPTIONS = {}


def initial(case, target_cells):
    return case.h


def rescale(value, ratio):
    return value  # ndmesh sets the target count; it is never recalibrated


def mesh(case, value, surface=None, *, options=None):
    import ndmesh

    from ..cases import domain

    geometry = domain(case)
    opts = dict(OPTIONS if options is None else options)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = ndmesh.generate(geometry, value, **opts)
    seconds = time.perf_counter() - t0
    info = {k: m.info.get(k) for k in ("converged", "iterations", "retriangulations")}
    notes = sorted({f"{w.category.__name__}: {w.message}" for w in caught})
    return {
        "points": m.points,
        "cells": m.cells,
        "seconds": seconds,
        "options": {"h": value, **opts, "defaults": not opts},
        "info": {**info, "warnings": notes},
    }
