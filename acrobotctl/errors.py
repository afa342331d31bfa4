"""Exception hierarchy and exit codes.

Only the CLI's top-level handler turns these into output (``error: ...`` on
stderr) and an exit code; library code raises them with a message that names
what failed, where, with which value, and what to try.
"""

EXIT_OK = 0
EXIT_CHECK_FAILED = 1
EXIT_USAGE = 2
EXIT_STAGE = 3
EXIT_STORE = 4
EXIT_INTERRUPTED = 130  # SIGINT (Ctrl-C): 128 + 2
EXIT_TERMINATED = 143  # SIGTERM: 128 + 15


class AcrobotctlError(Exception):
    """Base class; the message is required and is shown to the user as is."""

    exit_code = EXIT_STAGE

    def __init__(self, message: str):
        assert message, "an AcrobotctlError needs a message"
        super().__init__(message)


class ConfigError(AcrobotctlError, ValueError):
    """A parameter file or a command-line option is wrong (exit 2)."""

    exit_code = EXIT_USAGE

    def __init__(self, message: str, problems: list[str] | None = None):
        super().__init__(message)
        self.problems = list(problems or [message])


class ModelError(AcrobotctlError):
    """The model cannot be built or evaluated for these parameters (exit 3)."""


class StageError(AcrobotctlError):
    """A stage could not produce its artifact (exit 3)."""


class CacheError(AcrobotctlError):
    """The results directory cannot be read or written (exit 4)."""

    exit_code = EXIT_STORE


class NeedsTable1Model(StageError):
    """The command needs the acrobot model of Table 1, and the parameter file is a Lagrangian system file
    (``model: lagrangian``), for which only ``equilibrium``, ``controllability``, ``exact-check``, ``output`` and
    ``report`` apply (exit 3)."""


class NotImplementedStage(AcrobotctlError):
    """A subcommand that is not implemented (exit 3)."""


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by the CLI's SIGTERM handler: unwinds exactly like Ctrl-C (every temporary
    file or folder is removed on the way out), and the CLI exits 143 instead of 130."""
