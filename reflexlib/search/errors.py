"""What goes wrong with a chain folder: each error's message names the file and what to do."""
from __future__ import annotations

__all__ = ["ChainError", "CheckpointMismatch", "ChainDamaged", "ChainLocked"]


class ChainError(RuntimeError):
    """A chain folder that cannot be used as it is; the message names the file and what to do."""


class CheckpointMismatch(ChainError):
    """A checkpoint written with other settings or by code with other physics than this run's."""


class ChainDamaged(ChainError):
    """A checkpoint or a finished part that cannot be read or is not what was written."""


class ChainLocked(ChainError):
    """Another process is writing the chain folder."""


_START_OVER = "delete the chain folder {out} to start the chain over"
