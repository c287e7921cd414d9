"""The BML realizer against the issue's done-when: brows rise in their window, the nod
oscillates ``repetition`` times from its sync point, feedback arrives in order with the
right times; bad input is refused in one line naming line:column, element and attribute."""
from __future__ import annotations

import numpy as np
import pytest

from fapstream.behaviour import animate
from fapstream.behaviour.bml import BML_NS, BmlError, parse_bml, realize
from fapstream.wire import EVENT_DECODER, Encoder, Feedback, Frame

# The BML 1.0 standard's introductory example, face-only: speech with sync points, a
# nod and a brow raise bound to its words (bml-initiative.org, "BML 1.0 Standard", Fig. 1).
STANDARD = f"""<?xml version="1.0" encoding="UTF-8"?>
<bml xmlns="{BML_NS}" id="bml1" characterId="Alice" composition="MERGE">
  <speech id="speech1" start="0">
    <text>This is a <sync id="syncstart1"/>complete <sync id="syncend1"/>BML example.</text>
  </speech>
  <head id="nod1" lexeme="NOD" repetition="{{rep}}" start="speech1:syncstart1"/>
  <faceLexeme id="brows1" lexeme="RAISE_BROWS" amount="1" start="speech1:syncstart1"
              end="speech1:syncend1"/>
  <gesture id="beat1" lexeme="BEAT" stroke="speech1:syncend1"/>
  <gaze id="gaze1" target="Bob" start="beat1:start" end="beat1:end"/>
</bml>"""

CZECH = f"""<bml xmlns="{BML_NS}" id="b2">
  <speech id="s1"><text>Dobrý den, vítám vás na <sync id="stress"/>nádraží.</text></speech>
  <head id="h1" lexeme="NOD" stroke="s1:stress"/>
  <faceLexeme id="f1" lexeme="RAISE_BROWS" start="s1:stress-0.2" end="h1:end+0.3"/>
</bml>"""


def _local_maxima(y: np.ndarray, floor: float) -> int:
    y = np.asarray(y, dtype=float)
    return int(sum(1 for k in range(1, len(y) - 1) if y[k] > floor and y[k] >= y[k - 1] and y[k] > y[k + 1]))


@pytest.mark.parametrize("rep", [1, 2, 3])
def test_standard_example_brows_and_nod(rep):
    anim = animate(STANDARD.format(rep=rep), lang="en", fps=50)
    comp, syncs = anim.composition, anim.realization.syncs
    t = comp.t_ns
    period = 1e9 / comp.fps
    f_start, f_end = syncs["brows1"]["start"], syncs["brows1"]["end"]
    assert syncs["brows1"]["start"] == syncs["speech1"]["syncstart1"]
    assert syncs["brows1"]["end"] == syncs["speech1"]["syncend1"]
    inside = (t > f_start) & (t < f_end)
    for fap in range(31, 37):
        v = comp.values(fap)
        assert np.all(v[~((t > f_start) & (t < f_end))] == 0), f"FAP {fap} moves outside the lexeme"
        assert v[inside].min() >= 0 and v[inside].max() > 50, f"FAP {fap} does not rise"
        ready = syncs["brows1"]["ready"]
        rising = v[(t >= f_start) & (t <= ready)]
        assert np.all(np.diff(rising) >= 0), f"FAP {fap} is not rising during the attack"
    pitch = comp.values(48)
    assert _local_maxima(pitch, floor=0.2 * pitch.max()) == rep
    moving = np.flatnonzero(pitch != 0)
    assert abs(t[moving[0]] - syncs["nod1"]["start"]) <= period
    assert syncs["nod1"]["start"] == syncs["speech1"]["syncstart1"]
    # the stroke (first lowest point of the head) lies on its sync point
    first_peak = next(k for k in range(1, len(pitch) - 1) if pitch[k] >= pitch[k - 1] and pitch[k] > pitch[k + 1])
    assert abs(t[first_peak] - syncs["nod1"]["stroke"]) <= period


def test_partial_realizer_warns_and_keeps_references_resolvable():
    anim = animate(STANDARD.format(rep=1), lang="en", fps=25)
    warned = {(f.warning, f.id) for f in anim.feedback if f.kind == "warningFeedback"}
    assert ("UNSUPPORTED_BEHAVIOR", "bml1:beat1") in warned and ("UNKNOWN_TARGET", "bml1:gaze1") in warned
    progress = [f.id for f in anim.feedback if f.kind == "syncPointProgress"]
    assert not any(p.startswith("bml1:beat1:") for p in progress)  # not realized: no progress
    s = anim.realization.syncs
    assert s["gaze1"]["start"] == s["beat1"]["start"] and s["beat1"]["stroke"] == s["speech1"]["syncend1"]


