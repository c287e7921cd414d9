"""Bring-your-own timing: phone files from aligners and TTS engines -> ``Utterance``.

=========  ==============================================  ==========================
format     what writes it                                  times
=========  ==============================================  ==========================
textgrid   Praat, Montreal Forced Aligner (long or short     seconds
           text format; the phone tier is used)
htk        HTK / HTS ``.lab`` (``start end label``;         integers, 100 ns units
           HTS full-context labels are reduced to the
           current phone)
mocha      MOCHA-TIMIT ``.lab``, any ``start end label``    decimal seconds
           file
pho        MBROLA ``.pho`` (``phone dur_ms [pos% f0]*``)    durations, ms
polly      Amazon Polly speech marks (JSON lines; the        ``time`` ms
           ``viseme`` marks)
azure      Azure viseme events (JSON list of                 ``audio_offset``,
           ``{audio_offset, viseme_id}``)                    100 ns ticks
=========  ==============================================  ==========================

``read(path, format=None, lang=None)`` detects the format from the extension
and content (``.lab`` with integer times = HTK, decimal = seconds) unless
``format`` is given, and the language from the labels unless ``lang`` is
given. Labels are mapped to our phone symbols (``fapstream.phones``): MFA IPA
for Czech, ARPAbet with stress digits for English, SAMPA for MBROLA, the
MOCHA set, Polly/Azure visemes (to one representative phone per class).
Silence labels become pauses: ``$`` at the edges and for pauses longer than
``LONG_PAUSE_NS``, else ``#``; the utterance always starts and ends with
``$`` (zero-length when the file has no silence there); gaps between labels
become pauses too. The text is ``None``.

Malformed input raises ``FileFormatError`` naming the file and line.

Next: ``fapstream.synth`` (utterance -> animation), ``fapstream phonemes --from``.
"""
from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Callable, Iterable, Mapping

from fapstream.errors import FileFormatError
from fapstream.frontend.durations import LONG_PAUSE_NS
from fapstream.phones import MOCHA_TO_ARPABET, PHONES
from fapstream.utterance import Segment, Utterance

__all__ = ["read", "read_textgrid", "read_htk", "read_mocha", "read_pho", "read_polly",
           "read_azure", "detect_format", "FORMATS", "LONG_PAUSE_NS", "SILENCE_LABELS",
           "CS_SAMPA", "EN_SAMPA", "POLLY_VISEMES", "azure_table"]

FORMATS = ("textgrid", "htk", "mocha", "pho", "polly", "azure")
# A Polly/Azure stream gives only onsets: the last mark lasts this long.
LAST_MARK_NS = 100_000_000

# Labels that mean silence in the formats we read (MFA "" / sil / sp / spn,
# HTK/HTS sil / pau / sp, TIMIT h#, MBROLA "_", ours).
SILENCE_LABELS = frozenset({"", "sil", "sp", "spn", "pau", "h#", "<sil>", "_", "#", "$",
                            "SIL", "SP", "PAU", "silence"})
_BREATH_LABELS = frozenset({"breath", "br", "=", "<breath>"})

