"""The Foxglove bridge (`arm foxglove`, `python -m arm_rostools.foxglove`): a Foxglove WebSocket
client written here (tornado's websocket client, RFC 6455, subprotocol `foxglove.sdk.v1`: the
protocol once called `foxglove.websocket.v1`) against a bridge process in its own ROS domain,
fed by rclpy publishers of this process."""

from __future__ import annotations

import asyncio
import json
import queue
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ros_node

from arm_rostools.bags.schema import message_definition
from arm_rostools.foxglove import BridgeError, TopicSpec, node_launch, parse_topic_spec
from arm_rostools.launch import Graph, NodeSpec
from arm_rostools.ros_env import DomainLease, ros_environment

ARM = Path(sys.executable).parent / "arm"
#: The SDK (0.30) speaks the Foxglove WebSocket protocol v1 under its new subprotocol name; it
#: refuses the old name `foxglove.websocket.v1` (docs/decisions.md).
SUBPROTOCOL = "foxglove.sdk.v1"
OP_MESSAGE_DATA = 0x01
JS, JS_TYPE = "/arm/joint_states", "sensor_msgs/msg/JointState"
K, K_TYPE = "/arm/impedance/stiffness", "std_msgs/msg/Float64MultiArray"
UNTYPED, UNTYPED_TYPE = "/test/untyped", "std_msgs/msg/String"
N = 50  # messages per topic checked byte for byte
DEADLINE_S = 30.0


# --------------------------------------------------------------------------------------------
# No ROS graph


def test_topic_specs_parse_and_reject_one_line():
    assert parse_topic_spec("arm/joint_states:sensor_msgs/JointState") == TopicSpec(JS, JS_TYPE)
    assert parse_topic_spec("/x") == TopicSpec("/x", None)
    assert parse_topic_spec(f"{JS}:{JS_TYPE}").arg() == f"{JS}:{JS_TYPE}"
    for bad in ("", ":std_msgs/msg/String", "/x:nonsense", "/a b:std_msgs/msg/String"):
        with pytest.raises(BridgeError) as err:
            parse_topic_spec(bad)
        assert "\n" not in str(err.value)


def test_node_launch_is_a_valid_graph_node():
    kwargs = node_launch({JS: JS_TYPE, K: K_TYPE}, port=9001)
    assert kwargs == {"module": "arm_rostools.foxglove", "on_exit": "ignore",
                      "args": [f"{JS}:{JS_TYPE}", f"{K}:{K_TYPE}", "--port", "9001",
                               "--host", "127.0.0.1"]}
    graph = Graph([NodeSpec("foxglove", **kwargs)], name="fox")
    graph.validate()
    cmd = graph.command("foxglove", "/tmp")
    assert "arm_rostools.foxglove" in cmd
    assert cmd[-5:] == [*kwargs["args"][-2:], "--ros-args", "-r", "__node:=foxglove"]
    with pytest.raises(BridgeError):
        node_launch(["/x:bad"])


def test_arm_foxglove_serves_the_pipeline_topics_by_default():
    from arm_bringup.cli.main import _pipeline_topics, build_parser
    from arm_bringup.stages import PIPELINE
    from arm_rostools.cli.foxglove import topic_specs

    args = build_parser().parse_args(["foxglove"])
    assert (args.port, args.host) == (8765, "127.0.0.1")
    specs = topic_specs(args, _pipeline_topics)
    assert [(s.topic, s.type_name) for s in specs] == [
        (t, PIPELINE.type_name(t)) for t in PIPELINE.topics()]
    args = build_parser().parse_args(["foxglove", "--topics", f"{JS},{K}:{K_TYPE}"])
    assert topic_specs(args, _pipeline_topics) == [TopicSpec(JS), TopicSpec(K, K_TYPE)]


def _taken_port() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    sock.listen()
    return sock


@pytest.mark.parametrize("command", [
    [str(ARM), "foxglove"],
    [sys.executable, "-m", "arm_rostools.foxglove", f"{JS}:{JS_TYPE}"],
])
@pytest.mark.integration
def test_port_in_use_is_a_one_line_error_exit_2(command):
    with _taken_port() as sock, DomainLease() as lease:
        port = sock.getsockname()[1]
        done = subprocess.run([*command, "--port", str(port)], capture_output=True, text=True,
                              env=ros_environment(lease.domain_id), timeout=DEADLINE_S)
    assert done.returncode == 2, done
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and f"127.0.0.1:{port}" in lines[0] and "in use" in lines[0], lines


