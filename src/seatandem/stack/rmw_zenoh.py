"""Key expressions, attachments and liveliness tokens: seatandem's native scheme and rmw_zenoh's.

The rmw_zenoh design document (ros2/rmw_zenoh ``docs/design.md``, "Topic and Service name
mapping to Zenoh key expressions", "Publishers", "Graph Cache") fixes:

- the data key ``<domain_id>/<fully_qualified_name>/<type_name>/<type_hash>``, e.g.
  ``0/chatter/std_msgs::msg::dds_::String_/RIHS01_df668c74...`` (type name as declared in DDS,
  hash as REP-2016's RIHS01, which rosbags computes: ``Typestore.hash_rihs01``);
- the per-sample attachment: sequence number (int64 LE), source timestamp (int64 LE, ns),
  one byte of GID length (16) and the 16-byte publisher GID (33 bytes);
- liveliness tokens ``@ros2_lv/<domain_id>/<session_id>/<node_id>/<entity_id>/<kind>/
  <mangled_enclave>/<mangled_namespace>/<node_name>[/<mangled_topic>/<type_name>/<type_hash>/
  <qos>]``, with ``/`` mangled to ``%`` and an empty name written ``%``.

`NativeScheme` (the default) puts a route on ``seatandem/<source>/<topic>`` with the ROS 2 type
in the Zenoh encoding (``application/cdr;<pkg>/msg/<Type>``); `RmwZenohScheme` puts it where a
ROS 2 node using rmw_zenoh on the same Zenoh network sees it: the source participant becomes the
ROS namespace (``0/auv/target/seatandem_msgs::msg::dds_::Target_/RIHS01_...``). Both carry the
rmw_zenoh attachment, so the receiver can count gaps and age samples either way. The source
timestamp is the publishing bus's clock (UTC on a boat; simulation time in software in the loop).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import lru_cache

from ..errors import ProtocolError

__all__ = ["Attachment", "encode_attachment", "decode_attachment", "dds_type_name", "ros_type_name",
           "type_hash", "topic_key", "mangle", "node_token", "entity_token", "qos_to_keyexpr",
           "NativeScheme", "RmwZenohScheme", "ATTACHMENT_SIZE", "LIVELINESS_PREFIX"]

ATTACHMENT_SIZE = 8 + 8 + 1 + 16
LIVELINESS_PREFIX = "@ros2_lv"
_ATT = struct.Struct("<qqB")


@dataclass(frozen=True, slots=True)
class Attachment:
    """rmw_zenoh's per-sample attachment: sequence number, source timestamp [ns], publisher GID."""

    sequence_number: int
    source_timestamp_ns: int
    gid: bytes

    @property
    def source_time(self) -> float:
        return self.source_timestamp_ns * 1e-9


def encode_attachment(sequence_number: int, source_timestamp_ns: int, gid: bytes) -> bytes:
    """33 bytes: int64 LE sequence number, int64 LE timestamp [ns], uint8 GID length (16), GID."""
    if len(gid) != 16:
        raise ValueError(f"GID must be 16 bytes, got {len(gid)}")
    return _ATT.pack(int(sequence_number), int(source_timestamp_ns), 16) + bytes(gid)


def decode_attachment(data: bytes | bytearray | memoryview | None) -> Attachment:
    """Parse an rmw_zenoh attachment; anything else raises `ProtocolError`."""
    if data is None:
        raise ProtocolError("sample has no attachment")
    raw = bytes(data)
    if len(raw) != ATTACHMENT_SIZE:
        raise ProtocolError(f"attachment must be {ATTACHMENT_SIZE} bytes, got {len(raw)}")
    seq, ts, n = _ATT.unpack_from(raw)
    if n != 16:
        raise ProtocolError(f"attachment GID length must be 16, got {n}")
    return Attachment(seq, ts, raw[_ATT.size:])


def dds_type_name(ros_type: str) -> str:
    """``pkg/msg/Type`` -> ``pkg::msg::dds_::Type_`` (the DDS name rmw_zenoh puts in keys)."""
    parts = ros_type.split("/")
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"ROS 2 type must be pkg/msg/Type, got {ros_type!r}")
    pkg, kind, name = parts
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_type_name(dds_name: str) -> str:
    """``pkg::msg::dds_::Type_`` -> ``pkg/msg/Type``; `ProtocolError` otherwise."""
    parts = dds_name.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_") or len(parts[3]) < 2:
        raise ProtocolError(f"not a DDS type name: {dds_name!r}")
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"


@lru_cache(maxsize=None)
def type_hash(ros_type: str) -> str:
    """REP-2016 RIHS01 hash of a type known to the project's typestore (`seatandem.io.ros2`)."""
    from ..io.ros2 import typestore

    return typestore().hash_rihs01(ros_type)


def _strip(name: str) -> str:
    return name.strip("/")


def topic_key(domain_id: int, fully_qualified_name: str, ros_type: str, hash_: str | None = None) -> str:
    """``<domain_id>/<fully_qualified_name>/<type_name>/<type_hash>`` (rmw_zenoh design.md)."""
    return f"{int(domain_id)}/{_strip(fully_qualified_name)}/{dds_type_name(ros_type)}/" \
           f"{hash_ if hash_ is not None else type_hash(ros_type)}"


def mangle(name: str) -> str:
    """``/`` -> ``%``; an empty name is ``%`` (liveliness tokens cannot be empty)."""
    return name.replace("/", "%") if name else "%"