# MBROLA SAMPA -> our symbols. Czech voices (cz1/cz2) use Czech SAMPA; English
# voices (en1, us1-3) use SAMPA for British/American English.
CS_SAMPA: Mapping[str, str] = {
    "a": "a", "a:": "A", "e": "e", "e:": "E", "i": "i", "i:": "I", "o": "o", "o:": "O",
    "u": "u", "u:": "U", "a_u": "@", "au": "@", "o_u": "%", "ou": "%", "e_u": "&", "eu": "&",
    "p": "p", "b": "b", "t": "t", "d": "d", "c": "T", "J\\": "D", "k": "k", "g": "g",
    "?": "?", "t_s": "c", "ts": "c", "d_z": "q", "dz": "q", "t_S": "C", "tS": "C",
    "d_Z": "Q", "dZ": "Q", "f": "f", "v": "v", "s": "s", "z": "z", "S": "S", "Z": "Z",
    "x": "x", "G": "G", "h\\": "h", "P\\": "R", "Q\\": "^", "r": "r", "l": "l", "j": "j",
    "m": "m", "F": "M", "n": "n", "N": "N", "J": "~",
}
EN_SAMPA: Mapping[str, str] = {
    "{": "AE", "A:": "AA", "A": "AA", "Q": "AA", "V": "AH", "@": "AH", "O:": "AO", "O": "AO",
    "aU": "AW", "aI": "AY", "e": "EH", "E": "EH", "3:": "ER", "r=": "ER", "@`": "ER",
    "eI": "EY", "I": "IH", "i:": "IY", "i": "IY", "@U": "OW", "oU": "OW", "OI": "OY",
    "U": "UH", "u:": "UW", "u": "UW", "I@": "IH", "e@": "EH", "U@": "UH",
    "p": "P", "b": "B", "t": "T", "d": "D", "k": "K", "g": "G", "tS": "CH", "dZ": "JH",
    "f": "F", "v": "V", "T": "TH", "D": "DH", "s": "S", "z": "Z", "S": "SH", "Z": "ZH",
    "h": "HH", "m": "M", "n": "N", "N": "NG", "l": "L", "r": "R", "r\\": "R", "w": "W",
    "j": "Y",
}
# Amazon Polly viseme values (Polly's phoneme/viseme tables) -> a representative
# phone per language. Polly merges l with t d n ("t"), h with k g ("k").
POLLY_VISEMES: Mapping[str, tuple[str, str]] = {  # value: (en, cs)
    "p": ("P", "p"), "t": ("T", "t"), "S": ("SH", "S"), "T": ("TH", "t"), "f": ("F", "f"),
    "k": ("K", "k"), "i": ("IY", "i"), "r": ("R", "r"), "s": ("S", "s"), "u": ("UW", "u"),
    "@": ("AH", "e"), "a": ("AA", "a"), "e": ("EY", "e"), "E": ("EH", "e"), "o": ("OW", "o"),
    "O": ("AO", "o"), "sil": ("$", "$"),
}


def _mfa_ipa() -> Mapping[str, str]:
    from fapstream.frontend.mfa import MFA_TO_OURS
    return MFA_TO_OURS


def azure_table() -> tuple[Mapping[str, object], ...]:
    """Rows of ``schemas/mappings/azure_visemes.toml`` indexed by Azure viseme id."""
    from fapstream.mappings import azure_visemes
    return azure_visemes()


# ---------------------------------------------------------------- label mapping

_HTS_CURRENT = re.compile(r"-([^+]+)\+")  # HTS full context: ...^prev-CURRENT+next=...


def _map_label(label: str, lang: str, style: str, path: str, line: int) -> str:
    """One file label -> our symbol ("" stays silence for the caller to classify)."""
    raw = label.strip()
    if raw in SILENCE_LABELS or raw.lower() in SILENCE_LABELS:
        return "#"
    if raw.lower() in _BREATH_LABELS:
        return "="
    if style == "mocha" and raw in MOCHA_TO_ARPABET:
        return MOCHA_TO_ARPABET[raw]
    if style == "pho":
        table = CS_SAMPA if lang == "cs" else EN_SAMPA
        if raw in table:
            return table[raw]
    if lang == "en":
        arpa = raw.rstrip("012").upper()
        if (lang, arpa) in PHONES:
            return arpa
        if raw in MOCHA_TO_ARPABET:
            return MOCHA_TO_ARPABET[raw]
    else:
        if (lang, raw) in PHONES:
            return raw
        ipa = _mfa_ipa()
        if raw in ipa:
            return ipa[raw]
    raise FileFormatError(f"unknown {lang} phone label {label!r}", path=path, line=line)