def test_bad_type_is_a_one_line_error_exit_2():
    done = subprocess.run([sys.executable, "-m", "arm_rostools.foxglove", "/x:nope/msg/Nope",
                           "--port", "0"], capture_output=True, text=True, timeout=DEADLINE_S)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "nope/msg/Nope" in done.stderr


# --------------------------------------------------------------------------------------------
# A bridge process, a WebSocket client and rclpy publishers


class BridgeProcess:
    """``python -m arm_rostools.foxglove ... --port 0`` in ``domain_id``; stdout lines are read
    by a thread (the first one names the port)."""

    def __init__(self, domain_id: int, args: list[str]) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "arm_rostools.foxglove", *args, "--port", "0",
             "--ros-args", "-r", "__node:=test_foxglove"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env=ros_environment(domain_id))
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.stdout: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.stdout.append(line.rstrip("\n"))
            self.lines.put(line.rstrip("\n"))
        self.lines.put(None)

    def port(self) -> int:
        line = self.lines.get(timeout=DEADLINE_S)
        assert line and line.startswith("Foxglove bridge on ws://localhost:"), \
            (line, self.proc.stderr.read() if line is None else "")
        return int(line.split("ws://localhost:")[1].split()[0])

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()


class FoxgloveClient:
    """A minimal Foxglove WebSocket protocol client: JSON ops and binary messageData."""

    def __init__(self, conn) -> None:
        self.conn = conn
        self.json: list[dict] = []
        self.data: dict[int, list[bytes]] = {}  # subscription id -> payloads, in order
        self.closed = False

    @classmethod
    async def connect(cls, port: int) -> FoxgloveClient:
        from tornado.websocket import websocket_connect

        conn = await asyncio.wait_for(websocket_connect(f"ws://127.0.0.1:{port}",
                                                        subprotocols=[SUBPROTOCOL]), DEADLINE_S)
        assert conn.selected_subprotocol == SUBPROTOCOL
        return cls(conn)

    async def pump(self, timeout: float) -> bool:
        """Read one message (up to ``timeout`` s); False when none came."""
        try:
            msg = await asyncio.wait_for(self.conn.read_message(), timeout)
        except TimeoutError:
            return False
        if msg is None:
            self.closed = True
        elif isinstance(msg, bytes):
            assert msg[0] == OP_MESSAGE_DATA, msg[:1]
            sub_id, _log_time = struct.unpack_from("<IQ", msg, 1)
            self.data.setdefault(sub_id, []).append(msg[13:])
        else:
            self.json.append(json.loads(msg))
        return True

    async def until(self, condition, what: str) -> None:
        deadline = time.monotonic() + DEADLINE_S
        while not condition():
            if self.closed or time.monotonic() > deadline:
                raise AssertionError(f"no {what} within {DEADLINE_S:g} s "
                                     f"(closed: {self.closed})")
            await self.pump(0.05)

    def channels(self) -> dict[str, dict]:
        out = {}
        for op in self.json:
            if op["op"] == "advertise":
                out.update({c["topic"]: c for c in op["channels"]})
        return out

    def send(self, op: dict) -> None:
        self.conn.write_message(json.dumps(op))


def _joint_state(i: int, frame: str = "cockpit"):
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = i // 1000, (i % 1000) * 1_000_000
    msg.header.frame_id = frame
    msg.name = ["shoulder_elevation", "elbow_flexion"]
    msg.position = [0.001 * i, -0.5 - i]
    return msg


def _stiffness(i: int):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=f"wrench stamp_ns={i}", size=6, stride=36),
                      MultiArrayDimension(label="displacement", size=6, stride=6)]
    msg.data = [float(i * 36 + j) for j in range(36)]
    return msg


@pytest.mark.ros
def test_bridge_serves_topics_live_byte_identical_and_stops_cleanly(monkeypatch):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from arm_pipeline.qos import rclpy_profile

    with DomainLease() as lease, ros_node(lease.domain_id, monkeypatch, "fox_test") as (node, _):
        # the pipeline's QoS: reliable, keep-last 100 000 (the bridge must still match it)
        pubs = {JS: node.create_publisher(_joint_state(0).__class__, JS, rclpy_profile()),
                K: node.create_publisher(_stiffness(0).__class__, K, rclpy_profile())}
        make = {JS: _joint_state, K: _stiffness}
        untyped_pub = node.create_publisher(String, UNTYPED, 10)
        bridge = BridgeProcess(lease.domain_id, [f"{JS}:{JS_TYPE}", f"{K}:{K_TYPE}", UNTYPED])
        try:
            port = bridge.port()
            asyncio.run(_scenario(port, bridge, pubs, make, untyped_pub, serialize_message))
        finally:
            bridge.close()


