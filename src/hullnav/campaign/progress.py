"""Progress reporting: a bar on a terminal, plain periodic lines otherwise, nothing when quiet."""

from __future__ import annotations

import sys
import time


def _fmt_s(s: float) -> str:
    if s != s or s == float("inf"):
        return "?"
    s = int(round(s))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


class Progress:
    """Counts trials done; ``mode`` is "bar", "lines" or "quiet" (default: bar on a TTY)."""

    def __init__(
        self,
        total: int,
        *,
        already: int = 0,
        mode: str | None = None,
        stream=None,
        interval: float | None = None,
        label: str = "trials",
    ):
        self.stream = stream if stream is not None else sys.stderr
        if mode is None:
            mode = "bar" if getattr(self.stream, "isatty", lambda: False)() else "lines"
        if mode not in ("bar", "lines", "quiet"):
            raise ValueError(f"progress mode must be bar, lines or quiet, got {mode!r}")
        self.mode = mode
        self.total = int(total)  # trials this run has to do
        self.already = int(already)  # trials found done (resume)
        self.done = 0
        self.label = label
        self.interval = interval if interval is not None else (0.2 if mode == "bar" else 10.0)
        self.t0 = time.monotonic()
        self._last = -1e9
        if self.mode == "lines":
            extra = f" ({self.already} already done)" if self.already else ""
            self._print(f"campaign: {self.total} {self.label} to run{extra}")

    def _print(self, s: str) -> None:
        print(s, file=self.stream, flush=True)

    def stats(self):
        el = time.monotonic() - self.t0
        rate = self.done / el if el > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        return el, rate, eta

    def update(self, k: int = 1) -> None:
        self.done += k
        if self.mode == "quiet":
            return
        now = time.monotonic()
        if now - self._last < self.interval and self.done < self.total:
            return
        self._last = now
        el, rate, eta = self.stats()
        pct = 100.0 * self.done / self.total if self.total else 100.0
        if self.mode == "bar":
            width = 30
            fill = int(width * self.done / self.total) if self.total else width
            bar = "#" * fill + "-" * (width - fill)
            self.stream.write(
                f"\r[{bar}] {self.done}/{self.total} {self.label} {pct:5.1f}% {rate:7.1f}/s ETA {_fmt_s(eta):>6} "
            )
            self.stream.flush()
        else:
            self._print(
                f"campaign: {self.done}/{self.total} {self.label} ({pct:.0f}%), "
                f"{rate:.1f}/s, elapsed {_fmt_s(el)}, ETA {_fmt_s(eta)}"
            )

    def close(self, message: str | None = None) -> None:
        if self.mode == "quiet":
            return
        el, rate, _ = self.stats()
        if self.mode == "bar":
            self.stream.write("\n")
        self._print(message or f"campaign: {self.done} {self.label} in {_fmt_s(el)} ({rate:.1f}/s)")
