"""`seatandem decode`, `seatandem encode`, `seatandem replay`: device recordings <-> JSON lines.

decode  PROTOCOL FILE|-   device bytes (a serial/TCP capture; for sick also the Wireshark-JSON
                          capture format, gzipped or not) -> one JSON message per line
encode  PROTOCOL FILE|-   JSON lines (as decode prints them) -> device bytes
replay  PROTOCOL FILE     a recording through the perception code offline (micron: Algorithm 1
                          per beam + Algorithm 2 per sweep; sick: Algorithm 2 per scan) -> Target
                          JSON lines; ``--messages`` prints the timed decoded messages instead

Output is produced only when the whole input was read and decoded (no partial output on an
error); user mistakes exit 2 with one line on stderr. Protocols without time on the wire
(seatrac, micron) decode with stamp 0; sick and mavlink carry the device clock, nmea the UTC
time of day (plus the date when RMC gives one).
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import sys

from ..errors import ConfigError, InputError

PROTOCOL_NAMES = ("seatrac", "micron", "sick", "nmea", "mavlink")


def register(sub: argparse._SubParsersAction) -> None:
    names = ", ".join(PROTOCOL_NAMES)
    p = sub.add_parser("decode", help="decode a device recording into JSON lines",
                       description=f"Decode device bytes into one JSON message per line. PROTOCOL: {names}. "
                       "Garbage between frames is skipped and counted (see --stats); --strict makes it an error.")
    p.add_argument("protocol", metavar="PROTOCOL", help=names)
    p.add_argument("file", metavar="FILE", help="recording file, or - for stdin")
    p.add_argument("--strict", action="store_true", help="fail (exit 2, no output) on any garbage or bad frame")
    p.add_argument("--stats", action="store_true", help="print frame/garbage counters to stderr")
    p.add_argument("--raw", action="store_true", help="sick: treat FILE as raw bytes even if it looks like JSON")
    p.add_argument("-o", "--output", metavar="PATH", help="write the JSON lines to PATH (atomically)")
    p.set_defaults(func=run_decode)

    e = sub.add_parser("encode", help="encode JSON lines into device bytes",
                       description=f"Encode JSON messages (one per line, as `decode` prints them) into the device's "
                       f"bytes. PROTOCOL: {names}.")
    e.add_argument("protocol", metavar="PROTOCOL", help=names)
    e.add_argument("file", metavar="FILE", help="JSON lines file, or - for stdin")
    e.add_argument("--cola", choices=("A", "B"), default="B", help="sick: CoLa dialect (default B)")
    e.add_argument("-o", "--output", metavar="PATH", help="write the bytes to PATH (atomically) instead of stdout")
    e.set_defaults(func=run_encode)

    r = sub.add_parser("replay", help="feed a recording through perception offline",
                       description="Decode a recording and run the GNC perception on it offline: micron sonar beams "
                       "through Algorithm 1 (beam_peak) and, per sweep, Algorithm 2 (localize_targets); sick LiDAR "
                       "scans through Algorithm 2 per scan. Prints Target JSON lines. Other protocols (or --messages) "
                       "print the decoded messages with their stamps.")
    r.add_argument("protocol", metavar="PROTOCOL", help=names)
    r.add_argument("file", metavar="FILE", help="recording file, or - for stdin")
    r.add_argument("--messages", action="store_true", help="print timed decoded messages instead of targets")
    r.add_argument("--pose", default="0,0,0", metavar="N,E,YAW_DEG",
                   help="the vehicle pose in NED [m, m, deg] for the whole recording (default 0,0,0)")
    r.add_argument("--threshold", type=float, default=80.0, help="sonar detection threshold 0..255 (paper: 80)")
    r.add_argument("--blanking", type=float, default=1.5, help="sonar blanking distance [m] (paper: 1.5)")
    r.add_argument("--merge-distance", type=float, default=1.0, help="Algorithm 2 merge distance [m]")
    r.add_argument("--echo", type=int, default=1, help="sick: echo to use, 1..3 (default 1)")
    r.add_argument("--bearing-offset", type=int, default=0, help="micron: bearing offset [1/16 grad]")
    r.add_argument("-o", "--output", metavar="PATH", help="write the JSON lines to PATH (atomically)")
    r.set_defaults(func=run_replay)


# --------------------------------------------------------------------------- helpers
def _protocol(name: str):
    from ..drivers import PROTOCOLS

    if name not in PROTOCOLS:
        raise ConfigError(f"unknown protocol {name!r}; choose one of {', '.join(PROTOCOL_NAMES)}")
    return PROTOCOLS[name]


def _read_bytes(path: str) -> bytes:
    if path == "-":
        return sys.stdin.buffer.read()
    try:
        with open(path, "rb") as f:
            return f.read()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None


def _maybe_gunzip(data: bytes, path: str) -> bytes:
    if data[:2] == b"\x1f\x8b":
        try:
            return gzip.decompress(data)
        except (OSError, EOFError) as exc:
            raise InputError(f"{path}: corrupt gzip data ({exc})") from None
    return data


def wireshark_payloads(data: bytes, path: str) -> list[bytes]:
    """TCP payloads of a Wireshark-style JSON capture (``_source.layers.tcp."tcp.payload"``)."""
    try:
        entries = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a Wireshark JSON capture ({exc})") from None
    if not isinstance(entries, list):
        raise InputError(f"{path}: a Wireshark JSON capture is a list of packets")
    out = []
    for i, e in enumerate(entries):
        try:
            tcp = e["_source"]["layers"]["tcp"]
        except (KeyError, TypeError):
            raise InputError(f"{path}: packet {i} has no _source.layers.tcp") from None
        hexs = tcp.get("tcp.payload") if isinstance(tcp, dict) else None
        if not hexs:
            continue
        try:
            out.append(bytes.fromhex(str(hexs).replace(":", "")))
        except ValueError:
            raise InputError(f"{path}: packet {i}: tcp.payload is not hex") from None
    return out


def _chunks(protocol: str, path: str, raw: bool = False) -> list[bytes]:
    data = _read_bytes(path)
    if protocol == "sick":
        data = _maybe_gunzip(data, path)
        if not raw and data.lstrip()[:1] in (b"[", b"{"):
            return wireshark_payloads(data, path)
    return [data]


def decode_recording(protocol: str, path: str, strict: bool = False, raw: bool = False) -> tuple[list, object]:
    """All messages of a recording and the stream statistics."""
    proto = _protocol(protocol)
    stream = proto.make_stream()
    msgs: list = []
    for chunk in _chunks(protocol, path, raw):
        msgs.extend(stream.feed(chunk))
    st = stream.stats
    if strict:
        bad = st.garbage_bytes + st.bad_checksum + st.bad_length + st.decode_errors
        buffered = len(getattr(getattr(stream, "framer", None), "buf", b"") or b"")
        if bad or buffered:
            raise InputError(f"{path}: not clean {protocol} data: {st.garbage_bytes} garbage bytes, "
                             f"{st.bad_checksum} bad checksums, {st.bad_length} bad lengths, "
                             f"{st.decode_errors} undecodable frames, {buffered} bytes of a partial frame")
    return msgs, st


def _write_text(lines: list[str], output: str | None) -> None:
    text = "".join(line + "\n" for line in lines)
    if output:
        from ..io.atomic import atomic_file

        with atomic_file(output, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
        sys.stdout.flush()


def _stats_line(st) -> str:
    return (f"frames {st.frames}, garbage bytes {st.garbage_bytes}, bad checksums {st.bad_checksum}, "
            f"bad lengths {st.bad_length}, missing checksums {st.missing_checksum}, undecodable {st.decode_errors}")


# --------------------------------------------------------------------------- commands
def run_decode(args: argparse.Namespace) -> int:
    from ..drivers.jsonio import to_json

    _protocol(args.protocol)
    msgs, st = decode_recording(args.protocol, args.file, args.strict, args.raw)
    lines = [json.dumps(to_json(m), separators=(",", ":")) for m in msgs]
    _write_text(lines, args.output)
    if args.stats:
        print(f"seatandem decode: {_stats_line(st)}", file=sys.stderr)
    return 0


def run_encode(args: argparse.Namespace) -> int:
    from ..drivers.jsonio import from_json
    from ..errors import ProtocolError

    proto = _protocol(args.protocol)
    data = _read_bytes(args.file)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{args.file}: JSON lines must be UTF-8 text") from None
    out = bytearray()
    for no, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        where = f"{args.file}:{no}"
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(f"{where}: bad JSON ({exc.msg})") from None
        msg = from_json(obj, where)
        try:
            out += proto.encode(msg, cola=args.cola) if args.protocol == "sick" else proto.encode(msg)
        except ProtocolError as exc:
            raise InputError(f"{where}: cannot encode as {args.protocol}: {exc}") from None
    if args.output:
        from ..io.atomic import atomic_file

        with atomic_file(args.output, "wb") as f:
            f.write(bytes(out))
    else:
        sys.stdout.buffer.write(bytes(out))
        sys.stdout.flush()
    return 0


def _parse_pose(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        n, e, yaw_deg = (float(x) for x in parts)
    except ValueError:
        raise ConfigError(f"--pose takes N,E,YAW_DEG (three numbers), got {text!r}") from None
    if not all(math.isfinite(v) for v in (n, e, yaw_deg)):
        raise ConfigError(f"--pose values must be finite, got {text!r}")
    return n, e, math.radians(yaw_deg)


def run_replay(args: argparse.Namespace) -> int:
    from ..drivers.jsonio import to_json

    _protocol(args.protocol)
    pose = _parse_pose(args.pose)
    if not 0 <= args.threshold <= 255:
        raise ConfigError(f"--threshold must be within 0..255, got {args.threshold}")
    if not args.merge_distance > 0 or not args.blanking >= 0:
        raise ConfigError("--merge-distance must be > 0 and --blanking >= 0")
    if not 1 <= args.echo <= 3:
        raise ConfigError(f"--echo must be 1, 2 or 3, got {args.echo}")
    msgs, _st = decode_recording(args.protocol, args.file)
    try:
        from ..perception import detection
    except ImportError:  # perception not available: replay is the timed messages only
        detection = None
    if args.messages or detection is None or args.protocol not in ("micron", "sick"):
        lines = [json.dumps({"t": getattr(m, "stamp", None), "msg": to_json(m)}, separators=(",", ":"))
                 for m in msgs]
        _write_text(lines, args.output)
        return 0
    from ..messages import LidarScan, SonarBeam

    targets: list = []
    if args.protocol == "micron":
        beams = [m for m in msgs if isinstance(m, SonarBeam)]
        for sweep in _sweeps(beams):
            peaks = [detection.beam_peak(b.ranges_m, b.intensities, args.blanking, args.threshold) for b in sweep]
            pts = detection.sonar_points_flu([b.bearing for b in sweep], peaks)
            targets += detection.localize_targets(pts, pose, args.merge_distance, stamp=sweep[-1].stamp)
    else:
        import numpy as np

        for s in (m for m in msgs if isinstance(m, LidarScan)):
            if s.ranges_m.shape[0] < args.echo:
                continue
            r = s.ranges_m[args.echo - 1] * math.cos(s.elevation)
            az = s.azimuths
            pts = np.column_stack([r * np.cos(az), r * np.sin(az)])
            targets += detection.localize_targets(pts, pose, args.merge_distance, stamp=s.stamp)
    _write_text([json.dumps(to_json(t), separators=(",", ":")) for t in targets], args.output)
    return 0


def _sweeps(beams: list) -> list[list]:
    """Split beams into sweeps where the bearing wraps (or reverses, for a sector scan)."""
    out: list[list] = []
    cur: list = []
    direction = 0
    for b in beams:
        if cur:
            d = math.remainder(b.bearing - cur[-1].bearing, 2 * math.pi)
            sgn = (d > 0) - (d < 0)
            wrapped = abs(b.bearing - cur[-1].bearing) > math.pi
            if (direction and sgn and sgn != direction) or wrapped:
                out.append(cur)
                cur, direction = [], 0
            elif sgn:
                direction = sgn
        cur.append(b)
    if cur:
        out.append(cur)
    return out
