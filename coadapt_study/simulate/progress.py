"""Progress of a simulated study in episodes, read from the files the jobs write.

Every job records each finished episode to disk as it goes (a participant's ``episodes.csv``, a baseline's
or a retrain run's ``learning_curve.csv``), so the progress bar counts those rows: it advances within
long jobs, works the same for local worker processes and for Ray on a shared folder, and needs no
channel between the workers and this process. The total is the study's episode budget, known before
any job runs (participants may end a block early; their unused episodes are not counted as done, so the
bar ends at the episodes actually run, not at 100 %).
"""

from __future__ import annotations

import threading
from pathlib import Path

from tqdm import tqdm

from coadapt_study.recording.records import EPISODES_FILE, RUN_CURVE_FILE

#: Folder-name markers of data set aside by a resume (not part of the current run's progress).
_SET_ASIDE = (".incomplete-", ".orphan-", ".truncated-")


def _rows(path: Path) -> int:
    """Complete data rows of a CSV with a header (a partial last line is not counted)."""
    try:
        data = path.read_bytes()
    except OSError:
        return 0
    return max(0, data.count(b"\n") - 1)


def recorded_episodes(out: Path) -> int:
    """Episodes recorded so far under ``out`` (participants' episodes and autonomous runs' curves)."""
    total = 0
    for name in (EPISODES_FILE, RUN_CURVE_FILE):
        for path in out.rglob(name):
            if not any(marker in part for part in path.parts for marker in _SET_ASIDE):
                total += _rows(path)
    return total


class EpisodeProgress:
    """A tqdm bar of recorded episodes under ``out``, refreshed every ``interval_s`` s by a thread."""

    def __init__(self, out: Path, total: int, *, enabled: bool = True, interval_s: float = 1.0) -> None:
        self.out = Path(out)
        self.interval_s = float(interval_s)
        self._start = recorded_episodes(self.out)  # episodes of an earlier, resumed run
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
        done = max(0, recorded_episodes(self.out) - self._start)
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
