"""The experimenter's live view of a session in Rerun (``coadapt run --rerun`` / ``--rerun-save FILE.rrd``).

Imported only when one of those flags is given, so a session without them never loads the Rerun SDK.

Logged on one timeline, ``tick`` (one step per agent tick, counted over the whole session; the scalars
are sent in columns every :data:`BATCH_S`):

- ``force/measured``, ``force/reference`` and the success band ``force/band_low`` / ``force/band_high``
  (reference ∓ ``learning.evaluation.success_threshold`` of it), N;
- ``press/ai``, ``press/human`` (N) and ``stiffness/z`` (K_p,z, 1/s²);
- ``feedback/rumble`` (eq. 13 intensity, 0..1), ``feedback/dominance`` (running eq. 14, 0..1);
- ``reward/total`` and ``reward/<term>`` for each named term of eqs. 8-12;
- ``session/markers``: a text entry when an episode (with its task and phase) starts, and ``session/episode``;
- ``scene/camera``: the study camera at :data:`CAMERA_HZ` (JPEG-compressed).

No usage data leaves the machine. The Python SDK's own tracing (OpenTelemetry) is switched off with
``TELEMETRY_ENABLED=false`` before the SDK is imported, and saving to a file sends nothing. The viewer is
the part of Rerun that collects usage analytics (``rerun analytics details``); ``--rerun`` therefore starts
the viewer itself with a private configuration folder whose ``rerun/analytics.json`` has
``analytics_enabled: false``, the file that ``rerun analytics disable`` writes, so the user's own Rerun
configuration is neither read nor changed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from coadapt_study.display.renderer import SceneRenderer
from coadapt_study.errors import CoadaptError
from coadapt_study.recording.records import REWARD_TERMS


class RerunViewError(CoadaptError):
    """The Rerun view could not be started (SDK or viewer missing, file not writable)."""


os.environ["TELEMETRY_ENABLED"] = "false"  # the SDK's OpenTelemetry tracing: off, set before the import
try:
    import rerun as rr
except ImportError as exc:  # pragma: no cover - rerun-sdk is a dependency
    raise RerunViewError(f"--rerun needs the rerun-sdk package ({exc}); pip install rerun-sdk") from None

#: The timeline every value is logged on: one sequence step per agent tick.
TIMELINE = "tick"
#: Rate of the scene-camera images, Hz (a few per second: enough to follow the robot, small files).
CAMERA_HZ = 5.0
#: Size of the scene-camera images, px.
CAMERA_SIZE = (320, 240)
#: Scalars are sent in batches of this many seconds of ticks (the live view lags by at most this much).
BATCH_S = 0.2
#: The viewer's gRPC port (Rerun's default).
VIEWER_PORT = 9876

_SERIES: dict[str, tuple[str, tuple[int, int, int]]] = {
    "force/measured": ("measured force (N)", (30, 110, 220)),
    "force/reference": ("reference force (N)", (20, 20, 20)),
    "force/band_low": ("success band low (N)", (120, 190, 120)),
    "force/band_high": ("success band high (N)", (120, 190, 120)),
    "press/ai": ("AI press (N)", (245, 150, 40)),
    "press/human": ("human press (N)", (70, 150, 235)),
    "stiffness/z": ("K_p,z (1/s²)", (140, 90, 200)),
    "feedback/rumble": ("rumble (0..1)", (200, 60, 60)),
    "feedback/dominance": ("running dominance (0..1)", (90, 90, 90)),
    "reward/total": ("reward", (20, 20, 20)),
    **{f"reward/{t}": (t, (120, 120, 120)) for t in REWARD_TERMS},
    "session/episode": ("episode", (60, 60, 60)),
}


def rerun_executable() -> str:
    """The ``rerun`` viewer program: next to this Python, on PATH, or inside the ``rerun_cli`` package."""
    beside = Path(sys.executable).with_name("rerun")
    if beside.is_file():
        return str(beside)
    found = shutil.which("rerun")
    if found:
        return found
    try:
        # the viewer binary's package, optional beside the SDK: looked for only when rerun is not on PATH
        import rerun_cli

        exe = Path(rerun_cli.__file__).with_name("rerun")
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    raise RerunViewError("the Rerun viewer ('rerun') was not found; reinstall rerun-sdk or use --rerun-save")


def private_viewer_config(folder: Path) -> dict[str, str]:
    """Environment of a viewer with analytics off (``XDG_CONFIG_HOME``, ``XDG_DATA_HOME`` in ``folder``)."""
    config_home, data_home = folder / "config", folder / "data"
    config_file = config_home / "rerun" / "analytics.json"
    config_file.parent.mkdir(parents=True, exist_ok=True)
    config = {
        "analytics_enabled": False,
        "analytics_id": "coadapt-study-private",
        "metadata": {},
        "config_file_path": str(config_file),
        "data_dir_path": str(data_home / "rerun" / "analytics"),
    }
    config_file.write_text(json.dumps(config), encoding="utf-8")
    return {"XDG_CONFIG_HOME": str(config_home), "XDG_DATA_HOME": str(data_home), "RERUN_APP_ONLY": "true"}


def spawn_viewer(port: int = VIEWER_PORT) -> subprocess.Popen:
    """Start the viewer (analytics off, see the module docstring), listening for the SDK on ``port``."""
    folder = Path(tempfile.mkdtemp(prefix="coadapt-rerun-"))
    env = {**os.environ, **private_viewer_config(folder)}
    try:
        return subprocess.Popen([rerun_executable(), "--port", str(port)], env=env, start_new_session=True)
    except OSError as exc:
        raise RerunViewError(f"cannot start the Rerun viewer: {exc}") from None


class RerunView:
    """Streams one session to the Rerun viewer and/or an ``.rrd`` file.

    Args:
        recording_name: shown in the viewer, e.g. ``"P03 session 1"``.
        spawn: start a viewer and stream to it.
        save: also (or only) write the recording to this ``.rrd`` file.
        success_threshold: half-width of the success band as a fraction of the reference force
            (``learning.evaluation.success_threshold``).
        agent_rate_hz: agent ticks per second, Hz (``learning.agent_rate_hz``; sets the camera's interval).
        plant: the scene (a ``MujocoPlant``) for the camera images, or None for no images.
        camera_hz: scene-camera image rate, Hz.
    """

    def __init__(
        self,
        recording_name: str,
        *,
        spawn: bool = False,
        save: str | Path | None = None,
        success_threshold: float,
        agent_rate_hz: float,
        plant: Any = None,
        camera_hz: float = CAMERA_HZ,
    ) -> None:
        if not spawn and save is None:
            raise RerunViewError("RerunView needs spawn=True or a save path")
        self.threshold = float(success_threshold)
        self.tick = 0
        self.camera_every = max(1, round(agent_rate_hz / camera_hz))
        self.batch_ticks = max(1, round(agent_rate_hz * BATCH_S))
        self._ticks: list[int] = []
        self._values: dict[str, list[float]] = {}
        self.rec = rr.RecordingStream("coadapt_study", send_properties=False)
        self.viewer: subprocess.Popen | None = None
        sinks: list[Any] = []
        if save is not None:
            path = Path(save)
            if path.suffix.lower() != ".rrd":
                raise RerunViewError(f"--rerun-save {path}: the file name must end in .rrd")
            path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(path)))
        if spawn:
            self.viewer = spawn_viewer()
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"))
        self.rec.set_sinks(*sinks)
        self.rec.send_recording_name(recording_name)
        for entity, (name, color) in _SERIES.items():
            self.rec.log(entity, rr.SeriesLines(names=name, colors=[color]), static=True)
        self._renderer = None
        self._plant = plant
        if plant is not None:
            self._renderer = SceneRenderer(plant.model, *CAMERA_SIZE)

    def marker(self, text: str, episode: int | None = None) -> None:
        """A text marker at the current tick (an episode or phase starts)."""
        self.flush()
        self.rec.set_time(TIMELINE, sequence=self.tick)
        self.rec.log("session/markers", rr.TextLog(text, level="INFO"))
        if episode is not None:
            self.rec.log("session/episode", rr.Scalars(float(episode)))

    def log_tick(self, info: Mapping[str, Any]) -> None:
        """One agent tick from the environment's ``info`` (after the channel added rumble and dominance)."""
        rec = self.rec
        rec.set_time(TIMELINE, sequence=self.tick)
        f_ref = float(info["f_ref_n"])
        stiffness = info.get("stiffness_z")
        values = {
            "force/measured": float(info["f_meas_n"]),
            "force/reference": f_ref,
            "force/band_low": f_ref * (1.0 - self.threshold),
            "force/band_high": f_ref * (1.0 + self.threshold),
            "press/ai": float(info["f_ai_n"]),
            "press/human": float(info["f_human_n"]),
            "feedback/rumble": float(info.get("rumble", 0.0)),
            "feedback/dominance": float(info.get("dominance_running", 0.0)),
            "reward/total": float(info["reward"]),
            **{f"reward/{t}": float(info[t]) for t in REWARD_TERMS if t in info},
        }
        if stiffness is not None:
            values["stiffness/z"] = float(stiffness)
        self._ticks.append(self.tick)
        for entity, value in values.items():
            self._values.setdefault(entity, []).append(value)
        if self._renderer is not None and self.tick % self.camera_every == 0:
            frame = self._renderer.render(self._plant.data)
            rec.log("scene/camera", rr.Image(frame).compress(jpeg_quality=80))
        self.tick += 1
        if len(self._ticks) >= self.batch_ticks:
            self.flush()

    def flush(self) -> None:
        """Send the buffered ticks (one column per entity: about half the cost of a log call per value)."""
        if not self._ticks:
            return
        index = [rr.TimeColumn(TIMELINE, sequence=self._ticks)]
        for entity, values in self._values.items():
            if len(values) == len(self._ticks):
                self.rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=values))
        self._ticks, self._values = [], {}

    def close(self) -> None:
        """Flush and close the sinks (the viewer keeps running). Safe to call twice."""
        if self.rec is not None:
            self.flush()
            self.rec.flush()
            self.rec.disconnect()
            self.rec = None  # type: ignore[assignment]
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
