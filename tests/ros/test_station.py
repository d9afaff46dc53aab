"""The operator station (`drill_bridge`) against the live graph: the panel's command API, its
refusals, its token and Origin rules on an address beyond 127.0.0.1, its recording, and the
Foxglove bridge as a Foxglove client sees it (a client written here on the `websockets` package
from the protocol's published description, decoding CDR with `rosbags`, not with our code)."""

from __future__ import annotations

import asyncio
import json
import math
import struct
import subprocess
import time

import pytest

from conftest import BIN, ROOT, Station, deadline, free_port, spin_for, spin_until

pytestmark = pytest.mark.skipif(not (BIN / "drill_bridge").is_file(), reason="drill_bridge is not built")


def live_frames(station: Station, seconds: float, token: str | None = None) -> list[dict]:
    """What the panel's WebSocket sends in `seconds`."""
    import websockets

    async def read():
        url = station.url.replace("http://", "ws://") + "api/live" + (f"?token={token}" if token else "")
        out = []
        async with websockets.connect(url) as ws:
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                try:
                    out.append(json.loads(await asyncio.wait_for(ws.recv(), deadline(2))))
                except asyncio.TimeoutError:
                    break
        return out
    return asyncio.run(read())


class TestOnOneStation:
    """The rig as built under one station (the class's); each test puts back the brake it applied."""

    def test_panel_commands_move_the_rig_and_bad_input_is_refused_and_changes_nothing(self, station):
        status, r = station.command({"op": "setpoint", "value": "8"})
        assert status == 200 and r["success"], r
        assert "76.4 rpm" in r["message"], r
        station.wait_settled(8.0, 0.4, 60)
        for raw, says in [("", "empty"), ("NaN", "not a finite number"), ("-1", "negative"),
                          ("1e6", "limits.max_top_drive_speed")]:
            status, r = station.command({"op": "setpoint", "value": raw})
            assert status == 200 and not r["success"] and r["message"].startswith("refused") and says in r["message"], (raw, r)
        # Still at 8 rad/s after the refusals.
        spin_for(station.node, 1.0)
        top, _ = station.read_joint_states()
        assert abs(top - 8.0) < 0.4, top
        # A mode the speed-loop drive cannot take comes back with the controller's own reason.
        status, r = station.command({"op": "mode", "value": "pid_motor"})
        assert not r["success"] and "cannot command drive.kind 'speed_loop'" in r["message"], r
        # A schedule cell that is not a number is refused here; one of the wrong shape by the node.
        status, r = station.command({"op": "schedule", "breakpoints": ["5"], "kp": ["abc"], "ki": ["0.1"], "kd": ["0"]})
        assert not r["success"] and "kp[0]" in r["message"], r
        status, r = station.command({"op": "schedule", "breakpoints": ["5", "10"], "kp": ["1"], "ki": ["0.1"], "kd": ["0"]})
        assert not r["success"] and "schedule" in r["message"], r
        status, r = station.command({"op": "schedule", "breakpoints": ["5", "10"], "kp": ["1", "2"],
                                     "ki": ["0.02", "0.02"], "kd": ["0", "0"]})
        assert r["success"], r
        frames = live_frames(station, 2.0)
        st = [f for f in frames if f["type"] == "status"][-1]
        assert st["mode"] == "gain_scheduled" and st["schedule"]["kp"] == [1.0, 2.0], st
        assert st["setpoint"] == 8.0, st
        samples = [f for f in frames if f["type"] == "samples"]
        assert samples and len(samples[0]["t"]) > 100, [len(f["t"]) for f in samples]  # the history at once
        assert all(len(f["omega_top"]) == len(f["t"]) == len(f["torque"]) for f in samples)
        # The brake slows the bit; release lets it come back.
        before = station.read_joint_states()[1]
        status, r = station.command({"op": "brake", "mode": "sudden", "force": "1"})
        assert r["success"], r
        station.wait_speed(lambda top, bit: bit < before - 1.0, 20)
        status, r = station.command({"op": "brake", "mode": "sudden", "force": "1e9"})
        assert not r["success"] and "force" in r["message"], r  # the plant's own reason
        status, r = station.command({"op": "brake", "mode": "release"})
        assert r["success"], r
        status, r = station.command({"op": "fly"})
        assert not r["success"] and "unknown op" in r["message"], r


    def test_a_page_of_another_origin_may_not_command(self, station):
        status, r = station.command({"op": "setpoint", "value": "9"}, origin="http://evil.example")
        assert status == 403 and "Origin" in r["message"], r
        status, r = station.command({"op": "setpoint", "value": "9"}, origin=station.url.rstrip("/"))
        assert status == 200 and r["success"], r


    def test_the_station_records_a_bag_that_rosbags_reads(self, station):
        from rosbags.highlevel import AnyReader
        status, r = station.command({"op": "record", "action": "start"})
        assert r["success"], r
        path = r["message"].split("recording to ", 1)[1]
        status, r2 = station.command({"op": "record", "action": "start"})
        assert not r2["success"] and "already recording" in r2["message"], r2
        spin_for(station.node, 2.0)
        frames = live_frames(station, 1.0)
        rec = [f for f in frames if f["type"] == "status"][-1]["recording"]
        assert rec["active"] and rec["path"] == path and rec["messages"] > 100, rec
        status, r = station.command({"op": "record", "action": "stop"})
        assert r["success"], r
        n = int(r["message"].split()[1])
        with AnyReader([__import__("pathlib").Path(path)]) as reader:
            counts = {c.topic: c.msgcount for c in reader.connections}
            assert sum(counts.values()) == n, (counts, n)
            assert counts["/joint_states"] > 100, counts
            js = next(reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                      if c.topic == "/joint_states")
            assert list(js.name) == ["top_drive_joint", "bit_joint"]


    def test_a_foxglove_client_gets_joint_states_as_cdr_and_sets_and_calls(self, station):
        from rosbags.typesys import Stores, get_typestore, get_types_from_msg
        store = get_typestore(Stores.ROS2_JAZZY)

        async def act(ws, state):
            ch = {c["topic"]: c for c in state["advertise"]}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 1, "channelId": ch["/joint_states"]["id"]},
                {"id": 2, "channelId": ch["/drill/torque_on_bit"]["id"]}]}))
            await ws.send(json.dumps({"op": "getParameters", "parameterNames": ["drill_controller.controller.mode"], "id": "get1"}))
            await ws.send(json.dumps({"op": "setParameters", "id": "set1", "parameters": [
                {"name": "drill_controller.controller.mode", "value": "pid_motor"}]}))

        state = asyncio.run(foxglove_session(station.foxglove_url, act, 3.0))
        info = state["serverInfo"]
        assert {"clientPublish", "parameters", "services", "time"} <= set(info["capabilities"]), info
        ch = {c["topic"]: c for c in state["advertise"]}
        from drill_experiments.live.topics import TOPICS
        assert set(ch) == set(TOPICS), sorted(ch)
        js_ch = ch["/joint_states"]
        assert js_ch["encoding"] == "cdr" and js_ch["schemaEncoding"] == "ros2msg" and js_ch["schemaName"] == "sensor_msgs/msg/JointState"
        # Our own message's schema, read by rosbags, decodes its CDR.
        tob = ch["/drill/torque_on_bit"]
        own = tob["schema"].split("=" * 80)[0]
        store.register(get_types_from_msg(own, "drill_msgs/msg/TorqueOnBit"))
        frames = [(struct.unpack_from("<IQ", b), b[12:]) for op, b in state["binary"] if op == 1]
        js = [store.deserialize_cdr(p, "sensor_msgs/msg/JointState") for (sid, _), p in frames if sid == 1]
        tobs = [store.deserialize_cdr(p, "drill_msgs/msg/TorqueOnBit") for (sid, _), p in frames if sid == 2]
        assert len(js) > 100 and len(tobs) > 100, (len(js), len(tobs))
        assert all(list(m.name) == ["top_drive_joint", "bit_joint"] and all(map(math.isfinite, m.velocity)) for m in js)
        stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in js]
        assert stamps == sorted(stamps) and stamps[-1] > stamps[0], stamps[:3]
        # Parameters: the get answers the mode; the refused set keeps it, with the node's reason.
        vals = {p["name"]: p["value"] for m in state["parameterValues"] for p in m["parameters"]}
        assert vals.get("drill_controller.controller.mode") == "gain_scheduled", state["parameterValues"]
        assert any("cannot command drive.kind" in s["message"] for s in state["status"]), state["status"]


    def test_a_foxglove_client_publishes_a_setpoint_and_calls_the_brake(self, station):
        from rosbags.typesys import Stores, get_typestore, get_types_from_msg
        store = get_typestore(Stores.ROS2_JAZZY)
        Float64 = store.types["std_msgs/msg/Float64"]

        async def act(ws, state):
            await ws.send(json.dumps({"op": "advertise", "channels": [
                {"id": 7, "topic": "/drill/speed_setpoint", "encoding": "cdr", "schemaName": "std_msgs/msg/Float64"}]}))
            await asyncio.sleep(0.2)  # the server handles the advertise before the data, in order
            payload = store.serialize_cdr(Float64(data=9.0), "std_msgs/msg/Float64")
            await ws.send(bytes([1]) + struct.pack("<I", 7) + bytes(payload))

        asyncio.run(foxglove_session(station.foxglove_url, act, 1.0))
        station.wait_settled(9.0, 0.4, 60)

        def schema(part: dict) -> tuple[str, str]:
            # The protocol's service description: request/response objects (or the older
            # requestSchema/responseSchema strings beside the service's type).
            return part["schemaName"], part["schema"]

        async def brake(ws, state):
            svc = {s["name"]: s for s in state["advertiseServices"]["services"]}["/drill/trigger_brake"]
            state["names"] = []
            for part in ("request", "response"):
                name, text = schema(svc[part])
                types = get_types_from_msg(text.split("=" * 80)[0], name)
                store.register(types)
                state["names"].append(next(iter(types)))  # rosbags files a srv part under its own name
            Req = store.types[state["names"][0]]
            body = bytes(store.serialize_cdr(Req(mode=0, force=1.0, ramp_time=0.0), state["names"][0]))
            enc = svc["request"]["encoding"].encode()
            await ws.send(bytes([2]) + struct.pack("<III", svc["id"], 42, len(enc)) + enc + body)

        before = station.read_joint_states()[1]
        state = asyncio.run(foxglove_session(station.foxglove_url, brake, 2.0))
        replies = [b for op, b in state["binary"] if op == 3]
        assert replies, state["status"]
        sid, call_id, n = struct.unpack_from("<III", replies[0])
        assert call_id == 42 and replies[0][12:12 + n] == b"cdr"
        resp = store.deserialize_cdr(replies[0][12 + n:], state["names"][1])
        assert resp.success, resp.message
        station.wait_speed(lambda top, bit: bit < before - 1.0, 20)
        status, r = station.command({"op": "brake", "mode": "release"})
        assert r["success"], r


