"""DDS Security in the live graph (issue 6 §5): the plant and controller built with the
`security` feature (target/security/release) run in enclaves of a keystore from
scripts/security/make_keystore.sh, and only the operator enclave can command them.

rclpy cannot be secured here (the Fast DDS in the PyPI wheels has no security plugins), so
every secured participant is a Rust one: drill_probe (drill_nodes/examples) tries one thing
with a given enclave and reports what happened; a secured drill_probe `watch` in the monitor
enclave is the observer of the plant's state. Every refusal is judged by its effect on the
plant (its top-drive speed, the brake lines of its log) and is followed by a positive control:
the operator enclave doing the same thing through the same probe, with the same time allowed,
and the effect appearing."""

from __future__ import annotations

import json
import os
import queue
import re
import shlex
import shutil
import subprocess
import threading
import time
import warnings
from pathlib import Path

import pytest

from conftest import ROOT, deadline, spin_for, spin_until

SEC = ROOT / "target" / "security" / "release"
PLAIN_PROBE = ROOT / "target" / "release" / "examples" / "drill_probe"
LAB = str(ROOT / "params/lab_rig.yaml")
README = (ROOT / "README.md").read_text()

have_libssl = subprocess.run(["pkg-config", "--exists", "openssl"], capture_output=True).returncode == 0 \
    if shutil.which("pkg-config") else False
pytestmark = pytest.mark.skipif(
    not have_libssl, reason="libssl-dev/pkg-config missing: the `security` feature cannot be built "
    "(.ci/run installs them)")

SETPOINT = 8.0     # rad/s, well inside the rig's limits
MOVED = 3.0        # rad/s: the top drive has answered a setpoint
AT_REST = 0.5      # rad/s: it has not
WINDOW = 4.0       # s each probe publishes or waits for a reply
BRAKE_ON = "Sudden { force: 1.0 }"  # the plant's name for the probe's brake command
RELEASED = "Release"                # and for its release


