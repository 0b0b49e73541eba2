"""The improvement stages after the final triangulation, one signature each.

Every stage is ``stage(state, domain, h, settings) -> State``: it takes the
mesh as the stages share it (:class:`~.state.State`), the domain, the user's
size (a float or a callable) and the :class:`~ndmesh.settings.Settings`, and
reports into ``state.info``. :data:`STAGES` names them; ``settings.stages``
says which run, in order (2-D: ``polish2d``; 3-D and 4-D: ``odt`` then
``slivers``).
"""

from . import odt, polish2d, slivers
from .state import State

STAGES = {"polish2d": polish2d.stage, "odt": odt.stage, "slivers": slivers.stage}

__all__ = ["STAGES", "State"]
