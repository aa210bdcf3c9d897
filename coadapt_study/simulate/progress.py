"""Progress of a simulated study in episodes, read from the files the jobs write.

Every job records each finished episode to disk as it goes (a participant's ``episodes.csv``, a baseline's
or a retrain run's ``learning_curve.csv``), so the progress bar counts those rows: it advances within
long jobs, works the same for local worker processes and for Ray on a shared folder, and needs no
channel between the workers and this process. The total is the study's episode budget, known before
any job runs (participants may end a block early; their unused episodes are not counted as done, so the
bar ends at the episodes actually run, not at 100 %).
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

from tqdm import tqdm

from coadapt_study.recording.records import EPISODES_FILE, RUN_CURVE_FILE

#: Folder-name markers of data set aside by a resume (not part of the current run's progress).
_SET_ASIDE = (".incomplete-", ".orphan-", ".truncated-")


class RowCounter:
    """Complete data rows of growing CSV files with a header, reading only what was appended since the
    last count (a partial last line is not counted; another file at the same path, i.e. a different
    inode, or a file that shrank is counted afresh).

    The progress bar counts every episode file of a study once a second while the jobs write them;
    reading each file whole every time grew with the run (hundreds of files of up to 700 rows), on the
    cores the jobs need."""

    def __init__(self) -> None:
        # path -> (file identity (device, inode), bytes read, newlines in them)
        self._seen: dict[Path, tuple[tuple[int, int], int, int]] = {}

    def rows(self, path: Path) -> int:
        """Data rows of ``path`` now (0 if it cannot be read)."""
        try:
            with path.open("rb") as f:
                st = os.fstat(f.fileno())
                ident = (st.st_dev, st.st_ino)
                seen_ident, offset, lines = self._seen.get(path, (ident, 0, 0))
                size = f.seek(0, 2)
                if seen_ident != ident or size < offset:  # another file at this path: count it afresh
                    offset, lines = 0, 0
                f.seek(offset)
                tail = f.read(size - offset)
        except OSError:
            return 0
        lines += tail.count(b"\n")
        self._seen[path] = (ident, offset + len(tail), lines)
        return max(0, lines - 1)


def recorded_episodes(out: Path, counter: RowCounter | None = None) -> int:
    """Episodes recorded so far under ``out`` (participants' episodes and autonomous runs' curves);
    ``counter`` keeps what was read before (:class:`RowCounter`)."""
    counter = counter or RowCounter()
    total = 0
    for name in (EPISODES_FILE, RUN_CURVE_FILE):
        for path in out.rglob(name):
            if not any(marker in part for part in path.parts for marker in _SET_ASIDE):
                total += counter.rows(path)
    return total


class EpisodeProgress:
    """A tqdm bar of recorded episodes under ``out``, refreshed every ``interval_s`` s by a thread."""

    def __init__(self, out: Path, total: int, *, enabled: bool = True, interval_s: float = 1.0) -> None:
        self.out = Path(out)
        self.interval_s = float(interval_s)
        self._counter = RowCounter()
        self._start = recorded_episodes(self.out, self._counter)  # episodes of an earlier, resumed run
        self.bar = tqdm(total=total, initial=0, desc="simulate", unit="episode", disable=not enabled)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, name="coadapt-progress", daemon=True)
        self._thread.start()

    def set_total(self, total: int) -> None:
        """The episode budget once it is known exactly (after the selection of Task 3 participants)."""
        self.bar.total = total
        self.bar.refresh()

    def note(self, text: str) -> None:
        """Show ``text`` (e.g. the last finished job) beside the bar."""
        self.bar.set_postfix_str(text)

    def refresh(self) -> None:
        """Count the recorded episodes now."""
        done = max(0, recorded_episodes(self.out, self._counter) - self._start)
        self.bar.n = done
        self.bar.refresh()

    def _poll(self) -> None:
        while not self._stop.wait(self.interval_s):
            self.refresh()

    def close(self) -> None:
        """Stop polling (after one last count) and close the bar."""
        self._stop.set()
        self._thread.join()
        self.refresh()
        self.bar.close()
