"""Render a sentence with our 3-D face to an MP4, with espeak-ng audio (one idea: the consumer).

    python examples/render_text.py "Dobrý den" out/hello.mp4
"""
import sys

from fapstream import synthesize
from fapstream.consumer import feed, get_consumer

text = sys.argv[1] if len(sys.argv) > 1 else "Dobrý den, já jsem mluvící hlava."
out = sys.argv[2] if len(sys.argv) > 2 else "out/hello.mp4"

anim = synthesize(text, lang="cs", engine="espeak")          # frames + audio
with get_consumer("spline_rig", output=out, size=(640, 480), view="three-quarter") as face:
    feed(face, anim.messages())                              # Hello, utterance, audio, frames, end
print(out)
