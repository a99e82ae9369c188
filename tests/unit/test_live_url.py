"""The URL `run --live` and `mc --live` print for the address they listen on.

The story: `--live-host 0.0.0.0` (every interface, docs/live.md) printed
`ws://0.0.0.0:9000`, an address a viewer cannot connect to; the URL shown for a wildcard
address is now the loopback one of its family (the server still listens everywhere)."""

from __future__ import annotations

import pytest

from coordland.live.options import LiveOptions, connect_url

pytestmark = pytest.mark.unit


@pytest.mark.parametrize(
    ("host", "url"),
    [
        ("127.0.0.1", "ws://127.0.0.1:9000"),
        ("0.0.0.0", "ws://127.0.0.1:9000"),
        ("::", "ws://[::1]:9000"),
        ("::1", "ws://[::1]:9000"),
        ("192.168.1.20", "ws://192.168.1.20:9000"),
        ("localhost", "ws://localhost:9000"),
    ],
)
def test_the_printed_url_is_one_a_viewer_can_connect_to(host: str, url: str) -> None:
    assert connect_url(host, 9000) == url
    assert LiveOptions(host=host, port=9000).url == url
