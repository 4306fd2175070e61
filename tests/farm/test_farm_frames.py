"""farm/frames.py without Blender or Dask: frame specs, contiguous chunks, the whole-PNG check."""
import random
import struct
import zlib

import pytest

from vem_lights.farm import frames as fr


def _png(w, h):
    raw = b"".join(b"\x00" + bytes(3 * w) for _ in range(h))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    return (fr.PNG_SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def test_parse_spec():
    assert fr.parse_spec("") is None
    assert fr.parse_spec("1-5") == [1, 2, 3, 4, 5]
    assert fr.parse_spec("9,1,5,5") == [1, 5, 9]
    assert fr.parse_spec("1-10:4, 20") == [1, 5, 9, 20]
    assert fr.parse_spec("-3-1") == [-3, -2, -1, 0, 1]
    for bad in ("1-x", "5-1", "1-5:0", "a", "1--"):
        with pytest.raises(ValueError, match="--frames"):
            fr.parse_spec(bad)


def test_chunks_are_contiguous_and_cover_exactly():
    for seed in range(200):
        rng = random.Random(seed)
        frames = sorted(rng.sample(range(-20, 300), rng.randint(1, 120)))
        size = rng.randint(1, 15)
        chunks = fr.chunk_frames(frames, size)
        assert [f for c in chunks for f in c] == frames, seed
        for c in chunks:
            assert 1 <= len(c) <= size and c == list(range(c[0], c[-1] + 1)), (seed, c)
        for a, b in zip(chunks, chunks[1:]):   # a cut only where the run breaks or the chunk is full
            assert b[0] != a[-1] + 1 or len(a) == size, (seed, a, b)
    with pytest.raises(ValueError):
        fr.chunk_frames([1, 2], 0)


def test_png_valid(tmp_path):
    p = tmp_path / "f.png"
    data = _png(8, 6)
    p.write_bytes(data)
    assert fr.png_valid(str(p)) and fr.png_valid(str(p), (8, 6))
    assert not fr.png_valid(str(p), (6, 8)), "the size must be the render's"
    for cut in (0, 8, 20, len(data) // 2, len(data) - 1):
        p.write_bytes(data[:cut])
        assert not fr.png_valid(str(p)), f"truncated at {cut}"
    flipped = bytearray(data)
    flipped[40] ^= 0xFF
    p.write_bytes(bytes(flipped))
    assert not fr.png_valid(str(p)), "a corrupted byte fails its chunk CRC"
    assert not fr.png_valid(str(tmp_path / "missing.png"))
    assert fr.format_ranges([1, 2, 3, 7, 9, 10]) == "1-3,7,9-10"
    assert fr.is_partial(".frame_00001.png.1a2b3c4d.tmp.png") and not fr.is_partial("frame_00001.png")
