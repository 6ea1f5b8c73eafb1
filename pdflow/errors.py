"""The errors pdflow reports to a user, each with the exit code the CLI gives it.

A user error (bad scene, unstable time step) is a ``SceneError`` and exits 2 with one line;
a run that goes numerically wrong is an ``InstabilityError`` and exits 3 with a diagnosis.
Anything else is a bug or an environment problem and exits 1 with a traceback.
"""


class PdflowError(Exception):
    """Base class of the errors the command line turns into a one-line message."""

    exit_code = 1


class SceneError(PdflowError):
    """The scene (file, ``--set`` override or combination of fields) is not valid."""

    exit_code = 2


class InstabilityError(PdflowError):
    """The run went numerically unstable: NaN, Inf or blow-up, with where and when."""

    exit_code = 3
