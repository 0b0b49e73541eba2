"""The tuning knobs of the pipeline: one frozen :class:`Settings` record per dimension.

``Settings.for_dim(d)`` gives the defaults; experts pass a modified copy to
:func:`ndmesh.generate` (``settings=Settings.for_dim(4).replace(odt_rounds=2)``).
Each knob is documented here once and read from here everywhere. Numeric
guards that are not choices (chunk sizes, Newton step counts, round-off
tolerances) stay beside the code that needs them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any

from .errors import NdmeshError


@dataclass(frozen=True)
class Settings:
    """Every tuning knob of :func:`ndmesh.generate`, for meshes of dimension ``dim``.

    Lengths are in units of the mesh size ``h``; angles in degrees.
    """

    dim: int

    # --- the DistMesh loop (Persson & Strang, steps 3-8) ---
    #: Retriangulate when a point moved more than ``ttol``·h since the last
    #: time. The paper uses 0.1; 0.3 (0.5 in 4-D) gives the same quality with
    #: a third of the Qhull calls, which dominate the run time.
    ttol: float = 0.3
    #: The same for the first two triangulations: the lattice's own Delaunay
    #: is a spring equilibrium, and an early second retriangulation lets the
    #: points leave it.
    ttol_first: float = 0.1
    #: Converged when every interior point moves less than ``dptol``·h in a
    #: step of the paper's size 0.2; with a smaller step the bound shrinks in
    #: proportion, so the test measures the force, not the step.
    dptol: float = 1e-3
    #: Forward-Euler step: distmeshnd's 0.1 above 2-D; in 2-D 0.3 (distmesh2d
    #: has 0.2) is still stable and settles in two thirds of the iterations.
    deltat: float = 0.1
    #: The "inside" tolerance: 0.1·h in n-D, 0.001·h in 2-D (as the paper).
    geps: float = 0.1
    #: The force-iteration budget.
    max_iter: int = 300
    #: 2-D stops when this quantile of the interior moves passes the dptol
    #: test: the largest moves are a few points gliding along lattice
    #: defects, which changes no angle; the 2-D polish settles the rest.
    #: ``None``: the largest move must pass (3-D and up).
    quantile: float | None = None
    #: 2-D: the same test holds for the moves of the boundary points (after
    #: their projection): the lattice's interior starts near equilibrium and
    #: passes the test after 5 iterations while the boundary layer is still
    #: settling (unit disk at h=0.01 stopped there: 1.1 deg, 209 triangles
    #: under 30 deg).
    boundary_settles: bool = False
    #: 3-D and up: after ``warmup`` iterations, measure the mean quality every
    #: ``check`` iterations and stop after ``plateau`` checks without a gain of
    #: ``plateau_gain``. 2-D keeps the paper's movement test: stopping on a
    #: plateau there leaves boundary triangles unsettled. ``check=0``: no test.
    warmup: int = 30
    check: int = 10
    plateau: int = 3
    plateau_gain: float = 1e-3
    #: The Delaunay code of every triangulation (the loop's, the final one,
    #: the ODT rounds'): None for Qhull (``scipy.spatial.Delaunay``), or a
    #: callable ``points (n, d) -> cells (m, d + 1)`` giving a triangulation
    #: of the points' convex hull, such as ``lambda p: shull.Delaunay(p).simplices``
    #: (the GPL ``shull`` package, 2-D and 3-D: about 6 times faster than Qhull
    #: on the 3-D ball's points, 1.6 times on its whole pipeline; see the
    #: performance notes). Its cells are
    #: checked (their volumes must add up to the hull's); where it raises or they do not,
    #: Qhull triangulates. The same points give the same cells only if the
    #: callable is deterministic.
    delaunay_backend: Callable[[Any], Any] | None = None

    # --- the size near features closer than h (:mod:`ndmesh.resolution`) ---
    #: With a uniform ``h``, fixed points closer than ``resolve_ratio`` times
    #: the local size make the size smaller there (``distance / ratio``, at
    #: least ``resolve_floor``·h, graded with slope ``resolve_grading``), for
    #: at most ``resolve_rounds`` rounds of sampling. None: the size stays
    #: ``h`` (2-D and 4-D, not measured there yet).
    resolve_ratio: float | None = 0.7
    resolve_floor: float = 0.25
    resolve_grading: float = 0.3
    resolve_rounds: int = 6

    # --- the improvement stages after the final triangulation, in order ---
    #: Names from :data:`ndmesh.improve.STAGES`.
    stages: tuple[str, ...] = ("odt", "slivers")

    # --- ODT smoothing (:mod:`ndmesh.improve.odt`) ---
    #: Rounds of ``odt_sweeps`` sweeps each; with ``odt_retriangulate`` every
    #: round ends with a final triangulation of the moved points. 4-D: the
    #: loop's spring equilibria are disordered (interior cells q ~ 0.81); 8
    #: rounds of 2 sweeps, each ending with the final triangulation, lift the
    #: mean radius ratio of the unit ball at h=0.2 from 0.79 to 0.82 before
    #: sliver removal, and make that stage faster (a sweep costs 1/7 of a
    #: round, the Qhull call). 3-D: a new triangulation would cost a Qhull call
    #: (1 s on the ball at h=0.05), so its 2 sweeps keep the loop's; they gain
    #: 0.001-0.003 in mean q after sliver removal for ~0.4 s on that ball.
    odt_rounds: int = 1
    odt_sweeps: int = 2
    odt_retriangulate: bool = False
    #: Relaxation: the fraction of the way to the ODT point taken in one sweep.
    odt_omega: float = 0.7

    # --- the vertices on sharp features, in the ODT sweeps and sliver removal ---
    #: The samples of a straight sharp edge (a box's) move along it, as the
    #: vertices on flat faces move within them; corners and samples of curved
    #: edges stay. Off by default: on the 4-D box [0,1]^4 at h=0.25 (seeds
    #: 0-3) it lifts the mean radius ratio from 0.774 to 0.781 at the same 15°
    #: minimum, and 0.7713 -> 0.7751 on a 2x1x1x0.5 box, but the changed
    #: meshes left (3-D box - ball) x [0, 1] at h=0.35, seed 0, at 11.3°
    #: (15.0° without; measured, issue 24).
    slide_edges: bool = False

    # --- sliver removal (:mod:`ndmesh.improve.slivers`) ---
    #: The default target score (``min_dihedral``).
    sliver_target: float = 30.0
    #: Relaxation sweeps of the interior vertices before the fix passes.
    relax_sweeps: int = 3
    #: Budget of fix passes (flip, peel, smooth), and the passes without
    #: progress after which fixing stops.
    max_passes: int = 12
    stall: int = 2
    #: Then (or when the passes run out) collapse edges of cells below
    #: ``collapse_below`` of the target and fix for ``collapse_passes`` more
    #: passes; at most ``collapse_rounds`` times.
    collapse_below: float = 2.0 / 3.0
    collapse_passes: int = 3
    collapse_rounds: int = 2
    #: A stuck fix on a curved boundary first wins back ``save`` of the volume
    #: error (beyond any debt) for its boundary moves to spend, and goes on for
    #: ``collapse_passes`` more passes; at most ``save_rounds`` times.
    save: float = 0.005
    save_rounds: int = 1
    #: Mean-quality sweeps after the worst cells are fixed, working around the
    #: cells whose radius ratio is below ``polish_q``. In 4-D a second sweep
    #: adds 0.0002-0.001 to the mean q for 2 s on the 4-D ball at h=0.2, and
    #: 0.6 instead of 0.7 gives the same mean in 70 % of the time (measured).
    polish_sweeps: int = 2
    polish_q: float = 0.7
    #: The largest link cycle that face removal (a flip) tries; in 4-D
    #: larger ones never helped.
    max_ring: int = 5

    @classmethod
    def for_dim(cls, d: int) -> Settings:
        """The defaults for ``d``-dimensional meshes (2, 3 or 4)."""
        if d not in _PER_DIM:
            raise NdmeshError(f"ndmesh meshes 2-D, 3-D and 4-D domains, not {d}-D")
        return cls(dim=d, **_PER_DIM[d])

    def replace(self, **changes: Any) -> Settings:
        """A copy with ``changes`` (field names as keywords); unknown names are an error."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise NdmeshError(f"Settings has no field {', '.join(unknown)}; the fields: {', '.join(sorted(known))}")
        return replace(self, **changes)

    def ttol_at(self, retriangulations: int) -> float:
        """The retriangulation threshold after ``retriangulations`` triangulations."""
        return self.ttol_first if retriangulations < 2 else self.ttol


_PER_DIM: dict[int, dict[str, Any]] = {
    2: dict(resolve_ratio=None, ttol=0.3, deltat=0.3,
            geps=1e-3, max_iter=1000, quantile=0.9, boundary_settles=True, check=0, stages=("polish2d",)),
    3: dict(ttol=0.3),
    4: dict(
        ttol=0.5, resolve_ratio=None, odt_rounds=8, odt_sweeps=2, odt_retriangulate=True, sliver_target=15.0,
        polish_sweeps=1, polish_q=0.6, max_ring=3,
    ),
}
