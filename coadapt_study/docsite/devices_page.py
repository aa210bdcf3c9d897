"""The device reference page, generated from the device kinds (:mod:`coadapt_study.human.device_registry`):
the ``--device`` table (the text ``coadapt devices --kinds`` prints, as Markdown), then one section per
kind with its module's docstring, so a new device module appears here with nothing else edited."""

from __future__ import annotations

import re
from types import ModuleType

from coadapt_study.human.device_registry import DEVICE_KINDS, device_table_markdown, kind_modules

#: A Sphinx role in a docstring (``:mod:`x```, ``:class:`~a.b.C```): shown as its target in code.
_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")


def docstring_markdown(text: str) -> str:
    """A module docstring as Markdown: reST ````code```` and Sphinx roles as code spans."""
    text = _ROLE.sub(lambda m: f"`{m.group(1)}`", text)
    return text.replace("``", "`").strip()


def modules_by_kind() -> dict[str, ModuleType]:
    """``{kind name: the module that declares it}`` for every device kind."""
    return {module.KIND.name: module for module in kind_modules()}


def devices_page() -> str:
    """The Markdown of the device reference."""
    modules = modules_by_kind()
    out = [
        "# Devices",
        "",
        "Every `--device SPEC` that `coadapt run` and `coadapt demo` accept, generated from the device "
        "modules of `coadapt_study/human/devices/` at build time (`coadapt devices --kinds` prints the "
        "same table in the terminal). Each device's settings are the `human.device` section of the "
        "protocol ([protocol reference](protocol.md)).",
        "",
        device_table_markdown(),
        "",
    ]
    for kind in DEVICE_KINDS:
        module = modules[kind.name]
        out += [f"## `{kind.grammar}`", "", docstring_markdown(module.__doc__ or ""), ""]
        out += [f"Module: `{module.__name__}`.", ""]
    return "\n".join(out)
