"""A faster ``add_message`` for ``mcap.writer.Writer`` (mcap 1.x), producing identical bytes.

``Writer.add_message`` costs about 9 us a message on the reference machine (a Message dataclass,
five ``struct.pack`` calls, two seeks); the run log writes ~250 messages per simulated second, so
that alone is a quarter of a JSBSim step per message. ``MessageAppender`` does the same work on the
writer's own chunk builder and statistics with one ``struct.pack`` (about 3 us). It relies on
private attributes of mcap 1.x (``Writer.__chunk_builder``, ``__statistics``, ``__chunk_size``,
``RecordBuilder._buffer``); when they are missing or of an unexpected type it falls back to the
public ``Writer.add_message``. ``tests/unit/test_log_writer.py`` checks that both paths give
byte-identical files, read back by mcap's own seeking and streaming readers.

Where ``coordland/_loop.c`` is built and the writer is a :class:`ChunkWriter`, the appends go
through its ``Appender`` instead (issue 11): it writes each Message record into a buffer of its
own and does the Python path's bookkeeping on mcap's objects (statistics, chunk times, message
indexes) once per batch, when the chunk is finished or before anything else writes into the
chunk (``MessageAppender.sync``: ChunkWriter's chunk finalisation calls it, so ``flush`` and
``finish`` do; ``RunLogWriter._register`` calls it before a channel or schema record); the same
bytes (``tests/unit/test_mcap_appender.py``). ``append_row`` is ``append`` of a
``RowEncoder``'s encoding, in the same C call there.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import orjson
import zstandard
from mcap._chunk_builder import ChunkBuilder
from mcap.opcode import Opcode
from mcap.records import Chunk, ChunkIndex, MessageIndex, Statistics
from mcap.writer import CompressionType, IndexType, Writer

from coordland.controllers import compiled

#: The run-log reader's kernel (coordland/log/_logread.c, coordland.log.reader.KERNEL_VERSION)
#: for its crc32: zlib.crc32's value folded with carry-less multiplication (about 5x zlib
#: 1.2.13's here, tests/unit/test_log_kernel.py), for the chunks' uncompressed CRC: 50 MB of
#: chunks in a full fuzzy mission. zlib.crc32 where it is not built or the CPU cannot fold.
LOGREAD_KERNEL_VERSION = 2
_logread_module, _ = compiled.load("coordland.log._logread", LOGREAD_KERNEL_VERSION)
_crc32: Callable[..., int] = (
    _logread_module.crc32
    if _logread_module is not None and _logread_module.CRC32_FOLDED
    else zlib.crc32
)

if TYPE_CHECKING:
    from collections.abc import Sequence

    from coordland.log.writer import RowEncoder

_loop_module, _loop_problem = compiled.load_loop()

#: zstd level of the run log's chunks. Level 1 against mcap's level 3 (``zstandard.compress``), on
#: a 1 MiB chunk of a real baseline mission's messages (one-off measurement, 2026-12-16, best of
#: 5): 1.61 against 3.24 ms, and a smaller chunk (ratio 5.5 against 4.6).
ZSTD_LEVEL = 1
# opcode, record length, channel id, records length (MCAP spec, "Message Index"), then the
# (log time, offset) pairs as little-endian uint64
_INDEX_HEADER = struct.Struct("<BQHI")


class ChunkWriter(Writer):
    """``mcap.writer.Writer`` whose chunks are finished by :meth:`_Writer__finalize_chunk`
    below: the same records in the same order as mcap 1.x's own, with zstd at
    :data:`ZSTD_LEVEL` through one reused compressor and each message index packed in one
    ``struct.pack`` (mcap writes it with two Python calls per message). Readers see an ordinary
    MCAP file (``tests/unit/test_log_writer.py`` reads it back with mcap's readers).

    It overrides a private method of mcap 1.x (name-mangled ``Writer.__finalize_chunk``) and
    reads its private attributes; :func:`chunk_writer_supported` says whether the installed
    mcap has them, else the run log uses the stock ``Writer``."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._zstd = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
        #: the compiled appender's sync (MessageAppender), called before a chunk is finished
        self.pending_sync: Callable[[], None] | None = None

    def _Writer__finalize_chunk(self) -> None:  # noqa: N802 - overrides mcap's private method
        if self.pending_sync is not None:  # the messages still in the compiled appender
            self.pending_sync()
        builder: ChunkBuilder | None = self._Writer__chunk_builder  # type: ignore[attr-defined]
        if not builder or builder.num_messages == 0:
            return
        stats: Statistics = self._Writer__statistics  # type: ignore[attr-defined]
        stats.chunk_count += 1
        chunk_data = builder.end()
        kind = self._Writer__compression  # type: ignore[attr-defined]
        if kind == CompressionType.ZSTD:
            compression, data = "zstd", self._zstd.compress(chunk_data)
        elif kind == CompressionType.LZ4:
            import lz4.frame  # type: ignore[import-untyped]

            compression, data = "lz4", lz4.frame.compress(chunk_data)
        else:
            compression, data = "", chunk_data
        crcs = self._Writer__enable_crcs  # type: ignore[attr-defined]
        chunk = Chunk(
            compression=compression, data=data, message_start_time=builder.message_start_time,
            message_end_time=builder.message_end_time,
            uncompressed_crc=_crc32(chunk_data) if crcs else 0,
            uncompressed_size=len(chunk_data),
        )  # fmt: skip
        flush = self._Writer__flush  # type: ignore[attr-defined]
        stream = self._Writer__stream  # type: ignore[attr-defined]
        records = self._Writer__record_builder  # type: ignore[attr-defined]
        flush()
        chunk_start = stream.tell()
        chunk.write(records)
        index = ChunkIndex(
            message_start_time=chunk.message_start_time, message_end_time=chunk.message_end_time,
            chunk_start_offset=chunk_start, chunk_length=records.count, message_index_offsets={},
            message_index_length=0, compression=chunk.compression, compressed_size=len(data),
            uncompressed_size=chunk.uncompressed_size,
        )  # fmt: skip
        flush()
        index_start = stream.tell()
        if self._Writer__index_types & IndexType.MESSAGE:  # type: ignore[attr-defined]
            buffer = records._buffer
            for channel_id, message_index in builder.message_indices.items():
                index.message_index_offsets[channel_id] = index_start + records.count
                pairs = message_index.records
                n = 16 * len(pairs)
                buffer.write(_INDEX_HEADER.pack(Opcode.MESSAGE_INDEX, 6 + n, channel_id, n))
                buffer.write(_pack_index(pairs))
        index.message_index_length = records.count
        flush()
        self._Writer__chunk_indices.append(index)  # type: ignore[attr-defined]
        builder.reset()


def _pack_index_python(pairs: list[tuple[int, int]]) -> bytes:
    """A message index's (log time, offset) pairs as little-endian uint64 (the reference of
    coordland/_loop.c's pack_index)."""
    return struct.pack(f"<{2 * len(pairs)}Q", *[x for p in pairs for x in p])


#: coordland/_loop.c's pack_index where it is built (the same bytes), else the Python form
_pack_index: Callable[[list[tuple[int, int]]], bytes] = (
    _pack_index_python if _loop_module is None else _loop_module.pack_index
)


def chunk_writer_supported() -> bool:
    """Whether the installed mcap has the private attributes :class:`ChunkWriter` uses."""
    probe = Writer(io.BytesIO())
    names = ("chunk_builder", "statistics", "compression", "enable_crcs", "flush", "stream",
             "record_builder", "index_types", "chunk_indices", "finalize_chunk")  # fmt: skip
    return all(hasattr(probe, f"_Writer__{n}") for n in names) and isinstance(
        getattr(probe._Writer__record_builder, "_buffer", None),  # type: ignore[attr-defined]
        io.BytesIO,
    )


# opcode, record length, channel id, sequence, log time, publish time (MCAP spec, "Message").
_MESSAGE_HEADER = struct.Struct("<BQHIQQ")
_MESSAGE_FIXED_LENGTH = 2 + 4 + 8 + 8


class MessageAppender:
    """Appends messages (sequence 0, publish time = log time) to a chunked ``Writer``."""

    def __init__(self, writer: Writer, *, fast: bool = True, compiled_path: bool = True) -> None:
        self._writer = writer
        self._max_log_time_ns = -1
        builder = getattr(writer, "_Writer__chunk_builder", None)
        stats = getattr(writer, "_Writer__statistics", None)
        chunk_size = getattr(writer, "_Writer__chunk_size", None)
        finalize = getattr(writer, "_Writer__maybe_finalize_chunk", None)
        record_writer = getattr(builder, "record_writer", None)
        self.fast = bool(
            fast
            and isinstance(builder, ChunkBuilder)
            and isinstance(stats, Statistics)
            and isinstance(chunk_size, int)
            and callable(finalize)
            and isinstance(getattr(record_writer, "_buffer", None), io.BytesIO)
        )
        self._builder = builder
        self._stats = stats
        self._chunk_size = chunk_size if isinstance(chunk_size, int) else 0
        self._finalize: Callable[[], None] | None = finalize if self.fast else None
        #: coordland/_loop.c's Appender, where it is built and the writer is a ChunkWriter
        #: (which syncs it before finishing a chunk); else None and the methods below run
        self.compiled: Any = None
        if (
            self.fast
            and compiled_path
            and _loop_module is not None
            and isinstance(writer, ChunkWriter)
        ):
            c = _loop_module.Appender(
                builder, stats, self._chunk_size, finalize, MessageIndex, orjson.dumps
            )
            self.compiled = c
            self.append = c.append  # type: ignore[method-assign]
            self.append_row = c.append_row  # type: ignore[method-assign]
            self.sync = c.sync  # type: ignore[method-assign]
            writer.pending_sync = c.sync

    @property
    def max_log_time_ns(self) -> int:
        """The latest log time appended so far (-1 before the first message)."""
        c = self.compiled
        return self._max_log_time_ns if c is None else int(c.max_log_time_ns)

    def sync(self) -> None:
        """Bring the chunk builder up to date (the compiled path's pending records); call it
        before anything else reads or writes the chunk builder. Nothing to do here."""

    def append_row(
        self, channel_id: int, log_time_ns: int, encoder: RowEncoder, values: Sequence[Any]
    ) -> None:
        """``append(channel_id, log_time_ns, encoder.encode(values))``."""
        self.append(channel_id, log_time_ns, encoder.encode(values))

    def append(self, channel_id: int, log_time_ns: int, data: bytes) -> None:
        """Add one message; same effect on the file as ``Writer.add_message``."""
        if log_time_ns > self._max_log_time_ns:
            self._max_log_time_ns = log_time_ns
        if not self.fast:
            self._writer.add_message(channel_id, log_time_ns, data, log_time_ns)
            return
        stats = self._stats
        builder = self._builder
        assert stats is not None and builder is not None and self._finalize is not None
        # Writer.add_message: file statistics
        if stats.message_count == 0 or log_time_ns < stats.message_start_time:
            stats.message_start_time = log_time_ns
        if log_time_ns > stats.message_end_time:
            stats.message_end_time = log_time_ns
        stats.channel_message_counts[channel_id] += 1
        stats.message_count += 1
        # ChunkBuilder.add_message: chunk times, message index, the record itself
        if builder.num_messages == 0 or log_time_ns < builder.message_start_time:
            builder.message_start_time = log_time_ns
        if log_time_ns > builder.message_end_time:
            builder.message_end_time = log_time_ns
        index = builder.message_indices.get(channel_id)
        if index is None:
            index = MessageIndex(channel_id=channel_id, records=[])
            builder.message_indices[channel_id] = index
        buffer = builder.record_writer._buffer
        index.records.append((log_time_ns, buffer.tell()))
        builder.num_messages += 1
        buffer.write(
            _MESSAGE_HEADER.pack(
                Opcode.MESSAGE,
                _MESSAGE_FIXED_LENGTH + len(data),
                channel_id,
                0,
                log_time_ns,
                log_time_ns,
            )
        )
        buffer.write(data)
        # Writer.__maybe_finalize_chunk
        if buffer.tell() > self._chunk_size:
            self._finalize()
