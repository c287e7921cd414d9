"""Lazy access to usd-core: ``pxr()`` imports it on first use, or raises
``MissingExtraError`` with ``pip install 'fapstream[usd]'``."""
from __future__ import annotations

from functools import lru_cache
from types import SimpleNamespace

from fapstream.consumer import require


@lru_cache(maxsize=1)
def pxr() -> SimpleNamespace:
    """The pxr modules this adapter uses (Usd, UsdGeom, UsdSkel, Sdf, Gf, Vt, UsdValidation)."""
    require("pxr", "usd")
    from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, UsdValidation, Vt

    return SimpleNamespace(Usd=Usd, UsdGeom=UsdGeom, UsdSkel=UsdSkel, Sdf=Sdf, Gf=Gf, Vt=Vt,
                           UsdValidation=UsdValidation)