def _guess_lang(labels: Iterable[str], style: str) -> str:
    """'en' when the labels read as ARPAbet / MOCHA / English SAMPA, else 'cs'."""
    labels = [x.strip() for x in labels if x.strip() and x.strip() not in SILENCE_LABELS
              and x.strip().lower() not in _BREATH_LABELS]
    if not labels:
        return "cs"
    if style == "mocha" and all(x in MOCHA_TO_ARPABET for x in labels):
        return "en"
    if style == "pho":
        return "cs" if all(x in CS_SAMPA for x in labels) else "en"
    arpabet = all(("en", x.rstrip("012").upper()) in PHONES for x in labels)
    upper = all(x.rstrip("012").isupper() for x in labels)
    czech = all(("cs", x) in PHONES or x in _mfa_ipa() for x in labels)
    if arpabet and (upper or not czech):
        return "en"
    if czech:
        return "cs"
    return "en" if all(x in MOCHA_TO_ARPABET for x in labels) else "cs"


# ---------------------------------------------------------------- building utterances

def _build(items: list[tuple[str, int, int, int]], lang: str, style: str, path: str) -> Utterance:
    """items: (label, start_ns, end_ns, line) in file order -> Utterance with $ edges."""
    segs: list[tuple[str, int, int]] = []
    prev_end = 0
    for label, a, b, line in items:
        if b < a:
            raise FileFormatError(f"interval ends before it starts ({a} ns > {b} ns)",
                                  path=path, line=line)
        if a < prev_end:
            raise FileFormatError(f"interval starts at {a} ns, before the previous one ends "
                                  f"({prev_end} ns)", path=path, line=line)
        phone = _map_label(label, lang, style, path, line)
        if a > prev_end:
            segs.append(("#", prev_end, a))  # a gap is silence
        segs.append((phone, a, b))
        prev_end = b
    # merge neighbouring pauses, then decide # vs $
    merged: list[list] = []
    for ph, a, b in segs:
        if ph == "#" and merged and merged[-1][0] == "#":
            merged[-1][2] = b
        else:
            merged.append([ph, a, b])
    if not merged:
        raise FileFormatError("no phone intervals", path=path)
    for k, m in enumerate(merged):
        if m[0] == "#" and (k == 0 or k == len(merged) - 1 or m[2] - m[1] >= LONG_PAUSE_NS):
            m[0] = "$"
    if merged[0][0] != "$":
        merged.insert(0, ["$", merged[0][1], merged[0][1]])
        merged[0][1] = merged[1][1]
    if merged[-1][0] != "$":
        merged.append(["$", merged[-1][2], merged[-1][2]])
    if merged[0][1] > 0:  # the utterance starts at 0: the opening pause covers the lead-in
        merged[0][1] = 0
    segments = tuple(Segment(phone=ph, start_ns=a, dur_ns=b - a) for ph, a, b in merged)
    return Utterance(lang=lang, segments=segments, text=None)


def _lines(path: str | Path) -> list[str]:
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise FileFormatError(f"cannot read: {e.strerror}", path=str(path)) from e
    # UTF-16 only with its byte-order mark (as Praat writes it): without one, any
    # even-length binary file would "decode" as UTF-16 and give a confusing error
    encodings = ("utf-16",) if data[:2] in (b"\xff\xfe", b"\xfe\xff") else ("utf-8-sig",)
    for enc in encodings:
        try:
            text = data.decode(enc)
            break
        except UnicodeDecodeError:
            continue
    else:
        raise FileFormatError("not UTF-8 text (nor UTF-16 with a byte-order mark)", path=str(path))
    return text.splitlines()


def _seconds_to_ns(text: str, path: str, line: int, what: str) -> int:
    try:
        value = float(text)
    except ValueError:
        raise FileFormatError(f"{what}: {text!r} is not a number", path=path, line=line) from None
    if not 0 <= value < 1e9:
        raise FileFormatError(f"{what}: {value} s is out of range", path=path, line=line)
    return round(value * 1_000_000_000)


