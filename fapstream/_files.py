"""Reading JSON files at the boundary: every failure is a one-line ``FileFormatError``
naming the file (and the line for a syntax error). Used by the readers of model.json,
face manifests and 2D-face annotations."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from .errors import FileFormatError

__all__ = ["load_json_file"]


def load_json_file(path: "str | os.PathLike") -> Any:
    """The parsed JSON of *path*; ``FileFormatError`` if unreadable, not UTF-8 or not JSON."""
    p = str(path)
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except OSError as e:
        raise FileFormatError(f"cannot read: {e.strerror or e}", path=p) from e
    except UnicodeDecodeError as e:
        raise FileFormatError(f"not UTF-8 text (byte {e.start}: {e.reason})", path=p) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise FileFormatError(f"not JSON: {e.msg}", path=p, line=e.lineno) from e
    except RecursionError:
        raise FileFormatError("not JSON: nested too deeply", path=p) from None
    except ValueError as e:  # e.g. an integer literal longer than Python's digit limit
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise FileFormatError(f"not JSON this reader accepts: {first[:120]}", path=p) from e
