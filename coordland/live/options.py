"""The options of the live view (``run --live``), a plain picklable record so a Monte Carlo or
tuning worker process can be told to serve its run."""

from __future__ import annotations

import math
from dataclasses import dataclass

from coordland.errors import InputError

DEFAULT_HOST = "127.0.0.1"  # loopback only: nothing is exposed unless asked for
DEFAULT_PORT = 8765  # the port the Foxglove app proposes for a Foxglove WebSocket connection
DEFAULT_REALTIME_FACTOR = 1.0
#: The two subprotocols served: the current Foxglove app speaks the first (foxglove-sdk's
#: server), Foxglove Studio 1.48 and Lichtblick the second (coordland.live.legacy).
SUBPROTOCOL_SDK = "foxglove.sdk.v1"
SUBPROTOCOL_V1 = "foxglove.websocket.v1"


@dataclass(frozen=True, slots=True)
class LiveOptions:
    """Serve a run over the Foxglove WebSocket protocol while it flies.

    ``realtime_factor`` paces the run at that many times real time (1: one simulated second
    per second; larger: faster). ``port`` 0 picks a free port (tests).
    """

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT
    realtime_factor: float = DEFAULT_REALTIME_FACTOR

    def __post_init__(self) -> None:
        if not isinstance(self.host, str) or not self.host.strip():
            raise InputError(f"--live-host {self.host!r}: must name an address")
        if not 0 <= self.port <= 65535:
            raise InputError(f"--live-port {self.port}: must be 0..65535")
        if not (math.isfinite(self.realtime_factor) and self.realtime_factor > 0.0):
            raise InputError(
                f"--realtime-factor {self.realtime_factor}: must be a positive finite number"
            )

    @property
    def url(self) -> str:
        return connect_url(self.host, self.port)


#: Addresses that mean "every interface": a server listens there, but no client can connect to
#: them, so the URL shown for them is the loopback one of the same family.
_WILDCARDS = {"0.0.0.0": "127.0.0.1", "::": "::1"}


def connect_url(host: str, port: int) -> str:
    """The ws:// URL a viewer on this machine connects to for a server bound to ``host``."""
    host = _WILDCARDS.get(host, host)
    shown = f"[{host}]" if ":" in host else host
    return f"ws://{shown}:{port}"


def checked_in_parent(options: LiveOptions) -> LiveOptions:
    """``options`` with a concrete port, once this process could listen there.

    For ``mc --live`` and ``tune --live``: the watched run is flown (and served) by a batch
    child whose output goes to a file, so this process checks the address first (a port in use
    is one line, exit 2, before anything is written) and can tell the user the real URL. Port 0
    becomes the free port the system picked. The port is released again at once; another
    program may take it in between (the child then fails that one run, and says why).
    """
    import socket
    from dataclasses import replace

    family = socket.AF_INET6 if ":" in options.host else socket.AF_INET
    try:
        with socket.socket(family, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind((options.host, options.port))
            port = int(s.getsockname()[1])
    except OSError as exc:
        raise InputError(
            f"--live-host {options.host} --live-port {options.port}: cannot listen there: "
            f"{exc.strerror or exc}"
        ) from None
    return replace(options, port=port)
