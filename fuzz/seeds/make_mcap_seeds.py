"""Writes the `mcap` fuzz target's seeds (fuzz/seeds/mcap/) and rebuilds the
two inputs that once crashed it (tests/fuzz_regressions/mcap/).

    python3 fuzz/seeds/make_mcap_seeds.py FORCECTL_BINARY

Seeds: a 20 ms ICFT log in each compression, truncated copies and copies
with a few bits flipped (seeded). Regressions, each rebuilt from a log
without compression: a chunk whose first record's length is near 2^64
(mcap 0.26's ChunkReader overflowed adding the record's header to it; the
chunk's CRC set to 0, "not computed", so the length is reached), and an
attachment record shorter than an attachment's header right after the
header record (mcap 0.26's parse_record sliced before checking; the data
section's CRC set to 0, so that a reader gets to the end)."""

import pathlib
import random
import struct
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
SEEDS = ROOT / "fuzz/seeds/mcap"
REGRESSIONS = ROOT / "tests/fuzz_regressions/mcap"
MAGIC = b"\x89MCAP0\r\n"


def log(exe, compression, out):
    subprocess.run(
        [exe, "run", str(ROOT / "experiments/baptista-predictive/icft.toml"), "--quiet",
         "--set", "run.duration=0.02", "--compression", compression, "-o", str(out)],
        check=True, stdout=subprocess.DEVNULL)
    return out.read_bytes()


def records(data):
    """(offset, opcode, length) of each top-level record after the magic."""
    at = len(MAGIC)
    while at + 9 <= len(data):
        op, n = data[at], struct.unpack_from("<Q", data, at + 1)[0]
        yield at, op, n
        if op == 0x02:  # footer
            return
        at += 9 + n


def main(exe):
    SEEDS.mkdir(parents=True, exist_ok=True)
    REGRESSIONS.mkdir(parents=True, exist_ok=True)
    rng = random.Random(18)
    with tempfile.TemporaryDirectory() as tmp:
        logs = {c: log(exe, c, pathlib.Path(tmp) / f"{c}.mcap") for c in ("zstd", "lz4", "none")}
    for c, d in logs.items():
        (SEEDS / f"icft_{c}.mcap").write_bytes(d)
        for frac in (0.3, 0.9):
            (SEEDS / f"icft_{c}_cut{int(frac * 100)}.mcap").write_bytes(d[: int(len(d) * frac)])
        for k in range(2):
            b = bytearray(d)
            for _ in range(4):
                i = rng.randrange(len(MAGIC), len(b))
                b[i] ^= 1 << rng.randrange(8)
            (SEEDS / f"icft_{c}_flip{k}.mcap").write_bytes(bytes(b))
    plain = logs["none"]
    # a chunk (opcode 0x06) whose first record's length is near 2^64
    for at, op, n in records(plain):
        if op == 0x06:
            b = bytearray(plain)
            body = at + 9
            struct.pack_into("<I", b, body + 24, 0)  # uncompressed_crc: not computed
            clen = struct.unpack_from("<I", b, body + 28)[0]
            first = body + 32 + clen + 8  # past compression and records' length
            struct.pack_into("<Q", b, first + 1, 2**64 - 8)
            (REGRESSIONS / "chunk_record_length_overflow.mcap").write_bytes(bytes(b))
            break
    # an attachment record (opcode 0x09) of 4 bytes after the header record
    at, op, n = next(records(plain))
    assert op == 0x01, "the first record is not the header"
    end = at + 9 + n
    short = bytes([0x09]) + struct.pack("<Q", 4) + b"\x00\x00\x00\x00"
    b = bytearray(plain[:end] + short + plain[end:])
    for at, op, n in records(bytes(b)):
        if op == 0x0F:  # data end: its CRC of the data section set to 0, "not computed"
            struct.pack_into("<I", b, at + 9, 0)
    (REGRESSIONS / "attachment_shorter_than_header.mcap").write_bytes(bytes(b))


if __name__ == "__main__":
    main(sys.argv[1])
