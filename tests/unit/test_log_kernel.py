"""The compiled run-log reader (coordland/log/_logread.c) against the Python reader beside it.

The story (issue 11, target 3): the metrics read of one tuning evaluation's log cost 13 % of
its flight (target <= 10 %); most of it was the Python record walk over every message of every
chunk and orjson building a dict per state row. The kernel walks the chunks' records and parses
the state and command payloads straight into float64 columns, for exactly the shape the writer
emits, and hands everything else back to the Python code; it also computes the CRCs (zlib's
CRC-32, folded with carry-less multiplication). The tables must stay what the Python
reader makes, bit for bit, on every kind of log: these tests compare the two (the
``readers_agree`` fixture, tests/conftest.py) on hand-made odd payloads, out-of-order, partial,
cut-short and damaged logs, and check the number parser against CPython's ``float`` on random
and hand-picked numbers. The real logs of every controller: tests/sim/test_acceptance.py and
tests/sim/test_log_kernel_real.py.
"""

from __future__ import annotations

import platform
import random
import struct
import warnings
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer

from coordland.controllers import compiled
from coordland.log import _pow5_gen, reader
from coordland.log.fields import COMMAND_FIELDS, STATE_FIELDS
from coordland.log.writer import RunLogWriter

pytestmark = pytest.mark.unit

Agree = Callable[..., Any]
X_KEY = (b'{"x":',)


def parse_floats(texts: list[bytes]) -> np.ndarray | None:
    """Each text as the one number of a ``{"x":...}`` payload, through the kernel."""
    kernel = reader._kernel_module
    assert kernel is not None
    parsed = kernel.parse_table([b'{"x":' + t + b"}" for t in texts], X_KEY, "f")
    return None if parsed is None else np.frombuffer(parsed[0], dtype=np.float64)


def assert_floats_exact(texts: list[bytes]) -> None:
    got = parse_floats(texts)
    assert got is not None
    want = np.array([float(t) for t in texts])
    bad = np.flatnonzero(got.view(np.uint64) != want.view(np.uint64))
    assert bad.size == 0, [(texts[i], got[i], want[i]) for i in bad[:5]]


def test_this_build_has_the_compiled_reader() -> None:
    assert reader._kernel_module is not None, reader._kernel_problem


def test_this_build_has_the_compiled_call_queue() -> None:
    """tests/unit/test_log_calls.py skips itself where coordland/log/_calls.c is not built; this
    fails there instead, as for the other kernels."""
    from coordland.log import background

    assert background._calls_module is not None, background._calls_problem


def test_crc32_is_zlibs() -> None:
    kernel = reader._kernel_module
    assert kernel is not None
    if platform.machine() == "x86_64" and "pclmulqdq" in Path("/proc/cpuinfo").read_text():
        assert kernel.CRC32_FOLDED == 1  # this machine folds: the fast path is the one tested
    rng = random.Random(32)
    blob = rng.randbytes(300_000)
    for n in [*range(0, 200), *rng.sample(range(200, len(blob)), 100), len(blob)]:
        start = rng.randrange(0, 17)
        data = memoryview(blob)[start : start + n]
        value = rng.randrange(2**32) if n % 2 else 0
        assert kernel.crc32(data, value) == zlib.crc32(data, value), (start, n, value)
    assert kernel.crc32(b"") == 0 and kernel.crc32(b"", 7) == 7
    assert reader._crc32(blob) == zlib.crc32(blob)


def test_the_writer_folds_its_chunk_crcs_with_the_readers_kernel() -> None:
    """coordland/log/mcap_append.py's chunk CRC is this kernel's crc32 (zlib's value, above)
    where it folds, loaded at the reader's kernel version."""
    from coordland.log import mcap_append

    assert mcap_append.LOGREAD_KERNEL_VERSION == reader.KERNEL_VERSION
    kernel = reader._kernel_module
    assert kernel is not None
    assert mcap_append._crc32 is (kernel.crc32 if kernel.CRC32_FOLDED else zlib.crc32)
    blob = random.Random(5).randbytes(1 << 20)
    assert mcap_append._crc32(blob) == zlib.crc32(blob)


