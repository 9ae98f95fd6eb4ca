"""Labels in output: one line, and no longer than :data:`LABEL_MAX_CHARS`.

A problem's name, a file name or a value quoted in an error message comes from the
user and may be anything (a 20 MB name, a newline): output shows at most
``LABEL_MAX_CHARS`` characters of it, the rest replaced by an ellipsis.
"""

from __future__ import annotations

__all__ = ["LABEL_MAX_CHARS", "VALUE_MAX_CHARS", "shorten"]

#: longest label printed (problem name, case id, file name) [characters]
LABEL_MAX_CHARS = 80
#: longest quoted value in an error message [characters]
VALUE_MAX_CHARS = 120

ELLIPSIS = "…"


def shorten(text, limit: int = LABEL_MAX_CHARS) -> str:
    """``text`` as a one-line label of at most ``limit`` characters.

    Line breaks and other control characters become spaces; a longer text keeps its first
    ``limit - 1`` characters and ends in an ellipsis ("…").
    """
    text = str(text)
    if len(text) > limit:
        text = text[: limit - 1] + ELLIPSIS
    if not text.isprintable():
        text = "".join(c if c.isprintable() else " " for c in text)
    return text
