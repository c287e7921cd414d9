"""Text front ends: text -> ``Utterance`` (phones with durations, optionally audio).

One call::

    >>> from fapstream.frontend import text_to_utterance, text_to_phones
    >>> text_to_phones("Dobrý den.")
    ['$', 'd', 'o', 'b', 'r', 'I', 'd', 'e', 'n', '$']
    >>> u = text_to_utterance("Ahoj, světe!", lang="cs")
    >>> str(u)
    '$ ? a h o j # s v j e t e $'

Engines:

- ``"rules"`` (default): our own G2P (Czech: ``fapstream.frontend.czech``;
  English: CMUdict + letter-to-sound rules, ``fapstream.frontend.english``),
  numbers and abbreviations spelled out (``fapstream.frontend.numbers``) and
  durations from a table (``fapstream.frontend.durations``). No audio.
- ``"espeak"``: libespeak-ng synthesises the text; its phoneme events give the
  segments and its PCM the ``audio`` (``fapstream.adapters.espeak``).

Punctuation makes pauses: ``. ! ? …`` a long pause ``$``, ``, ; : ( ) – —`` a
short pause ``#``; the utterance starts and ends with ``$``. Characters the
front end cannot read raise ``UnknownCharacterError`` naming them;
``lenient=True`` drops them with an ``UnknownCharacterWarning``.

Next: ``fapstream.adapters.phonefiles`` (timings from files),
``fapstream.synth`` (utterance -> animation).
"""
from __future__ import annotations

import re
import unicodedata
import warnings
from typing import Iterator

from ..errors import FapStreamError
from ..phones import LANGS
from ..utterance import Utterance
from . import czech
from .durations import check_rate, timed
from .numbers import expand_cs, expand_en

__all__ = ["text_to_utterance", "text_to_phones", "UnknownCharacterError",
           "UnknownCharacterWarning", "LANGS", "ENGINES"]

ENGINES = ("rules", "espeak")

# Punctuation -> pause. Sentence ends are long pauses, phrase breaks short ones.
# Quotes and apostrophes outside words are ignored (they carry no pause).
_PAUSE_OF = {**{c: "$" for c in ".!?…"}, **{c: "#" for c in ",;:()[]{}–—"}}
_IGNORED = frozenset("„“”\"'‚‘’«»*_")
_STRENGTH = {"#": 1, "$": 2}
_EN_LETTERS = frozenset("abcdefghijklmnopqrstuvwxyz'")

_TOKEN = re.compile(r"""
    (?P<word>[^\W\d_]+(?:['’][^\W\d_]+)*)   # letters, English contractions (don't)
  | (?P<dash>(?<=\s)-(?=\s)|(?<=\s)-$|^-(?=\s))  # a free-standing hyphen is a dash
  | (?P<hyphen>-)                             # inside a word (Frýdek-Místek): a word break
  | (?P<space>\s+)
  | (?P<other>.)
""", re.VERBOSE)


class UnknownCharacterError(FapStreamError, ValueError):
    """The text has characters the front end cannot read; ``.chars`` lists them."""

    def __init__(self, lang: str, chars: list[str]):
        self.chars = chars
        shown = ", ".join(f"{c!r} (U+{ord(c):04X} {unicodedata.name(c, '?')})" for c in chars)
        super().__init__(f"{lang} front end cannot read {shown}; remove them, or drop them with "
                         f"lenient=True ('fapstream phonemes --lenient')")


class UnknownCharacterWarning(UserWarning):
    """``lenient=True`` dropped characters the front end cannot read."""


