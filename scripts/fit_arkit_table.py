#!/usr/bin/env python
"""Re-fit the FAP <-> ARKit magnitudes on the ICT face and rewrite the shipped table.

    python scripts/fit_arkit_table.py            # rewrite schemas/mappings/arkit.toml + arkit_fit.json
    python scripts/fit_arkit_table.py --check    # fit, compare with the shipped table, write nothing

How the fit works: fapstream/renderers/spline_rig/arkit_fit.py (module docstring).
The fit starts from the table's structure (which FAPs each shape moves) and
replaces the magnitudes it can measure; it runs ~1 min on 2 cores. The shipped
face (``--face ict``) is used, so ../shared is not needed.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TABLE = ROOT / "schemas" / "mappings" / "arkit.toml"
REPORT = ROOT / "schemas" / "mappings" / "arkit_fit.json"

HEADER_OLD_START = "# The magnitudes are"
HEADER_OLD_END = "# ARKit -> FAP -> ARKit exact"
HEADER = """\
# The magnitudes are FITTED on paired data (scripts/fit_arkit_table.py; how:
# fapstream/renderers/spline_rig/arkit_fit.py): the spline rig deforms the
# ICT-FaceKit face for each FAP alone and for the frames of synthesized Czech
# and English speech, bounded least squares finds the ARKit weights whose ICT
# shapes reproduce each deformation, and each FAP row is the least-squares fit
# of the sampled FAP values on those weights. Entries the data cannot measure
# (the eyeball FAPs: ICT's eyeLook shapes move only the lids; the tongue: ICT
# has no tongue shape; mouthLeft/Right: no inverse) keep the earlier estimates
# (full jaw opening ~1024 MNS, blink 1024 IRISD, gaze 25 degrees = 43633 AU).
# Residuals per FAP (mm): arkit_fit.json. Where ARKit shapes overlap (smile /
# dimple / stretch / frown share the lip corners) the inner and outer lip
# contours keep different proportions so every shape stays linearly
# independent (a test checks the rank), which is what makes
"""


def rewrite_table(text: str, M: np.ndarray, shapes, fitted_cols) -> str:
    from fapstream.fap import fap
    a = text.index(HEADER_OLD_START)
    b = text.index(HEADER_OLD_END)
    text = text[:a] + HEADER + text[b:]
    out = []
    current = None
    col = {s: k for k, s in enumerate(shapes)}
    for line in text.splitlines():
        m = re.match(r'^name = "(\w+)"', line)
        if m:
            current = m.group(1)
        m = re.match(r"^faps = \{(.*)\}(\s*#.*)?$", line)
        if m and current in col:
            k = col[current]
            keys = [kv.split("=")[0].strip() for kv in m.group(1).split(",") if kv.strip()]
            vals = [f"{key} = {int(round(M[fap(key).index, k]))}" for key in keys]
            comment = m.group(2) or ""
            if fitted_cols[k]:
                comment = "   # fitted"
            line = "faps = { " + ", ".join(vals) + " }" + comment
        out.append(line)
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare a re-fit with the shipped table; write nothing")
    ap.add_argument("--tolerance", type=float, default=0.02,
                    help="--check: largest relative change of any entry (default 0.02)")
    args = ap.parse_args(argv)
    from fapstream.mappings import ArkitMap, load_table
    from fapstream.renderers.spline_rig.arkit_face import ArkitFace
    from fapstream.renderers.spline_rig.arkit_fit import fit
    # fit from the estimate's structure: the shipped table has the same structure (zeros stay zeros)
    af = ArkitFace()
    res = fit(af, progress=lambda s: print(s, file=sys.stderr))
    shipped = ArkitMap(load_table(TABLE, name="arkit")).matrix
    if args.check:
        scale = np.abs(shipped).max(axis=1, keepdims=True)
        scale[scale == 0] = 1
        worst = float(np.abs((res.matrix - shipped) / scale).max())
        print(f"largest change vs the shipped table: {worst:.4f} of the row's largest entry")
        return 0 if worst <= args.tolerance else 1
    TABLE.write_text(rewrite_table(TABLE.read_text(), res.matrix, af.table.shapes, res.fitted))
    report = {
        "how": ("scripts/fit_arkit_table.py on the shipped ICT face; see "
                "fapstream/renderers/spline_rig/arkit_fit.py"),
        "samples": res.samples, "fitted_entries": res.fitted_entries,
        "estimated_entries": res.estimated_entries,
        "residual": ("per FAP at + and - its amplitude (95th percentile of |value| in the speech, "
                     "else NOMINAL_AMPLITUDE): RMS vertex distance (mm) between the spline rig (a) and "
                     "the ICT shapes through the fitted table (b) over the vertices either moves by "
                     "> 0.1 mm; best_mm = the bounded least-squares fit itself (what the shapes allow); "
                     "motion_mm = RMS motion of (a) there (residual = motion: (b) does not move at all, "
                     "e.g. a jaw closing past rest)"),
        "per_fap": {str(k): v for k, v in sorted(res.per_fap.items())},
        "speech": res.speech,
        "notes": res.notes,
    }
    REPORT.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {TABLE} and {REPORT}")
    for lang, s in res.speech.items():
        print(f"  {lang}: mouth-region RMS (a) vs (b) {s['mouth_rms_mm']} mm "
              f"(the table it started from: {s['mouth_rms_mm_table_before']} mm) over {s['frames']} frames")
    return 0


if __name__ == "__main__":
    sys.exit(main())
