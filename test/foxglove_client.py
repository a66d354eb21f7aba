"""A real Foxglove WebSocket client for the tests (the ``websockets`` package), independent of
the server library: the protocol handshake with the server's subprotocol, ``serverInfo`` and
``advertise``, ``subscribe``, then binary frames (0x01 message data, 0x02 time) parsed by
hand per the protocol spec and payloads decoded with rosbags from the advertised ``ros2msg``
schema text.

:class:`FoxgloveClient` reads on its own thread; ``stalled=True`` never reads after the
subscription (receive buffer and the library's frame queue kept tiny, so the TCP window
closes and the server sees a client that stopped reading).
"""

from __future__ import annotations

import json
import socket
import struct
import threading
import time
from urllib.parse import urlparse

SUBPROTOCOL = "foxglove.sdk.v1"
OP_MESSAGE, OP_TIME = 0x01, 0x02
DEADLINE_S = 20.0


class FoxgloveClient:
    def __init__(self, url: str, stalled: bool = False, quit_after: tuple | None = None):
        from websockets.sync.client import connect

        u = urlparse(url)
        sock = socket.socket(socket.AF_INET6 if ":" in u.hostname else socket.AF_INET)
        if stalled:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        sock.settimeout(DEADLINE_S)
        sock.connect((u.hostname, u.port))
        self.ws = connect(url, sock=sock, subprotocols=[SUBPROTOCOL], max_size=None,
                          max_queue=1 if stalled else 4096,
                          open_timeout=DEADLINE_S).__enter__()
        self.subprotocol = self.ws.subprotocol
        self.local_port = sock.getsockname()[1]
        self.server_info = json.loads(self.ws.recv(timeout=DEADLINE_S))
        self.channels: dict[str, dict] = {}            # topic -> advertised channel
        self.messages: dict[str, list] = {}            # topic -> [(timestamp ns, payload)]
        self.times: list[int] = []
        self.closed = threading.Event()
        self.aborted = False
        self._sub_topic: dict[int, str] = {}
        self._cond = threading.Condition()
        self._thread = None
        self.stalled = stalled
        self.quit_after = quit_after      # (topic, n): drop the connection after n messages

    # ---- protocol -------------------------------------------------------------------
    def _handle(self, frame) -> None:
        if self.aborted:              # a dropped viewer reads nothing more
            return
        if isinstance(frame, str):
            doc = json.loads(frame)
            if doc.get("op") == "advertise":
                for ch in doc["channels"]:
                    self.channels[ch["topic"]] = ch
            return
        op = frame[0]
        if op == OP_MESSAGE:
            sub_id, stamp = struct.unpack_from("<IQ", frame, 1)
            topic = self._sub_topic[sub_id]
            self.messages.setdefault(topic, []).append((stamp, frame[13:]))
            if self.quit_after and self.quit_after == (topic, len(self.messages[topic])):
                self.abort()
        elif op == OP_TIME:
            self.times.append(struct.unpack_from("<Q", frame, 1)[0])

    def wait_advertised(self, topics) -> None:
        """Read (on this thread) until every topic in ``topics`` is advertised."""
        deadline = time.monotonic() + DEADLINE_S
        while not set(topics) <= set(self.channels):
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"advertised {sorted(self.channels)}, not {sorted(topics)}")
            self._handle(self.ws.recv(timeout=left))

    def subscribe(self, topics) -> None:
        """Subscribe to ``topics`` (advertised first); then read on a thread unless stalled."""
        self.wait_advertised(topics)
        subs = []
        for sub_id, topic in enumerate(topics, start=1):
            self._sub_topic[sub_id] = topic
            subs.append({"id": sub_id, "channelId": self.channels[topic]["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        if not self.stalled:
            self._thread = threading.Thread(target=self._read, daemon=True)
            self._thread.start()

    def _read(self) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            for frame in self.ws:
                with self._cond:
                    self._handle(frame)
                    self._cond.notify_all()
        except (ConnectionClosed, OSError):
            pass
        finally:
            self.closed.set()
            with self._cond:
                self._cond.notify_all()

    def wait_for(self, condition, what: str, timeout_s: float = DEADLINE_S) -> None:
        """Block until ``condition()`` holds (checked on every frame); AssertionError at the
        deadline naming ``what``."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not condition():
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"timed out after {timeout_s:g} s waiting for {what}")
                self._cond.wait(min(left, 0.5))

    def drain(self) -> int:
        """Stalled client, after the server stopped: read what is still buffered, up to the
        connection's end; returns the frames read."""
        from websockets.exceptions import ConnectionClosed

        n = 0
        try:
            while True:
                self._handle(self.ws.recv(timeout=DEADLINE_S))
                n += 1
        except ConnectionClosed:
            return n

    def close(self) -> None:
        try:
            self.ws.close()
        except OSError:           # already dropped (abort) or closed by the server
            pass
        if self._thread is not None:
            self._thread.join(DEADLINE_S)

    def abort(self) -> None:
        """Drop the TCP connection without a closing handshake (a crashed viewer)."""
        self.aborted = True
        self.ws.socket.shutdown(socket.SHUT_RDWR)


def tcp_queues(local_port: int, remote_port: int) -> tuple[int, int] | None:
    """(tx_queue, rx_queue) [bytes] of this machine's IPv4 TCP socket local_port ->
    remote_port (/proc/net/tcp), None if there is none: tx_queue > 0 on the server's side
    means it has data its client did not take."""
    with open("/proc/net/tcp") as f:
        next(f)
        for line in f:
            fields = line.split()
            local, remote = (int(a.split(":")[1], 16) for a in fields[1:3])
            if (local, remote) == (local_port, remote_port):
                tx, rx = (int(x, 16) for x in fields[4].split(":"))
                return tx, rx
    return None


def decoder(channel: dict):
    """A function payload -> message object, from the channel's advertised ros2msg schema,
    by rosbags (an independent CDR reader)."""
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    assert channel["encoding"] == "cdr" and channel["schemaEncoding"] == "ros2msg"
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(channel["schema"], channel["schemaName"]))
    return lambda payload: store.deserialize_cdr(payload, channel["schemaName"])