def test_the_shipped_powers_of_five_are_the_generators() -> None:
    shipped = (Path(reader.__file__).parent / "_pow5.h").read_text()
    assert shipped == _pow5_gen.header()
    for q in (-342, -28, -27, -1, 0, 1, 27, 55, 308):  # the table's definition, spot-checked
        value = _pow5_gen.pow5_128(q)
        assert 1 << 127 <= value < 1 << 128
        if 0 <= q <= 55:  # 5**q exactly, shifted
            assert value == 5**q << (128 - (5**q).bit_length())


def test_numbers_parse_exactly_as_python_float() -> None:
    rng = np.random.default_rng(20261216)
    n = 40_000
    bits = rng.integers(0, 2**64, n, dtype=np.uint64)  # every exponent, subnormals included
    doubles = bits.view(np.float64)
    assert_floats_exact([repr(float(x)).encode() for x in doubles[np.isfinite(doubles)]])
    scaled = rng.normal(0.0, 1.0, n) * 10.0 ** rng.integers(-9, 7, n)  # the logs' range
    assert_floats_exact([repr(float(x)).encode() for x in scaled])
    texts = []  # 1 to 19 digits, any exponent of the table and beyond
    for w, digits, e in zip(
        rng.integers(1, 10**19, n, dtype=np.uint64).tolist(),
        rng.integers(1, 20, n).tolist(),
        rng.integers(-370, 330, n).tolist(),
        strict=True,
    ):
        text = f"{str(w)[:digits]}e{e}"
        if abs(float(text)) != float("inf"):
            texts.append(text.encode())
    assert_floats_exact(texts)
    halfway = []  # exactly between two doubles: ties go to even
    for _ in range(5000):
        m, e2 = int(rng.integers(2**52, 2**53)), int(rng.integers(53, 63))
        halfway.append(str((2 * m + 1) << (e2 - 53)).encode())
    assert_floats_exact(halfway)


@pytest.mark.parametrize(
    "text",
    [
        "0", "-0", "0.0", "-0.0", "3", "-3", "1E5", "1e+5", "1e-5", "0.1e+2", "0e0",
        "9007199254740993", "9007199254740995", "9999999999999999999", "1e-400", "-1e-400",
        "4.9e-324", "5e-324", "2.4703282292062327e-324", "2.4703282292062328e-324",
        "2.2250738585072011e-308", "2.2250738585072014e-308", "1.7976931348623157e308",
        "1.7976931348623158e308", "0.000001", "123456789012345678e-10", "0e99999999",
        "1.0000000000000002", "0.30000000000000004", "6.02214076e23", "1e22", "1e23",
    ],
)  # fmt: skip
def test_hand_picked_numbers(text: str) -> None:
    assert_floats_exact([text.encode()])


@pytest.mark.parametrize(
    "text",
    [
        "01", "1.", ".5", "+1", "-", "1e", "1e+", "--1", "NaN", "Infinity", "-Infinity", "1e400",
        "-1e400", "1.7976931348623159e308", "12345678901234567890", "1.2345678901234567890",
        "0x10", "1_0", " 1", "1 ", "true", '"1"', "null1", "",
    ],
)  # fmt: skip
def test_what_the_number_parser_leaves_to_orjson(text: str) -> None:
    """Not a JSON number it takes: the whole channel goes to the Python reader."""
    assert parse_floats([b"1.5", text.encode()]) is None


