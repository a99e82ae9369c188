"""A Dask scheduler address checked before anything is written: its form, then that a Dask
scheduler answers there (one TCP connection; a ``tcp://`` scheduler sends its handshake at once,
so an open port of something else, or a proxy that accepts every connection, is caught too),
with a short timeout: a typo or a stopped cluster gets one line and exit status 2 within
seconds instead of a hang and a traceback."""

from __future__ import annotations

import ipaddress
import re
import socket

from coordland.errors import InputError

__all__ = ["PROBE_TIMEOUT_S", "SCHEMES", "check_scheduler", "parse_scheduler"]

#: Protocols a ``dask.distributed`` client connects over here (TCP, or TCP with TLS).
SCHEMES = ("tcp", "tls")
#: Seconds to wait for the scheduler's port to accept a connection.
PROBE_TIMEOUT_S = 3.0
_HOSTNAME = re.compile(r"^(?=.{1,253}$)[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
                       r"(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*\.?$")  # fmt: skip
_FORM = "an address like tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786)"


def parse_scheduler(address: object) -> tuple[str, str, int]:
    """(scheme, host, port) of ``tcp://HOST:PORT`` / ``tls://HOST:PORT`` / ``HOST:PORT`` (tcp,
    as Dask reads it); IPv6 as ``[::1]``."""
    where = f"--scheduler {address!r}"
    if not isinstance(address, str) or not address.strip():
        raise InputError(f"{where}: must be {_FORM}")
    text = address.strip()
    scheme, sep, rest = text.partition("://")
    if not sep:  # dask.distributed reads HOST:PORT as tcp://HOST:PORT
        scheme, rest = "tcp", text
    if scheme not in SCHEMES:
        raise InputError(f"{where}: protocol {scheme!r} is not one of {', '.join(SCHEMES)}")
    rest = rest.rstrip("/")
    if rest.startswith("["):
        host, bracket, port_text = rest[1:].partition("]")
        if not bracket or not port_text.startswith(":"):
            raise InputError(f"{where}: must be {_FORM}")
        port_text = port_text[1:]
        try:
            ipaddress.IPv6Address(host)
        except ValueError:
            raise InputError(f"{where}: {host!r} is not an IPv6 address") from None
    else:
        host, colon, port_text = rest.rpartition(":")
        if not colon:
            raise InputError(f"{where}: no port; must be {_FORM}")
        if not _HOSTNAME.match(host):
            raise InputError(f"{where}: {host!r} is not a host name or IP address")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise InputError(f"{where}: port {port_text!r} is not a number in 1..65535")
    return scheme, host, int(port_text)


def check_scheduler(address: object, timeout_s: float = PROBE_TIMEOUT_S) -> str:
    """The address, stripped, if its form is right and its port accepts a TCP connection.

    Raises
    ------
    InputError
        A malformed address, a host that does not resolve, or nothing listening there within
        ``timeout_s`` (one line each).
    """
    scheme, host, port = parse_scheduler(address)
    where = f"--scheduler {address}"
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        raise InputError(
            f"{where}: cannot connect: host {host!r} does not resolve ({exc})"
        ) from None
    reasons = []
    for family, kind, proto, _, sockaddr in infos:
        try:
            with socket.socket(family, kind, proto) as sock:
                sock.settimeout(timeout_s)
                sock.connect(sockaddr)
                if scheme == "tls" or _dask_greeting(sock.recv(64)):
                    return str(address).strip()
                reasons.append("something listens there, but it is not a Dask scheduler")
        except TimeoutError:
            reasons.append(f"no Dask handshake within {timeout_s:g} s")
        except OSError as exc:
            reasons.append(exc.strerror or str(exc))
    raise InputError(
        f"{where}: cannot connect: no Dask scheduler answers at {host}:{port} "
        f"({'; '.join(dict.fromkeys(reasons))})"
    )


def _dask_greeting(data: bytes) -> bool:
    """A dask.distributed TCP server speaks first: a frame count (little-endian u64, small)
    followed by frame lengths and its handshake (measured with distributed 2024-2025)."""
    return len(data) >= 8 and 0 < int.from_bytes(data[:8], "little") < 1024
