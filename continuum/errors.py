"""Errors of the continuum stage: a scene that cannot be run, and a run that left its bounds."""


class CaseError(ValueError):
    """A scene file that cannot be run. The message names the file, the field and the range."""


class SolverError(RuntimeError):
    """The transport left its bounds; the message names the time, the cell and the quantity."""


class MomentumDivergence(RuntimeError):
    """The momentum solve produced an invalid state."""