async def _scenario(port, bridge, pubs, make, untyped_pub, serialize) -> None:
    client = await FoxgloveClient.connect(port)
    await client.until(lambda: any(o["op"] == "serverInfo" for o in client.json), "serverInfo")
    # typed topics are advertised at once; the untyped one once its publisher is discovered
    await client.until(lambda: {JS, K, UNTYPED} <= set(client.channels()), "advertise")
    channels = client.channels()
    for topic, type_name in ((JS, JS_TYPE), (K, K_TYPE), (UNTYPED, UNTYPED_TYPE)):
        ch = channels[topic]
        assert ch["encoding"] == "cdr"
        assert ch["schemaName"] == type_name
        assert (ch["schemaEncoding"], ch["schema"]) == message_definition(type_name)
    sub_ids = {JS: 1, K: 2}
    client.send({"op": "subscribe", "subscriptions": [
        {"id": sub_ids[t], "channelId": channels[t]["id"]} for t in (JS, K)]})

    async def until_pub(condition, what):
        deadline = time.monotonic() + DEADLINE_S
        while not condition():
            assert time.monotonic() < deadline, f"no {what} within {DEADLINE_S:g} s"
            await client.pump(0.02)

    # a client subscribes -> the bridge subscribes to the ROS topic (and only then)
    await until_pub(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()),
                    "bridge subscriptions")
    assert untyped_pub.get_subscription_count() == 0  # nobody watches it
    # warm-up: the bridge's best-effort reader may not have matched our writer yet when our
    # writer has matched it; publish until a message of each topic has come through
    warm = 0
    while not all(client.data.get(sub_ids[t]) for t in pubs):
        assert warm < 10 * N and not client.closed, "no message came through the bridge"
        for topic, pub in pubs.items():
            if not client.data.get(sub_ids[topic]):
                pub.publish(serialize(make[topic](10_000 + warm)))
        warm += 1
        await client.pump(0.05)
    # the checked messages: CDR bytes from rclpy, published raw, must arrive byte-identical
    sent = {t: [serialize(make[t](i)) for i in range(N)] for t in pubs}
    for i in range(N):
        for topic, pub in pubs.items():
            pub.publish(sent[topic][i])
    checked = {t: set(sent[t]) for t in pubs}

    def received(topic):
        return [p for p in client.data.get(sub_ids[topic], []) if p in checked[topic]]

    await client.until(lambda: all(len(received(t)) >= N for t in pubs), "checked messages")
    for topic in pubs:
        assert received(topic) == sent[topic], topic  # all, in order, byte for byte
    # unsubscribing one channel drops that ROS subscription
    client.send({"op": "unsubscribe", "subscriptionIds": [sub_ids[K]]})
    await until_pub(lambda: pubs[K].get_subscription_count() == 0, "unsubscribe")
    assert pubs[JS].get_subscription_count() >= 1
    # SIGINT: the bridge stops, closes the connection and says what it forwarded
    bridge.proc.send_signal(signal.SIGINT)
    await client.until(lambda: client.closed, "close of the connection")
    deadline = time.monotonic() + DEADLINE_S
    while bridge.proc.poll() is None:
        assert time.monotonic() < deadline, "bridge did not exit after SIGINT"
        await asyncio.sleep(0.02)
    assert bridge.proc.returncode == 0, bridge.proc.stderr.read()
    while bridge.lines.get(timeout=DEADLINE_S) is not None:
        pass
    assert bridge.stdout[-1].startswith("Foxglove bridge stopped: forwarded "), bridge.stdout
    assert "Traceback" not in bridge.proc.stderr.read()