def readme_block() -> list[str]:
    """The commands of README "Running with DDS Security", comments stripped."""
    sec = README.split("## Running with DDS Security", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```bash\n(.*?)```", sec, re.S).group(1)
    return [ln.split("  #")[0].strip() for ln in block.splitlines() if ln.split("  #")[0].strip()]


def sign(ks: Path, xml: Path, out: Path):
    subprocess.run(["openssl", "smime", "-sign", "-text", "-in", str(xml), "-out", str(out),
                    "-signer", str(ks / "public/permissions_ca.cert.pem"),
                    "-inkey", str(ks / "private/permissions_ca.key.pem")], check=True)


@pytest.fixture(scope="module")
def keystores(tmp_path_factory):
    """The README's keystore (made by its own command), a rogue one from another CA, and two
    hand-made enclaves: a forged operator (another CA's certificate for CN=/drill/operator with
    the real operator's signed permissions) and 'lax' copies of the monitor and operator whose
    governance, signed by the real permissions CA, turns access control off for them."""
    for b in ("drill_plant", "drill_controller", "examples/drill_probe"):
        assert (SEC / b).exists(), f"{SEC / b} missing: run `make security-build` (make test-ros does)"
    assert PLAIN_PROBE.exists(), "target/release/examples/drill_probe missing: make test-ros builds it"
    d = tmp_path_factory.mktemp("security")
    make = [c for c in readme_block() if c.startswith("make keystore")]
    assert make, "README lost its `make keystore` command"
    subprocess.run([*shlex.split(make[0]), f"KEYSTORE={d / 'keystore'}"], cwd=ROOT, check=True,
                   capture_output=True)
    ks = d / "keystore"
    subprocess.run([str(ROOT / "scripts/security/make_keystore.sh"), str(d / "rogue")], check=True,
                   capture_output=True)
    rogue = d / "rogue"
    forged = d / "forged/enclaves/drill/operator"
    forged.mkdir(parents=True)
    for f in ("cert.pem", "key.pem"):
        shutil.copy(rogue / "enclaves/drill/operator" / f, forged / f)
    shutil.copy(rogue / "public/identity_ca.cert.pem", forged / "identity_ca.cert.pem")
    for f in ("permissions_ca.cert.pem", "governance.p7s", "permissions.p7s"):
        shutil.copy(ks / "enclaves/drill/operator" / f, forged / f)
    lax_xml = d / "lax_governance.xml"
    lax_xml.write_text((ks / "enclaves/governance.xml").read_text()
                       .replace("<enable_read_access_control>true", "<enable_read_access_control>false")
                       .replace("<enable_write_access_control>true", "<enable_write_access_control>false"))
    for who in ("monitor", "operator"):
        lax = d / f"lax/enclaves/drill/{who}"
        shutil.copytree(ks / "enclaves/drill" / who, lax, symlinks=False)
        (lax / "governance.p7s").unlink()
        sign(ks, lax_xml, lax / "governance.p7s")
    return {"keystore": ks, "rogue": rogue, "forged": d / "forged", "lax": d / "lax"}


def sec_env(keystore: Path) -> dict:
    return {**os.environ, "ROS_SECURITY_ENABLE": "true", "ROS_SECURITY_STRATEGY": "Enforce",
            "ROS_SECURITY_KEYSTORE": str(keystore)}


def probe(keystore: Path | None, enclave: str | None, *argv: str, timeout: float = 60) -> list[dict]:
    """Runs drill_probe to its end: secured (the feature build) in `enclave` of `keystore`, or,
    with keystore None, the default build with no certificate at all."""
    if keystore is None:
        cmd, env = [str(PLAIN_PROBE), *argv], {k: v for k, v in os.environ.items()
                                                if not k.startswith("ROS_SECURITY")}
    else:
        cmd, env = [str(SEC / "examples/drill_probe"), *argv, "--ros-args", "--enclave", enclave], \
            sec_env(keystore)
    for attempt in (1, 2):
        try:
            r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
            break
        except subprocess.TimeoutExpired as e:
            out = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            # A secured participant now and then hangs while it creates its first endpoint (in
            # RustDDS's secured stack; README, known limits). Such a probe has sent nothing, so one
            # fresh probe is the same first try; the hang is reported, not hidden.
            if attempt == 1 and '"started"' in out and '"created"' not in out:
                warnings.warn(f"{cmd[1]}: secured probe hung creating its endpoint; ran it again")
                continue
            # What it had printed says how far it got.
            raise AssertionError(f"{cmd}: still running after {timeout} s\nstdout: {out!r}\n"
                                 f"stderr: {e.stderr!r}") from None
    events = [json.loads(ln) for ln in r.stdout.splitlines() if ln.startswith("{")]
    assert events, f"{cmd}: no report\n{r.stderr}"
    return events


def last(events, kind):
    return next((e for e in reversed(events) if e["event"] == kind), None)


class Watch:
    """The monitor enclave's view of /joint_states: (wall time, top-drive speed)."""

    def __init__(self, proc: subprocess.Popen):
        self.proc, self.samples, self.q = proc, [], queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for ln in self.proc.stdout:
            if ln.startswith('{"event": "joint_states"'):
                self.samples.append((time.monotonic(), json.loads(ln)["omega_top"]))

    def since(self, t0):
        return [w for t, w in self.samples if t >= t0]

    def wait(self, cond, timeout) -> bool:
        end = time.monotonic() + deadline(timeout)
        while time.monotonic() < end:
            if cond():
                return True
            time.sleep(0.05)
        return cond()


@pytest.fixture(scope="module")
def secured(keystores, tmp_path_factory):
    """Secured plant (rig, real time) and controller started with the README's commands,
    and the monitor's watch; ended by PID."""
    ks = keystores["keystore"]
    logs = tmp_path_factory.mktemp("secured-logs")
    env = sec_env(ks)
    cmds = [c for c in readme_block() if c.startswith("target/security/release/drill_")]
    assert [shlex.split(c)[0].rsplit("/", 1)[1] for c in cmds] == ["drill_plant", "drill_controller"], cmds
    procs = []
    try:
        for i, c in enumerate(cmds):
            argv = shlex.split(c.rstrip("&").strip())
            if argv[0].endswith("drill_controller"):
                # The rig's gain schedule is not tuned (params/lab_rig.yaml) and does not bring
                # the top drive back to rest; in open loop its speed follows the setpoint, so
                # every case starts from rest and a setpoint's effect is plain.
                argv += ["-p", "controller.mode:=open_loop"]
            log = (logs / f"{i}.log").open("w")
            procs.append(subprocess.Popen(argv, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT))
        watch = subprocess.Popen([str(SEC / "examples/drill_probe"), "watch", "--ros-args", "--enclave",
                                  "/drill/monitor"], env=env, stdout=subprocess.PIPE, text=True)
        procs.append(watch)
        w = Watch(watch)
        plant_log = lambda: (logs / "0.log").read_text()  # noqa: E731
        ctrl_log = lambda: (logs / "1.log").read_text()  # noqa: E731
        assert w.wait(lambda: len(w.samples) > 20, 60), plant_log() + ctrl_log()
        # The plant's stream says nothing of the controller, which may still be setting up its
        # secured participant: the cases start once it has said it is up.
        assert w.wait(lambda: "started" in ctrl_log(), 60), plant_log() + ctrl_log()
        yield {"watch": w, "plant_log": plant_log, "ctrl_log": ctrl_log, **keystores}
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(2)
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


def brakes(log: str) -> int:
    return len(re.findall(r"\]: brake: ", log))


def brake_lines(log: str) -> list[str]:
    """What follows "brake: " in each of the plant's brake lines: the command it applied and the
    plant's time ("Sudden { force: 1.0 } at t = 12.345 s"), word for word its reply's message."""
    return re.findall(r"\]: brake: (.*)$", log, re.M)


def command(line: str) -> str:
    return line.rsplit(" at t = ", 1)[0]


def setpoint_had_no_effect(s, who, events):
    """After a refused probe the top drive stayed at rest all the while it was publishing."""
    w = s["watch"]
    during = w.since(events["t0"])
    assert len(during) > 20, f"{who}: the observer saw no samples; cannot judge"
    assert max(abs(x) for x in during) < AT_REST, f"{who}: the setpoint reached the plant"


def try_setpoint(s, keystore, enclave):
    t0 = time.monotonic()
    ev = probe(keystore, enclave, "publish", "/drill/speed_setpoint", str(SETPOINT), str(WINDOW))
    return {"t0": t0, "events": ev}


def operator_setpoint(s, value, until, attempts=6):
    """The operator's setpoint through the probe until the observer sees `until` hold. A fresh
    secured participant's writer is now and then matched without its samples ever arriving
    (RustDDS 0.15.1, seen in about one run in three on this loaded machine), so a new probe is
    tried, at most `attempts` times (six: this is called eight times a run, and three allowed a
    failed run in about four); each attempt is judged by the plant's state alone."""
    w = s["watch"]
    tried = []
    for _ in range(attempts):
        t0 = time.monotonic()
        ev = probe(s["keystore"], "/drill/operator", "publish", "/drill/speed_setpoint", str(value),
                   str(WINDOW))
        tried.append(ev)
        if w.wait(lambda: until(w.since(t0)), 2.0):
            return len(tried)
    raise AssertionError((value, tried, w.samples[-3:], s["plant_log"](), s["ctrl_log"]()))


def operator_brake(s, *extra, attempts=6):
    """The operator's brake call (`extra` = ("release",) to release) through the probe until one
    is answered, judged by the brake's state. drill_probe sends one request per call, once it
    has matched the plant's service, and takes only that request's reply. A fresh secured
    writer is matched as soon as discovery names the plant's reader, before the key exchange
    that lets the plant read what it sends, so a request may arrive late, and a probe that timed
    out may still be served after it; every request asks for the same state, so a fresh probe
    after an unanswered one is harmless. The answered call's own line must be in the plant's
    log, every brake line since the first attempt must apply the command asked for (a sudden
    1 N brake, or a release), and there are never more lines than requests sent.
    Returns those lines and the reply."""
    want = RELEASED if extra == ("release",) else BRAKE_ON
    before = len(brake_lines(s["plant_log"]()))
    tried = []
    for _ in range(attempts):
        ev = probe(s["keystore"], "/drill/operator", "brake", str(WINDOW), *extra)
        tried.append(ev)
        reply = last(ev, "reply")
        if reply:
            assert reply["success"], ev
            # The plant logs a request before it answers it.
            applied = brake_lines(s["plant_log"]())[before:]
            assert reply["message"] in applied, (reply, applied)
            assert {command(a) for a in applied} == {want}, (want, applied)
            # One request per probe: a line beyond that is the plant's doing.
            sent = sum(1 for e in tried for x in e if x.get("event") == "sent")
            assert len(applied) <= sent, (applied, tried)
            return applied, reply
    raise AssertionError((extra, tried, s["plant_log"]()))


def at_rest(s):
    """Each case starts from rest, whatever the one before it left (a failed case stops before
    its own return to rest, and would fail the next one too)."""
    w = s["watch"]
    if not (w.samples and abs(w.samples[-1][1]) < AT_REST / 2):
        operator_setpoint(s, 0.0, lambda xs: xs and abs(xs[-1]) < AT_REST / 2)


def operator_control(s, brake_too=True):
    """The positive control: the operator enclave, through the same probe in the same time,
    moves the top drive and works the brake; then puts both back."""
    operator_setpoint(s, SETPOINT, lambda xs: xs and max(abs(x) for x in xs) > MOVED)
    if brake_too:
        operator_brake(s)
        # The brake is applied: the plant's latest brake command is the operator's.
        assert command(brake_lines(s["plant_log"]())[-1]) == BRAKE_ON, s["plant_log"]()
        operator_brake(s, "release")
        assert command(brake_lines(s["plant_log"]())[-1]) == RELEASED, s["plant_log"]()
    # Back to rest for the next case.
    operator_setpoint(s, 0.0, lambda xs: xs and abs(xs[-1]) < AT_REST / 2)


def test_secured_plant_and_controller_log_their_enclaves_and_obey_the_operator(secured):
    """(a) The secured graph works: the operator's setpoint reaches the plant through the
    controller (seen by the monitor enclave) and its brake call is answered and applied."""
    assert "DDS Security ON: enclave /drill/plant" in secured["plant_log"]()
    assert "DDS Security ON: enclave /drill/controller" in secured["ctrl_log"]()
    operator_control(secured)


def test_a_participant_without_a_certificate_can_neither_command_nor_brake(secured, node):
    """(b) A default build (no security at all) and rclpy: they see no one to talk to, and
    what they send changes nothing."""
    from drill_msgs.srv import TriggerBrake
    from std_msgs.msg import Float64
    at_rest(secured)
    n0 = brakes(secured["plant_log"]())
    r = try_setpoint(secured, None, None)
    assert last(r["events"], "started")["security"] == "off"
    assert last(r["events"], "done")["matched"] == 0 and last(r["events"], "done")["sent"] > 10
    setpoint_had_no_effect(secured, "unsecured probe", r)
    assert last(probe(None, None, "brake", str(WINDOW)), "timeout"), "the brake answered an unsecured caller"
    # The same from rclpy, as an operator's script would try it.
    t0 = time.monotonic()
    pub = node.create_publisher(Float64, "/drill/speed_setpoint", 10)
    end = t0 + WINDOW
    while time.monotonic() < end:
        pub.publish(Float64(data=SETPOINT))
        spin_for(node, 0.05)
    assert pub.get_subscription_count() == 0
    setpoint_had_no_effect(secured, "rclpy", {"t0": t0})
    assert not node.create_client(TriggerBrake, "/drill/trigger_brake").wait_for_service(timeout_sec=WINDOW)
    assert brakes(secured["plant_log"]()) == n0
    operator_control(secured)


def test_a_valid_identity_without_the_permission_cannot_command_or_brake(secured):
    """(c) The monitor enclave (valid certificate, permissions that read but command nothing):
    its participant refuses it the setpoint writer and the brake client, and nothing reaches
    the plant. A participant that skips its own checks cannot be made with these crates
    (RustDDS has no way around them), and the nearest thing, a governance of its own that turns
    access control off (signed by the real permissions CA), gets no match at all, the operator's
    permissions no better than the monitor's: that isolates no remote permission check, it shows
    only that a participant with another governance is shut out. The positive control is the
    operator with the graph's own governance."""
    s = secured
    at_rest(s)
    n0 = brakes(s["plant_log"]())
    r = try_setpoint(s, s["keystore"], "/drill/monitor")
    assert "Not allowed to create a DataWriter to topic rt/drill/speed_setpoint" in \
        last(r["events"], "refused")["error"], r["events"]
    assert "rq/drill/trigger_brakeRequest" in \
        last(probe(s["keystore"], "/drill/monitor", "brake", str(WINDOW)), "refused")["error"]
    for who in ("/drill/monitor", "/drill/operator"):
        r = try_setpoint(s, s["lax"], who)
        done = last(r["events"], "done")
        assert done["sent"] > 10 and done["matched"] == 0, (who, r["events"])
        setpoint_had_no_effect(s, f"{who} with a governance of its own", r)
    assert last(probe(s["lax"], "/drill/monitor", "brake", str(WINDOW)), "timeout")
    assert brakes(s["plant_log"]()) == n0
    operator_control(s)


def test_a_certificate_from_another_ca_is_refused(secured):
    """(d) A forged operator: a certificate for CN=/drill/operator from another identity CA,
    carrying the real operator's signed permissions; and a whole rogue keystore's operator."""
    s = secured
    at_rest(s)
    n0 = brakes(s["plant_log"]())
    for ks, who in ((s["forged"], "forged operator"), (s["rogue"], "rogue keystore's operator")):
        r = try_setpoint(s, ks, "/drill/operator")
        assert "ON" in last(r["events"], "started")["security"], r["events"]
        assert last(r["events"], "done")["matched"] == 0, (who, r["events"])
        setpoint_had_no_effect(s, who, r)
        assert last(probe(ks, "/drill/operator", "brake", str(WINDOW)), "timeout"), who
    assert brakes(s["plant_log"]()) == n0
    operator_control(s, brake_too=True)


def test_enforce_names_a_missing_file_and_a_plain_build_refuses_security(keystores, tmp_path):
    """Start-up refusals: Enforce with a missing file exits 2 naming the file; a binary built
    without the feature asked for security exits 2 saying so; Permissive runs unsecured and warns."""
    ks = tmp_path / "ks"
    shutil.copytree(keystores["keystore"], ks, symlinks=True)
    (ks / "enclaves/drill/plant/permissions.p7s").unlink()
    r = subprocess.run([str(SEC / "drill_plant"), "--ros-args", "--params-file", LAB, "--enclave",
                        "/drill/plant"], env=sec_env(ks), capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "enclaves/drill/plant/permissions.p7s" in r.stderr, r.stderr
    # The default build's participant code is the nodes' (drill_ros::security::participant).
    r = subprocess.run([str(PLAIN_PROBE), "publish", "/drill/x", "0", "0", "--ros-args", "--enclave",
                        "/drill/plant"], env=sec_env(keystores["keystore"]),
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "built without DDS Security" in r.stderr, r.stderr
    env = {**sec_env(ks), "ROS_SECURITY_STRATEGY": "Permissive"}
    r = subprocess.run([str(SEC / "examples/drill_probe"), "publish", "/drill/x", "0", "0", "--ros-args",
                        "--enclave", "/drill/plant"], env=env, capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and "OFF (Permissive" in r.stdout and "permissions.p7s" in r.stdout, r.stdout


def test_readme_commands_are_the_ones_tested():
    """Each line of the README's block is run above or by make test-ros: `make keystore` made the
    keystore, the node lines started the graph, the environment is sec_env's, the probe line is
    the operator's positive control, and `make security-build` is what make test-ros runs."""
    block = readme_block()
    assert "make security-build" in block
    recipe = subprocess.run(["make", "-n", "--no-print-directory", "security-build"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout
    assert "--features security" in recipe and "target/security/release/" in recipe
    assert "--bin drill_plant" in recipe and "--bin drill_controller" in recipe
    export = next(c for c in block if c.startswith("export "))
    env = dict(kv.split("=", 1) for kv in shlex.split(export)[1:])
    assert env == {"ROS_SECURITY_ENABLE": "true", "ROS_SECURITY_STRATEGY": "Enforce",
                   "ROS_SECURITY_KEYSTORE": "$PWD/keystore"}
    assert {k: v for k, v in sec_env(Path("/ks")).items() if k in env} == {**env, "ROS_SECURITY_KEYSTORE": "/ks"}
    argv = shlex.split(next(c for c in block if "drill_probe" in c))
    assert argv[0] == "target/security/release/examples/drill_probe"
    assert argv[1:3] == ["publish", "/drill/speed_setpoint"] and argv[-3:] == ["--ros-args", "--enclave",
                                                                              "/drill/operator"]
