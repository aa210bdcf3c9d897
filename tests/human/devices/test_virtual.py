"""The virtual pad finds the SDL2 pygame bundles: in ``pygame_ce.libs`` (pygame-ce) or ``pygame.libs``."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices import virtual
from coadapt_study.human.devices.base import pygame_with_events


def _site(tmp_path: Path, libs_folder: str, lib_name: str) -> tuple[str, Path]:
    """A fake site-packages with a ``pygame`` package and a wheel's bundle folder holding ``lib_name``."""
    site = tmp_path / "site-packages"
    (site / "pygame").mkdir(parents=True)
    (site / libs_folder).mkdir()
    lib = site / libs_folder / lib_name
    lib.write_bytes(b"")
    (site / libs_folder / "libfreetype-1a2b.so.6").write_bytes(b"")  # a bundled library that is not SDL
    return str(site / "pygame"), lib


def test_pygame_ce_bundle_folder_is_searched(tmp_path: Path) -> None:
    pygame_dir, lib = _site(tmp_path, "pygame_ce.libs", "libSDL2-2-5c4b3a21.0.so.0.3200.4")
    found = virtual._sdl_library_candidates(pygame_dir, maps_path=str(tmp_path / "no-maps"))
    assert [os.path.realpath(p) for p in found] == [str(lib.resolve())]


def test_pygame_bundle_folder_is_still_searched(tmp_path: Path) -> None:
    pygame_dir, lib = _site(tmp_path, "pygame.libs", "libSDL2-2-1667c208.0.so.0.2800.4")
    found = virtual._sdl_library_candidates(pygame_dir, maps_path=str(tmp_path / "no-maps"))
    assert [os.path.realpath(p) for p in found] == [str(lib.resolve())]


def test_the_sdl_already_loaded_in_the_process_comes_first(tmp_path: Path) -> None:
    pygame_dir, bundled = _site(tmp_path, "pygame_ce.libs", "libSDL2-2-5c4b3a21.0.so.0.3200.4")
    loaded = tmp_path / "elsewhere" / "libSDL2-2.0.so.0"
    loaded.parent.mkdir()
    loaded.write_bytes(b"")
    maps = tmp_path / "maps"
    maps.write_text(
        f"7f0000000000-7f0000001000 r-xp 00000000 08:01 42 {loaded}\n"
        "7f0000002000-7f0000003000 r-xp 00000000 08:01 43 /usr/lib/libc.so.6\n"
        "7ffc00000000-7ffc00021000 rw-p 00000000 00:00 0 [stack]\n"
        f"7f0000004000-7f0000005000 r--p 00001000 08:01 42 {loaded}\n"
    )
    found = virtual._sdl_library_candidates(pygame_dir, maps_path=str(maps))
    assert found == [str(loaded), str(bundled)]  # each once, the loaded copy first


def test_no_sdl_anywhere_is_an_empty_list(tmp_path: Path) -> None:
    pygame_dir = tmp_path / "site-packages" / "pygame"
    pygame_dir.mkdir(parents=True)
    assert virtual._sdl_library_candidates(str(pygame_dir), maps_path=str(tmp_path / "no-maps")) == []


def test_missing_sdl_is_a_one_line_device_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(virtual, "_sdl_cache", None)
    monkeypatch.setattr(virtual, "_sdl_library_candidates", lambda _pygame_dir: [])
    with pytest.raises(DeviceError, match=r"SDL2 library .* is not loaded nor in") as info:
        virtual.load_pygame_sdl()
    message = str(info.value)
    assert "\n" not in message
    assert "pygame_ce.libs" in message and "pygame.libs" in message


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/maps is Linux's")
def test_the_installed_pygame_sdl_is_found_and_is_the_loaded_one() -> None:
    pygame = pygame_with_events()
    found = virtual._sdl_library_candidates(os.path.dirname(pygame.__file__))
    assert found, "no SDL2 found for the installed pygame"
    assert found[0] in virtual._loaded_sdl_libraries()