# ---------------------------------------------------------------- TextGrid

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_FLAG = re.compile(r"<\w+>")


def _tg_tokens(lines: list[str]) -> list[tuple[str, int]]:
    """Praat's text format as tokens: numbers, "strings" (with "" escapes), <flags>.

    The long format's ``key =`` names and ``item [1]:`` headers are dropped, so
    both formats reduce to the same token stream (that is how Praat reads them).
    """
    tokens: list[tuple[str, int]] = []
    for n, raw in enumerate(lines, 1):
        i = 0
        s = raw
        while i < len(s):
            c = s[i]
            if c.isspace():
                i += 1
            elif c == '"':
                j = i + 1
                buf = []
                while True:
                    if j >= len(s):
                        raise FileFormatError("unterminated string", path=None, line=n)
                    if s[j] == '"':
                        if j + 1 < len(s) and s[j + 1] == '"':
                            buf.append('"')
                            j += 2
                            continue
                        break
                    buf.append(s[j])
                    j += 1
                tokens.append(('"' + "".join(buf), n))
                i = j + 1
            elif c == "!":  # comment to end of line
                break
            else:
                j = i
                while j < len(s) and not s[j].isspace() and s[j] != '"':
                    j += 1
                word = s[i:j]
                i = j
                # keep numbers and <flags>; key names ("xmin", "tiers?"), "=",
                # and "[1]:" item headers of the long format are skipped
                if _NUMBER.fullmatch(word) or _FLAG.fullmatch(word):
                    tokens.append((word, n))
    return tokens


def read_textgrid(path: str | Path, lang: str | None = None, tier: str | None = None) -> Utterance:
    """Praat TextGrid (long or short text format, as Praat and MFA write them).

    The phone tier is ``tier`` when given, else the interval tier named
    ``phones``/``phone``/``phonemes``/``segments`` (MFA also writes
    ``"<speaker> - phones"``), else the only interval tier.
    """
    p = str(path)
    lines = _lines(path)
    if not lines or "ooTextFile" not in lines[0]:
        raise FileFormatError('not a Praat text file (first line must say File type = "ooTextFile")',
                              path=p, line=1)
    try:
        toks = _tg_tokens(lines[1:])
    except FileFormatError as e:
        raise FileFormatError(e.reason, path=p, line=(e.line or 0) + 1) from None
    toks = [(t, n + 1) for t, n in toks]
    pos = 0

    def take(kind: str) -> tuple[str, int]:
        nonlocal pos
        if pos >= len(toks):
            raise FileFormatError(f"file ends where a {kind} was expected", path=p,
                                  line=len(lines))
        t, n = toks[pos]
        pos += 1
        if kind == "string" and not t.startswith('"'):
            raise FileFormatError(f"expected a {kind}, got {t!r}", path=p, line=n)
        if kind == "number" and t.startswith('"'):
            raise FileFormatError(f"expected a number, got {t[1:]!r}", path=p, line=n)
        return (t[1:] if kind == "string" else t), n

    cls, n = take("string")
    if cls != "TextGrid":
        raise FileFormatError(f'Object class must be "TextGrid", got {cls!r}', path=p, line=n)
    take("number")  # xmin
    take("number")  # xmax
    flag, n = take("number")
    if flag != "<exists>":
        raise FileFormatError("TextGrid has no tiers", path=p, line=n)
    size, n = take("number")
    try:
        n_tiers = int(size)
    except ValueError:
        raise FileFormatError(f"tier count {size!r} is not an integer", path=p, line=n) from None
    tiers = []
    for _ in range(n_tiers):
        kind, kn = take("string")
        name, _ = take("string")
        take("number")
        take("number")
        count_t, cn = take("number")
        try:
            count = int(count_t)
        except ValueError:
            raise FileFormatError(f"interval count {count_t!r} is not an integer", path=p,
                                  line=cn) from None
        items = []
        for _ in range(count):
            if kind == "IntervalTier":
                a, an = take("number")
                b, _ = take("number")
                text, tn = take("string")
                items.append((text, _seconds_to_ns(a, p, an, "xmin"),
                              _seconds_to_ns(b, p, an, "xmax"), tn))
            elif kind == "TextTier":
                take("number")
                take("string")
            else:
                raise FileFormatError(f"unknown tier class {kind!r}", path=p, line=kn)
        if kind == "IntervalTier":
            tiers.append((name, items, kn))
    chosen = None
    if tier is not None:
        chosen = next((t for t in tiers if t[0] == tier), None)
        if chosen is None:
            raise FileFormatError(f"no interval tier named {tier!r} (tiers: "
                                  f"{', '.join(repr(t[0]) for t in tiers)})", path=p)
    else:
        names = ("phones", "phone", "phonemes", "segments", "phoneme")
        for t in tiers:
            base = t[0].rsplit(" - ", 1)[-1].strip().lower()
            if base in names:
                chosen = t
                break
        if chosen is None and len(tiers) == 1:
            chosen = tiers[0]
        if chosen is None:
            raise FileFormatError("cannot tell which tier holds the phones (tiers: "
                                  f"{', '.join(repr(t[0]) for t in tiers)}); pass tier=",
                                  path=p)
    items = chosen[1]
    lang = lang or _guess_lang([x[0] for x in items], "textgrid")
    return _build(items, lang, "textgrid", p)


