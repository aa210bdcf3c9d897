"""The protocol reference page, generated from the pydantic schema (``Protocol.model_json_schema()``).

One section per model, in the order a protocol file nests them, each a table of its fields: the YAML
key, the type (a nested model links to its section), the unit (the schema's ``unit`` where a field
declares one, else the one its name's suffix states), the bounds, the default and the description.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator, Mapping
from typing import Any

from coadapt_study.protocol.schema import Protocol

#: Units named by a field's suffix (the protocol's naming convention).
SUFFIX_UNITS: tuple[tuple[str, str], ...] = (
    ("_n_per_s", "N/s"),
    ("_n_s", "N/s"),
    ("_m_s", "m/s"),
    ("_rad_s", "rad/s"),
    ("_nm", "N m"),
    ("_hz", "Hz"),
    ("_ms", "ms"),
    ("_kg", "kg"),
    ("_rad", "rad"),
    ("_s", "s"),
    ("_n", "N"),
    ("_m", "m"),
)
_BOUNDS = (
    ("minimum", ">="),
    ("exclusiveMinimum", ">"),
    ("maximum", "<="),
    ("exclusiveMaximum", "<"),
    ("minLength", "length >="),
    ("maxLength", "length <="),
    ("minItems", "items >="),
    ("maxItems", "items <="),
)
MISSING = "—"


def unit_of(name: str, prop: Mapping[str, Any]) -> str:
    """The field's unit: the schema's ``unit`` key, else its name's suffix, else ''."""
    if prop.get("unit"):
        return str(prop["unit"])
    base = name.split("_xy_", 1)[0] + name[name.find("_xy_") + 3 :] if "_xy_" in name else name
    return next((unit for suffix, unit in SUFFIX_UNITS if base.endswith(suffix)), "")


def _ref_name(ref: str) -> str:
    return ref.rsplit("/", 1)[-1]


def anchor(model: str) -> str:
    """The heading anchor of a model's section."""
    return model.lower()


def type_text(prop: Mapping[str, Any]) -> str:
    """A readable type: ``number``, ``list of integer``, ``one of static, line_y``, a link to a model."""
    if "$ref" in prop:
        name = _ref_name(prop["$ref"])
        return f"[{name}](#{anchor(name)})"
    if "enum" in prop:
        return "one of " + ", ".join(f"`{v}`" for v in prop["enum"])
    if "const" in prop:
        return f"`{prop['const']}`"
    for key in ("anyOf", "oneOf"):
        if key in prop:
            parts = [type_text(p) for p in prop[key] if p.get("type") != "null"]
            nullable = any(p.get("type") == "null" for p in prop[key])
            return " or ".join(parts) + (" or null" if nullable else "")
    kind = prop.get("type", "")
    if kind == "array":
        if "prefixItems" in prop:
            return "[" + ", ".join(type_text(p) for p in prop["prefixItems"]) + "]"
        return f"list of {type_text(prop.get('items', {}))}"
    if kind == "object" and isinstance(prop.get("additionalProperties"), Mapping):
        return f"map to {type_text(prop['additionalProperties'])}"
    return str(kind) or "any"


def bounds_text(prop: Mapping[str, Any]) -> str:
    """``>= 0, <= 120``; element bounds of a list or a fixed-length tuple after ``each``."""
    items = prop.get("minItems"), prop.get("maxItems")
    keys = [
        k for k, _ in _BOUNDS if k in prop and not (items[0] == items[1] and k in ("minItems", "maxItems"))
    ]
    parts = [
        f"{op} {prop[key]:g}" if isinstance(prop[key], float) else f"{op} {prop[key]}"
        for key, op in _BOUNDS
        if key in keys
    ]
    if items[0] is not None and items[0] == items[1]:
        parts.append(f"{items[0]} items")
    if "pattern" in prop:
        parts.append(f"matches `{prop['pattern']}`")
    inner = prop.get("items") or (prop.get("prefixItems") or [None])[0] or prop.get("additionalProperties")
    if isinstance(inner, Mapping) and (inner_bounds := bounds_text(inner)):
        parts.append(f"each {inner_bounds}")
    for key in ("anyOf", "oneOf"):
        for alternative in prop.get(key, ()):
            if text := bounds_text(alternative):
                parts.append(text)
    return ", ".join(parts)


def default_text(name: str, prop: Mapping[str, Any], required: bool) -> str:
    """The default as YAML-like text; ``required`` when the field has none; a nested model's defaults
    are in its own section."""
    if required:
        return "required"
    value = prop.get("default")
    nested = "$ref" in prop or any("$ref" in p for p in prop.get("anyOf", ()))
    if nested and ("default" not in prop or isinstance(value, Mapping)):
        return "see its section"
    if "default" not in prop:
        return MISSING
    text = json.dumps(value, ensure_ascii=False)
    return f"`{text}`" if len(text) <= 60 else f"`{text[:57]}...`"


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _models_in_order(schema: Mapping[str, Any]) -> Iterator[tuple[str, Mapping[str, Any]]]:
    """The root, then each model the first time a field refers to it (depth first, file order)."""
    defs = schema.get("$defs", {})
    seen: set[str] = set()

    def refs(prop: Any) -> Iterator[str]:
        if isinstance(prop, Mapping):
            if "$ref" in prop:
                yield _ref_name(prop["$ref"])
            for value in prop.values():
                yield from refs(value)
        elif isinstance(prop, list):
            for value in prop:
                yield from refs(value)

    def walk(name: str, model: Mapping[str, Any]) -> Iterator[tuple[str, Mapping[str, Any]]]:
        yield name, model
        for prop in model.get("properties", {}).values():
            for ref in refs(prop):
                if ref not in seen and ref in defs:
                    seen.add(ref)
                    yield from walk(ref, defs[ref])

    yield from walk(schema.get("title", "Protocol"), schema)


def model_fields(model: Mapping[str, Any]) -> list[dict[str, str]]:
    """One row per field: key, type, unit, bounds, default, description."""
    required = set(model.get("required", ()))
    return [
        {
            "field": name,
            "type": type_text(prop),
            "unit": unit_of(name, prop),
            "bounds": bounds_text(prop),
            "default": default_text(name, prop, name in required),
            "description": prop.get("description", ""),
        }
        for name, prop in model.get("properties", {}).items()
    ]


def _description(text: str) -> str:
    return re.sub(r"``([^`]+)``", r"`\1`", text or "")


def protocol_page(schema: Mapping[str, Any] | None = None) -> str:
    """The Markdown of the protocol reference (from ``Protocol.model_json_schema()`` by default)."""
    schema = schema if schema is not None else Protocol.model_json_schema()
    out = [
        "# Protocol reference",
        "",
        "Every number that defines a study lives in a protocol YAML file (`protocols/coadaptation.yaml` is "
        "the paper's regime). `coadapt protocol check FILE` validates one. This page is generated from the "
        "schema at build time: every field with its type, unit, bounds, default and description. A field "
        f"without a description in the schema shows {MISSING}.",
        "",
    ]
    for name, model in _models_in_order(schema):
        out += [f"## {name} {{#{anchor(name)}}}", "", _description(model.get("description", "")), ""]
        rows = model_fields(model)
        if not rows:
            continue
        out += ["| field | type | unit | bounds | default | description |", "|---|---|---|---|---|---|"]
        for r in rows:
            cells = [
                f"`{r['field']}`",
                r["type"],
                r["unit"],
                r["bounds"],
                r["default"],
                _description(r["description"]) or MISSING,
            ]
            out.append("| " + " | ".join(_cell(c) for c in cells) + " |")
        out.append("")
    return "\n".join(out)
