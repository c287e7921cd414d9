"""A Czech sentence -> a UsdSkel face animation that usdview plays.

    python examples/usd_from_text.py "Dobrý den, jak se máte?" hello.usdc
    usdview hello.usdc        # if you have USD's tools; Omniverse/Blender import it too

The file holds our default face as a SkelRoot (skeleton + blendshapes) and a
SkelAnimation at 25 fps. USD's own validators check it before we finish.
"""
import sys

from fapstream.adapters.usd import validate, write_usd
from fapstream.synth import synthesize

text = sys.argv[1] if len(sys.argv) > 1 else "Dobrý den, jak se máte?"
out = sys.argv[2] if len(sys.argv) > 2 else "hello.usdc"

animation = synthesize(text, lang="cs", fps=25)
result = write_usd(out, animation.messages())
errors = [issue for issue in validate(out) if issue.severity == "error"]
print(f"{result.frames} frames, time codes 0..{result.end_time_code} at {result.fps:g} fps -> {out}")
for issue in errors:
    print(issue)
sys.exit(1 if errors else 0)
