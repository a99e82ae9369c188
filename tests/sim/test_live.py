"""The live view (`run --live`): real WebSocket clients of both Foxglove subprotocols at once.

The story: foxglove-sdk 0.30's server negotiates only `foxglove.sdk.v1`; a client offering only
`foxglove.websocket.v1` (Foxglove Studio 1.48, Lichtblick) got HTTP 400. Both must connect to
the same address, see the log's channels, subscribe to /a1/state and receive its messages,
while the log stays byte-identical to a run without the live view.
"""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import InvalidStatus

from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.errors import InputError
from coordland.live.options import LiveOptions
from coordland.live.server import LiveServer
from coordland.log.fields import STATE_FIELDS
from coordland.paths import REPO_ROOT
from coordland.runner import RunOptions, run_scenario
from coordland.scenario import Scenario, load_scenario, resolve_scenario_path

pytestmark = pytest.mark.sim

DURATION_S = 12.0
FACTOR = 6.0  # 12 simulated seconds in about 2 s of wall time


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    scripts = REPO_ROOT / "scripts"
    return load_scenario(resolve_scenario_path(None, scripts), scripts)


def _fly(scenario: Scenario, path: Path, live: LiveOptions | None) -> None:
    make = controller_factory("baseline", ControllerOptions())
    run_scenario(scenario, make, "baseline", RunOptions(path, duration_s=DURATION_S, live=live))


async def _connect(port: int, subprotocol: str) -> ClientConnection:
    deadline = time.monotonic() + 60.0
    while True:
        try:
            return await connect(
                f"ws://127.0.0.1:{port}",
                subprotocols=[subprotocol],
                max_size=None,  # type: ignore[list-item]
            )
        except OSError:  # not listening yet: the vehicles are still loading and trimming
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.05)


async def _watch_a1_state(port: int, subprotocol: str, wanted: int) -> dict[str, object]:
    """Connect, read serverInfo and advertise, subscribe to /a1/state, collect messages."""
    ws = await _connect(port, subprotocol)
    seen: dict[str, object] = {"subprotocol": ws.subprotocol, "ops": [], "states": []}
    channels: dict[str, dict[str, object]] = {}
    sub_id = 41
    subscribed = False
    async with ws:
        async for frame in ws:
            if isinstance(frame, str):
                msg = json.loads(frame)
                seen["ops"].append(msg["op"])  # type: ignore[attr-defined]
                if msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
                if "/a1/state" in channels and not subscribed:
                    seen["a1_channel"] = channels["/a1/state"]
                    request = {"id": sub_id, "channelId": channels["/a1/state"]["id"]}
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [request]}))
                    subscribed = True
            elif frame[0] == 0x01:  # Message Data: opcode, subscription id, log time, payload
                _, sub, log_time_ns = struct.unpack_from("<BIQ", frame)
                assert sub == sub_id
                seen["states"].append((log_time_ns, json.loads(frame[13:])))  # type: ignore[attr-defined]
                if len(seen["states"]) >= wanted:  # type: ignore[arg-type]
                    break
    seen["topics"] = sorted(channels)
    return seen


def test_both_subprotocols_receive_a1_state_and_the_log_is_unchanged(
    scenario: Scenario, tmp_path: Path
) -> None:
    port = _free_port()
    live_path = tmp_path / "live.mcap"
    flight = threading.Thread(
        target=_fly, args=(scenario, live_path, LiveOptions(port=port, realtime_factor=FACTOR))
    )
    start = time.monotonic()
    flight.start()

    async def both() -> list[dict[str, object]]:
        return list(
            await asyncio.gather(
                _watch_a1_state(port, "foxglove.sdk.v1", 25),
                _watch_a1_state(port, "foxglove.websocket.v1", 25),
            )
        )

    try:
        sdk, legacy = asyncio.run(asyncio.wait_for(both(), timeout=120))
    finally:
        flight.join(timeout=120)
    wall_s = time.monotonic() - start

    plain_path = tmp_path / "plain.mcap"
    _fly(scenario, plain_path, None)

    with plain_path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    log_topics = {c.topic for c in summary.channels.values()}
    for seen, proto in ((sdk, "foxglove.sdk.v1"), (legacy, "foxglove.websocket.v1")):
        assert seen["subprotocol"] == proto
        assert seen["ops"][:2] == ["serverInfo", "advertise"]  # type: ignore[index]
        channel = seen["a1_channel"]
        assert channel["encoding"] == "json"  # type: ignore[index]
        assert channel["schemaEncoding"] == "jsonschema"  # type: ignore[index]
        states = seen["states"]
        assert len(states) == 25  # type: ignore[arg-type]
        times = [ns for ns, _ in states]  # type: ignore[union-attr]
        assert times == sorted(times)
        assert all(set(STATE_FIELDS) == set(s) for _, s in states)  # type: ignore[union-attr]
        # the same channels as the log, so the shipped layout works live
        assert log_topics == set(seen["topics"])  # type: ignore[arg-type]
    # paced: 12 simulated seconds at 6x take at least 2 s
    assert wall_s >= DURATION_S / FACTOR
    assert live_path.read_bytes() == plain_path.read_bytes()


