"""Keyboard fallback with an injected key state and clock (no real key events needed)."""

from __future__ import annotations

import pytest

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.keyboard import KeyboardDevice, key_codes
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.testing.protocols import changed

KB = shipped_protocol().human.device.keyboard


class Keys:
    """Held keys by pygame code, indexable like ``pygame.key.get_pressed()``."""

    def __init__(self) -> None:
        self.held: set[int] = set()

    def __call__(self) -> Keys:
        return self

    def __getitem__(self, code: int) -> bool:
        return code in self.held


@pytest.fixture
def setup(clock, pygame_events):
    keys = Keys()
    cfg = shipped_protocol().human.device.keyboard
    device = KeyboardDevice(cfg, 100.0, key_state=keys, clock=clock).open()
    yield device, keys, key_codes(cfg), clock
    device.close()


def test_holding_up_ramps_force_at_the_configured_rate(setup) -> None:
    device, keys, code, clock = setup
    assert device.read().force_n == 0.0
    keys.held.add(code["up"])
    clock.advance(0.25)
    assert device.read().force_n == pytest.approx(25.0)
    clock.advance(0.25)
    assert device.read().force_n == pytest.approx(50.0)
    keys.held.clear()
    clock.advance(1.0)
    assert device.read().force_n == pytest.approx(50.0)  # released: force holds


def test_force_is_clipped_to_zero_and_full_scale(setup) -> None:
    device, keys, code, clock = setup
    device.read()
    keys.held.add(code["up"])
    clock.advance(5.0)
    assert device.read().force_n == 100.0
    keys.held = {code["down"]}
    clock.advance(0.3)
    assert device.read().force_n == pytest.approx(70.0)
    clock.advance(5.0)
    assert device.read().force_n == 0.0


def test_up_and_down_together_cancel(setup) -> None:
    device, keys, code, clock = setup
    device.read()
    keys.held = {code["up"], code["down"]}
    clock.advance(1.0)
    assert device.read().force_n == 0.0


def test_button_keys_give_events_on_press_only(setup) -> None:
    device, keys, code, _clock = setup
    keys.held = {code["confirm"], code["pause"]}
    cmd = device.read()
    assert cmd.confirm and cmd.pause and not cmd.end_early
    assert not device.read().confirm
    keys.held = {code["end_early"]}
    cmd = device.read()
    assert cmd.end_early and not cmd.confirm


def test_unknown_key_name_names_the_field(pygame_events) -> None:
    cfg = changed(KB, keys=changed(KB.keys, pause="nosuchkey"))
    with pytest.raises(DeviceError, match=r"keys\.pause.*'nosuchkey'"):
        KeyboardDevice(cfg, 100.0, key_state=Keys()).open()


def test_real_key_state_opens_a_small_window_when_none_exists(pygame_events) -> None:
    pg = pygame_events
    with KeyboardDevice(shipped_protocol().human.device.keyboard, 100.0) as device:
        assert pg.display.get_surface() is not None
        assert device.read().force_n == 0.0
    pg.display.quit()
