"""The :class:`State` that flows from improvement stage to improvement stage."""

import time
from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class State:
    """What flows from stage to stage.

    Attributes
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
        Positively oriented.
    labels : (k,) int
        The first ``k`` points are the fixed ones (the domain's features and
        the user's points); ``labels[i]`` is the id of the feature point ``i``
        samples, in ``features``.
    features : list of ndmesh.geometry.grouping.Feature
        The domain's features (``domain.features(h)``) and the user's points.
    volume : float or None
        The mesh volume whose volume error the stages must not exceed (set by
        the first stage that moves the boundary; None before).
    info : dict
        The run's record; each stage adds its own entry.
    seed : int
        The user's seed, for the stages that draw random orders.
    deadline : float or None
        ``time.perf_counter()`` value by which the stages stop (the user's
        ``time_limit``); a stage cut short says so in its entry of ``info``.
    size : callable or None
        The size function the pipeline made of ``h``
        (:func:`ndmesh.sizing.as_size_function`), and ``h0`` its smallest
        value, so that a stage need not make (and search) it again.
    h0 : float or None
    """

    points: np.ndarray
    cells: np.ndarray
    labels: np.ndarray
    features: list
    volume: float
    info: dict
    seed: int = 0
    deadline: float = None
    size: object = None
    h0: float = None

    @property
    def fixed(self):
        """``(n,) bool``: the fixed points."""
        return np.arange(len(self.points)) < len(self.labels)

    def sliders(self):
        """``(n,) bool``: the fixed points on a feature they may slide along (a CSG crease)."""
        slides = np.array([f.project is not None for f in self.features] + [False], dtype=bool)
        out = np.zeros(len(self.points), dtype=bool)
        out[: len(self.labels)] = slides[self.labels]
        return out

    def edge_ids(self):
        """``(f + 1,) bool`` by feature id: the features that sample a sharp curve (not a crease)."""
        return np.array([f.dim == 1 and f.project is None for f in self.features] + [False], dtype=bool)

    def on_edges(self):
        """``(n,) bool``: the fixed points that sample a sharp curve (``edge_ids``)."""
        out = np.zeros(len(self.points), dtype=bool)
        out[: len(self.labels)] = self.edge_ids()[self.labels]
        return out

    def out_of_time(self):
        """True when the deadline has passed."""
        return self.deadline is not None and time.perf_counter() > self.deadline

    def replace(self, **changes):
        """A copy with ``changes``."""
        return replace(self, **changes)