def test_parse_table_layout_and_kinds() -> None:
    kernel = reader._kernel_module
    assert kernel is not None
    keys = (b'{"a":', b',"b":', b',"s":', b',"c":')
    blobs = [b'{"a":1.5,"b":true,"s":"x,y","c":null}', b'{"a":-2,"b":false,"s":"","c":7e-3}']
    parsed = kernel.parse_table(blobs, keys, "fbsf")
    assert parsed is not None
    columns, strings = parsed
    got = np.frombuffer(columns, dtype=np.float64).reshape(3, 2)
    assert got[0].tolist() == [1.5, -2.0] and got[1].tolist() == [1.0, 0.0]
    assert np.isnan(got[2, 0]) and got[2, 1] == 7e-3
    assert strings == [["x,y", ""]]
    assert kernel.parse_table([], keys, "fbsf") == (bytearray(), [[]])
    for odd in (
        b'{"a":1,"b":1,"s":"","c":1}',  # a number where a bool is due
        b'{"a":true,"b":true,"s":"","c":1}',  # a bool where a number is due
        b'{"a":null,"b":null,"s":"","c":1}',  # null where a bool is due
        b'{"a":1,"b":true,"s":"\\u00e9","c":1}',  # an escape: orjson decodes it
        b'{"a":1,"b":true,"s":"\xff","c":1}',  # not UTF-8
        b'{"a":1,"b":true,"s":1,"c":1}',
        b'{"a":1,"b":true,"s":"","c":1} ',
        b'{"a":1,"b":true,"s":"","c":1}}',
        b'{"a":1,"b":true,"s":"","c":1',
        b'{"a":1,"b":true,"s":"","c":1,"d":2}',
        b'{"b":true,"a":1,"s":"","c":1}',
        b'{"a": 1,"b":true,"s":"","c":1}',
        b"",
    ):
        assert kernel.parse_table([blobs[0], odd], keys, "fbsf") is None, odd
    with pytest.raises(ValueError, match="one kind per key"):
        kernel.parse_table(blobs, keys, "fbs")
    with pytest.raises(ValueError, match="kinds are"):
        kernel.parse_table(blobs, keys, "fbxf")


def _state_text(t_s: float, k: int, special: dict[str, str] | None = None) -> bytes:
    parts = []
    for i, (name, kind) in enumerate(STATE_FIELDS.items()):
        if special and name in special:
            value = special[name]
        elif kind is bool:
            value = "true" if (k + i) % 3 == 0 else "false"
        else:
            value = repr(t_s if name == "t_s" else (k - 50) / 7.0 * 10.0 ** (i % 9 - 4))
        parts.append(f'"{name}":{value}')
    return ("{" + ",".join(parts) + "}").encode()


def _plain_log(
    path: Path,
    payloads: list[tuple[int, bytes]],
    *,
    compression: CompressionType = CompressionType.ZSTD,
    chunk_size: int = 4096,
    command: bool = False,
) -> Path:
    """A log with a `run` record and /a1/state (or /a1/command): the given (log time, payload)."""
    with path.open("wb") as f:
        writer = Writer(f, compression=compression, chunk_size=chunk_size)
        writer.start()
        writer.add_metadata("run", {"vehicles": "a1", "epoch_ns": "0"})
        schema = writer.register_schema("coordland.State", "jsonschema", b"{}")
        topic = "/a1/command" if command else "/a1/state"
        channel = writer.register_channel(topic, "json", schema)
        for t_ns, payload in payloads:
            writer.add_message(channel, t_ns, payload, t_ns)
        writer.finish()
    return path


ODD_STATE_VALUES = [
    {"h_agl_ft": "null"}, {"h_agl_ft": "3"}, {"h_agl_ft": "-0"}, {"h_agl_ft": "1E-7"},
    {"h_agl_ft": "1e400"}, {"h_agl_ft": "1e-400"}, {"h_agl_ft": "12345678901234567890123"},
    {"h_agl_ft": "4.9e-324"}, {"h_agl_ft": "true"}, {"h_agl_ft": '"12"'}, {"h_agl_ft": "01"},
    {"h_agl_ft": "NaN"}, {"h_agl_ft": " 2.5"}, {"wow": "null"}, {"wow": "1"}, {"wow": '"yes"'},
    {"flare": "0"},
]  # fmt: skip


@pytest.mark.parametrize("special", ODD_STATE_VALUES, ids=lambda s: f"{s}")
def test_odd_state_values_read_as_the_python_reader_does(
    tmp_path: Path, readers_agree: Agree, special: dict[str, str]
) -> None:
    payloads = [(k * 25_000_000, _state_text(k / 40.0, k, special if k == 7 else None))
                for k in range(40)]  # fmt: skip
    readers_agree(_plain_log(tmp_path / "odd.mcap", payloads))


