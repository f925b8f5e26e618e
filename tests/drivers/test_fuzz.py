"""Robustness: every decoder fuzzed with Hypothesis raises nothing but ProtocolError, never hangs
(pytest-timeout), never allocates from an unchecked length field (tracemalloc), and the stream
framers stay bounded.

Default suite: FUZZ_EXAMPLES examples x FRAMES_PER_EXAMPLE frames = 10 000 random and mutated
frames per protocol (one Hypothesis-drawn blob plus mutations of valid frames, half of them with
rebuilt with valid checksums and lengths so the inner parsers are reached). `test_fuzz_long` (marked slow) runs
the same with 20 x more.
"""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as hst

from seatandem.drivers import PROTOCOLS, micron, mavlink, nmea, seatrac, sick
from seatandem.drivers.messages import (AcoFix, ImuSample, MavArm, MavHeartbeat, MavSetMode, MicronAlive,
                                        MicronCommand, MicronParams, MicronVersion, SeatracDatReceive,
                                        SeatracDatSend, SeatracFixMessage, SeatracPingError, SeatracPingSend,
                                        SeatracStatus, SopasReply)
from seatandem.errors import ProtocolError
from seatandem.messages import Attitude, GnssFix, Heading, LidarScan, RcCommand, SonarBeam

FUZZ_EXAMPLES = 200
FRAMES_PER_EXAMPLE = 50
COUNT: dict[str, int] = {}


# --------------------------------------------------------------------------- corpora of valid frames
def _sick_corpus() -> list[bytes]:
    rng = np.random.default_rng(0)
    out = []
    for n, echoes in ((11, 1), (50, 3), (3, 2)):
        r = rng.uniform(0.2, 60, (echoes, n))
        r[:, ::3] = np.nan
        out.append(sick.encode(LidarScan(1.0, "l", 0, math.radians(-2.5), math.radians(-137.5), math.radians(0.25),
                                         r, np.full((echoes, n), 100.0))))
    out.append(sick.encode(ImuSample(1.0, "imu", np.ones(3), np.zeros(3), np.array([0, 0, 0, 1.0]))))
    out.append(sick.encode(SopasReply(0.0, "l", "sRA", "DeviceIdent", b"\x00\x08MRS1xxxC")))
    out.append(sick.frame_cola_a(sick.binary_to_cola_a(sick.unframe_cola_b(out[1]))))
    return out


def _seatrac_corpus() -> list[bytes]:
    f = AcoFix(1, 15, 5, 0.1, 0.2, 0.3, 1.0, 1500.0, -60.0, True, True, True, False, False, 10, 0.01, 12.3,
               (-1.0, -2.0, -3.0, -4.0), 1.0, -0.5, 0.1, 1.0, 2.0, 3.0)
    msgs = [SeatracPingSend(0, "u", 3, 4), SeatracFixMessage(0, "u", seatrac.CID_XCVR_FIX, f),
            SeatracPingError(0, "u", 0x34, 15), SeatracDatSend(0, "u", 2, b"hello", 0),
            SeatracDatReceive(0, "u", f, True, b"abc"), SeatracStatus(0, "u", 3, 1.0, 12.0, 10.0, 1.0, 2.0, 1500.0, 0, 0, 0)]
    return [seatrac.encode(m) for m in msgs]