# ---------------------------------------------------------------- .lab (HTK and seconds)

def _lab_rows(path: str | Path) -> list[tuple[str, str, str, int]]:
    rows = []
    for n, line in enumerate(_lines(path), 1):
        s = line.strip()
        if not s or s.startswith("#") or s == "." or s.startswith("///"):
            continue
        parts = s.split()
        if len(parts) < 3:
            raise FileFormatError(f"expected 'start end label', got {s[:80]!r}", path=str(path), line=n)
        rows.append((parts[0], parts[1], parts[2], n))
    if not rows:
        raise FileFormatError("no label lines", path=str(path))
    return rows


def _is_integer_lab(rows) -> bool:
    return all(re.fullmatch(r"\d+", a) and re.fullmatch(r"\d+", b) for a, b, _, _ in rows)


def read_htk(path: str | Path, lang: str | None = None) -> Utterance:
    """HTK/HTS ``.lab``: ``start end label`` with integer times in 100 ns units."""
    p = str(path)
    items = []
    for a, b, label, n in _lab_rows(path):
        if not (re.fullmatch(r"\d{1,15}", a) and re.fullmatch(r"\d{1,15}", b)):
            raise FileFormatError(f"HTK times must be integers of at most 15 digits (100 ns units), "
                                  f"got {a[:20]!r} {b[:20]!r}", path=p, line=n)
        m = _HTS_CURRENT.search(label)
        phone = m.group(1) if m else label
        items.append((phone, int(a) * 100, int(b) * 100, n))
    lang = lang or _guess_lang([x[0] for x in items], "htk")
    return _build(items, lang, "htk", p)


def read_mocha(path: str | Path, lang: str | None = None) -> Utterance:
    """MOCHA-TIMIT ``.lab`` (or any ``start end label`` file in decimal seconds)."""
    p = str(path)
    items = [(label, _seconds_to_ns(a, p, n, "start"), _seconds_to_ns(b, p, n, "end"), n)
             for a, b, label, n in _lab_rows(path)]
    lang = lang or _guess_lang([x[0] for x in items], "mocha")
    return _build(items, lang, "mocha", p)


# ---------------------------------------------------------------- MBROLA .pho

