"""The DualShock device for real, against SDL's virtual PS4 pad (pygame's bundled SDL, dummy video)."""

from __future__ import annotations

import pytest

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.dualshock import DualShockDevice
from coadapt_study.human.devices.sdl_mapping import guid_vendor_product, list_pads, resolve_layout
from coadapt_study.human.feedback import vibrotactile_intensity
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.testing.protocols import changed

PAD = shipped_protocol().human.device.dualshock

FORCE_MAX = 100.0
RIGHT_Y, CROSS, CIRCLE, TRIANGLE, OPTIONS = 3, 0, 1, 3, 6


def _force(device: DualShockDevice, pad, value: float) -> float:
    pad.set_axis(RIGHT_Y, value)
    return device.read().force_n


def test_virtual_pad_is_found_by_vendor_and_mapped_like_sdl_hidapi(virtual_pad) -> None:
    with DualShockDevice(changed(PAD, name_pattern="^$"), FORCE_MAX) as device:  # vendor id only
        assert "Wireless Controller" in device.name
        lay = device.layout
        assert (lay.axis, lay.axis_sign, lay.confirm, lay.end_early, lay.pause) == (3, 1.0, 0, 3, 6)


def test_list_pads_reports_the_virtual_pad(virtual_pad) -> None:
    (pad,) = list_pads(shipped_protocol().human.device.dualshock)
    assert (pad.name, pad.vendor_id, pad.product_id, pad.axes, pad.buttons, pad.matches) == (
        "Wireless Controller", 0x054C, 0x09CC, 6, 16, True,
    )  # fmt: skip


def test_stick_maps_to_press_force_with_dead_zone_inversion_and_full_scale(virtual_pad) -> None:
    with DualShockDevice(shipped_protocol().human.device.dualshock, FORCE_MAX) as device:
        assert device.read().force_n == 0.0
        assert _force(device, virtual_pad, -1.0) == FORCE_MAX  # fully forward = full press
        assert _force(device, virtual_pad, 1.0) == 0.0  # pulling back never pulls
        assert _force(device, virtual_pad, -0.078125) == 0.0  # inside the 0.08 dead zone
        assert _force(device, virtual_pad, -0.5) == pytest.approx(FORCE_MAX * (0.5 - 0.08) / 0.92)
        assert _force(device, virtual_pad, 0.0) == 0.0


def test_invert_false_and_response_exponent(virtual_pad) -> None:
    cfg = changed(PAD, invert=False, response_exponent=2.0, dead_zone=0.0)
    with DualShockDevice(cfg, FORCE_MAX) as device:
        assert _force(device, virtual_pad, -1.0) == 0.0
        assert _force(device, virtual_pad, 0.5) == pytest.approx(25.0)


def test_buttons_give_one_event_per_press(virtual_pad) -> None:
    with DualShockDevice(shipped_protocol().human.device.dualshock, FORCE_MAX) as device:
        virtual_pad.set_button(CROSS, True)
        first, held = device.read(), device.read()
        assert first.confirm and not (first.end_early or first.pause)
        assert not held.confirm
        virtual_pad.set_button(CROSS, False)
        assert not device.read().confirm
        virtual_pad.set_button(TRIANGLE, True)
        virtual_pad.set_button(OPTIONS, True)
        cmd = device.read()
        assert cmd.end_early and cmd.pause and not cmd.confirm
        virtual_pad.set_button(CIRCLE, True)  # not bound
        assert device.read() == type(cmd)(force_n=0.0)


def test_a_tap_between_two_reads_still_counts(virtual_pad, pygame_events) -> None:
    with DualShockDevice(shipped_protocol().human.device.dualshock, FORCE_MAX) as device:
        device.read()
        virtual_pad.set_button(CROSS, True)
        pygame_events.event.pump()
        virtual_pad.set_button(CROSS, False)
        pygame_events.event.pump()
        assert device.read().confirm
        assert not device.read().confirm


def test_rumble_reaching_the_pad_follows_eq13(virtual_pad) -> None:
    with DualShockDevice(shipped_protocol().human.device.dualshock, FORCE_MAX) as device:
        for error_n in (0.0, 2.0, -5.0, 9.0, 15.0, -30.0, 60.0):
            intensity = vibrotactile_intensity(error_n)
            device.send_feedback(intensity)
            low, high = virtual_pad.rumble_log[-1]
            expected = intensity * 65535
            assert abs(low - expected) <= 1 and abs(high - expected) <= 1, (error_n, low, high, expected)


