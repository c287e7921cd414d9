"""libFuzzer (atheris) harness for the wire decoders; run by tests/wire/test_fuzz.py.

Every input goes through every decoder and the topic parser; the only
exception allowed is ``DecodeError``. A decoded message must re-encode and
decode to itself. Anything else is a crash: atheris prints the input and
exits non-zero.

Usage (libFuzzer flags pass through)::

    python tests/wire/atheris_harness.py -runs=20000 CORPUS_DIR
"""
from __future__ import annotations

import sys

import atheris
import msgspec  # noqa: F401  (imported first: instrumenting numpy/msgspec costs seconds, finds nothing)
import numpy  # noqa: F401

with atheris.instrument_imports():
    from fapstream import wire  # noqa: F401  (instrumented; decode_all uses it)

from decode_all import check  # noqa: E402  (after the instrumented imports above)


def one_input(data: bytes) -> None:
    check(data)


if __name__ == "__main__":
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()
