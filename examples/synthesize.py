"""Text -> articulatory track and MPEG-4 FAP frames in one call, no sockets.

Run: python examples/synthesize.py "Dobrý den" [cs|en] [targets|cm|model.json]
"""
import sys

from fapstream import synthesize

text = sys.argv[1] if len(sys.argv) > 1 else "Dobrý den, jak se máte?"
lang = sys.argv[2] if len(sys.argv) > 2 else "cs"
model = sys.argv[3] if len(sys.argv) > 3 else "targets"

anim = synthesize(text, lang=lang, fps=25, model=model)
print(anim)
print("phones:", anim.utterance)
jaw = anim.artic.column("jaw")
lips = anim.artic.column("lip_open")
for frame, j, o in zip(anim.frames[::5], jaw[::5], lips[::5]):
    fap = frame.fap_values()
    print(f"{frame.t_ns / 1e6:7.0f} ms  {frame.phone if isinstance(frame.phone, str) else '-':>2}  "
          f"jaw {j:5.2f}  lip_open {o:5.2f}  FAP3 open_jaw {fap[2]:4d}  FAP5 raise_b_midlip {fap[4]:5d}  "
          f"viseme {frame.viseme}")
