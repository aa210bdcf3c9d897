"""The browser's pad as a device: the local pad's stick shaping, the newest input per tick, the rumble
sent as motor magnitudes, the latency sample per tick, the pause above the round-trip bound."""

from __future__ import annotations

import threading
import time

import pytest

from coadapt_study.errors import DeviceError
from coadapt_study.human.device_registry import make_device
from coadapt_study.human.devices.dualshock import stick_to_force
from coadapt_study.human.devices.web import WebDevice
from coadapt_study.protocol.loader import shipped_protocol


@pytest.fixture()
def device():
    cfg = shipped_protocol().human.device
    sent: list[dict] = []
    dev = make_device("web", cfg)
    assert isinstance(dev, WebDevice)
    dev.attach(sent.append)
    dev.open()
    return dev, sent, cfg


def test_a_web_device_opens_only_with_a_browser_attached() -> None:
    with pytest.raises(DeviceError, match="no browser attached"):
        WebDevice(shipped_protocol().human.device).open()


def test_the_newest_input_is_read_shaped_as_the_local_pad(device) -> None:
    dev, _, cfg = device
    dev.push_input(1, -0.3, 10.0, 11.0)
    dev.push_input(3, -0.7, 30.0, 31.0, confirm=True)
    dev.push_input(2, -0.1, 20.0, 21.0)  # late: the newer one stands
    cmd = dev.read()
    assert cmd.force_n == pytest.approx(stick_to_force(-0.7, cfg.dualshock, cfg.force_max_n)) and cmd.confirm
    assert not dev.read().confirm  # a button is an event, read once


def test_rumble_goes_out_as_the_pads_motor_magnitudes(device) -> None:
    dev, sent, cfg = device
    dev.send_feedback(0.4)
    ds = cfg.dualshock
    assert sent[-1]["strong"] == pytest.approx(0.4 * ds.rumble_low_weight)
    assert sent[-1]["weak"] == pytest.approx(0.4 * ds.rumble_high_weight)
    assert sent[-1]["duration_ms"] == ds.rumble_duration_ms


def test_a_tick_read_gives_its_latency_sample_on_the_server_clock(device) -> None:
    dev, _, _ = device
    samples = []
    dev.on_sample = lambda task, ep, s: samples.append((task, ep, s))
    dev.push_clock(12.0, 500.0)  # the page's clock is 500 ms ahead
    dev.push_input(7, -0.5, 1500.0, 1003.0)
    dev.tick_context = (1, 2, 9)
    dev.read()
    ((task, ep, s),) = samples
    assert (task, ep, s.seq, s.applied_step, s.rtt_ms) == (1, 2, 7, 10, 12.0)
    assert s.client_send_ms == pytest.approx(1000.0) and s.server_recv_ms == 1003.0
    dev.read()  # outside an episode tick: no sample
    assert len(samples) == 1


def test_a_round_trip_above_the_bound_pauses_the_tick_until_it_recovers(device) -> None:
    dev, sent, _ = device
    dev.max_rtt_ms = 150.0
    marks = []
    dev.on_pause = lambda name, fields: marks.append((name, fields))
    dev.push_clock(400.0, 0.0)
    dev.tick_context = (1, 1, 5)
    threading.Timer(0.3, lambda: dev.push_clock(40.0, 0.0)).start()
    t0 = time.monotonic()
    dev.read()
    assert time.monotonic() - t0 >= 0.25
    assert [m[0] for m in marks] == ["latency_pause_started", "latency_pause_ended"]
    assert marks[0][1]["rtt_ms"] == 400.0 and marks[1][1]["paused_s"] >= 0.25
    assert [m["kind"] for m in sent if m["type"] == "notice"] == ["pause", "resume"]


def test_a_browser_that_left_ends_the_next_read(device) -> None:
    dev, _, _ = device
    dev.disconnect("the browser disconnected")
    with pytest.raises(DeviceError, match="browser left"):
        dev.read()
    with pytest.raises(DeviceError):
        dev.navigate()
