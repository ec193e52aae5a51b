"""Errors of the synthetic flight tests; each message names the problem."""

__all__ = ["GenerationError", "ManoeuvreError", "PilotError"]


class PilotError(ValueError):
    """A pilot, target or schedule is set up wrongly; the message names the problem."""


class ManoeuvreError(PilotError):
    """A manoeuvre is unknown or defined wrongly."""


class GenerationError(PilotError):
    """A test point or campaign cannot be generated or read; the message names the problem."""
