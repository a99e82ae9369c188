"""The live view of a run over the Foxglove WebSocket protocol (both subprotocols)."""

from coordland.live.options import LiveOptions
from coordland.live.server import LiveServer, announce

__all__ = ["LiveOptions", "LiveServer", "announce"]
