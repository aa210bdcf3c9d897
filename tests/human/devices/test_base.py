"""What a device can do is declared on HumanDevice: the defaults, each shipped device's declaration, the
snapshot round trip, and the channel calling the hooks of a device that overrides none of them."""

from __future__ import annotations

import numpy as np
import pytest

from coadapt_study.errors import DeviceError, RecordingError
from coadapt_study.human.channel import DisplayPercept, HumanChannel
from coadapt_study.human.device_registry import make_device
from coadapt_study.human.devices.base import HumanCommand, HumanDevice, restore_device, snapshot_classes
from coadapt_study.protocol import load_protocol
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.recording.state_codec import class_table, decode_state, encode_state

DT = 0.02  # agent tick of the default protocol, s


class PlainDevice(HumanDevice):
    """A device that implements only the abstract hooks: every capability is the base class's default."""

    def __init__(self, force_n: float = 12.0) -> None:
        super().__init__()
        self.force_n = force_n
        self.reads = 0
        self.feedback: list[float] = []

    @property
    def name(self) -> str:
        return "plain"

    def _open(self) -> None: ...

    def _close(self) -> None: ...

    def _read(self) -> HumanCommand:
        self.reads += 1
        return HumanCommand(force_n=self.force_n)

    def _send_feedback(self, intensity: float) -> None:
        self.feedback.append(intensity)


def _percept() -> DisplayPercept:
    return DisplayPercept(contact=True, human_force_n=5.0, dominance=0.4, t_s=0.02, step=0)


def test_a_device_that_declares_nothing_is_a_persons_device_without_extras() -> None:
    device = PlainDevice()
    assert device.paced is True
    assert device.needs_window is False
    assert device.answers_questionnaires is False
    assert device.snapshots is False


def test_the_default_hooks_do_nothing_and_leave_the_device_as_it_was() -> None:
    with PlainDevice() as device:
        before = dict(vars(device))
        assert device.observe(_percept()) is None
        assert device.new_episode() is None
        assert device.begin_task(2) is None
        assert vars(device) == before
        assert device.read().force_n == 12.0


def test_answer_without_the_capability_names_the_device_and_the_questionnaire() -> None:
    q = load_protocol().study.pre_questionnaire
    with pytest.raises(DeviceError, match=rf"plain does not answer questionnaires \({q.id}\)"):
        PlainDevice().answer(q)


def test_snapshot_without_the_capability_is_refused() -> None:
    with pytest.raises(DeviceError, match="plain keeps no state"):
        PlainDevice().snapshot()


@pytest.mark.parametrize(
    ("spec", "paced", "needs_window", "answers", "snapshots"),
    [
        ("ps4", True, False, False, False),
        ("keyboard", True, True, False, False),
        ("synthetic", False, False, True, True),
        ("synthetic:cohort:3:1", False, False, True, True),
    ],
)
def test_each_shipped_device_declares_what_it_can_do(spec, paced, needs_window, answers, snapshots) -> None:
    device = make_device(spec, shipped_protocol().human.device, tick_s=DT)
    assert (device.paced, device.needs_window, device.answers_questionnaires, device.snapshots) == (
        paced, needs_window, answers, snapshots,
    )  # fmt: skip


def test_a_scripted_device_is_not_paced(tmp_path) -> None:
    script = tmp_path / "press.csv"
    script.write_text("t_s,force_n\n0.0,10.0\n")
    device = make_device(f"scripted:{script}", shipped_protocol().human.device, tick_s=DT)
    assert device.paced is False
    assert not (device.needs_window or device.answers_questionnaires or device.snapshots)


def test_a_synthetic_snapshot_restores_a_closed_device_that_continues_identically() -> None:
    device = make_device("synthetic:attentive:5", shipped_protocol().human.device, tick_s=DT).open()
    device.begin_task(1)
    device.new_episode()
    for step in range(30):
        device.send_feedback(0.3)
        device.observe(DisplayPercept(True, 20.0, 0.5, (step + 1) * DT, step))
        device.read()
    blob = device.snapshot()
    restored = restore_device(blob)
    assert type(restored) is type(device)
    assert not restored.is_open
    restored.open()
    for step in range(30, 60):
        for d in (device, restored):
            d.send_feedback(0.6)
            d.observe(DisplayPercept(True, 20.0, 0.5, (step + 1) * DT, step))
        assert restored.read() == device.read()


def test_restore_device_refuses_what_holds_no_device() -> None:
    with pytest.raises(DeviceError, match="holds a dict, not a HumanDevice"):
        restore_device({"device": None})


def test_a_synthetic_snapshot_holds_only_registered_classes_and_saves_without_pickle() -> None:
    """The snapshot goes through the state file format with the registered classes as its allowlist."""
    device = make_device("synthetic:erratic:2", shipped_protocol().human.device, tick_s=DT).open()
    device.new_episode()
    classes = class_table(snapshot_classes())
    back = restore_device(decode_state(encode_state(device.snapshot(), classes), "s", classes))
    assert type(back) is type(device) and not back.is_open
    with pytest.raises(RecordingError, match="is not one this state may hold"):
        encode_state(device.snapshot(), class_table(snapshot_classes()[1:]))


def test_the_channel_drives_a_device_that_overrides_no_hook() -> None:
    device = PlainDevice(force_n=7.0).open()
    channel = HumanChannel(device, shipped_protocol().human.feedback, True, DT)
    channel.begin_task(1)
    channel.reset()
    info = {
        "t_s": DT, "step": 0, "force_error_n": 10.0, "f_meas_n": 70.0, "f_ref_n": 80.0, "f_ai_n": 80.0,
        "f_human_n": 0.0, "contact": True,
    }  # fmt: skip
    assert channel.after_step(info) == 7.0
    assert device.reads == 1
    assert len(device.feedback) == 1 and device.feedback[0] > 0.0
    assert np.isfinite(info["dominance_running"])


class TaskDevice(PlainDevice):
    """Records the tasks it is told about."""

    def __init__(self) -> None:
        super().__init__()
        self.tasks: list[int] = []

    def begin_task(self, task: int) -> None:
        self.tasks.append(task)


def test_the_channel_tells_the_device_each_task_block() -> None:
    device = TaskDevice().open()
    channel = HumanChannel(device, shipped_protocol().human.feedback, False, DT)
    channel.begin_task(2)
    channel.begin_task(3)
    assert device.tasks == [2, 3]
