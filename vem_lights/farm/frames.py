"""Frame lists, contiguous chunks, output names and the validity check of a written frame.
Pure Python (no bpy, no Dask): the farm client, the workers and the tests share it."""
import os
import struct
import zlib

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def parse_spec(spec):
    """'1-240', '1,5,9', '1-100:10' (step), mixed with commas → sorted list of unique ints.
    '' → None (the scene's own range, known once a worker has opened the file)."""
    spec = (spec or "").strip()
    if not spec:
        return None
    out = set()
    for part in spec.split(","):
        part = part.strip()
        step = 1
        try:
            if ":" in part:
                part, st = part.split(":", 1)
                step = int(st)
                if step < 1:
                    raise ValueError
            body = part[1:]
            if "-" in body:
                cut = body.index("-") + 1
                a, b = int(part[:cut]), int(part[cut + 1:])
                if b < a:
                    raise ValueError
                out.update(range(a, b + 1, step))
            else:
                out.add(int(part))
        except ValueError:
            raise ValueError(f"--frames {spec!r}: {part!r} is not a frame, A-B or A-B:STEP") from None
    return sorted(out)


def chunk_frames(frames, size):
    """Split sorted frames into chunks of at most ``size`` frames, each a run of consecutive
    frames (a worker opens the .blend once per chunk and steps through it in order)."""
    if size < 1:
        raise ValueError(f"--chunk {size}: must be at least 1")
    chunks, cur = [], []
    for f in frames:
        if cur and (f != cur[-1] + 1 or len(cur) == size):
            chunks.append(cur)
            cur = []
        cur.append(f)
    if cur:
        chunks.append(cur)
    return chunks


def format_ranges(frames):
    """Sorted frames → '1-4,7,9-12' (for messages)."""
    out, i = [], 0
    while i < len(frames):
        j = i
        while j + 1 < len(frames) and frames[j + 1] == frames[j] + 1:
            j += 1
        out.append(str(frames[i]) if i == j else f"{frames[i]}-{frames[j]}")
        i = j + 1
    return ",".join(out)


def frame_name(frame):
    return f"frame_{frame:05d}.png"


def is_partial(name):
    """A frame's temporary name while it is written (core/atomic.atomic_write): hidden,
    never matched by the final-name check."""
    return name.startswith(".frame_") and ".tmp" in name


def png_valid(path, size=None):
    """True when ``path`` is a whole PNG: signature, every chunk's CRC, IHDR first, IEND last
    and, when ``size`` = (width, height) is given, those dimensions. A truncated or
    half-written file fails here."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError:
        return False
    if not data.startswith(PNG_SIGNATURE):
        return False
    pos, first = len(PNG_SIGNATURE), True
    while pos + 12 <= len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        end = pos + 12 + length
        if end > len(data):
            return False
        body = data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:end])
        if zlib.crc32(kind + body) & 0xFFFFFFFF != crc:
            return False
        if first:
            if kind != b"IHDR" or length != 13:
                return False
            if size is not None and struct.unpack(">II", body[:8]) != tuple(size):
                return False
            first = False
        if kind == b"IEND":
            return end == len(data)
        pos = end
    return False


def done_frames(out_dir, frames, size=None):
    """The frames of ``frames`` whose final file in ``out_dir`` is a whole PNG (of ``size``)."""
    return [f for f in frames if png_valid(os.path.join(out_dir, frame_name(f)), size)]


def remove_partials(out_dir):
    """Delete partial files that a killed or failed writer left (never a final name)."""
    n = 0
    try:
        names = os.listdir(out_dir)
    except OSError:
        return 0
    for name in names:
        if is_partial(name):
            try:
                os.remove(os.path.join(out_dir, name))
                n += 1
            except OSError:
                pass
    return n