def test_sync_markers_fall_at_word_starts():
    anim = animate(STANDARD.format(rep=1), lang="en", fps=50)
    segs = anim.utterance.segments
    w1 = anim.realization.syncs["speech1"]["syncstart1"]
    # "This is a | complete": the marker is where the first phone of "complete" starts
    first = next(s for s in segs if s.start_ns == w1)
    assert first.phone == "K"


def test_czech_nod_on_stressed_word():
    anim = animate(CZECH, fps=25)
    syncs = anim.realization.syncs
    pitch = anim.composition.values(48)
    k = int(np.argmax(pitch))
    assert abs(anim.composition.t_ns[k] - syncs["s1"]["stress"]) <= 1e9 / 25
    assert syncs["f1"]["start"] == syncs["s1"]["stress"] - 200_000_000


def test_feedback_in_order_with_times():
    anim = animate(STANDARD.format(rep=2), lang="en", fps=25)
    fb = anim.feedback
    warnings = [f for f in fb if f.kind == "warningFeedback"]
    assert fb[:len(warnings)] == warnings  # warnings first: they are known when the block is read
    prog = fb[len(warnings):]
    assert prog[0].id == "bml1:start" and prog[-1].id == "bml1:end"
    times = [f.t_ns for f in fb]
    assert times == sorted(times)
    syncs = anim.realization.syncs
    for f in fb:
        if f.kind == "syncPointProgress":
            assert f.t_ns == syncs[f.behaviour][f.sync]
    assert {f.id for f in fb if f.kind == "syncPointProgress"} >= {"bml1:nod1:stroke", "bml1:brows1:end",
                                                                   "bml1:speech1:syncstart1"}
    # in the message stream each feedback goes out before the first frame past its time
    enc = Encoder()
    msgs = list(anim.messages(start_pts_ns=5_000_000_000, wall_clock=lambda: 0))
    last_frame_pts = -1
    seen = []
    for m in msgs:
        if isinstance(m, Frame):
            last_frame_pts = m.pts_ns
        elif isinstance(m, Feedback):
            assert m.pts_ns >= last_frame_pts
            assert m.pts_ns == 5_000_000_000 + m.t_ns
            assert EVENT_DECODER.decode(enc.encode(m)) == m
            seen.append(m.id)
    assert seen == [f.id for f in fb]


def test_unsupported_and_unknown_give_warnings_and_the_block_goes_on():
    xml = f"""<bml xmlns="{BML_NS}" id="b">
      <gesture id="g1" lexeme="BEAT"/>
      <faceLexeme id="f1" lexeme="WIGGLE_EARS"/>
      <faceFacs id="f2" au="99"/>
      <faceFacs id="f3" au="12" side="LEFT" start="f1:end"/>
      <gaze id="z1" target="table" influence="HEAD"/>
      <gazeShift id="z2" target="LEFT" influence="WHOLE" start="3"/>
      <x:thing xmlns:x="urn:other" id="q"/>
    </bml>"""
    anim = animate(xml)
    kinds = {(f.warning, f.id) for f in anim.feedback if f.kind == "warningFeedback"}
    assert ("UNSUPPORTED_BEHAVIOR", "b:g1") in kinds
    assert ("UNKNOWN_LEXEME", "b:f1") in kinds
    assert ("UNKNOWN_AU", "b:f2") in kinds
    assert ("UNKNOWN_TARGET", "b:z1") in kinds
    assert ("UNSUPPORTED_BEHAVIOR", "b:q") in kinds and ("PARTIAL_BEHAVIOR", "b:z2") in kinds
    # influence WHOLE: the head takes most of the turn to the left, the eyes the rest
    c = anim.composition
    assert c.values(49)[-1] > 2 * c.values(23)[-1] > 0
    # f3 (AU12 left) is realized, after f1's (skipped) end: the left corner rises, the right does not
    assert anim.composition.values(59).max() > 0 and anim.composition.values(60).max() == 0


