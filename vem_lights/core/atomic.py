"""Writing a file so that a reader never sees it half written."""
import contextlib
import os
import secrets

# A new file's mode as open() would give it; read once (os.umask can only be read by setting it).
_UMASK = os.umask(0o022)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_write(path, suffix=None):
    """Yield a temporary path beside ``path`` (not created yet) for the caller to write; when the
    block ends without an error that file replaces ``path`` in one rename, with the mode a new
    file gets (0666 less the umask), otherwise it is removed. An interrupted or failed write
    leaves the old file intact. ``suffix`` (default: ``path``'s extension) ends the temporary
    name, for writers that choose a format by it (USD) or append it (numpy's savez)."""
    path = os.path.abspath(path)
    folder = os.path.dirname(path)
    os.makedirs(folder, exist_ok=True)
    ext = os.path.splitext(path)[1] if suffix is None else suffix
    tmp = os.path.join(folder, f".{os.path.basename(path)}.{secrets.token_hex(4)}.tmp{ext}")
    try:
        yield tmp
        if not os.path.exists(tmp):
            raise OSError(f"{path}: nothing was written")
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    finally:
        for leftover in (tmp, tmp + "1"):   # Blender keeps a .blend1 backup beside a saved file
            if os.path.exists(leftover):
                os.unlink(leftover)
