"""Text from files and users, made safe to print on one terminal line."""

from __future__ import annotations

import re

__all__ = ["counted", "number_word", "plain", "printable", "slug"]

_WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine")

#: Control characters (C0, DEL, C1) and lone surrogates: what a terminal would act on, or
#: what cannot be encoded.
_UNPRINTABLE = re.compile(r"[\x00-\x1f\x7f-\x9f\ud800-\udfff]")


def printable(text: str) -> str:
    r"""Return ``text`` with control characters and lone surrogates shown as escapes.

    A name read from a file can hold ``\x1b[2J`` (clear the screen) or a newline that would
    forge a line of output; printed through this it stays one inert line.

    Examples
    --------
    >>> printable("paper\x1b[2J-fig3")
    'paper\\x1b[2J-fig3'
    >>> printable("line\nbreak")
    'line\\nbreak'
    """
    return _UNPRINTABLE.sub(lambda m: m.group().encode("unicode_escape",
                                                       "backslashreplace").decode("ascii"),
                            text)


def slug(text: str, default: str, most: int = 40) -> str:
    """Return ``text`` as a safe piece of a file name: ASCII letters, digits, ``.``, ``_``, ``-``.

    Every other run of characters becomes one ``-``, leading and trailing dots and dashes go,
    and at most ``most`` characters remain (``default`` if none do), so that no name from a
    file can name a path elsewhere (``../``, a separator, a drive).

    Examples
    --------
    >>> slug("paper-fig3", "scene"), slug("../../etc/passwd", "scene"), slug("$$", "scene")
    ('paper-fig3', 'etc-passwd', 'scene')
    """
    return re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-.")[:most].strip("-.") or default


def plain(text: str) -> str:
    r"""Return ``text`` to show as it is in a matplotlib text: its dollar signs escaped.

    matplotlib reads ``$...$`` as mathematics (and raises at drawing time on what it cannot
    parse); a name from a file is shown as written.

    Examples
    --------
    >>> print(plain("$x$ costs 5$"))
    \$x\$ costs 5\$
    """
    return text.replace("$", r"\$")


def counted(n: int, noun: str, plural: str | None = None) -> str:
    """Return ``n`` and the noun, plural unless there is one (``noun + "s"`` by default).

    Examples
    --------
    >>> counted(1, "obstacle"), counted(4, "obstacle"), counted(0, "trial")
    ('1 obstacle', '4 obstacles', '0 trials')
    >>> counted(3, "vertex", "vertices")
    '3 vertices'
    """
    return f"{n} {noun if n == 1 else plural or noun + 's'}"


def number_word(n: int) -> str:
    """Return a small number in words (``"three"``), a larger one in digits.

    Examples
    --------
    >>> number_word(4), number_word(12)
    ('four', '12')
    """
    return _WORDS[n] if 0 <= n < len(_WORDS) else str(n)
