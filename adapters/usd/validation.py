"""USD validation (what ``usdchecker`` does, without the binary).

The usd-core wheel ships no ``usdchecker`` and 26.11 dropped the Python
``ComplianceChecker``; ``pxr.UsdValidation`` runs the same registered
validators (core stage metadata and composition, UsdGeom, UsdShade, UsdSkel
binding checks ...) from Python::

    >>> issues = validate("face.usdc")              # doctest: +SKIP
    >>> [i for i in issues if i.severity == "error"]
    []

``fapstream usd --check FILE`` prints the same list.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fapstream.errors import FileFormatError

from ._pxr import pxr

__all__ = ["Issue", "validate", "errors_of"]

_SEVERITY = {"Error": "error", "Warn": "warning", "Info": "info", "None_": "info"}


@dataclass(frozen=True)
class Issue:
    """One finding: ``severity`` error|warning|info, the validator's error ``name``,
    its ``message`` and the prim/property ``sites`` it names."""

    severity: str
    name: str
    message: str
    sites: tuple[str, ...]
    validator: str

    def __str__(self) -> str:
        where = ", ".join(self.sites) or "/"
        return f"{self.severity}: {self.name} at {where}: {self.message} [{self.validator}]"


def _tf_reason(error: Exception) -> str:
    """The quoted reasons of a Tf.ErrorException, without pxr's C++ function and source file.

    "Error in 'pxrInternal_...::UsdStage::Open' at line 1287 in file .../stage.cpp : 'Failed to
    open layer @x@'" -> "Failed to open layer @x@" (the parser's own reason first when it gave one).
    """
    reasons = re.findall(r" : '(.*)'\s*$", str(error), flags=re.MULTILINE)
    specific = [r for r in reasons if not r.startswith("Failed to open layer")]
    return "; ".join(specific or reasons) or (str(error).strip().splitlines() or [type(error).__name__])[-1]


def validate(target: Any) -> list[Issue]:
    """Run every registered ``UsdValidation`` validator on a stage or a file path.

    Raises ``FileFormatError`` when the file cannot be opened as USD.
    """
    p = pxr()
    stage = target
    if isinstance(target, (str, Path)):
        path = str(target)
        if not Path(path).is_file():
            raise FileFormatError("no such file", path=path)
        try:
            stage = p.Usd.Stage.Open(path)
        except Exception as e:  # pxr raises Tf.ErrorException
            raise FileFormatError(f"not a readable USD layer: {_tf_reason(e)}", path=path) from e
        if stage is None:
            raise FileFormatError("not a readable USD layer", path=path)
    validators = p.UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    found = p.UsdValidation.ValidationContext(validators).Validate(stage)
    out = []
    for e in found:
        if e.HasNoError():
            continue
        sites = []
        for s in e.GetSites():
            if s.IsProperty():
                sites.append(str(s.GetProperty().GetPath()))
            elif s.IsPrim():
                sites.append(str(s.GetPrim().GetPath()))
        v = e.GetValidator()
        out.append(Issue(_SEVERITY.get(e.GetType().name, "info"), e.GetName(),
                         e.GetMessage().strip(), tuple(sites),
                         v.GetMetadata().name if v is not None else ""))
    return out


def errors_of(issues: list[Issue]) -> list[Issue]:
    """Only the ``error`` issues."""
    return [i for i in issues if i.severity == "error"]
