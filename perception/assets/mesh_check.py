"""Up-front check that a mesh file can become a SAPIEN shape.

Why: SAPIEN accepts a broken OBJ with one log line: garbage text cooks no convex hull (the link silently
has no collision) and an empty file fails only at the first render. The check classifies the OBJ's lines
and characters with numpy instead of parsing the mesh, a small cost beside building the world (docs/results.md);
it does not check that face indices are in range. Results are cached per file version (path, size,
modification time): the same files are loaded again and again.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

MIN_VERTICES = 3


def _flag_table() -> bytes:
    """A ``bytes.translate`` table: per byte, bit 0 set where it cannot be in a vertex line, bit 1 where it
    cannot be in a face line (after the line's keyword letter)."""
    number, index = b"0123456789+- \t\r\n", b"/"
    return bytes((0 if i in number + b".eE" else 1) | (0 if i in number + index else 2) for i in range(256))


_FLAGS = _flag_table()


def _first_bad_line(data: bytes, flags: np.ndarray, starts: np.ndarray, lines: np.ndarray, bit: int) -> str | None:
    """``line N: 'text'`` of the first of ``lines`` (indices into ``starts``, the first byte of each line of
    ``data``) with a byte whose ``flags`` (per byte, and one more) have ``bit`` set after its keyword letter,
    or None."""
    ends = np.append(starts[1:], len(data))
    spans = np.stack([starts[lines] + 1, ends[lines]], axis=1).ravel()  # [start + 1, end) of each line
    bad = (np.bitwise_or.reduceat(flags, spans)[::2] & bit) != 0
    if not bad.any():
        return None
    first = int(lines[np.argmax(bad)])
    text = data[starts[first]:ends[first]].decode(errors="replace").strip()
    return f"line {first + 1}: {text[:60]!r}"


def mesh_problem(path: Path) -> str | None:
    """What is wrong with the mesh file ``path``, or None. An OBJ needs at least ``MIN_VERTICES`` vertex
    lines ``v x y z`` of numbers and one face line ``f i j k`` of indices; another format only needs to be
    non-empty (SAPIEN's Assimp reads it)."""
    try:
        stat = Path(path).stat()
    except OSError as e:
        return f"cannot be read ({e.strerror})"
    return _obj_problem(str(path), stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=4096)
def _obj_problem(path: str, size: int, mtime_ns: int) -> str | None:
    """``mesh_problem`` of one version (``size``, ``mtime_ns``) of the file ``path``."""
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        return f"cannot be read ({e.strerror})"
    if not data.strip():
        return "the file is empty"
    if Path(path).suffix.lower() != ".obj":
        return None
    chars = np.frombuffer(data + b"\n\n", np.uint8)  # padding: every line has a second byte
    starts = np.concatenate([[0], np.flatnonzero(chars[:len(data)] == ord("\n")) + 1])
    blank = (chars[starts + 1] == ord(" ")) | (chars[starts + 1] == ord("\t"))
    vertex_lines = np.flatnonzero(blank & (chars[starts] == ord("v")))
    face_lines = np.flatnonzero(blank & (chars[starts] == ord("f")))
    if len(vertex_lines) < MIN_VERTICES:
        return f"not a mesh: {len(vertex_lines)} vertex line(s) 'v x y z', expected at least {MIN_VERTICES}"
    if len(face_lines) == 0:
        return "not a mesh: no face line 'f i j k'"
    flags = np.frombuffer(data.translate(_FLAGS) + b"\0", np.uint8)
    for lines, bit, what in ((vertex_lines, 1, "vertex is not numbers"), (face_lines, 2, "face is not vertex indices")):
        bad = _first_bad_line(data, flags, starts, lines, bit)
        if bad:
            return f"a {what} ({bad})"
    return None
