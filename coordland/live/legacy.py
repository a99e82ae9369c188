"""The ``foxglove.websocket.v1`` side of the live view, on the ``websockets`` library.

foxglove-sdk 0.30's server negotiates only ``foxglove.sdk.v1``; Foxglove Studio 1.48 (the last
open-source release) and Lichtblick offer only ``foxglove.websocket.v1``. This module speaks
the part of that protocol a viewer of a run needs, as documented in the protocol's
specification (github.com/foxglove/ws-protocol, docs/spec.md):

- on connection: a ``serverInfo`` JSON message (capability ``time``), then one ``advertise``
  with every channel (JSON encoding, JSON schema); later channels are advertised as they appear;
- ``subscribe`` / ``unsubscribe`` from the client;
- binary *Message Data* frames: opcode 0x01, uint32 subscription id, uint64 log time (ns),
  the message bytes (little-endian); binary *Time* frames: opcode 0x02, uint64 time (ns).

Everything here runs on one asyncio event loop (the live server's thread): :class:`V1Hub`'s
methods are called through ``loop.call_soon_threadsafe``. A client that cannot keep up loses
messages (its queue is bounded), never the run.
"""

from __future__ import annotations

import asyncio
import json
import struct
from dataclasses import dataclass, field
from typing import Any

from websockets.asyncio.server import ServerConnection
from websockets.exceptions import ConnectionClosed

OP_MESSAGE_DATA = 0x01
OP_TIME = 0x02
_MESSAGE_HEADER = struct.Struct("<BIQ")
_TIME_FRAME = struct.Struct("<BQ")
#: Frames queued for one client before newer ones are dropped (about 20 s of a three-ship run).
CLIENT_QUEUE_FRAMES = 20_000


@dataclass(eq=False)
class _Client:
    ws: ServerConnection
    queue: asyncio.Queue[str | bytes]
    #: channel id -> subscription id
    subscriptions: dict[int, int] = field(default_factory=dict)
    dropped: int = 0

    def put(self, frame: str | bytes) -> None:
        try:
            self.queue.put_nowait(frame)
        except asyncio.QueueFull:
            self.dropped += 1


class V1Hub:
    """Channels, the latest message of each, and the connected v1 clients."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.channels: dict[int, dict[str, Any]] = {}
        self.latest: dict[int, tuple[int, bytes]] = {}
        self.clients: set[_Client] = set()

    # --- called from the simulation thread, through the loop ------------------------------
    def add_channel(self, channel_id: int, topic: str, schema_name: str, schema: bytes) -> None:
        entry = {
            "id": channel_id,
            "topic": topic,
            "encoding": "json",
            "schemaName": schema_name,
            "schema": schema.decode(),
            "schemaEncoding": "jsonschema",
        }
        self.channels[channel_id] = entry
        text = json.dumps({"op": "advertise", "channels": [entry]})
        for client in self.clients:
            client.put(text)

    def publish(self, channel_id: int, log_time_ns: int, data: bytes) -> None:
        self.latest[channel_id] = (log_time_ns, data)
        for client in self.clients:
            sub = client.subscriptions.get(channel_id)
            if sub is not None:
                client.put(_MESSAGE_HEADER.pack(OP_MESSAGE_DATA, sub, log_time_ns) + data)

    def time(self, log_time_ns: int) -> None:
        frame = _TIME_FRAME.pack(OP_TIME, log_time_ns)
        for client in self.clients:
            client.put(frame)

    # --- one connection -------------------------------------------------------------------
    async def serve(self, ws: ServerConnection) -> None:
        client = _Client(ws, asyncio.Queue(maxsize=CLIENT_QUEUE_FRAMES))
        client.put(
            json.dumps(
                {
                    "op": "serverInfo",
                    "name": self.name,
                    "capabilities": ["time"],
                    "supportedEncodings": [],
                    "metadata": {},
                    "sessionId": str(id(self)),
                }
            )
        )
        client.put(json.dumps({"op": "advertise", "channels": list(self.channels.values())}))
        self.clients.add(client)
        sender = asyncio.create_task(self._send(client))
        try:
            async for message in ws:
                if isinstance(message, str):
                    self._handle(client, message)
        except ConnectionClosed:
            pass
        finally:
            self.clients.discard(client)
            sender.cancel()

    async def _send(self, client: _Client) -> None:
        try:
            while True:
                await client.ws.send(await client.queue.get())
        except ConnectionClosed:
            pass

    def _handle(self, client: _Client, text: str) -> None:
        try:
            request = json.loads(text)
            op = request.get("op")
        except (ValueError, AttributeError):
            self._status(client, 2, "not a JSON object with an op")
            return
        if op == "subscribe":
            for sub in request.get("subscriptions", []):
                channel_id, sub_id = sub.get("channelId"), sub.get("id")
                if channel_id not in self.channels or not isinstance(sub_id, int):
                    self._status(client, 1, f"subscribe: unknown channel {channel_id!r}")
                    continue
                client.subscriptions[channel_id] = sub_id
                latest = self.latest.get(channel_id)  # a late viewer gets the scene at once
                if latest is not None:
                    ns, data = latest
                    client.put(_MESSAGE_HEADER.pack(OP_MESSAGE_DATA, sub_id, ns) + data)
        elif op == "unsubscribe":
            gone = set(request.get("subscriptionIds", []))
            for channel_id, sub_id in list(client.subscriptions.items()):
                if sub_id in gone:
                    del client.subscriptions[channel_id]
        else:
            self._status(client, 1, f"operation {op!r} is not supported by this server")

    @staticmethod
    def _status(client: _Client, level: int, message: str) -> None:
        client.put(json.dumps({"op": "status", "level": level, "message": message}))
