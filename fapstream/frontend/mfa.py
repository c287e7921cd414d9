"""Agreement of the Czech G2P with the Montreal Forced Aligner Czech dictionary.

The MFA dictionary (``shared/data/mfa_czech_dictionary/czech_mfa.dict``, CC BY
4.0) lists word → IPA-like phones. ``MFA_TO_OURS`` maps its phone set to our
symbols; ``agreement(path, n, seed)`` samples ``n`` plain lower-case words
(seeded), transcribes each one as a phrase of its own with our rules and
compares.

Normalisation before comparing (the dictionary cannot express these, so they
are not disagreements): our glottal stops ``?`` are dropped (the dictionary
has none) and our voiceless ř ``^`` is compared as ``R`` (the dictionary has
one ř). A word agrees when the phone strings are equal; the phone error rate
is the Levenshtein distance over the dictionary's length.

Used by ``tests/frontend/test_mfa.py`` and ``docs/frontend.md``.
"""
from __future__ import annotations

import random
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from . import czech

__all__ = ["MFA_TO_OURS", "read_dictionary", "normalise_ours", "mfa_phones", "agreement",
           "Agreement"]

# MFA phone -> our symbol(s). Syllabic r̩ l̩ m̩ n̩ are plain r l m n for us
# (syllabicity follows from the context).
MFA_TO_OURS: Mapping[str, str] = {
    "a": "a", "aː": "A", "ɛ": "e", "ɛː": "E", "ɪ": "i", "iː": "I", "o": "o", "oː": "O",
    "u": "u", "uː": "U", "aw": "@", "ow": "%", "ew": "&",
    "p": "p", "b": "b", "t": "t", "d": "d", "c": "T", "ɟ": "D", "k": "k", "ɡ": "g",
    "ts": "c", "dz": "q", "tʃ": "C", "dʒ": "Q", "f": "f", "v": "v", "s": "s", "z": "z",
    "ʃ": "S", "ʒ": "Z", "x": "x", "ɣ": "G", "ɦ": "h", "r̝": "R", "r": "r", "r̩": "r",
    "l": "l", "l̩": "l", "j": "j", "m": "m", "m̩": "m", "ɱ": "M", "n": "n", "n̩": "n",
    "ɲ": "~", "ŋ": "N",
}
_WORD = re.compile(r"[a-záčďéěíňóřšťúůýž]+")


def read_dictionary(path: str | Path) -> dict[str, list[str]]:
    """Plain lower-case Czech words -> our symbols (first pronunciation of each word).

    Entries with other characters or unmappable phones (``spn``, a few broken
    lines) are skipped.
    """
    words: dict[str, list[str]] = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            word, _, pron = line.rstrip("\n").partition("\t")
            if word in words or not _WORD.fullmatch(word):
                continue
            phones = pron.split()
            if phones and all(p in MFA_TO_OURS for p in phones):
                words[word] = [MFA_TO_OURS[p] for p in phones]
    return words


def mfa_phones(word: str) -> list[str]:
    """Our transcription of ``word`` spoken alone, without the pauses."""
    return czech.phrase_phones([word])


def normalise_ours(phones: list[str]) -> list[str]:
    return ["R" if p == "^" else p for p in phones if p != "?"]


def _levenshtein(a: list[str], b: list[str]) -> int:
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, 1):
        cur = [i]
        for j, y in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y)))
        prev = cur
    return prev[-1]


@dataclass(frozen=True)
class Agreement:
    words: int
    exact: int
    phone_errors: int
    phones: int
    disagreements: tuple[tuple[str, str, str], ...]  # (word, ours, dictionary)

    @property
    def word_agreement(self) -> float:
        return self.exact / self.words

    @property
    def phone_error_rate(self) -> float:
        return self.phone_errors / self.phones


def agreement(path: str | Path, n: int = 2000, seed: int = 0,
              dictionary: dict[str, list[str]] | None = None) -> Agreement:
    """Word and phone agreement on ``n`` words sampled with ``random.Random(seed)``."""
    entries = dictionary if dictionary is not None else read_dictionary(path)
    sample = random.Random(seed).sample(sorted(entries), n)
    exact = errors = total = 0
    diffs = []
    for word in sample:
        ours = normalise_ours(mfa_phones(word))
        ref = entries[word]
        d = _levenshtein(ours, ref)
        exact += d == 0
        errors += d
        total += len(ref)
        if d:
            diffs.append((word, " ".join(ours), " ".join(ref)))
    return Agreement(n, exact, errors, total, tuple(diffs))