@pytest.mark.parametrize(
    "odd",
    [
        b'{"t_s": 0.175}',
        b"[0.175]",
        b"",
        b"not json",
        _state_text(0.175, 7).replace(b'"wow"', b'"w\\u006fw"'),  # the same key, escaped
        _state_text(0.175, 7).replace(b',"flare":false', b"").replace(b',"flare":true', b""),
        _state_text(0.175, 7)[:-1] + b',"extra":1}',
        _state_text(0.175, 7).replace(b",", b", "),
        _state_text(0.175, 7) + b"\n",
    ],
)
def test_odd_state_payloads_read_as_the_python_reader_does(
    tmp_path: Path, readers_agree: Agree, odd: bytes
) -> None:
    payloads = [(k * 25_000_000, odd if k == 7 else _state_text(k / 40.0, k)) for k in range(40)]
    readers_agree(_plain_log(tmp_path / "odd.mcap", payloads))


@pytest.mark.parametrize("limits", ["", "elevator_max,tvc_rate", "\\u00e9", "é", '\\"q\\"', "\t"])
def test_command_strings_read_as_the_python_reader_does(
    tmp_path: Path, readers_agree: Agree, limits: str
) -> None:
    rows = []
    for k in range(30):
        text = limits if k == 3 else ("" if k % 2 else "tvc_rate")
        rows.append((k * 25_000_000, (
            f'{{"t_s":{k / 40.0!r},"baseline":{"true" if k % 5 == 0 else "false"},'
            f'"elevator_req_deg":{k / 3.0!r},"tvc_req_deg":-0.0,"elevator_cmd_deg":1e-300,'
            f'"tvc_cmd_deg":null,"v_demand":{k}e-3,"v_achieved":2.5,"active_limits":"{text}"}}'
        ).encode()))  # fmt: skip
    run = readers_agree(_plain_log(tmp_path / "cmd.mcap", rows, command=True))
    if limits == "\t":  # a raw control character: invalid JSON, the same one-line error
        assert isinstance(run, str) and "invalid JSON" in run
    else:
        assert not isinstance(run, str) and list(run.command["a1"]) == list(COMMAND_FIELDS)