def _tokens(text: str, lang: str, lenient: bool) -> Iterator[tuple[str, str]]:
    """("word", lower-case word) and ("pause", "#"|"$") tokens in text order.

    All unknown characters are collected first, so the error names every one.
    """
    letters = czech.LETTERS if lang == "cs" else _EN_LETTERS
    unknown: list[str] = []
    out: list[tuple[str, str]] = []
    for m in _TOKEN.finditer(text):
        kind, tok = m.lastgroup, m.group()
        if kind == "word":
            word = tok.lower().replace("’", "'")
            bad = [c for c in word if c not in letters]
            if bad:
                unknown.extend(bad)
                word = "".join(c for c in word if c in letters)
            if word.strip("'"):
                out.append(("word", word.strip("'")))
        elif kind == "dash":
            out.append(("pause", "#"))
        elif kind == "other":
            if tok in _PAUSE_OF:
                out.append(("pause", _PAUSE_OF[tok]))
            elif tok not in _IGNORED:
                unknown.append(tok)
    if unknown:
        unique = list(dict.fromkeys(unknown))
        if not lenient:
            raise UnknownCharacterError(lang, unique)
        warnings.warn(f"dropped characters the {lang} front end cannot read: "
                      f"{' '.join(repr(c) for c in unique)}", UnknownCharacterWarning,
                      stacklevel=3)
    return iter(out)


def _phrases(text: str, lang: str, lenient: bool) -> list[tuple[list[str], str]]:
    """Split into (words, pause after) phrases; consecutive pauses merge to the strongest."""
    phrases: list[tuple[list[str], str]] = []
    words: list[str] = []
    for kind, tok in _tokens(text, lang, lenient):
        if kind == "word":
            words.append(tok)
        elif words:
            phrases.append((words, tok))
            words = []
        elif phrases and _STRENGTH[tok] > _STRENGTH[phrases[-1][1]]:
            phrases[-1] = (phrases[-1][0], tok)
    if words:
        phrases.append((words, "$"))
    return phrases


def text_to_phones(text: str, lang: str = "cs", lenient: bool = False) -> list[str]:
    """Phone symbols of ``text`` (rule engine), starting and ending with ``$``.

    Raises
    ------
    ValueError
        Unknown language, no words in the text, or a number out of range.
    UnknownCharacterError
        Characters the front end cannot read (unless ``lenient``).
    """
    if lang not in LANGS:
        raise ValueError(f"unknown language {lang!r} (known: {', '.join(LANGS)})")
    expanded = expand_cs(text) if lang == "cs" else expand_en(text)
    leftover = re.findall(r"\d+", expanded)
    if leftover:
        raise ValueError(f"cannot read the number {leftover[0]!r} in {text!r}")
    phrases = _phrases(expanded, lang, lenient)
    if not phrases:
        raise ValueError(f"no words in {text!r}")
    phones = ["$"]
    for words, pause in phrases:
        if lang == "cs":
            phones.extend(czech.phrase_phones(words))
        else:
            from . import english
            phones.extend(english.phrase_phones(words))
        phones.append(pause)
    phones[-1] = "$"
    return phones


def text_to_utterance(text: str, lang: str = "cs", engine: str = "rules", rate: float = 1.0,
                      lenient: bool = False) -> Utterance:
    """Text -> timed ``Utterance`` (the producer's input).

    Parameters
    ----------
    text : str
        Plain text; numbers, ordinals (``5.``) and common abbreviations are spelled out.
    lang : str
        ``"cs"`` (Czech) or ``"en"`` (English).
    engine : str
        ``"rules"`` (our G2P + duration table, no audio) or ``"espeak"``
        (libespeak-ng: its phoneme timings and audio).
    rate : float
        Speaking rate 0.5 … 2.0 (1.0 = normal); ``ValueError`` outside.
    lenient : bool
        Drop unreadable characters with a warning instead of raising.
    """
    rate = check_rate(rate)
    if engine == "rules":
        phones = text_to_phones(text, lang, lenient)
        return Utterance(lang=lang, segments=timed(lang, phones, rate), text=text)
    if engine == "espeak":
        if lang not in LANGS:
            raise ValueError(f"unknown language {lang!r} (known: {', '.join(LANGS)})")
        from ..adapters.espeak import synthesize
        return synthesize(text, lang=lang, rate=rate)
    raise ValueError(f"unknown engine {engine!r} (known: {', '.join(ENGINES)})")
