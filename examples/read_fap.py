"""Read an MPEG-4 .fap file and print how far the jaw opens in each frame.

    python examples/read_fap.py ../shared/conformance/fap/xface_joy.fap

One idea: a FapFile is a list of records, each a 68-slot mask and int32 values
(index = FAP number - 1) in FAP units; FAP 3 (open_jaw) is in MNS units.
"""
import sys
from pathlib import Path

from fapstream.adapters.fapfile import read_fap
from fapstream.fap import fap

# default: a real file from the shared/ folder beside the repository
path = sys.argv[1] if len(sys.argv) > 1 else \
    Path(__file__).resolve().parents[2] / "shared/conformance/fap/xface_joy.fap"
f = read_fap(path)
jaw = fap("open_jaw")
print(f"{path}: {len(f.records)} frames at {f.fps:g} fps, {f.duration_s:.2f} s, "
      f"FAPs {', '.join(map(str, f.driven()))}")
for i, rec in enumerate(f.records):
    if rec.mask[jaw.index]:
        value = int(rec.values[jaw.index])
        print(f"{i / f.fps:6.2f} s  {jaw.name} {value:6d} {jaw.unit}  " + "#" * max(0, value // 20))
