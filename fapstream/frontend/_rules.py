"""The letter-context rule matcher shared by the Czech and English letter-to-sound rules.

A compiled rule is ``(letters, phones, left, right, ...)``: it reads *letters* at a
position when *left* (a regex anchored at the end, or None) matches the text before
and *right* (a regex matched at the start, or None) the text after; the first rule
that matches wins, so tables list specific rules before general ones.
"""
from __future__ import annotations

from typing import Sequence

__all__ = ["first_match"]


def first_match(rules: Sequence[tuple], word: str, i: int) -> tuple[list[str], int] | None:
    """``(phones, number of letters read)`` of the first rule reading *word* at *i*, else None."""
    for letters, phones, left, right, *_ in rules:
        if not word.startswith(letters, i):
            continue
        if left is not None and not left.search(word[:i]):
            continue
        if right is not None and not right.match(word[i + len(letters):]):
            continue
        return phones, len(letters)
    return None