def test_rumble_motor_weights(virtual_pad) -> None:
    with DualShockDevice(changed(PAD, rumble_low_weight=0.5, rumble_high_weight=0.0), FORCE_MAX) as device:
        device.send_feedback(0.8)
        low, high = virtual_pad.rumble_log[-1]
        assert abs(low - 0.4 * 65535) <= 1 and high == 0


def test_feedback_outside_unit_interval_is_rejected(virtual_pad) -> None:
    with (
        DualShockDevice(shipped_protocol().human.device.dualshock, FORCE_MAX) as device,
        pytest.raises(DeviceError, match=r"in \[0, 1\]"),
    ):
        device.send_feedback(1.5)


def test_unplug_ramps_force_to_zero_pauses_once_and_replug_continues(virtual_pad, clock) -> None:
    with DualShockDevice(changed(PAD, unplug_ramp_s=0.5), FORCE_MAX, clock=clock) as device:
        assert _force(device, virtual_pad, -1.0) == FORCE_MAX
        virtual_pad.detach()
        cmd = device.read()
        assert (cmd.connected, cmd.pause, cmd.force_n) == (False, True, FORCE_MAX)
        clock.advance(0.25)
        cmd = device.read()
        assert (cmd.connected, cmd.pause) == (False, False)
        assert cmd.force_n == pytest.approx(FORCE_MAX / 2)
        clock.advance(0.3)
        assert device.read().force_n == 0.0
        device.send_feedback(1.0)  # no pad: silently nothing
        virtual_pad.attach()
        virtual_pad.set_axis(RIGHT_Y, -0.5)
        cmd = device.read()
        assert cmd.connected and not cmd.pause
        assert cmd.force_n == pytest.approx(FORCE_MAX * (0.5 - 0.08) / 0.92)
        assert _force(device, virtual_pad, -1.0) == FORCE_MAX


def test_unplug_is_noticed_even_if_someone_else_drained_the_events(virtual_pad, pygame_events, clock) -> None:
    with DualShockDevice(shipped_protocol().human.device.dualshock, FORCE_MAX, clock=clock) as device:
        device.read()
        virtual_pad.detach()
        pygame_events.event.get()  # e.g. the display's event loop
        cmd = device.read()
        assert not cmd.connected and cmd.pause


def test_open_without_a_pad_names_the_selection(pygame_events) -> None:
    with pytest.raises(DeviceError, match=r"no PS4 pad found .*vendor 0x054c.*0 joystick"):
        DualShockDevice(shipped_protocol().human.device.dualshock, FORCE_MAX).open()
    with pytest.raises(DeviceError, match="index=2"):
        DualShockDevice(changed(PAD, index=2), FORCE_MAX).open()


def test_read_before_open_is_an_error() -> None:
    with pytest.raises(DeviceError, match="not open"):
        DualShockDevice(shipped_protocol().human.device.dualshock, FORCE_MAX).read()


def test_layout_follows_sdl_mapping_of_an_evdev_pad() -> None:
    # SDL's database entry for a DualShock 4 on Linux evdev (hid-sony / hid-playstation).
    mapping = {"a": "b0", "b": "b1", "x": "b3", "y": "b2", "start": "b9", "righty": "a4", "rightx": "a3"}
    lay = resolve_layout(shipped_protocol().human.device.dualshock, mapping)
    assert (lay.axis, lay.confirm, lay.end_early, lay.pause) == (4, 0, 2, 9)
    assert resolve_layout(shipped_protocol().human.device.dualshock, {"righty": "a4~"}).axis_sign == -1.0
    raw = resolve_layout(changed(PAD, resolve_from_mapping=False), mapping)
    assert (raw.axis, raw.end_early, raw.pause) == (3, 3, 6)


def test_guid_decoding_gives_usb_ids() -> None:
    assert guid_vendor_product("030000004c050000cc09000011810000") == (0x054C, 0x09CC)
    assert guid_vendor_product("ff009b514c050000cc09000000007601") == (0x054C, 0x09CC)  # virtual pad
    assert guid_vendor_product("05000000506c61794d61746500000000") is None  # name-based GUID
    assert guid_vendor_product("zz") is None
