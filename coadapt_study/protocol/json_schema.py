"""The protocol's JSON Schema, generated from the pydantic models: the same fields, bounds and descriptions.

Editors that speak the YAML language server validate a protocol as it is typed when its first line is
``# yaml-language-server: $schema=coadaptation.schema.json`` (the schema file beside the shipped
protocols, written by ``coadapt protocol schema``). The schema checks each field alone; what spans
fields (a ramp shorter than its episode, the agent rate dividing the physics rate, the consent file
inside the protocol's folder) only ``coadapt protocol check`` decides, so a protocol the schema refuses
is always refused by the check, but not the other way round.
"""

from __future__ import annotations

import json
from typing import Any

from coadapt_study.protocol.schema import Protocol

#: The JSON Schema dialect pydantic generates.
SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"
#: The schema file beside the shipped protocols.
SCHEMA_FILE_NAME = "coadaptation.schema.json"


def protocol_json_schema() -> dict[str, Any]:
    """The protocol's JSON Schema (draft 2020-12) as a mapping."""
    return {"$schema": SCHEMA_DIALECT, **Protocol.model_json_schema()}


def protocol_json_schema_text() -> str:
    """The schema as the text ``coadapt protocol schema`` prints and the committed file holds."""
    return json.dumps(protocol_json_schema(), indent=2, ensure_ascii=False) + "\n"
