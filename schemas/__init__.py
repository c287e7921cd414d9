"""The contracts as data (installed as ``fapstream.schemas``): a JSON Schema per wire
message, golden msgpack vectors in ``vectors/``, mapping tables in ``mappings/``.
See ``README.md`` in this folder."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["path"]


def path(*parts: str) -> Path:
    """Filesystem path of a file shipped in ``schemas/`` (e.g. ``path("mappings", "arkit.toml")``)."""
    return Path(str(resources.files(__name__).joinpath(*parts)))
