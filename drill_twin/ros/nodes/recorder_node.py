"""``drill_recorder``: record topics, as received (raw CDR), into an MCAP file.

Console script ``recorder_node --output run.mcap [--overwrite] [--topics T ...]``; SIGINT or
SIGTERM finishes the file (summary, index) and exits 0, a write failure (disk full) exits 1,
a bad output path exits 2 before anything starts.

Topics (parameter ``topics``, default: the rig's, :data:`drill_twin.live.topics.RIG_TOPICS`)
are subscribed with ``raw=True``: the bytes DDS delivers are written untouched. A topic of
known type (the rig's, or given as ``name:pkg/msg/Type``) is subscribed at once, reliable;
any other is subscribed when discovery shows its type, with the QoS that matches every
publisher (reliable only if all are, as rosbag2 does). ``log_time`` is the node clock at
receipt; ``publish_time`` the message's own stamp (JointState ``header.stamp``, Clock) or,
for messages without one, ``log_time``. The file layout is :mod:`drill_twin.recording.writer`.

Namespaces: each topic is subscribed relative to the node's namespace (``-r __ns:=/rig1``
records ``/rig1/drill/joint_states``; ``/clock`` follows a ``/clock:=...`` remap) and stored
under the name it was given, the contract's (``/drill/joint_states``), so ``report``,
``replay`` and ``observe`` read a namespaced rig's file like any other.
"""

from __future__ import annotations

import importlib
import sys

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

from drill_twin.live.topics import RIG_TOPICS, local
from drill_twin.recording import msgdefs
from drill_twin.recording.cdr import leading_stamp_ns
from drill_twin.recording.offered_qos import adapt_to_offers
from drill_twin.recording.output import OutputPathError
from drill_twin.recording.writer import (DEFAULT_CHUNK_BYTES, DEFAULT_CHUNK_INTERVAL_S, Counts,
                                         RecordingWriter)

NODE_NAME = "drill_recorder"
DEFAULT_TOPICS = tuple(name for name, _ in RIG_TOPICS)
KNOWN_TYPES = dict(RIG_TOPICS)
QUEUE_DEPTH = 1000          # 1 s of joint states at 1 kHz buffered while a chunk is written


def parse_topic(spec: str) -> tuple[str, str | None]:
    """``/name`` or ``/name:pkg/msg/Type`` -> (name, type or None)."""
    name, _, type_name = spec.partition(":")
    return name, (msgdefs.canonical_type(type_name) if type_name else KNOWN_TYPES.get(name))


