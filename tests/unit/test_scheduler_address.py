"""A bad Dask scheduler address: one line, exit status 2, quickly, before anything is written.

The story (issue 12, class 7): ``coordland mc --scheduler garbage`` hung for 10 s and printed a
traceback. Now the address is parsed (protocol, host, port) and probed before the output folder
is made: nothing listening, a host that does not resolve, or a port that accepts the connection
but does not speak Dask's handshake (in this sandbox a proxy accepts every TCP connection) is
one line, well inside ``PROBE_TIMEOUT_S``.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from coordland.cli import main
from coordland.errors import InputError
from coordland.scheduler import PROBE_TIMEOUT_S, check_scheduler, parse_scheduler

pytestmark = pytest.mark.unit

MALFORMED = [
    ("garbage", "no port"),
    ("tcp:/127.0.0.1:8786", "not a host name"),
    ("127.0.0.1", "no port"),
    ("", "must be an address"),
    ("   ", "must be an address"),
    ("http://127.0.0.1:8786", "protocol 'http'"),
    ("ucx://127.0.0.1:8786", "protocol 'ucx'"),
    ("tcp://", "no port"),
    ("tcp://127.0.0.1", "no port"),
    ("tcp://:8786", "not a host name"),
    ("tcp://127.0.0.1:", "port ''"),
    ("tcp://127.0.0.1:0", "port '0'"),
    ("tcp://127.0.0.1:65536", "port '65536'"),
    ("tcp://127.0.0.1:-1", "port '-1'"),
    ("tcp://127.0.0.1:87a6", "port '87a6'"),
    ("tcp://host name:8786", "not a host name"),
    ("tcp://bad_host!:8786", "not a host name"),
    ("tcp://[::1:8786", "must be an address"),
    ("tcp://[nothex]:8786", "not an IPv6 address"),
    ("tcp://a..b:8786", "not a host name"),
]


@pytest.mark.parametrize(("address", "words"), MALFORMED)
def test_malformed_addresses(address: str, words: str) -> None:
    with pytest.raises(InputError, match="--scheduler") as info:
        check_scheduler(address)
    assert words in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("address", "parsed"),
    [
        ("tcp://127.0.0.1:8786", ("tcp", "127.0.0.1", 8786)),
        ("tls://sched.example.org:8786/", ("tls", "sched.example.org", 8786)),
        ("tcp://[::1]:8786", ("tcp", "::1", 8786)),
        ("  tcp://localhost:1  ", ("tcp", "localhost", 1)),
        ("127.0.0.1:8786", ("tcp", "127.0.0.1", 8786)),  # Dask's default protocol
    ],
)
def test_well_formed_addresses_parse(address: str, parsed: tuple[str, str, int]) -> None:
    assert parse_scheduler(address) == parsed


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture()
def server() -> Iterator[tuple[socket.socket, list[bytes]]]:
    """A local TCP server; the test sets what it says on accept (nothing: a silent port)."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(4)
    greeting: list[bytes] = []
    conns: list[socket.socket] = []

    def serve() -> None:
        while True:
            try:
                conn, _ = sock.accept()
            except OSError:
                return
            conns.append(conn)
            if greeting:
                conn.sendall(greeting[0])

    threading.Thread(target=serve, daemon=True).start()
    yield sock, greeting
    sock.close()
    for c in conns:
        c.close()


def test_nothing_listening_is_refused_at_once() -> None:
    started = time.monotonic()
    with pytest.raises(InputError, match="cannot connect.*refused"):
        check_scheduler(f"tcp://127.0.0.1:{_free_port()}")
    assert time.monotonic() - started < 1.0


def test_unresolvable_host() -> None:
    with pytest.raises(InputError, match="does not resolve"):
        check_scheduler("tcp://no-such-host.invalid:8786")


def test_a_silent_port_is_not_a_scheduler(server: tuple[socket.socket, list[bytes]]) -> None:
    port = server[0].getsockname()[1]
    started = time.monotonic()
    with pytest.raises(InputError, match="no Dask handshake within 0.5 s"):
        check_scheduler(f"tcp://127.0.0.1:{port}", timeout_s=0.5)
    assert time.monotonic() - started < 2.0


def test_a_port_speaking_something_else(server: tuple[socket.socket, list[bytes]]) -> None:
    sock, greeting = server
    greeting.append(b"HTTP/1.0 400 Bad Request\r\n\r\n")
    with pytest.raises(InputError, match="not a Dask scheduler"):
        check_scheduler(f"tcp://127.0.0.1:{sock.getsockname()[1]}", timeout_s=1.0)


def test_a_dask_greeting_passes(server: tuple[socket.socket, list[bytes]]) -> None:
    """The bytes a distributed scheduler sends on accept (frame count 1, recorded): accepted."""
    sock, greeting = server
    greeting.append(bytes.fromhex("3a00000000000000010000000000000000") + b"compression")
    address = f"tcp://127.0.0.1:{sock.getsockname()[1]}"
    assert check_scheduler(address, timeout_s=1.0) == address


@pytest.mark.parametrize("command", ["mc", "tune"])
@pytest.mark.parametrize(
    "address", ["garbage", "tcp://127.0.0.1:0", "tcp://no-such-host.invalid:1", "FREE", "SILENT"]
)
def test_cli_refuses_before_writing(
    command: str,
    address: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    server: tuple[socket.socket, list[bytes]],
) -> None:
    if address == "FREE":
        address = f"tcp://127.0.0.1:{_free_port()}"
    elif address == "SILENT":
        address = f"tcp://127.0.0.1:{server[0].getsockname()[1]}"
    out = tmp_path / "out"
    argv = {
        "mc": ["mc", "--runs", "2", "--out", str(out), "--scheduler", address],
        "tune": ["tune", "--controller", "smc", "--out", str(out), "--scheduler", address],
    }[command]
    started = time.monotonic()
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--scheduler" in lines[0] and "Traceback" not in err, err
    assert not out.exists()  # nothing written
    assert time.monotonic() - started < PROBE_TIMEOUT_S + 2.0
