"""Read the header of a demo file without loading the demos (and without torch).

The runtime writes demonstrations as MCAP with one JSON message on the ``/demo/meta`` topic:
``{"observation_size": int, "action_size": int, "spec_name": str, ...}``. `dexspec validate` reads only that
message to check a DAPG spec's demos against its observation and action spaces before any training starts.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

META_TOPIC = "/demo/meta"


class DemoMetaError(ValueError):
    """The file is not an MCAP demo file with a readable ``/demo/meta`` message."""


def read_demo_meta(path: str | Path) -> dict[str, Any]:
    """The ``/demo/meta`` JSON object of an MCAP demo file; `DemoMetaError` if absent or malformed."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            for _schema, _channel, message in reader.iter_messages(topics=[META_TOPIC]):
                meta = json.loads(message.data)
                break
            else:
                raise DemoMetaError(f"no '{META_TOPIC}' message in the file")
    except DemoMetaError:
        raise
    except (McapError, OSError, ValueError, EOFError, KeyError) as exc:  # json errors are ValueErrors
        raise DemoMetaError(f"not a readable MCAP demo file ({type(exc).__name__}: {exc})") from None
    if not isinstance(meta, dict):
        raise DemoMetaError(f"the '{META_TOPIC}' message is not a JSON object")
    for key in ("observation_size", "action_size"):
        if not isinstance(meta.get(key), int) or isinstance(meta.get(key), bool):
            raise DemoMetaError(f"the '{META_TOPIC}' message lacks an integer '{key}'")
    return meta


def write_demo_meta_only(path: str | Path, meta: dict[str, Any]) -> None:
    """Write an MCAP file holding just a ``/demo/meta`` message (tests and tools that need a header)."""
    from mcap.writer import Writer

    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="dexspec")
        schema = writer.register_schema(
            name="dexspec.DemoMeta", encoding="jsonschema", data=json.dumps({"type": "object"}).encode()
        )
        channel = writer.register_channel(topic=META_TOPIC, message_encoding="json", schema_id=schema)
        writer.add_message(channel_id=channel, log_time=0, data=json.dumps(meta).encode(), publish_time=0)
        writer.finish()
