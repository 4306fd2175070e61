"""Numbered file sequences: 'shot.####.exr', 'shot.%04d.exr', a glob ('seq/*.exr'), a folder,
or one numbered file.

Blender writes frame numbers as '#' runs (padding = run length; wider numbers still match);
printf patterns ('%04d', '%d') are what ffmpeg and OpenCV use.  A folder holds one sequence
(if it holds several, the error lists them).  Missing numbers are reported as gaps.
"""
import glob
import os
import re

from ..errors import SourceError

_HASHES = re.compile(r"#+")
_PRINTF = re.compile(r"%0?(\d*)d")
_TRAILING = re.compile(r"^(.*?)(\d+)(\D*)$")
_GLOB = re.compile(r"[*?\[]")


def _pattern_regex(base):
    """Regex (number as group 1) for a file name with one '#'-run or printf field."""
    m = _HASHES.search(base) or _PRINTF.search(base)
    if m is None:
        return None
    width = len(m.group(0)) if m.group(0).startswith("#") else int(m.group(1) or 1)
    pre, post = re.escape(base[:m.start()]), re.escape(base[m.end():])
    return re.compile(f"^{pre}(-?\\d{{{width},}}){post}$")


def find_sequence(spec, extensions=(".exr",)):
    """Files of a sequence, sorted by number: a list of (number, path).

    ``spec``: a pattern with '#'s or '%0Nd', a folder, or one file whose name ends in a number
    (its siblings with the same prefix and suffix are the sequence)."""
    spec = os.fspath(spec)
    if os.path.isdir(spec):
        return _one_sequence(spec, sorted(glob.glob(os.path.join(spec, "*"))), extensions, "in this folder")
    if _GLOB.search(os.path.basename(spec)):
        return _one_sequence(spec, sorted(glob.glob(spec)), extensions, "match the pattern")
    folder, base = os.path.split(spec)
    folder = folder or "."
    rx = _pattern_regex(base)
    if rx is None:
        stem, ext = os.path.splitext(base)
        m = _TRAILING.match(stem)
        if m is None or not os.path.isfile(spec):
            raise SourceError(f"{spec}: not a sequence pattern ('####' or '%04d'), a folder, "
                              "or an existing numbered file")
        rx = re.compile(f"^{re.escape(m.group(1))}(\\d+){re.escape(m.group(3) + ext)}$")
    if not os.path.isdir(folder):
        raise SourceError(f"{spec}: folder {folder} does not exist")
    out = sorted((int(mm.group(1)), os.path.join(folder, n))
                 for n in os.listdir(folder) if (mm := rx.match(n)))
    if not out:
        raise SourceError(f"{spec}: no files match the pattern in {folder}")
    numbers = [n for n, _ in out]
    if len(set(numbers)) != len(numbers):
        dup = sorted({n for n in numbers if numbers.count(n) > 1})
        raise SourceError(f"{spec}: frame numbers {dup[:5]} appear twice (differently padded names)")
    return out


def trailing_number(name):
    """(prefix, digits, suffix with extension) of a file name whose stem ends in a number."""
    stem, ext = os.path.splitext(name)
    m = _TRAILING.match(stem)
    return None if m is None else (m.group(1), m.group(2), m.group(3) + ext)


def _one_sequence(spec, paths, extensions, where):
    """The single numbered sequence among ``paths`` (sorted (number, path)), or a SourceError."""
    groups = {}
    for p in paths:
        m = _TRAILING.match(os.path.splitext(os.path.basename(p))[0])
        if m and os.path.splitext(p)[1].lower() in extensions and os.path.isfile(p):
            key = (m.group(1), m.group(3), os.path.splitext(p)[1])
            groups.setdefault(key, []).append((int(m.group(2)), p))
    if not groups:
        raise SourceError(f"{spec}: no numbered {'/'.join(extensions)} files {where}")
    if len(groups) > 1:
        names = ", ".join(f"{a}#{b}{c}" for a, b, c in sorted(groups))
        raise SourceError(f"{spec}: holds {len(groups)} sequences ({names}); give a pattern")
    return sorted(next(iter(groups.values())))


def gaps(numbers):
    """Missing runs in a sorted list of frame numbers: [(first_missing, last_missing), …]."""
    return [(a + 1, b - 1) for a, b in zip(numbers, numbers[1:]) if b - a > 1]
