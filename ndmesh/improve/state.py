"""The :class:`State` that flows from improvement stage to improvement stage."""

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
    fixed : (n,) bool
        The fixed points (the domain's features and the user's points); they
        are the first ones.
    volume : float or None
        The mesh volume whose volume error the stages must not exceed (set by
        the first stage that moves the boundary; None before).
    info : dict
        The run's record; each stage adds its own entry.
    """

    points: np.ndarray
    cells: np.ndarray
    fixed: np.ndarray
    volume: float
    info: dict

    def replace(self, **changes):
        """A copy with ``changes``."""
        return replace(self, **changes)