def test_a_station_beyond_127_0_0_1_needs_a_token_and_refuses_commands_without_it(graph, node, tmp_path):
    # Without a token the station does not start on 127.0.0.2.
    p = subprocess.run([str(BIN / "drill_bridge"), "--ros-args", "-p", "panel.address:=127.0.0.2",
                        "-p", f"panel.port:={free_port()}", "-p", "foxglove.port:=0"],
                       capture_output=True, text=True, timeout=deadline(30))
    assert p.returncode == 2 and "binding 127.0.0.2 needs a token" in p.stderr, p.stderr
    from std_msgs.msg import Float64
    seen: list[float] = []
    node.create_subscription(Float64, "/drill/speed_setpoint", lambda m: seen.append(m.data), 10)
    st = Station(graph, node, address="127.0.0.2", env={"DRILL_BRIDGE_TOKEN": "s3cret-token"})
    status, r = st.command({"op": "setpoint", "value": "7"})
    assert status == 401 and not r["success"], r
    status, r = st.command({"op": "setpoint", "value": "7"}, token="wrong")
    assert status == 403 and not r["success"], r
    spin_for(node, 1.0)
    assert seen == [], seen  # nothing reached the graph
    import websockets
    with pytest.raises(websockets.exceptions.InvalidStatus):
        live_frames(st, 0.5)
    assert any(f["type"] == "samples" for f in live_frames(st, 1.0, token="s3cret-token"))
    # The Foxglove server there is read-only: it offers no client publishing.
    info = asyncio.run(foxglove_session(st.foxglove_url, lambda ws, msgs: None, 1.0))["serverInfo"]
    assert "clientPublish" not in info["capabilities"], info
    status, r = st.command({"op": "setpoint", "value": "7"}, token="s3cret-token")
    assert status == 200 and r["success"], r
    assert spin_until(node, lambda: seen == [7.0], 10), seen


