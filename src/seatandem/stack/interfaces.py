"""The small interfaces of a vehicle's software stack (paper Fig 13; DESIGN.md).

A `Node` is a named module with declared input and output topics, a period, and a pure
``step(t, inputs) -> outputs``: ``inputs`` maps each input topic to its latest message (or
None if nothing arrived yet, as a ROS topic with depth 1), ``outputs`` maps output topics to
the messages to publish this step (absent or None: publish nothing).

A `Transport` moves messages by topic: ``publish(topic, msg)``, ``subscribe(topic, type,
callback)``, ``close()``. The in-process LocalBus and the Zenoh bus implement it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Node(Protocol):
    name: str
    inputs: Mapping[str, type]  # topic -> message type
    outputs: Mapping[str, type]
    period: float  # s

    def step(self, t: float, inputs: Mapping[str, Any]) -> Mapping[str, Any]: ...


@runtime_checkable
class Transport(Protocol):
    def publish(self, topic: str, msg: Any) -> None: ...

    def subscribe(self, topic: str, msg_type: type, callback: Callable[[str, Any], None]) -> None: ...

    def close(self) -> None: ...