def test_a_client_without_a_foxglove_subprotocol_is_refused() -> None:
    async def attempt(port: int) -> int:
        try:
            await connect(f"ws://127.0.0.1:{port}", subprotocols=["chat.v2"])  # type: ignore[list-item]
        except InvalidStatus as exc:
            return int(exc.response.status_code)
        return 101

    with LiveServer(LiveOptions(port=0)) as server:
        assert asyncio.run(attempt(server.port)) == 400


def test_a_port_in_use_is_one_input_error() -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(InputError, match=f"--live-port {port}: cannot listen there"):
            LiveServer(LiveOptions(port=port)).start()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"port": 70000}, "--live-port"), ({"realtime_factor": 0.0}, "--realtime-factor")],
)
def test_bad_live_options(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(InputError, match=message):
        LiveOptions(**kwargs)  # type: ignore[arg-type]


def test_tune_chooses_one_evaluation_to_serve() -> None:
    """`tune --live --live-eval K` serves exactly the K-th evaluation it flies."""
    from coordland.tuning.problem import Dispatcher

    live = LiveOptions(port=0)
    dispatcher = Dispatcher.__new__(Dispatcher)
    dispatcher.live, dispatcher.flown = (live, 2), 0
    served = [dispatcher._live_for_next() for _ in range(5)]
    assert served == [None, None, live, None, None]


# --- mc and tune: one chosen run, served by the batch child that flies it -------------------
# The story: `mc --live` was lost when `mc` became the campaign runner (every run flies in its
# own child process, whose output goes to a file), so a campaign could not be watched at all.

CAMPAIGN = """[campaign]
scenario = "three_ship"
controllers = ["baseline"]
runs = 2
seed = 5
duration_s = 12.0

[dispersions]
wind_kts = { uniform = [0.0, 15.0] }
wind_from_deg = { uniform = [0.0, 360.0] }
"""


def _log_states(path: Path, topic: str = "/a1/state") -> list[tuple[int, dict[str, object]]]:
    with path.open("rb") as f:
        return [
            (m.log_time, json.loads(m.data))
            for _, c, m in make_reader(f).iter_messages(topics=[topic])
        ]


def _watch_in_thread(
    port: int, subprotocols: tuple[str, ...], wanted: int
) -> tuple[threading.Thread, list[dict[str, object]]]:
    seen: list[dict[str, object]] = []

    def watch() -> None:
        async def all_of_them() -> list[dict[str, object]]:
            return list(
                await asyncio.gather(*(_watch_a1_state(port, p, wanted) for p in subprotocols))
            )

        seen.extend(asyncio.run(asyncio.wait_for(all_of_them(), timeout=300)))

    thread = threading.Thread(target=watch)
    thread.start()
    return thread, seen


def test_mc_serves_the_chosen_run_and_its_log_is_unchanged(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from coordland.cli import main

    campaign = tmp_path / "c.toml"
    campaign.write_text(CAMPAIGN)
    port = _free_port()
    thread, seen = _watch_in_thread(port, ("foxglove.sdk.v1", "foxglove.websocket.v1"), 20)
    watched = tmp_path / "watched"
    code = main([
        "mc", "--campaign", str(campaign), "--out", str(watched), "--quiet", "--live",
        "--live-run", "1", "--live-port", str(port), "--realtime-factor", str(FACTOR),
    ])  # fmt: skip
    thread.join(timeout=300)
    assert code == 0
    assert f"live view: run 1 (baseline) at ws://127.0.0.1:{port}" in capsys.readouterr().err
    assert [s["subprotocol"] for s in seen] == ["foxglove.sdk.v1", "foxglove.websocket.v1"]
    run1 = _log_states(watched / "runs" / "baseline" / "mc_0001.mcap")
    run0 = _log_states(watched / "runs" / "baseline" / "mc_0000.mcap")
    for client in seen:
        # 20 consecutive messages of run 1 exactly as logged (from wherever the client joined),
        # not run 0's (other draws)
        states = client["states"]
        assert states[0] in run1  # type: ignore[index]
        start = run1.index(states[0])  # type: ignore[index]
        assert states == run1[start : start + 20]
        # not run 0's: the window as a whole (a client that joins at t = 0 sees a first state
        # the two runs share, since only the wind differs; checking that one message alone
        # failed now and then on a loaded machine)
        assert all(states != run0[j : j + 20] for j in range(len(run0)))
    unwatched = tmp_path / "unwatched"
    assert main(["mc", "--campaign", str(campaign), "--out", str(unwatched), "--quiet"]) == 0
    for run in ("mc_0000.mcap", "mc_0001.mcap"):
        a = (watched / "runs" / "baseline" / run).read_bytes()
        assert a == (unwatched / "runs" / "baseline" / run).read_bytes(), run


def test_mc_live_options_are_checked_before_anything_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from coordland.cli import main

    campaign = tmp_path / "c.toml"
    campaign.write_text(CAMPAIGN)
    out = tmp_path / "out"
    base = ["mc", "--campaign", str(campaign), "--out", str(out), "--quiet", "--live"]
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        cases = [
            (["--live-run", "2"], "--live-run 2: the campaign has runs 0..1"),
            (["--live-controller", "smc"], "--live-controller smc: not a controller"),
            (["--realtime-factor", "0.01"], "beyond the campaign's timeout_s"),
            (["--live-port", str(port)], f"--live-port {port}: cannot listen there"),
        ]
        for extra, message in cases:
            assert main(base + extra) == 2
            err = capsys.readouterr().err
            assert err.startswith("coordland: error: ") and message in err, err
            assert err.count("\n") == 1
    assert not out.exists()


def test_tune_serves_the_chosen_evaluation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from coordland.cli import main

    port = _free_port()
    thread, seen = _watch_in_thread(port, ("foxglove.websocket.v1",), 10)
    code = main([
        "tune", "--controller", "smc", "--pop", "2", "--generations", "1", "--duration",
        str(DURATION_S), "--out", str(tmp_path / "tune"), "--quiet", "--live", "--live-eval", "1",
        "--live-port", str(port), "--realtime-factor", str(FACTOR),
    ])  # fmt: skip
    thread.join(timeout=300)
    assert code == 0
    assert f"live view: evaluation 1 at ws://127.0.0.1:{port}" in capsys.readouterr().err
    (client,) = seen
    assert client["subprotocol"] == "foxglove.websocket.v1"
    assert len(client["states"]) == 10  # type: ignore[arg-type]
    logs = {p.name for p in (tmp_path / "tune" / "logs").glob("*.mcap")}
    if "g0001_i0001.mcap" in logs:  # kept when on the front: the messages are its own
        logged = _log_states(tmp_path / "tune" / "logs" / "g0001_i0001.mcap")
        states = client["states"]
        start = logged.index(states[0])  # type: ignore[index]
        assert states == logged[start : start + 10]


def test_tune_live_options_are_checked_before_anything_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from coordland.cli import main

    out = tmp_path / "tune"
    base = ["tune", "--controller", "smc", "--out", str(out), "--quiet", "--live"]
    cases = [
        (["--realtime-factor", "0.1"], "beyond --eval-timeout 1800"),
        (["--scheduler", "tcp://127.0.0.1:1"], "--live with --scheduler"),
    ]
    for extra, message in cases:
        assert main(base + extra) == 2
        err = capsys.readouterr().err
        assert err.startswith("coordland: error: ") and message in err, err
    assert not out.exists()
