"""Reading and writing the whitespace-separated number files of the Brown/PARSEC layout."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from swarmtrack.errors import FormatError


def read_numbers(path, expected=None, what="numbers"):
    """All numbers of a text file as a float64 vector; FormatError names the file and the problem.

    expected: an exact count, or None for any count.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FormatError(path, "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(path, f"cannot read: {exc}") from None
    tokens = text.split()
    values = np.empty(len(tokens))
    for i, tok in enumerate(tokens):
        try:
            values[i] = float(tok)
        except ValueError:
            raise FormatError(path, f"item {i + 1} is not a number: {tok[:40]!r}") from None
    if not np.all(np.isfinite(values)):
        bad = int(np.flatnonzero(~np.isfinite(values))[0])
        raise FormatError(path, f"item {bad + 1} is not finite: {tokens[bad]!r}")
    if expected is not None and len(values) != expected:
        raise FormatError(path, f"expected {expected} {what}, found {len(values)}")
    return values


def read_xml(path, what="XML"):
    """The root element of an XML file; FormatError naming the file when it is missing or not XML."""
    import xml.etree.ElementTree as ET
    try:
        return ET.parse(path).getroot()
    except FileNotFoundError:
        raise FormatError(path, "file not found") from None
    except ET.ParseError as exc:
        raise FormatError(path, f"not {what} (not valid XML: {exc})") from None


def write_atomically(path, text):
    """Write text (str or bytes) to path through a temporary file in the same folder, so readers never
    see half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if isinstance(text, bytes) else "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def format_rows(rows):
    """Rows of numbers as lines, with enough digits to round-trip float64."""
    return "".join(" ".join(repr(float(x)) for x in row) + "\n" for row in np.atleast_2d(rows))