# ---------------------------------------------------------------- systematic disagreements
_VOICING = {frozenset(p) for p in (("p", "b"), ("t", "d"), ("T", "D"), ("k", "g"), ("s", "z"),
                                   ("S", "Z"), ("c", "q"), ("C", "Q"), ("x", "h"), ("x", "G"),
                                   ("f", "v"))}
_DIPHTHONG = {"@": ["a", "u"], "%": ["o", "u"], "&": ["e", "u"]}
_VOWEL = set("aAeEiIoOuU@%&")

# Why the dictionary is wrong (or, for "sx", makes the other standard choice).
REASONS: Mapping[str, str] = {
    "glide": "dictionary omits the hiatus glide j between i/í and a vowel (Czech orthoepy inserts it)",
    "prefix": "dictionary forms a diphthong across a prefix boundary (ne-u, po-u, na-u); "
              "the boundary has a glottal stop and two vowels",
    "voicing": "dictionary misses voicing assimilation or final devoicing (obstruent voicing "
               "follows the next obstruent; obstruents before a pause or a glottal stop are "
               "voiceless)",
    "nasal": "dictionary misses nasal place assimilation (n -> ŋ before k/g, m/n -> ɱ before f/v)",
    "sx": "word-internal s+h: the dictionary has Moravian [zɦ], we use Bohemian [sx] (both "
          "standard; our documented choice)",
}


def _without_glide(x: list[str]) -> list[str]:
    return [ph for i, ph in enumerate(x)
            if not (ph == "j" and 0 < i < len(x) - 1 and x[i - 1] in ("i", "I")
                    and x[i + 1] in _VOWEL)]


def _split_diphthongs(x: list[str]) -> list[str]:
    out: list[str] = []
    for ph in x:
        out.extend(_DIPHTHONG.get(ph, [ph]))
    return out


def _only(pairs: list[tuple[str, str]], ok) -> bool:
    return bool(pairs) and all(a == b or ok(a, b) for a, b in pairs)


def classify(ours: list[str], ref: list[str]) -> str | None:
    """Key of ``REASONS`` when the disagreement is one systematic dictionary gap, else None.

    ``ours`` is normalised (``normalise_ours``); each check undoes one process
    and asks whether the strings then agree.
    """
    if _without_glide(ours) == ref:
        return "glide"
    if _split_diphthongs(ref) == ours and ours != ref:
        return "prefix"
    if len(ours) == len(ref):
        pairs = list(zip(ours, ref))
        if _only(pairs, lambda a, b: frozenset((a, b)) in _VOICING):
            return "voicing"
        if _only(pairs, lambda a, b: (a, b) in (("N", "n"), ("M", "m"), ("M", "n"))):
            return "nasal"
        if " ".join(ours).replace("s x", "z h") == " ".join(ref):
            return "sx"
    return None


def main(argv: list[str] | None = None) -> int:
    """``python -m fapstream.frontend.mfa DICT [TSV]``: print the agreement, write the list."""
    import sys
    args = sys.argv[1:] if argv is None else argv
    a = agreement(args[0], 2000, 0)
    rows = []
    for word, ours, ref in a.disagreements:
        key = classify(ours.split(), ref.split())
        if key:
            rows.append((word, ours, ref, key))
    counts = {k: sum(r[3] == k for r in rows) for k in REASONS}
    print(f"words {a.words}  exact {a.exact} ({100 * a.word_agreement:.1f} %)  "
          f"phone error rate {100 * a.phone_error_rate:.2f} %  disagreements "
          f"{len(a.disagreements)}  systematic {len(rows)} {counts}")
    if len(args) > 1:
        with open(args[1], "w", encoding="utf-8") as f:
            f.write("# word\tours (normalised)\tMFA dictionary (our symbols)\treason\n")
            for key, text in REASONS.items():
                f.write(f"# {key}: {text}\n")
            for row in rows:
                f.write("\t".join(row) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
