"""The command line's progress bar (bake, render, farm)."""
import sys
import time


class Progress:
    """A progress bar on stderr: redrawn in place on a terminal, a line every 10 % otherwise."""

    def __init__(self, label, stream=None, width=30, start=0):
        """start: work already done before this run (a resumed bake): counted in the bar,
        not in the rate or the ETA."""
        self.label, self.width, self.start = label, width, int(start or 0)
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.monotonic()
        self.last_decile = -1

    def __call__(self, done, total):
        total = max(total, 1)
        frac = done / total
        dt = time.monotonic() - self.t0
        rate = (done - self.start) / dt if dt > 0 else 0.0
        eta = (total - done) / rate if rate > 0 else 0.0
        bar = "#" * int(frac * self.width) + "-" * (self.width - int(frac * self.width))
        line = f"{self.label} [{bar}] {done}/{total} {rate:.1f}/s ETA {eta:.0f}s"
        if self.tty:
            self.stream.write("\r" + line + ("\n" if done >= total else ""))
            self.stream.flush()
        elif int(frac * 10) != self.last_decile or done >= total:
            self.last_decile = int(frac * 10)
            print(line, file=self.stream, flush=True)
