"""Protocol schema and loading: the only place study numbers enter."""

from coadapt_study.protocol.loader import default_protocol_path, load_protocol, protocol_from_mapping
from coadapt_study.protocol.schema import Protocol

__all__ = ["Protocol", "default_protocol_path", "load_protocol", "protocol_from_mapping"]
