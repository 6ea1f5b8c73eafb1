"""The errors pdflow reports to a user, each with the exit code the CLI gives it.

A user error (bad scene, unstable time step) is a ``SceneError`` and exits 2 with one line,
as does a ``RunOutputError`` (a folder given as a run that is none);
a run that goes numerically wrong is an ``InstabilityError`` and exits 3 with a diagnosis.
Anything else is a bug or an environment problem and exits 1 with a traceback. An error
raised during a run also carries its facts as data (``facts``), which summary.json keeps
under ``failure``, so a script reads them without parsing the message.
"""


class PdflowError(Exception):
    """Base class of the errors the command line turns into a one-line message."""

    exit_code = 1
    kind = "error"

    def __init__(self, message, facts=None):
        super().__init__(message)
        self.facts = dict(facts or {})

    def failure(self):
        """What went wrong, as summary.json's ``failure``: kind, exit code, message, facts."""
        return {"kind": self.kind, "exit_code": self.exit_code, "message": str(self),
                **self.facts}


class SceneError(PdflowError):
    """The scene (file, ``--set`` override or combination of fields) is not valid."""

    exit_code = 2
    kind = "bad-input"


class RunOutputError(PdflowError):
    """A run's output folder cannot be read as one: missing, not a run, or without what the
    command needs."""

    exit_code = 2
    kind = "bad-input"


class InstabilityError(PdflowError):
    """The run went numerically unstable: NaN, Inf or blow-up, with where and when."""

    exit_code = 3
    kind = "instability"