@pytest.mark.parametrize("xml, match", [
    ("<bml xmlns='%s' id='b'><head id='h' lexeme='NOD'></bml>" % BML_NS, r"^line 1:\d+: malformed XML"),
    ("<bml xmlns='%s' id='b'>\n <head id='h' lexeme='NOD' repetition='two'/></bml>" % BML_NS,
     r"^line 2:2: <head> attribute 'repetition': 'two' is not a whole number"),
    ("<bml xmlns='%s' id='b'><faceLexeme id='f' lexeme='RAISE_BROWS' start='nope:start'/></bml>" % BML_NS,
     r"^line 1:\d+: <faceLexeme> attribute 'start': 'nope:start' refers to 'nope', which is not a behaviour"),
    ("<bml xmlns='%s' id='b'><head id='a' lexeme='NOD' start='c:end'/><head id='c' lexeme='NOD' "
     "start='a:stroke'/></bml>" % BML_NS, r"cyclic sync references: a -> c -> a"),
    ("<bml xmlns='%s' id='b'><head id='a' lexeme='NOD' start='a:end'/></bml>" % BML_NS,
     r"cyclic sync references: a -> a"),
    ("<bml xmlns='%s' id='b'><faceLexeme id='f' lexeme='RAISE_BROWS' start='2' end='1'/></bml>" % BML_NS,
     r"sync points out of order"),
    ("<bml id='b'/>", r"namespace"),
    ("<bml xmlns='%s'/>" % BML_NS, r"attribute 'id': a <bml> block needs an id"),
    ("<bml xmlns='%s' id='b' composition='MIX'/>" % BML_NS, r"attribute 'composition'"),
    ("<bml xmlns='%s' id='b'><faceLexeme id='f' lexeme='RAISE_BROWS' amount='nan'/></bml>" % BML_NS,
     r"attribute 'amount'"),
])
def test_bad_bml_one_line(xml, match):
    with pytest.raises(BmlError, match=match) as e:
        realize(parse_bml(xml))
    assert "\n" not in str(e.value)


def test_an_unknown_declared_encoding_is_one_line_not_a_lookup_error():
    """The twin of SiGML's fuzz finding: expat asks Python for the declared codec (LookupError)."""
    with pytest.raises(BmlError, match=r"^line 1:1: malformed XML: the declaration's unknown encoding: u-tf-8$"):
        parse_bml(f'<?xml version="1.0" encoding="u-tf-8"?><bml xmlns="{BML_NS}" id="b"/>'.encode())


def test_entities_are_refused():
    laughs = ('<?xml version="1.0"?><!DOCTYPE bml [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
              f'<bml xmlns="{BML_NS}" id="b"><speech id="s"><text>&b;</text></speech></bml>')
    with pytest.raises(BmlError, match="DOCTYPE is not allowed"):
        parse_bml(laughs)
    external = ('<?xml version="1.0"?><!DOCTYPE bml SYSTEM "file:///etc/passwd">'
                f'<bml xmlns="{BML_NS}" id="b"/>')
    with pytest.raises(BmlError, match="DOCTYPE"):
        parse_bml(external)
    with pytest.raises(BmlError, match="malformed XML"):
        parse_bml(f'<bml xmlns="{BML_NS}" id="b">&undefined;</bml>')


def test_composition_and_block_reference():
    xml = f"""<bml xmlns="{BML_NS}" id="blk" composition="append">
      <wait id="w" start="blk:start+0.5" duration="1"/>
      <faceShift id="fs" lexeme="JOY" start="w:end"/>
      <gazeShift id="g" target="LEFT" start="1"/>
      <headDirectionShift id="hd" target="10,-5" start="fs:start"/>
    </bml>"""
    block = parse_bml(xml)
    assert block.composition == "APPEND"
    anim = animate(xml)
    s = anim.realization.syncs
    assert s["w"]["start"] == 500_000_000 and s["w"]["end"] == 1_500_000_000
    assert s["fs"]["start"] == 1_500_000_000
    c = anim.composition
    assert c.values(23)[-1] > 0 and c.values(49)[-1] > 0 and c.values(48)[-1] < 0  # held shifts
    assert c.expression[-1][0] == 1 and c.expression[-1][1] == 63  # FAP 2: joy at full intensity
    assert 2 in c.driven


def test_several_speeches_play_one_after_another():
    xml = f"""<bml xmlns="{BML_NS}" id="b">
      <speech id="s1"><text>Dobrý den.</text></speech>
      <speech id="s2"><text>Jak <sync id="w"/>se máte?</text></speech>
      <speech id="s3" start="s2:end+0.5"><text>Ahoj.</text></speech>
      <head id="h" lexeme="NOD" stroke="s2:w"/>
    </bml>"""
    anim = animate(xml)
    s = anim.realization.syncs
    assert s["s2"]["start"] == s["s1"]["end"] and s["s3"]["start"] == s["s2"]["end"] + 500_000_000
    assert anim.utterance.duration_ns == s["s3"]["end"]
    # the marker inside the second speech is where "se" starts
    seg = next(x for x in anim.utterance.segments if x.start_ns == s["s2"]["w"])
    assert seg.phone == "s"
    with pytest.raises(BmlError, match=r"<speech> 's2' starts at .* before 's1' ends"):
        animate(xml.replace('<speech id="s2">', '<speech id="s2" start="0.2">'))