def message_class(type_name: str):
    pkg, name = msgdefs.split_type(type_name)
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class RecorderNode(Node):
    """Record ``topics`` into ``output_path``; ``close()`` finishes the file.

    ``counts`` (received vs written per topic), ``failed`` (the reason, after a write error)
    and ``stop_future`` (done when recording stopped on an error) are for the rig and tests.
    """

    def __init__(self, context=None, output_path=None, topics=None, overwrite=False,
                 **node_kwargs):
        super().__init__(NODE_NAME, context=context, **node_kwargs)
        p = self._declare(output_path, topics, overwrite)
        self.stop_future = Future()
        self.failed: str | None = None
        self._closed = False
        self._received: dict[str, int] = {}
        self._subs, self._types, self._reliable, self._pending = {}, {}, {}, set()
        self._warned: set[str] = set()
        self._stamped: dict[str, bool] = {}     # {topic: its type starts with a stamp}
        # {topic: the most writers a subscription of it ever matched} (the rig's graph guard)
        self.matched_writers: dict[str, int] = {}
        try:
            self.writer = RecordingWriter(
                p["output_path"], overwrite=p["overwrite"],
                chunk_size_bytes=p["chunk_size_bytes"], chunk_interval_s=p["chunk_interval_s"])
        except (OutputPathError, ValueError):
            super().destroy_node()
            raise
        self._depth = p["queue_depth"]
        for spec in p["topics"]:
            name, type_name = parse_topic(spec)
            self._received[name] = 0
            if type_name:
                self._subscribe(name, type_name, reliable=True)
            else:
                self._pending.add(name)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._flush_timer = self.create_timer(min(0.1, p["chunk_interval_s"] / 5),
                                              self._on_flush_timer, clock=steady)
        self._discovery_timer = self.create_timer(0.25, self._on_discovery, clock=steady)
        self.get_logger().info(f"recording {', '.join(sorted(self._received))} "
                               f"to {self.writer.path}")

    def _declare(self, output_path, topics, overwrite) -> dict:
        def param(name, default, description):
            return self.declare_parameter(
                name, default, ParameterDescriptor(description=description, read_only=True)).value

        values = {
            "output_path": param("output_path", "", "MCAP file to write"),
            "topics": param("topics", list(DEFAULT_TOPICS),
                            "topics to record, each /name or /name:pkg/msg/Type"),
            "overwrite": param("overwrite", False, "replace an existing output file"),
            "chunk_interval_s": param("chunk_interval_s", DEFAULT_CHUNK_INTERVAL_S,
                                      "close a chunk once its first message is this old [s]"),
            "chunk_size_bytes": param("chunk_size_bytes", DEFAULT_CHUNK_BYTES,
                                      "close a chunk at this uncompressed size [bytes]"),
            "queue_depth": param("queue_depth", QUEUE_DEPTH, "subscription history depth"),
        }
        if output_path is not None:
            values["output_path"] = str(output_path)
        if topics is not None:
            values["topics"] = list(topics)
        values["overwrite"] = bool(overwrite or values["overwrite"])
        return values

    # ---- subscriptions ----------------------------------------------------------------
    def _qos(self, reliable: bool, latched: bool = False) -> QoSProfile:
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=self._depth,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)

    def _subscribe(self, topic: str, type_name: str, reliable: bool, latched: bool = False):
        try:
            cls = message_class(type_name)
        except (ImportError, AttributeError, LookupError) as exc:
            self._warn_once(topic, f"cannot record {topic}: type {type_name} not installed ({exc})")
            return
        if topic in self._subs:
            self.destroy_subscription(self._subs.pop(topic))
        self._types[topic], self._reliable[topic] = type_name, reliable
        self._stamped[topic] = msgdefs.has_leading_stamp(type_name)
        self._subs[topic] = self.create_subscription(
            cls, local(topic), lambda data, t=topic: self._on_message(t, data),
            self._qos(reliable, latched), raw=True, event_callbacks=SubscriptionEventCallbacks(
                matched=lambda info, t=topic: self._on_matched(t, info)))

    def _on_matched(self, topic: str, info) -> None:
        self.matched_writers[topic] = max(self.matched_writers.get(topic, 0), info.total_count)

    def _on_discovery(self) -> None:
        """Subscribe topics whose type discovery now shows; follow best-effort publishers."""
        if self._closed:
            return
        graph = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            if self._resolved(topic) in graph:
                self._pending.discard(topic)
                reliability, durability = adapt_to_offers(self._offers(topic))
                self._subscribe(topic, graph[self._resolved(topic)][0], reliability == "reliable",
                                durability == "transient_local")
        for topic, type_name in list(self._types.items()):
            seen = graph.get(self._resolved(topic), [])
            if seen and type_name not in seen:
                self._warn_once(topic, f"{topic} has type {seen[0]}, not {type_name}; "
                                "not recorded (give /name:pkg/msg/Type)")
            elif self._reliable[topic] and adapt_to_offers(self._offers(topic))[0] != "reliable":
                self.get_logger().warning(f"{topic}: a publisher is best effort; "
                                          "subscribing best effort")
                self._subscribe(topic, type_name, reliable=False)

    def _offers(self, topic: str) -> list:
        return [i.qos_profile for i in self.get_publishers_info_by_topic(local(topic))]

    def _resolved(self, topic: str) -> str:
        """The graph's name of a recorded topic: in this node's namespace, remapped."""
        return self.resolve_topic_name(local(topic))

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().error(text)

    # ---- recording --------------------------------------------------------------------
    def _now_ns(self) -> int:
        """The node clock now [ns] (sim time if it is on), without the Time object that
        ``get_clock().now()`` builds: read once per message."""
        handle = self.get_clock().handle
        with handle:
            return handle.get_now().nanoseconds

    def _on_message(self, topic: str, data: bytes) -> None:
        self._received[topic] += 1
        if self.failed or self._closed:
            return
        now_ns = self._now_ns()
        if not self.writer.has_topic(topic):
            infos = self.get_publishers_info_by_topic(local(topic))
            hashes = [str(i.topic_type_hash) for i in infos if str(i.topic_type_hash)]
            try:
                self.writer.add_topic(topic, self._types[topic], [i.qos_profile for i in infos],
                                      type_hash=hashes[0] if hashes else None)
            except msgdefs.DefinitionNotFound as exc:
                self._warn_once(topic, f"cannot record {topic}: {exc}")
                return
        publish_ns = now_ns
        if self._stamped[topic] and len(data) >= 12:
            publish_ns = leading_stamp_ns(data)
        if not self.writer.write(topic, data, now_ns, publish_ns) or self.writer.failed:
            self._stop()

    def _on_flush_timer(self) -> None:
        if not (self.failed or self._closed):
            self.writer.tick()
            if self.writer.failed:
                self._stop()

    def _stop(self) -> None:
        """A write failed: stop recording (the rig carries on), say why, once."""
        if self.failed is None and self.writer.failed:
            self.failed = self.writer.failed
            self.get_logger().error(self.failed)
            for sub in self._subs.values():
                self.destroy_subscription(sub)
            self._subs.clear()
            if not self.stop_future.done():
                self.stop_future.set_result(self.failed)

    @property
    def topics(self) -> list:
        """The topic names this recorder records (subscribed or waiting for discovery)."""
        return sorted(self._received)

    @property
    def counts(self) -> Counts:
        written = {t: 0 for t in self._received}
        written.update(self.writer.written)
        return Counts(received=dict(self._received), written=written)

    def close(self) -> Counts:
        """Stop receiving, finish the file (summary, index, footer); idempotent. Returns and
        logs the received vs written counts."""
        if not self._closed:
            self._closed = True
            for sub in self._subs.values():
                self.destroy_subscription(sub)
            self._subs.clear()
            self.writer.close()
            if self.writer.failed and self.failed is None:
                self._stop()
            counts = self.counts
            self.get_logger().info(f"closed {self.writer.path}: " + "; ".join(counts.lines()))
        return self.counts

    def destroy_node(self):
        self.close()
        return super().destroy_node()