@pytest.mark.parametrize(
    "compression", [CompressionType.ZSTD, CompressionType.LZ4, CompressionType.NONE]
)
def test_out_of_order_messages_sort_the_same(
    tmp_path: Path, readers_agree: Agree, compression: CompressionType
) -> None:
    order = list(range(60))
    random.Random(5).shuffle(order)
    payloads = [(k // 2 * 25_000_000, _state_text(k / 40.0, k)) for k in order]  # ties kept
    run = readers_agree(_plain_log(tmp_path / "shuffled.mcap", payloads, compression=compression))
    assert not isinstance(run, str) and len(run.state["a1"]) == 60


def _writer_log(path: Path) -> Path:
    rng = random.Random(11)
    with RunLogWriter(path, vehicles=("a1", "a2"), metadata={"controller": "t"},
                      flush_interval_s=0.5) as log:  # fmt: skip
        log.event(0.0, "INFO", "start", None)
        for k in range(120):
            t_s = k / 40.0
            for v in ("a1", "a2"):
                row = [t_s if n == "t_s" else (rng.random() < 0.5 if kind is bool else
                       rng.uniform(-1e4, 1e4) * 10.0 ** rng.randint(-12, 3))
                       for n, kind in STATE_FIELDS.items()]  # fmt: skip
                log.state(v, t_s, row)
                log.command(v, t_s, (t_s, k % 2 == 0, rng.random(), -0.0, 0.0, 1.0,
                                     float("nan"), rng.random(), "tvc_rate" if k % 3 else ""))  # fmt: skip
                log.message(f"/{v}/controller", t_s, {"t_s": t_s, "u": rng.random()},
                            "test.Telemetry", {"type": "object", "properties": {}})  # fmt: skip
                log.fix(v, t_s, 52.0 + k * 1e-5, 4.1, 100.0)
        log.touchdown("a2", 2.5, (2.5, 3.5, 250.0, 1.25, 130.0, 6.0, 1.3))
        log.event(2.9, "INFO", "end: landed", "a2")
    return path


def test_writer_logs_cut_short_and_damaged_read_as_the_python_reader_does(
    tmp_path: Path, readers_agree: Agree
) -> None:
    log = _writer_log(tmp_path / "run.mcap")
    for commands in (True, False):
        run = readers_agree(log, commands=commands)
        assert not isinstance(run, str) and len(run.state["a1"]) == 120
    blob = log.read_bytes()
    rng = random.Random(20261216)
    bad = tmp_path / "bad.mcap"
    for cut in sorted(rng.sample(range(8, len(blob)), 25)):  # a killed writer's .partial
        bad.write_bytes(blob[:cut])
        readers_agree(bad)
        readers_agree(bad, allow_partial=True)
    for _ in range(40):  # a flipped bit anywhere
        damaged = bytearray(blob)
        damaged[rng.randrange(len(blob))] ^= 1 << rng.randrange(8)
        bad.write_bytes(bytes(damaged))
        readers_agree(bad, allow_partial=True)


def test_the_walk_collects_what_the_python_walk_does(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The scan itself (every channel's log times and payload bytes, the damage found) is the
    same with and without the kernel, for damaged files too: the kernel stops at every record
    it does not take and the Python walk goes on from there."""
    log = _writer_log(tmp_path / "run.mcap")
    blob = log.read_bytes()
    rng = random.Random(7)
    variants = [blob]
    for _ in range(30):
        damaged = bytearray(blob)
        damaged[rng.randrange(len(blob))] ^= 1 << rng.randrange(8)
        variants.append(bytes(damaged))
    for data in variants:
        for wanted in (None, reader.RunTopics(True), ["/a1/controller"]):
            fast = reader._scan(data, wanted)
            with monkeypatch.context() as m:
                m.setattr(reader, "_kernel_module", None)
                m.setattr(compiled, "_warned", {"run-log reader"})
                slow = reader._scan(data, wanted)
            assert fast.times == slow.times and fast.data == slow.data
            assert set(fast.channels) == set(slow.channels)
            assert (fast.damage, fast.footer, fast.truncated) == (
                slow.damage,
                slow.footer,
                slow.truncated,
            )


def test_walk_arguments_and_stops() -> None:
    kernel = reader._kernel_module
    assert kernel is not None
    head = struct.Struct("<BQHIQQ")

    def message(channel: int, t_ns: int, payload: bytes) -> bytes:
        return head.pack(0x05, 22 + len(payload), channel, 0, t_ns, t_ns) + payload

    data = message(1, 5, b"ab") + message(2, 6, b"c") + message(3, 7, b"d") + b"\x07" + bytes(8)
    times: dict[int, list[int]] = {1: []}
    blobs: dict[int, list[bytes]] = {1: []}
    stop = kernel.walk(data, 0, {1}, {1: None, 2: None}, times, blobs)
    assert (times, blobs) == ({1: [5]}, {1: [b"ab"]})
    assert stop == 2 * 9 + 2 * 22 + 3  # channel 3 is not defined: the Python walk keeps it
    assert kernel.walk(data, stop, {1}, {1: None, 2: None, 3: None}, times, blobs) == len(data) - 9
    assert kernel.walk(data[:-3], len(data) - 9, set(), {}, {}, {}) == len(data) - 9  # cut short
    assert kernel.walk(b"", 0, set(), {}, {}, {}) == 0
    with pytest.raises(TypeError):
        kernel.walk(data, 0, [1], {}, times, blobs)


def test_without_the_kernel_one_warning_and_the_same_tables(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, readers_agree: Agree
) -> None:
    log = _writer_log(tmp_path / "run.mcap")
    monkeypatch.setattr(reader, "_kernel_module", None)
    monkeypatch.setattr(reader, "_kernel_problem", "not built (test)")
    monkeypatch.setattr(compiled, "_warned", set())
    with pytest.warns(RuntimeWarning, match="compiled run-log reader is not built") as record:
        reader.read_run(log)
        reader.read_run(log)
    assert len([w for w in record if "run-log reader" in str(w.message)]) == 1
    assert "the Python reader runs instead" in str(record[0].message)
    monkeypatch.undo()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        readers_agree(log)
