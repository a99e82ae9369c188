"""The live view: a run served over the Foxglove WebSocket protocol while it flies.

One address (default ws://127.0.0.1:8765) answers both protocol generations. A front server on
the ``websockets`` library negotiates the subprotocol of each connection:

- ``foxglove.sdk.v1`` (the current Foxglove app): the connection is relayed, frame for frame, to
  a foxglove-sdk server (``foxglove.start_server``) listening on a free loopback port;
- ``foxglove.websocket.v1`` (Foxglove Studio 1.48, Lichtblick): served by
  :class:`coordland.live.legacy.V1Hub`;
- anything else: refused with HTTP 400 by the handshake.

:class:`LiveServer` is a :class:`coordland.log.writer.LogListener`: the log writer hands it the
log's channels and the exact bytes of every message, so the live view carries the same channels
and schemas as the file (the shipped layout works live) and the file does not change. Messages
are paced at ``realtime_factor`` times real time by sleeping in the simulation thread.
"""

from __future__ import annotations

import asyncio
import logging
import sys
import threading
import time
from collections.abc import Sequence
from types import TracebackType

import foxglove
from websockets.asyncio.client import connect
from websockets.asyncio.server import Server, ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response
from websockets.typing import Subprotocol

from coordland.errors import InputError
from coordland.live.legacy import V1Hub
from coordland.live.options import SUBPROTOCOL_SDK, SUBPROTOCOL_V1, LiveOptions, connect_url

_log = logging.getLogger("coordland.live")

#: Simulated seconds between two Time broadcasts (the viewer's clock follows the run).
TIME_PERIOD_S = 0.1
#: Topics whose latest message a newly subscribing viewer is sent at once (sent rarely).
LATCHED_TOPICS = ("/scene",)
_START_TIMEOUT_S = 10.0


def _select(conn: ServerConnection, offered: Sequence[Subprotocol]) -> Subprotocol | None:
    for wanted in (SUBPROTOCOL_SDK, SUBPROTOCOL_V1):
        if wanted in offered:
            return Subprotocol(wanted)
    return None


class _Relatch(foxglove.ServerListener):
    """Send the latest message of a latched topic again when a (sdk) viewer subscribes to it."""

    def __init__(self, owner: LiveServer) -> None:
        self.owner = owner

    def on_subscribe(self, client: object, channel: object) -> None:
        self.owner._relatch(getattr(channel, "topic", ""))


