"""Bridges to other formats and ecosystems (installed as ``fapstream.adapters``):
``fapfile`` (MPEG-4 ``.fap``/``.fdp``), ``espeak`` (espeak-ng phoneme events and
audio), ``phonefiles`` (TextGrid, HTK, MBROLA, Polly, Azure, MOCHA readers),
``usd`` (UsdSkel). Each imports its heavy dependencies itself."""
