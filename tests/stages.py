"""Stand-in improvement stages for tests of what follows the stages."""


def inverting_stage(state, domain, h, settings):
    """A stage that breaks the mesh: the first cell turned inside out."""
    cells = state.cells.copy()
    cells[0, [0, 1]] = cells[0, [1, 0]]
    return state.replace(cells=cells)