class LiveServer:
    """Serve a run live (see the module docstring). Use as a context manager."""

    def __init__(self, options: LiveOptions, name: str = "coordland") -> None:
        self.options = options
        self.name = name
        self.port = options.port
        self._context = foxglove.Context()
        self._sdk: foxglove.WebSocketServer | None = None
        self._sdk_channels: dict[int, foxglove.Channel] = {}
        self._topics: dict[int, str] = {}
        self._latest: dict[str, tuple[int, int, bytes]] = {}
        self._hub = V1Hub(name)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._front: Server | None = None
        self._first_ns: int | None = None
        self._wall0 = 0.0
        self._next_time_ns = 0
        self._lock = threading.Lock()

    # --- start and stop -------------------------------------------------------------------
    def start(self) -> LiveServer:
        where = f"--live-host {self.options.host} --live-port {self.options.port}"
        try:
            self._sdk = foxglove.start_server(
                name=self.name, host="127.0.0.1", port=0, context=self._context,
                capabilities=[foxglove.Capability.Time], server_listener=_Relatch(self),
            )  # fmt: skip
        except Exception as exc:  # the SDK reports bind failures as its own error type
            raise InputError(f"live view: cannot start the foxglove-sdk server: {exc}") from None
        started = threading.Event()
        failure: list[BaseException] = []

        def run_loop() -> None:
            loop = asyncio.new_event_loop()
            self._loop = loop
            try:
                self._front = loop.run_until_complete(self._open_front())
            except BaseException as exc:  # reported to start() below
                failure.append(exc)
                started.set()
                loop.close()
                return
            started.set()
            loop.run_forever()
            loop.run_until_complete(self._close_front())
            loop.close()

        self._thread = threading.Thread(target=run_loop, name="coordland-live", daemon=True)
        self._thread.start()
        if not started.wait(_START_TIMEOUT_S) or failure:
            self._sdk.stop()
            reason = failure[0] if failure else "timed out"
            detail = getattr(reason, "strerror", None) or str(reason)
            raise InputError(f"{where}: cannot listen there: {detail}")
        return self

    async def _open_front(self) -> Server:
        server = await serve(
            self._handle, self.options.host, self.options.port,
            subprotocols=[Subprotocol(SUBPROTOCOL_SDK), Subprotocol(SUBPROTOCOL_V1)],
            select_subprotocol=_select, process_request=self._check_request,
            compression=None, max_size=None, ping_interval=None,
        )  # fmt: skip
        self.port = server.sockets[0].getsockname()[1]
        return server

    async def _close_front(self) -> None:
        if self._front is not None:
            self._front.close()
            await self._front.wait_closed()

    def close(self) -> None:
        loop, thread = self._loop, self._thread
        if loop is not None and thread is not None and thread.is_alive():
            loop.call_soon_threadsafe(loop.stop)
            thread.join(timeout=10)
        self._thread = None
        if self._sdk is not None:
            self._sdk.stop()
            self._sdk = None

    def __enter__(self) -> LiveServer:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def url(self) -> str:
        return connect_url(self.options.host, self.port)

    # --- connections ----------------------------------------------------------------------
    @staticmethod
    def _check_request(conn: ServerConnection, request: Request) -> Response | None:
        """HTTP 426 for a plain HTTP request, 400 unless a Foxglove subprotocol is offered."""
        text = [("Content-Type", "text/plain")]
        if "Upgrade" not in request.headers:  # a browser pointed at the address
            body = b"coordland live view: connect a Foxglove WebSocket client to this address\n"
            return Response(426, "Upgrade Required", Headers(text), body)
        offered = {
            p.strip()
            for value in request.headers.get_all("Sec-WebSocket-Protocol")
            for p in value.split(",")
        }
        if not offered & {SUBPROTOCOL_SDK, SUBPROTOCOL_V1}:
            body = f"offer subprotocol {SUBPROTOCOL_SDK} or {SUBPROTOCOL_V1}\n".encode()
            return Response(400, "Bad Request", Headers(text), body)
        return None

    async def _handle(self, ws: ServerConnection) -> None:
        _log.info("viewer connected from %s with subprotocol %s", ws.remote_address, ws.subprotocol)
        if ws.subprotocol == SUBPROTOCOL_V1:
            await self._hub.serve(ws)
        elif ws.subprotocol == SUBPROTOCOL_SDK and self._sdk is not None:
            await self._relay(ws, self._sdk.port)

    @staticmethod
    async def _relay(ws: ServerConnection, port: int) -> None:
        async with connect(
            f"ws://127.0.0.1:{port}", subprotocols=[Subprotocol(SUBPROTOCOL_SDK)],
            compression=None, max_size=None, ping_interval=None,
        ) as upstream:  # fmt: skip

            async def pump(source: object, sink: object) -> None:
                try:
                    async for frame in source:  # type: ignore[attr-defined]
                        await sink.send(frame)  # type: ignore[attr-defined]
                except ConnectionClosed:
                    pass

            tasks = [
                asyncio.create_task(pump(ws, upstream)),
                asyncio.create_task(pump(upstream, ws)),
            ]
            _, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in pending:
                task.cancel()

    # --- the log listener (simulation thread) ---------------------------------------------
    def channel(self, channel_id: int, topic: str, schema_name: str, schema: bytes) -> None:
        self._topics[channel_id] = topic
        self._sdk_channels[channel_id] = foxglove.Channel(
            topic, schema=foxglove.Schema(name=schema_name, encoding="jsonschema", data=schema),
            message_encoding="json", context=self._context,
        )  # fmt: skip
        self._call(self._hub.add_channel, channel_id, topic, schema_name, schema)

    def message(self, channel_id: int, log_time_ns: int, data: bytes) -> None:
        self._pace(log_time_ns)
        topic = self._topics.get(channel_id)
        if topic in LATCHED_TOPICS:
            with self._lock:
                self._latest[topic] = (channel_id, log_time_ns, data)
        self._sdk_channels[channel_id].log(data, log_time=log_time_ns)
        self._call(self._hub.publish, channel_id, log_time_ns, data)
        if log_time_ns >= self._next_time_ns:
            self._next_time_ns = log_time_ns + int(TIME_PERIOD_S * 1e9)
            if self._sdk is not None:
                self._sdk.broadcast_time(log_time_ns)
            self._call(self._hub.time, log_time_ns)

    def _pace(self, log_time_ns: int) -> None:
        if self._first_ns is None:
            self._first_ns, self._wall0 = log_time_ns, time.monotonic()
            return
        due = self._wall0 + (log_time_ns - self._first_ns) / 1e9 / self.options.realtime_factor
        wait = due - time.monotonic()
        if wait > 0.0:
            time.sleep(wait)

    def _relatch(self, topic: str) -> None:
        with self._lock:
            latest = self._latest.get(topic)
        if latest is not None:
            channel_id, ns, data = latest
            self._sdk_channels[channel_id].log(data, log_time=ns)

    def _call(self, fn: object, *args: object) -> None:
        loop = self._loop
        if loop is not None and not loop.is_closed():
            try:
                loop.call_soon_threadsafe(fn, *args)  # type: ignore[arg-type]
            except RuntimeError:  # the loop closed in between
                pass


def announce(server: LiveServer) -> None:
    """Tell the user where to connect (stderr: stdout may carry --json)."""
    sys.stderr.write(
        f"live view: {server.url} (Foxglove: Open connection -> Foxglove WebSocket -> "
        f"{server.url}), paced at {server.options.realtime_factor:g}x real time\n"
    )
    sys.stderr.flush()
