"""The progress display of sweeps: tqdm when it is installed (its notebook widget in
Jupyter), else one line on standard error rewritten in place."""

import sys
import time
from typing import Callable, Optional


class _Line:
    def __init__(self, desc: str) -> None:
        self.desc = desc
        self.start = time.monotonic()
        self.last = 0.0
        self.shown = False

    def __call__(self, done: int, of: int, failed: int) -> None:
        now = time.monotonic()
        if done < of and now - self.last < 0.2:
            return
        self.last = now
        width = 30
        filled = width * done // max(of, 1)
        bar = "#" * filled + "-" * (width - filled)
        extra = f", {failed} failed" if failed else ""
        sys.stderr.write(
            f"\r{self.desc} [{bar}] {done}/{of} runs{extra} ({now - self.start:.1f} s)"
        )
        if done >= of:
            sys.stderr.write("\n")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        pass


class _Tqdm:
    def __init__(self, desc: str) -> None:
        from tqdm.auto import tqdm  # type: ignore

        self._tqdm = tqdm
        self.desc = desc
        self.bar = None
        self.n = 0

    def __call__(self, done: int, of: int, failed: int) -> None:
        if self.bar is None:
            self.bar = self._tqdm(total=of, desc=self.desc, unit="run")
        self.bar.update(done - self.n)
        self.n = done
        if failed:
            self.bar.set_postfix(failed=failed)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def make(progress: object, desc: str) -> Optional[Callable[[int, int, int], None]]:
    """The callback for ``progress``: a callable as given, True for a bar, False/None
    for nothing."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress  # type: ignore[return-value]
    try:
        return _Tqdm(desc)
    except ImportError:
        return _Line(desc)