async def foxglove_session(url: str, act, seconds: float) -> dict:
    """A Foxglove WebSocket protocol client: the server's JSON messages by op (the last of
    each, advertise accumulated), and its binary frames as (opcode, bytes). `act(ws, state)` runs
    once the channels are advertised."""
    import websockets
    state: dict = {"advertise": [], "binary": [], "status": [], "parameterValues": []}
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"]) as ws:
        acted = False
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                m = await asyncio.wait_for(ws.recv(), 0.2)
            except asyncio.TimeoutError:
                m = None
            if isinstance(m, bytes):
                state["binary"].append((m[0], m[1:]))
            elif m is not None:
                msg = json.loads(m)
                if msg["op"] == "advertise":
                    state["advertise"] += msg["channels"]
                elif msg["op"] in ("status", "parameterValues"):
                    state[msg["op"]].append(msg)
                else:
                    state[msg["op"]] = msg
            if not acted and state["advertise"] and "advertiseServices" in state:
                acted = True
                r = act(ws, state)
                if asyncio.iscoroutine(r):
                    await r
    return state


def test_the_table_3_2_open_loop_load_case_from_the_panel_and_auto_ending_it(graph, node):
    """What an operator does at the panel on the field string: Manual (open loop) at 6 rad/s,
    the Table 3.1 weight on bit, and the bit sticks and slips; Auto (the gain schedule) and the
    bit turns steadily at the setpoint. Commands go through the panel's API only; the plant
    runs at 5x real time in lockstep so that the minutes of the case take a test's seconds."""
    st = Station(graph, node, params=[str(ROOT / "params/field.yaml")],
                 plant_args=("-p", "node.lockstep:=true", "-p", "node.real_time_factor:=5.0"))
    for body in ({"op": "mode", "value": "open_loop"}, {"op": "setpoint", "value": "6"}):
        status, r = st.command(body)
        assert r["success"], r
    st.window(20.0)  # the start-up settles
    status, r = st.command({"op": "wob", "value": "97347"})
    assert r["success"], r
    st.window(10.0)
    w = [m.velocity[1] for m in st.window(30.0)]
    assert min(w) < 0.1 and max(w) > 2 * 6.0, (min(w), max(w))  # sticks, then slips past 2x
    status, r = st.command({"op": "mode", "value": "gain_scheduled"})
    assert r["success"], r
    # The gain schedule takes over from wherever the slip left the bit; within two minutes of
    # the switch a whole 20 s window stays within 10 % of the setpoint.
    seen = []
    for _ in range(6):
        w = [m.velocity[1] for m in st.window(20.0)]
        seen.append((round(min(w), 2), round(max(w), 2)))
        if min(w) > 0.9 * 6.0 and max(w) < 1.1 * 6.0:
            break
    else:
        pytest.fail(f"no steady 20 s window in 120 s after the switch: {seen}")
    print("after the switch to Auto, (min, max) bit speed per 20 s window:", seen)


def test_the_foxglove_bridge_sends_the_sim_clock(graph, node):
    """With the plant publishing /clock, a Foxglove client gets the protocol's time messages
    (binary opcode 2, u64 nanoseconds), rising with the plant's sim time."""
    st = Station(graph, node, plant_args=("-p", "node.publish_clock:=true"))
    state = asyncio.run(foxglove_session(st.foxglove_url, lambda ws, s: None, 2.0))
    assert "time" in state["serverInfo"]["capabilities"]
    times = [struct.unpack_from("<Q", b)[0] for op, b in state["binary"] if op == 2]
    assert len(times) > 10, len(times)
    assert times == sorted(times) and times[-1] > times[0], times[:5]
    top, _ = st.read_joint_states()
    stamp = st._stamp(st._js[-1])
    assert abs(times[-1] * 1e-9 - stamp) < 5.0, (times[-1], stamp)  # the same clock, seconds apart at most