def _micron_corpus() -> list[bytes]:
    bins = np.arange(60, dtype=np.uint8)
    return [micron.encode(SonarBeam(0, "s", 0.5, np.zeros(60), bins, 10.0), micron.HeadDataInfo(hd_ctrl=1)),
            micron.encode(SonarBeam(0, "s", 0.5, np.zeros(60), bins // 17 * 17, 10.0), micron.HeadDataInfo(hd_ctrl=0)),
            micron.encode(MicronAlive(0, "s", 1.0, 3, 0x40)), micron.encode(MicronVersion(0, "s", 1, 2, 3, 4, 5)),
            micron.encode(MicronParams(0, "s")), micron.encode(MicronCommand(0, "s", micron.MT_SEND_DATA, 2, 9))]


def _nmea_corpus() -> list[bytes]:
    return [nmea.encode(GnssFix(100.0, "g", 60.1, 24.9, 10.0, 4, 12, 0.8)),
            nmea.encode(GnssFix(1e9, "g", -33.0, -70.0, speed_mps=2.0, course=1.0), sentence="RMC"),
            nmea.encode(Heading(0, "g", 1.0)), nmea.encode(Heading(0, "g", 2.0), sentence="THS"),
            nmea.encode(Attitude(5.0, "g", 0.01, 0.02, 0.3)),
            b"$GPGSV,3,1,10,25,70,260,46,02,55,052,,12,53,162,46,20,52,107,,1*65\r\n"]


def _mavlink_corpus() -> list[bytes]:
    return [mavlink.encode(m) for m in (RcCommand(0, "a", 1400, 1500, 1600), MavHeartbeat(0, "a"), MavArm(0, "a", True),
                                        MavSetMode(0, "a", "ALT_HOLD"), Attitude(1.0, "a", 0.1, 0.2, 0.3))]


# --------------------------------------------------------------------------- deep mutators
# Mutate the content and rebuild a valid frame (checksum, lengths), so the inner parsers see it.
def _deep_sick(rng, b: bytes) -> bytes:
    if b[:4] != sick.STX4:
        return _mutate(rng, b)
    return sick.frame_cola_b(_mutate(rng, sick.unframe_cola_b(b)))


def _deep_seatrac(rng, b: bytes) -> bytes:
    sync, raw = seatrac.unframe(b)
    return seatrac.frame(_mutate(rng, raw) or b"\x00", sync)


def _deep_micron(rng, b: bytes) -> bytes:
    body = _mutate(rng, b[13:-1])
    out = bytearray(b[:13] + body + b"\n")
    n = len(out)
    out[1:5] = f"{n - 6:04X}".encode()
    out[5:7] = (n - 6).to_bytes(2, "little")
    out[9] = n - 11 if n - 11 <= 255 else 0
    return bytes(out)


def _deep_nmea(rng, b: bytes) -> bytes:
    line = b.rstrip(b"\r\n")
    star = line.rfind(b"*")
    body = bytes(c if 32 <= c < 127 and c not in b"*$!" else ord("x") for c in _mutate(rng, line[1:star]))
    return line[:1] + body + b"*" + f"{nmea.checksum(body):02X}".encode() + b"\r\n"


def _deep_mavlink(rng, b: bytes) -> bytes:
    """A message with random field values, packed with a valid CRC."""
    m = mavlink._mav(int(rng.integers(1, 256)), int(rng.integers(0, 256)))
    u16 = lambda: int(rng.integers(0, 65536))  # noqa: E731
    f = lambda: float(rng.choice([0.0, -1e30, 1e30, np.nan, np.inf, rng.normal()]))  # noqa: E731
    k = int(rng.integers(0, 5))
    if k == 0:
        msg = m.rc_channels_override_encode(int(rng.integers(0, 256)), int(rng.integers(0, 256)), *[u16() for _ in range(18)])
    elif k == 1:
        msg = m.attitude_encode(int(rng.integers(0, 2**32)), f(), f(), f(), f(), f(), f())
    elif k == 2:
        msg = m.scaled_pressure2_encode(int(rng.integers(0, 2**32)), f(), f(), int(rng.integers(-32768, 32768)))
    elif k == 3:
        msg = m.command_long_encode(1, 1, int(rng.choice([400, 0, 65535])), 0, f(), f(), f(), f(), f(), f(), f())
    else:
        msg = m.set_mode_encode(int(rng.integers(0, 256)), int(rng.integers(0, 256)), int(rng.integers(0, 2**32)))
    return msg.pack(m)


CASES = {
    "sick": (_sick_corpus, sick.decode, _deep_sick),
    "seatrac": (_seatrac_corpus, seatrac.decode, _deep_seatrac),
    "micron": (_micron_corpus, micron.decode, _deep_micron),
    "nmea": (_nmea_corpus, nmea.decode, _deep_nmea),
    "mavlink": (_mavlink_corpus, mavlink.decode, _deep_mavlink),
}
_CORPORA: dict[str, list[bytes]] = {}


def _mutate(rng: np.random.Generator, frame: bytes) -> bytes:
    b = bytearray(frame)
    for _ in range(int(rng.integers(1, 4))):
        op = int(rng.integers(0, 8))
        n = len(b)
        if op == 0 and n:  # flip bits
            for i in rng.integers(0, n, int(rng.integers(1, 4))):
                b[int(i)] ^= 1 << int(rng.integers(0, 8))
        elif op == 1:  # insert random bytes
            i = int(rng.integers(0, n + 1))
            b[i:i] = rng.integers(0, 256, int(rng.integers(1, 9))).astype(np.uint8).tobytes()
        elif op == 2 and n:  # delete a slice
            i = int(rng.integers(0, n))
            del b[i : i + int(rng.integers(1, 16))]
        elif op == 3 and n:  # truncate
            del b[int(rng.integers(0, n)) :]
        elif op == 4 and n > 8:  # overwrite a word with an extreme value (length and count fields)
            i = int(rng.integers(0, n - 4))
            b[i : i + 4] = bytes(rng.choice([b"\xff\xff\xff\xff", b"\x00\x00\x00\x00", b"\x7f\xff\xff\xff",
                                             b"\x00\x00\xff\xff", b"\xff\xff\x00\x00"]))
        elif op == 5 and n:  # duplicate a slice
            i = int(rng.integers(0, n))
            b[i:i] = b[i : i + int(rng.integers(1, 32))]
        elif op == 6 and n:  # replace a byte by a protocol-significant one
            b[int(rng.integers(0, n))] = int(rng.choice([0x02, 0x03, 0x0A, 0x0D, 0x24, 0x23, 0x2A, 0x2C, 0x40, 0xFD, 0xFE]))
        else:  # random ASCII hex/text noise (reaches text parsers)
            i = int(rng.integers(0, n + 1))
            b[i:i] = bytes(rng.choice(np.frombuffer(b"0123456789ABCDEF,.-+*$ ", np.uint8), int(rng.integers(1, 6))))
    return bytes(b)


def _check(name: str, decode, data: bytes) -> None:
    try:
        out = decode(data)
    except ProtocolError:
        return
    assert isinstance(out, list)


def _run(name: str, seed: int, blob: bytes, n_frames: int) -> None:
    corpus_fn, decode, deep = CASES[name]
    corpus = _CORPORA.setdefault(name, corpus_fn())
    rng = np.random.default_rng(seed)
    frames = [blob]
    for k in range(n_frames - 1):
        base = corpus[int(rng.integers(0, len(corpus)))]
        frames.append(deep(rng, base) if k % 2 else _mutate(rng, base))
    for f in frames:
        _check(name, decode, f)
    # the tolerant stream side: arbitrary chunking of the whole lot, bounded buffer
    stream = PROTOCOLS[name].make_stream()
    data = b"".join(frames)
    pos = 0
    while pos < len(data):
        step = int(rng.integers(1, 2000))
        out = stream.feed(data[pos : pos + step])
        assert isinstance(out, list)
        pos += step
    buf = getattr(getattr(stream, "framer", None), "buf", b"")
    assert len(buf) <= 1 << 20
    COUNT[name] = COUNT.get(name, 0) + len(frames)


_SETTINGS = dict(deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@pytest.mark.timeout(120)
@pytest.mark.parametrize("name", sorted(CASES))
def test_fuzz_decoders(name):
    @settings(max_examples=FUZZ_EXAMPLES, **_SETTINGS)
    @given(seed=hst.integers(0, 2**32 - 1), blob=hst.binary(max_size=512))
    def run(seed, blob):
        _run(name, seed, blob, FRAMES_PER_EXAMPLE)

    before = COUNT.get(name, 0)
    run()
    assert COUNT[name] - before >= 10_000


@pytest.mark.slow
@pytest.mark.timeout(1800)
@pytest.mark.parametrize("name", sorted(CASES))
def test_fuzz_long(name):
    @settings(max_examples=20 * FUZZ_EXAMPLES, **{**_SETTINGS, "derandomize": False})
    @given(seed=hst.integers(0, 2**32 - 1), blob=hst.binary(max_size=4096))
    def run(seed, blob):
        _run(name, seed, blob, FRAMES_PER_EXAMPLE)

    run()


# --------------------------------------------------------------------------- length fields
@pytest.mark.parametrize("name,data", [
    ("sick", sick.STX4 + b"\xff\xff\xff\xff" + b"sSN LMDscandata "),
    ("sick", sick.frame_cola_b(b"sSN LMDscandata " + bytes(40) + b"\xff\xff")),
    ("micron", b"@FFFF\xff\xff\xff\x02\x00\x02\x80\x02"),
    ("micron", b"@0031\x31\x00\x02\xff\x26\x02\x80\x02" + b"\xff" * 40 + b"\n"),
    ("seatrac", seatrac.frame(bytes([seatrac.CID_DAT_RECEIVE]) + bytes(16) + b"\x01\xff", "$")),
    ("mavlink", b"\xfd\xff\x00\x00\x00\x01\x01\x46\x00\x00"),
])
def test_huge_length_fields_do_not_allocate(name, data):
    """A length/count field claiming a huge size is rejected without allocating it."""
    _, decode, _ = CASES[name]
    tracemalloc.start()
    try:
        with pytest.raises(ProtocolError):
            decode(data)
        stream = PROTOCOLS[name].make_stream()
        stream.feed(data)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 512 * 1024


@pytest.mark.timeout(120)
def test_fuzz_can_waterjet_frames():
    """The waterjet CAN bytes interface (SocketCAN frames): 10 000 random and mutated frames."""
    from seatandem.drivers import can_waterjet as cw
    from seatandem.drivers.messages import WaterjetFeedback
    from seatandem.messages import JoystickCommand

    corpus = [cw.encode(JoystickCommand(0.0, "u", 500, -200)), cw.encode(WaterjetFeedback(0.0, "w", 0, 1200.0, 300.0))]
    n = [0]

    @settings(max_examples=FUZZ_EXAMPLES, **_SETTINGS)
    @given(seed=hst.integers(0, 2**32 - 1), blob=hst.binary(max_size=64))
    def run(seed, blob):
        rng = np.random.default_rng(seed)
        frames = [blob] + [_mutate(rng, corpus[int(rng.integers(0, 2))]) for _ in range(FRAMES_PER_EXAMPLE // 2 - 1)]
        frames += [rng.integers(0, 256, 16 * int(rng.integers(1, 4))).astype(np.uint8).tobytes()
                   for _ in range(FRAMES_PER_EXAMPLE // 2)]
        for f in frames:
            _check("can", cw.decode, f)
        n[0] += len(frames)

    run()
    assert n[0] >= 10_000
