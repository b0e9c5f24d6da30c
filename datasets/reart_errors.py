"""The ReArt importer's one error type: input that cannot be imported, said in one sentence."""

from __future__ import annotations

from typing import NoReturn


class ReartImportError(ValueError):
    """Input that cannot be imported; the message is one sentence naming the file and key."""


def fail(message: str) -> NoReturn:
    """Raise :class:`ReartImportError` with ``message`` (one sentence, no final full stop)."""
    raise ReartImportError(message)