def read_pho(path: str | Path, lang: str | None = None) -> Utterance:
    """MBROLA ``.pho``: ``phone duration_ms [position_% pitch_hz]*``; ``;`` comments."""
    p = str(path)
    rows = []
    for n, line in enumerate(_lines(path), 1):
        s = line.split(";", 1)[0].strip()
        if not s or s.startswith("#"):  # "#" lines are MBROLA flush commands
            continue
        parts = s.split()
        if len(parts) < 2:
            raise FileFormatError(f"expected 'phone duration_ms [pos pitch]...', got {s[:80]!r}",
                                  path=p, line=n)
        try:
            dur_ms = float(parts[1])
            pairs = [float(x) for x in parts[2:]]
        except ValueError:
            raise FileFormatError(f"duration and pitch points must be numbers: {s[:80]!r}",
                                  path=p, line=n) from None
        if not 0 <= dur_ms < 1e12 or len(pairs) % 2:
            raise FileFormatError(f"negative, non-finite or huge duration (0 .. 1e12 ms) or odd "
                                  f"pitch list: {s[:80]!r}", path=p, line=n)
        rows.append((parts[0], round(dur_ms * 1_000_000), n))
    if not rows:
        raise FileFormatError("no phone lines", path=p)
    lang = lang or _guess_lang([r[0] for r in rows], "pho")
    items, t = [], 0
    for label, dur_ns, n in rows:
        items.append((label, t, t + dur_ns, n))
        t += dur_ns
    return _build(items, lang, "pho", p)


# ---------------------------------------------------------------- Polly, Azure

def _onsets(marks: list[tuple[str, int, int]], path: str) -> list[tuple[str, int, int, int]]:
    """(phone, onset_ns, line) -> intervals ending at the next onset."""
    items = []
    for k, (phone, t_ns, n) in enumerate(marks):
        end = marks[k + 1][1] if k + 1 < len(marks) else t_ns + LAST_MARK_NS
        if end < t_ns:
            raise FileFormatError(f"marks go back in time ({t_ns} ns, then {end} ns)",
                                  path=path, line=marks[k + 1][2])
        items.append((phone, t_ns, end, n))
    return items


def read_polly(path: str | Path, lang: str = "en") -> Utterance:
    """Amazon Polly speech marks (JSON lines); the ``viseme`` marks give the timing."""
    p = str(path)
    marks = []
    for n, line in enumerate(_lines(path), 1):
        s = line.strip()
        if not s:
            continue
        try:
            mark = json.loads(s)
        except json.JSONDecodeError as e:
            raise FileFormatError(f"not JSON: {e.msg}", path=p, line=n) from None
        except RecursionError:
            raise FileFormatError("not JSON: nested too deeply", path=p, line=n) from None
        if not isinstance(mark, dict) or "type" not in mark or "time" not in mark:
            raise FileFormatError("a speech mark needs 'time' and 'type'", path=p, line=n)
        if not isinstance(mark["type"], str) or mark["type"] not in ("sentence", "word", "viseme", "ssml"):
            raise FileFormatError(f"unknown speech mark type {mark['type']!r}", path=p, line=n)
        if mark["type"] != "viseme":
            continue
        value = mark.get("value")
        if not isinstance(value, str) or value not in POLLY_VISEMES:
            raise FileFormatError(f"unknown Polly viseme {value!r} (known: "
                                  f"{' '.join(POLLY_VISEMES)})", path=p, line=n)
        t = mark["time"]
        if not isinstance(t, int) or isinstance(t, bool) or t < 0:
            raise FileFormatError(f"time must be a non-negative integer (ms), got {t!r}",
                                  path=p, line=n)
        phone = POLLY_VISEMES[value][0 if lang == "en" else 1]
        marks.append(("#" if phone == "$" else phone, t * 1_000_000, n))
    if not marks:
        raise FileFormatError("no viseme speech marks", path=p)
    return _build([(ph if ph != "#" else "", a, b, n) for ph, a, b, n in _onsets(marks, p)],
                  lang, "polly", p)


