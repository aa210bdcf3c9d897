"""devices_page.py: the device reference holds the registry's table and every kind's module docstring."""

from __future__ import annotations

from coadapt_study.docsite.devices_page import devices_page, docstring_markdown, modules_by_kind
from coadapt_study.human.device_registry import DEVICE_KINDS, device_table_markdown


def test_the_page_holds_the_registrys_device_table():
    assert f"\n{device_table_markdown()}\n" in devices_page()


def test_every_kind_has_a_section_with_its_modules_docstring():
    page = devices_page()
    modules = modules_by_kind()
    assert set(modules) == {kind.name for kind in DEVICE_KINDS}
    for kind in DEVICE_KINDS:
        section = page.split(f"## `{kind.grammar}`\n", 1)[1].split("\n## ", 1)[0]
        assert docstring_markdown(modules[kind.name].__doc__ or "") in section
        assert f"`{modules[kind.name].__name__}`" in section


def test_a_docstrings_rest_markup_becomes_markdown_code():
    text = "Uses :class:`~coadapt_study.human.devices.base.HumanDevice` and ``read()``."
    assert docstring_markdown(text) == "Uses `coadapt_study.human.devices.base.HumanDevice` and `read()`."