@pytest.mark.ros
def test_clients_connect_subscribe_and_leave_and_the_bridge_keeps_serving(monkeypatch):
    """Three cycles of connect, subscribe, receive and disconnect while messages keep coming
    (the last client gone each time, the bridge's last ROS subscription dropped, as when a
    viewer is closed during a run): the bridge process stays up, serves the
    next client, and ends with exit 0 on SIGINT with no traceback. Before the pump's fix the
    first disconnect ended it with 'RCLError: failed to wait on wait set: wait set is empty',
    exit 1."""
    from rclpy.serialization import serialize_message

    from arm_pipeline.qos import rclpy_profile

    with DomainLease() as lease, ros_node(lease.domain_id, monkeypatch, "fox_cycles") as (
            node, ex):
        pub = node.create_publisher(_joint_state(0).__class__, JS, rclpy_profile())
        bridge = BridgeProcess(lease.domain_id, [f"{JS}:{JS_TYPE}"])
        try:
            port = bridge.port()

            async def cycles() -> None:
                for cycle in range(3):
                    client = await FoxgloveClient.connect(port)
                    await client.until(lambda c=client: JS in c.channels(), "advertise")
                    client.send({"op": "subscribe", "subscriptions": [
                        {"id": 7, "channelId": client.channels()[JS]["id"]}]})
                    i = 0
                    while not client.data.get(7):
                        assert i < 20 * N and not client.closed, f"cycle {cycle}: no message"
                        pub.publish(serialize_message(_joint_state(cycle * 100_000 + i)))
                        i += 1
                        await client.pump(0.05)
                    client.conn.close()
                    # the bridge drops its ROS subscription once nobody watches; messages
                    # keep coming meanwhile, as in a run (the crash needed a ready wait)
                    deadline = time.monotonic() + DEADLINE_S
                    while pub.get_subscription_count() > 0:
                        assert time.monotonic() < deadline, f"cycle {cycle}: still subscribed"
                        pub.publish(serialize_message(_joint_state(cycle * 100_000 + i)))
                        i += 1
                        await asyncio.sleep(0.001)
                    # give the bridge's loop turns with no subscription left, then check it
                    for _ in range(10):
                        ex.spin_once(timeout_sec=0.02)
                        await asyncio.sleep(0.02)
                    assert bridge.proc.poll() is None, (cycle, bridge.proc.stderr.read())

            asyncio.run(cycles())
            bridge.proc.send_signal(signal.SIGINT)
            assert bridge.proc.wait(timeout=DEADLINE_S) == 0, bridge.proc.stderr.read()
            err = bridge.proc.stderr.read()
            assert "Traceback" not in err and "RCLError" not in err, err
        finally:
            bridge.close()


# --------------------------------------------------------------------------------------------
# The subprotocol gate: the old name answered with what to update, everything else relayed


def _upgrade(port: int, subprotocols: list[str]) -> bytes:
    """Send a WebSocket upgrade request offering ``subprotocols`` (none: no header) over a raw
    socket and return everything the server sends until it closes the connection."""
    import base64
    import os

    key = base64.b64encode(os.urandom(16)).decode()
    lines = ["GET / HTTP/1.1", f"Host: 127.0.0.1:{port}", "Upgrade: websocket",
             "Connection: Upgrade", f"Sec-WebSocket-Key: {key}", "Sec-WebSocket-Version: 13"]
    if subprotocols:
        lines.append(f"Sec-WebSocket-Protocol: {', '.join(subprotocols)}")
    with socket.create_connection(("127.0.0.1", port), timeout=DEADLINE_S) as sock:
        sock.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        out = b""
        while data := sock.recv(65536):
            out += data
    return out


def test_the_old_subprotocol_is_answered_with_what_to_update_and_one_line():
    from arm_rostools.foxglove.bridge import (
        OLD_SUBPROTOCOL,
        OLD_SUBPROTOCOL_ANSWER,
        SUBPROTOCOL,
        FoxgloveBridge,
    )

    refused: list[str] = []
    with FoxgloveBridge("127.0.0.1", 0, on_refused=refused.append) as bridge:
        answer = _upgrade(bridge.port, [OLD_SUBPROTOCOL])
        head, _, body = answer.partition(b"\r\n\r\n")
        assert head.split(b"\r\n")[0] == b"HTTP/1.1 400 Bad Request"
        assert f"Content-Length: {len(body)}".encode() in head.split(b"\r\n")
        assert body.decode() == OLD_SUBPROTOCOL_ANSWER
        assert SUBPROTOCOL in body.decode() and "lichtblick#819" in body.decode()
        # the SDK's own answer to a request without a subprotocol passes through unchanged
        assert _upgrade(bridge.port, []) == (b"HTTP/1.1 400 Bad Request\r\n\r\n"
                                             b"Missing expected sec-websocket-protocol header")
    assert len(refused) == 1, refused
    assert "\n" not in refused[0]
    assert f"offered the subprotocol {OLD_SUBPROTOCOL};" in refused[0]
    assert f"speaks {SUBPROTOCOL}" in refused[0]