def read_azure(path: str | Path, lang: str = "en") -> Utterance:
    """Azure viseme events: a JSON list of ``{"audio_offset": ticks, "viseme_id": 0..21}``.

    ``audio_offset`` is in 100 ns ticks (Azure's VisemeReceived event); the
    phone of each id is the ``en``/``cs`` column of ``azure_visemes.toml``.
    """
    p = str(path)
    try:
        text = "\n".join(_lines(path))
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise FileFormatError(f"not JSON: {e.msg}", path=p, line=e.lineno) from None
    except RecursionError:
        raise FileFormatError("not JSON: nested too deeply", path=p) from None
    if not isinstance(data, list):
        raise FileFormatError("expected a JSON list of viseme events", path=p, line=1)
    table = azure_table()
    # line numbers: find each event's line by its position in the text
    starts = [m.start() for m in re.finditer(r"\{", text)]
    marks = []
    for k, ev in enumerate(data):
        n = text.count("\n", 0, starts[k]) + 1 if k < len(starts) else None
        if not isinstance(ev, dict):
            raise FileFormatError(f"event {k}: expected an object", path=p, line=n)
        off, vid = ev.get("audio_offset", ev.get("AudioOffset")), ev.get("viseme_id",
                                                                          ev.get("VisemeId"))
        if not isinstance(off, int) or isinstance(off, bool) or off < 0:
            raise FileFormatError(f"event {k}: audio_offset must be a non-negative integer "
                                  f"(100 ns ticks), got {off!r}", path=p, line=n)
        if not isinstance(vid, int) or isinstance(vid, bool) or not 0 <= vid < len(table):
            raise FileFormatError(f"event {k}: viseme_id must be 0..{len(table) - 1}, got {vid!r}",
                                  path=p, line=n)
        phone = str(table[vid][lang])
        marks.append(("" if phone == "$" else phone, off * 100, n))
    if not marks:
        raise FileFormatError("no viseme events", path=p)
    return _build(_onsets(marks, p), lang, "azure", p)


# ---------------------------------------------------------------- detection

def detect_format(path: str | Path) -> str:
    """Format name from the extension and, for ``.lab``/``.json``/``.txt``, the content."""
    p = Path(path)
    ext = p.suffix.lower()
    if ext == ".textgrid":
        return "textgrid"
    if ext == ".pho":
        return "pho"
    lines = _lines(path)
    head = next((x.strip() for x in lines if x.strip()), "")
    if "ooTextFile" in head:
        return "textgrid"
    if ext == ".lab" or re.match(r"^\S+\s+\S+\s+\S+", head) and not head.startswith(("{", "[")):
        rows = _lab_rows(path)
        return "htk" if _is_integer_lab(rows) else "mocha"
    if head.startswith("["):
        return "azure"
    if head.startswith("{"):
        return "polly"
    raise FileFormatError("cannot tell the format (use format=textgrid|htk|mocha|pho|polly|azure)",
                          path=str(path))


_READERS: dict[str, Callable[..., Utterance]] = {
    "textgrid": read_textgrid, "htk": read_htk, "mocha": read_mocha, "pho": read_pho,
    "polly": read_polly, "azure": read_azure,
}


def read(path: str | Path, format: str | None = None, lang: str | None = None) -> Utterance:
    """Read any supported phone file into an ``Utterance`` (``text`` is ``None``).

    Parameters
    ----------
    path : str or Path
    format : str, optional
        One of ``FORMATS``; detected from the extension/content when omitted.
    lang : str, optional
        ``"cs"`` or ``"en"``; guessed from the labels when omitted (Polly and
        Azure default to English).
    """
    fmt = format or detect_format(path)
    if fmt not in _READERS:
        raise ValueError(f"unknown phone-file format {fmt!r} (known: {', '.join(FORMATS)})")
    if lang is not None and lang not in ("cs", "en"):
        raise ValueError(f"unknown language {lang!r} (known: cs, en)")
    if fmt in ("polly", "azure"):
        return _READERS[fmt](path, lang=lang or "en")
    return _READERS[fmt](path, lang=lang)
