"""rmw_zenoh key, attachment and liveliness formats, against the rmw_zenoh design document.

Reference values: ros2/rmw_zenoh ``docs/design.md`` ("Topic and Service name mapping to Zenoh
key expressions", "Graph Cache", "Publishers"), and rmw_zenoh's ``qos_to_keyexpr`` comment
(liveliness_utils.hpp) for the QoS substring.
"""

from __future__ import annotations

import struct
import time

import pytest
from hypothesis import given
from hypothesis import strategies as st

from seatandem import messages as m
from seatandem.errors import ProtocolError
from seatandem.stack.rmw_zenoh import (ATTACHMENT_SIZE, RmwZenohScheme, decode_attachment, dds_type_name,
                                       encode_attachment, entity_token, mangle, node_token, qos_to_keyexpr,
                                       ros_type_name, topic_key, type_hash)

STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
ADD_TWO_INTS_HASH = "RIHS01_e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"


def test_topic_keys_of_the_design_document():
    # design.md: `chatter` on ROS_DOMAIN_ID 0, then under the /robot1 namespace
    assert type_hash("std_msgs/msg/String") == STRING_HASH  # REP-2016 hash, computed (rosbags)
    assert topic_key(0, "/chatter", "std_msgs/msg/String") == \
        "0/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH
    assert topic_key(0, "/robot1/chatter", "std_msgs/msg/String") == \
        "0/robot1/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH
    # design.md: the add_two_ints service on domain 2 (hash given, the type is not in our store)
    assert topic_key(2, "add_two_ints", "example_interfaces/srv/AddTwoInts", ADD_TWO_INTS_HASH) == \
        "2/add_two_ints/example_interfaces::srv::dds_::AddTwoInts_/" + ADD_TWO_INTS_HASH


def test_dds_type_names_round_trip():
    assert dds_type_name("std_msgs/msg/String") == "std_msgs::msg::dds_::String_"
    assert ros_type_name("seatandem_msgs::msg::dds_::Target_") == "seatandem_msgs/msg/Target"
    for bad in ("std_msgs::msg::String", "a::b::dds_::", "x"):
        with pytest.raises(ProtocolError):
            ros_type_name(bad)


def test_liveliness_tokens_of_the_design_document():
    # design.md "Graph Cache" examples (listener node and its subscription; talker's publisher)
    assert node_token(2, "aac3178e146ba6f1fc6e6a4085e77f21", 0, "listener") == \
        "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"
    assert entity_token(2, "aac3178e146ba6f1fc6e6a4085e77f21", 0, 10, "MS", "listener", "/chatter",
                        "std_msgs/msg/String", qos=qos_to_keyexpr(depth=10)) == \
        "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/10/MS/%/%/listener/%chatter/" \
        "std_msgs::msg::dds_::String_/" + STRING_HASH + "/::,10:,:,:,,"
    assert entity_token(2, "8b20917502ee955ac4476e0266340d5c", 0, 10, "MP", "talker", "/chatter",
                        "std_msgs/msg/String", qos=qos_to_keyexpr(depth=7)) == \
        "@ros2_lv/2/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/" \
        "std_msgs::msg::dds_::String_/" + STRING_HASH + "/::,7:,:,:,,"
    assert mangle("") == "%" and mangle("/auv/target") == "%auv%target"


def test_qos_substring():
    assert qos_to_keyexpr() == "::,:,:,:,,"
    assert qos_to_keyexpr(reliability=2, depth=10) == "2::,10:,:,:,,"  # best effort


def test_attachment_layout():
    # design.md "Publishers": int64 LE sequence number, int64 LE source timestamp [ns],
    # one byte GID length (16), 16 bytes GID
    gid = bytes(range(16))
    raw = encode_attachment(42, 1_700_000_000_123_456_789, gid)
    assert len(raw) == ATTACHMENT_SIZE == 33
    assert raw[:8] == struct.pack("<q", 42)
    assert raw[8:16] == struct.pack("<q", 1_700_000_000_123_456_789)
    assert raw[16] == 16 and raw[17:] == gid
    a = decode_attachment(raw)
    assert (a.sequence_number, a.source_timestamp_ns, a.gid) == (42, 1_700_000_000_123_456_789, gid)


@given(st.binary(max_size=64))
def test_attachment_decoder_raises_only_protocol_error(data):
    try:
        decode_attachment(data)
    except ProtocolError:
        pass


def test_bus_in_rmw_zenoh_mode_uses_ros_keys_and_graph_tokens():
    zenoh = pytest.importorskip("zenoh")
    from seatandem.stack.zenoh_bus import EXCHANGE_ROUTES, ZenohBus
    from seatandem.stack.zenoh_config import loopback_mesh

    mesh = loopback_mesh(["usv", "auv"], lease_s=2.0)
    scheme = RmwZenohScheme(0)
    usv = ZenohBus("usv", EXCHANGE_ROUTES, settings=mesh["usv"], scheme=scheme)
    auv = ZenohBus("auv", EXCHANGE_ROUTES, settings=mesh["auv"], scheme=scheme)
    keys, tokens = [], []
    sub = usv.session.declare_subscriber("0/**", lambda s: keys.append(str(s.key_expr)))
    lv = usv.session.liveliness().declare_subscriber("@ros2_lv/0/**", lambda s: tokens.append(str(s.key_expr)),
                                                      history=True)
    try:
        got = []
        usv.subscribe("/target", m.Target, lambda t, x: got.append(x))
        assert usv.wait_for_peers(["auv"], 10)
        time.sleep(0.3)
        auv.publish("/target", m.Target(5.0, "ned", 1.0, 2.0, target_id=3))
        deadline = time.monotonic() + 5
        while not got and time.monotonic() < deadline:
            usv.poll(timeout=0.05)
        assert got and got[0].target_id == 3
        h = type_hash("seatandem_msgs/msg/Target")
        deadline = time.monotonic() + 5
        while not keys and time.monotonic() < deadline:
            time.sleep(0.01)
        assert keys == [f"0/auv/target/seatandem_msgs::msg::dds_::Target_/{h}"]
        time.sleep(0.3)
        assert any(t.endswith("/NN/%/%auv/seatandem_auv") for t in tokens)
        assert any("/MP/%/%auv/seatandem_auv/%auv%target/seatandem_msgs::msg::dds_::Target_/" + h in t
                   for t in tokens)
        # a key whose hash does not match its type is malformed
        usv.session  # noqa: B018
        auv.session.put(f"0/auv/target/seatandem_msgs::msg::dds_::Target_/RIHS01_{'0' * 64}", b"\x00\x01\x00\x00",
                        attachment=encode_attachment(1, 0, b"\x00" * 16))
        deadline = time.monotonic() + 5
        while usv.stats()["/target"]["malformed"] == 0 and time.monotonic() < deadline:
            usv.poll(timeout=0.05)
        assert usv.stats()["/target"]["malformed"] == 1
        del zenoh
    finally:
        sub.undeclare()
        lv.undeclare()
        auv.close()
        usv.close()