# rmw/types.h enums and rmw_zenoh's default QoS (RELIABLE, VOLATILE, KEEP_LAST, depth 42, AUTOMATIC)
RELIABLE, BEST_EFFORT = 1, 2
TRANSIENT_LOCAL, VOLATILE = 1, 2
KEEP_LAST, KEEP_ALL = 1, 2
_DEFAULT_QOS = (RELIABLE, VOLATILE, KEEP_LAST, 42)


def qos_to_keyexpr(reliability: int = RELIABLE, durability: int = VOLATILE, history: int = KEEP_LAST,
                   depth: int = 42) -> str:
    """rmw_zenoh's compact QoS string: fields equal to its default are left empty.

    Layout ``<rel>:<dur>:<hist>,<depth>:<deadline s>,<ns>:<lifespan s>,<ns>:<liveliness>,<s>,<ns>``;
    deadline, lifespan and liveliness are always the defaults here.
    """
    vals = (reliability, durability, history, depth)
    r, d, h, n = ("" if v == dv else str(int(v)) for v, dv in zip(vals, _DEFAULT_QOS))
    return f"{r}:{d}:{h},{n}:,:,:,,"


def node_token(domain_id: int, session_id: str, node_id: int, node_name: str, namespace: str = "",
               enclave: str = "") -> str:
    """``@ros2_lv/<domain>/<session_id>/<node_id>/<node_id>/NN/<enclave>/<namespace>/<node_name>``."""
    return f"{LIVELINESS_PREFIX}/{int(domain_id)}/{session_id}/{node_id}/{node_id}/NN/{mangle(enclave)}/" \
           f"{mangle(namespace)}/{node_name}"


def entity_token(domain_id: int, session_id: str, node_id: int, entity_id: int, kind: str, node_name: str,
                 topic: str, ros_type: str, hash_: str | None = None, qos: str | None = None,
                 namespace: str = "", enclave: str = "") -> str:
    """A publisher (``MP``) / subscription (``MS``) / service (``SS``, ``SC``) liveliness token."""
    if kind not in ("MP", "MS", "SS", "SC"):
        raise ValueError(f"entity kind must be MP, MS, SS or SC, got {kind!r}")
    h = hash_ if hash_ is not None else type_hash(ros_type)
    return (f"{LIVELINESS_PREFIX}/{int(domain_id)}/{session_id}/{node_id}/{entity_id}/{kind}/{mangle(enclave)}/"
            f"{mangle(namespace)}/{node_name}/{mangle(topic)}/{dds_type_name(ros_type)}/{h}/"
            f"{qos if qos is not None else qos_to_keyexpr()}")


# --------------------------------------------------------------------------- key schemes
class NativeScheme:
    """``<prefix>/<source>/<topic>``; the ROS 2 type rides in the Zenoh encoding's schema."""

    name = "native"

    def __init__(self, prefix: str = "seatandem") -> None:
        self.prefix = _strip(prefix)

    def key(self, route, ros_type: str) -> str:
        return f"{self.prefix}/{route.source}/{route.key_suffix}"

    def pattern(self, route) -> str:
        """The key expression a subscriber (and the ACL) uses for `route`, whatever the type."""
        return f"{self.prefix}/{route.source}/{route.key_suffix}"

    def space_patterns(self) -> tuple[str, ...]:
        return (f"{self.prefix}/**",)

    def liveliness_patterns(self) -> tuple[str, ...]:
        return ()

    def encoding_schema(self, ros_type: str) -> str | None:
        return ros_type

    def ros_type_of(self, key: str, schema: str | None) -> str:
        if not schema:
            raise ProtocolError(f"{key}: the encoding names no ROS 2 type")
        return schema


class RmwZenohScheme:
    """rmw_zenoh's ``<domain>/<source>/<topic>/<dds type>/<RIHS01>``; the source is the ROS namespace."""

    name = "rmw_zenoh"

    def __init__(self, domain_id: int = 0) -> None:
        if not 0 <= int(domain_id) <= 232:
            raise ValueError(f"ROS_DOMAIN_ID must be 0..232, got {domain_id}")
        self.domain_id = int(domain_id)

    def key(self, route, ros_type: str) -> str:
        return topic_key(self.domain_id, f"{route.source}/{route.key_suffix}", ros_type)

    def pattern(self, route) -> str:
        return f"{self.domain_id}/{route.source}/{route.key_suffix}/*/*"

    def space_patterns(self) -> tuple[str, ...]:
        return (f"{self.domain_id}/**",)

    def liveliness_patterns(self) -> tuple[str, ...]:
        return (f"{LIVELINESS_PREFIX}/{self.domain_id}/**",)

    def encoding_schema(self, ros_type: str) -> str | None:
        return None

    def ros_type_of(self, key: str, schema: str | None) -> str:
        parts = key.split("/")
        if len(parts) < 4 or not parts[-1].startswith("RIHS01_"):
            raise ProtocolError(f"not an rmw_zenoh topic key: {key!r}")
        ros_type = ros_type_name(parts[-2])
        try:
            expected = type_hash(ros_type)
        except Exception:
            raise ProtocolError(f"{key}: unknown ROS 2 type {ros_type!r}") from None
        if parts[-1] != expected:
            raise ProtocolError(f"{key}: type hash does not match {ros_type}")
        return ros_type
