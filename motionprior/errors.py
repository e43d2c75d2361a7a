"""Exceptions raised for bad user input."""

from __future__ import annotations


class MotionPriorError(ValueError):
    """Base class of the errors motionprior raises for bad input."""


class MotionFormatError(MotionPriorError):
    """A motion file is malformed. The message names the file, the line or frame, and the fault."""

    def __init__(self, path, message: str, *, line: int | None = None, frame: int | None = None):
        where = str(path)
        if line is not None:
            where += f", line {line}"
        if frame is not None:
            where += f", frame {frame}"
        super().__init__(f"{where}: {message}")
        self.path = str(path)
        self.line = line
        self.frame = frame


class RigError(MotionPriorError):
    """A rig joint map is invalid or does not match the file it is applied to."""


class CheckpointError(MotionPriorError):
    """A prior checkpoint is corrupt, of another format version, or does not match its config."""