def _options(parser) -> None:
    parser.add_argument("--output", "-o", help="MCAP file to write (or the output_path "
                        "parameter)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing file")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to record, each "
                        f"/name or /name:pkg/msg/Type (default: {' '.join(DEFAULT_TOPICS)})")


def _build(opts, **node_kwargs) -> RecorderNode:
    return RecorderNode(output_path=opts.output, topics=opts.topics, overwrite=opts.overwrite,
                        **node_kwargs)


def _finish(node: RecorderNode, code: int) -> int:
    """Finish the file, print what was received and written; a write failure exits 1."""
    from drill_twin.run.exits import EXIT_FAILED

    counts = node.close()
    print("\n".join(counts.lines()), flush=True)
    if node.failed:
        print(f"recorder_node: error: {node.failed}", file=sys.stderr)
        return EXIT_FAILED
    return code


def main(args=None) -> int:
    """``recorder_node``: record until SIGINT/SIGTERM (exit 0), then finish the file and print
    the counts; a write failure (disk full) exits 1, a bad output path 2."""
    from drill_twin.ros.spin import run_node

    return run_node(RecorderNode, args, prog="recorder_node", description=__doc__,
                    options=_options, build=_build, finish=_finish, parameter_help=False)


if __name__ == "__main__":
    sys.exit(main())
