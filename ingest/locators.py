"""How a manifest entry names the series it reads, as the one text key the readers use.

A column is named by its header text (``x_mm``), a TDMS channel by ``GROUP/CHANNEL``, and a
column of a table by its 1-based position, whose key is ``"position N"`` (so that error
messages and provenance read ``field 'position 3'``). Spreadsheet letters count from ``A`` = 1.
"""

from __future__ import annotations

import re

_POSITION = re.compile(r"position ([1-9][0-9]*)")
_LETTERS = re.compile(r"[A-Z]{1,3}")


def position_key(position: int) -> str:
    """The key of the column at 1-based ``position``."""
    return f"position {position}"


def position_of(key: str) -> int | None:
    """The 1-based position named by ``key``, or None when it names a column by its text."""
    match = _POSITION.fullmatch(key)
    return int(match.group(1)) if match else None


def letter_position(letters: str) -> int | None:
    """The 1-based position of an Excel column letter (``A`` = 1, ``AA`` = 27), or None."""
    if not _LETTERS.fullmatch(letters):
        return None
    index = 0
    for letter in letters:
        index = index * 26 + ord(letter) - ord("A") + 1
    return index