def test_the_refusal_line_goes_to_stderr_by_default(capfd):
    from arm_rostools.foxglove.bridge import OLD_SUBPROTOCOL, FoxgloveBridge

    with FoxgloveBridge("127.0.0.1", 0) as bridge:
        assert _upgrade(bridge.port, [OLD_SUBPROTOCOL]).startswith(b"HTTP/1.1 400 ")
    err = capfd.readouterr().err
    lines = [line for line in err.splitlines() if OLD_SUBPROTOCOL in line]
    assert len(lines) == 1 and lines[0].startswith("Foxglove bridge: refused"), err


def test_clients_of_the_current_name_are_relayed_byte_for_byte_and_closed_at_stop():
    """A client offering both names (as Lichtblick from #819 does) gets foxglove.sdk.v1 through
    the gate: serverInfo, the channel, and every published payload unchanged and in order;
    closing the bridge closes its connection."""
    from arm_rostools.foxglove.bridge import OLD_SUBPROTOCOL, SUBPROTOCOL, FoxgloveBridge

    async def scenario(bridge: FoxgloveBridge) -> None:
        from tornado.websocket import websocket_connect

        conn = await asyncio.wait_for(websocket_connect(
            f"ws://127.0.0.1:{bridge.port}", subprotocols=[OLD_SUBPROTOCOL, SUBPROTOCOL]),
            DEADLINE_S)
        assert conn.selected_subprotocol == SUBPROTOCOL
        client = FoxgloveClient(conn)
        await client.until(lambda: any(o["op"] == "serverInfo" for o in client.json),
                           "serverInfo")
        await client.until(lambda: UNTYPED in client.channels(), "advertise")
        client.send({"op": "subscribe", "subscriptions": [
            {"id": 3, "channelId": client.channels()[UNTYPED]["id"]}]})
        deadline = time.monotonic() + DEADLINE_S
        while UNTYPED not in bridge.demanded():
            assert time.monotonic() < deadline, "the subscription did not reach the server"
            await client.pump(0.02)
        sent = [b"\x00\x01\x00\x00" + struct.pack("<I", 6) + f"m{i:04d}".encode() + b"\x00"
                for i in range(N)]
        for i, payload in enumerate(sent):
            bridge.publish(UNTYPED, payload, 1_000 + i)
        await client.until(lambda: len(client.data.get(3, [])) >= N, "the published messages")
        assert client.data[3] == sent
        bridge.close()
        await client.until(lambda: client.closed, "close of the connection")

    refused: list[str] = []
    with FoxgloveBridge("127.0.0.1", 0, on_refused=refused.append) as bridge:
        bridge.advertise(UNTYPED, UNTYPED_TYPE)
        asyncio.run(scenario(bridge))
    assert refused == []


@pytest.mark.ros
def test_the_bridge_process_prints_one_line_for_an_old_client():
    """`python -m arm_rostools.foxglove`: an old client is one line on stderr, the bridge
    keeps serving (a current client connects after it) and exits 0 on SIGINT."""
    from arm_rostools.foxglove.bridge import OLD_SUBPROTOCOL

    with DomainLease() as lease:
        bridge = BridgeProcess(lease.domain_id, [f"{UNTYPED}:{UNTYPED_TYPE}"])
        try:
            port = bridge.port()
            assert _upgrade(port, [OLD_SUBPROTOCOL]).startswith(b"HTTP/1.1 400 ")

            async def connect() -> None:
                client = await FoxgloveClient.connect(port)
                await client.until(lambda: UNTYPED in client.channels(), "advertise")
                client.conn.close()

            asyncio.run(connect())
            bridge.proc.send_signal(signal.SIGINT)
            assert bridge.proc.wait(timeout=DEADLINE_S) == 0
            err = bridge.proc.stderr.read()
        finally:
            bridge.close()
    lines = [line for line in err.splitlines() if OLD_SUBPROTOCOL in line]
    assert len(lines) == 1 and f"offered the subprotocol {OLD_SUBPROTOCOL};" in lines[0], err
    assert "Traceback" not in err
