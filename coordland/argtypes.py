"""argparse value types shared by every ``coordland`` subcommand (one-line errors, exit 2)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def seed(text: str) -> int:
    """A random seed: an integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be an integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"seed must be >= 0, got {value}")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return value


def nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


#: Longest log file stem: NAME.mcap.partial.N must stay inside the usual 255-byte name limit.
MAX_STEM_CHARS = 200


def file_stem(text: str) -> str:
    """A plain file stem for an output (``--name``): not empty, no folder, not hidden, printable."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    if text != text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} starts or ends with white space")
    if "/" in text or "\\" in text or text in (".", ".."):
        raise argparse.ArgumentTypeError(f"{text!r} must be a file stem, not a path")
    if text.startswith("."):
        raise argparse.ArgumentTypeError(f"{text!r} would be a hidden file")
    if not text.isprintable():
        raise argparse.ArgumentTypeError(f"{text!r} contains control characters")
    if len(text) > MAX_STEM_CHARS:
        raise argparse.ArgumentTypeError(f"longer than {MAX_STEM_CHARS} characters")
    if text.endswith((".mcap", ".partial")):
        raise argparse.ArgumentTypeError(f"{text!r}: give the stem, without .mcap")
    return text


def duration_s(text: str) -> float:
    """A flight time limit: positive, finite, at most the scenario's own upper bound (2 h)."""
    from coordland.ranges import SCENARIO_RANGES

    value = positive_float(text)
    hi = SCENARIO_RANGES["duration_s"][1]
    if value > hi:
        raise argparse.ArgumentTypeError(f"expected at most {hi:g} s, got {text!r}")
    return value


def int_in(lo: int, hi: int, what: str) -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi] (``what`` says why the bound)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"expected {lo} .. {hi} ({what}), got {value}")
        return value

    parse.__name__ = f"integer {lo}..{hi}"
    return parse
