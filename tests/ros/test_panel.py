"""The web operator panel (drill_panel/) in a real browser: Debian's Chromium, driven by Selenium
through Debian's chromedriver, against drill_bridge serving the panel over the live graph (the
`station` fixture). Each test acts as an operator does, by typing and clicking, and judges by
what the page shows, polled against deadlines; the top-drive and bit speeds are the page's own
readouts (`omega-top`, `omega-bit`), cross-checked with /joint_states through rclpy where the
claim is about the plant.

Skipped until target/release/drill_bridge is built. Chromium and chromedriver come from
scripts/test_packages.sh; without them these tests skip, except under CI=true, where they fail.
DRILL_PANEL_SCREENSHOT=path.png saves a screenshot of the panel at 1400x900."""

from __future__ import annotations

import os
import statistics
import time
from pathlib import Path

import pytest

from conftest import ROOT, deadline

BRIDGE = ROOT / "target" / "release" / "drill_bridge"
if not BRIDGE.exists():
    pytest.skip(f"{BRIDGE.relative_to(ROOT)} is not built: the panel tests need the bridge",
                allow_module_level=True)

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]
VIEWPORT = (1400, 900)

POLL = 0.05         # s between two looks at the page
SETPOINT = 8.0      # rad/s: the setpoint test's target, well inside the rig's limits
BASELINE = 6.0      # rad/s: the refusal test's speed before its bad inputs
NEAR = 0.3          # rad/s: "at the setpoint"
HELD = 0.6          # rad/s: the most a refused command may move the top drive (the rig rings by 0.3)
BAD_SETPOINTS = ["", "NaN", "-1", "1e6"]


def missing(what: str):
    if os.environ.get("CI") == "true":
        pytest.fail(f"{what} is missing (scripts/test_packages.sh installs it when run as root)")
    pytest.skip(f"{what} is missing: run scripts/test_packages.sh as root")


@pytest.fixture
def browser(tmp_path: Path):
    """Headless Chromium with a fresh profile, ended when the test ends."""
    for exe in (CHROMIUM, CHROMEDRIVER):
        if not exe.exists():
            missing(str(exe))
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing("the selenium package (requirements.txt)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for flag in [*CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'chromium-profile'}",
                 f"--window-size={VIEWPORT[0]},{VIEWPORT[1]}"]:
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    # An explicit chromedriver: Selenium Manager (which would download one) is never asked.
    service = Service(str(CHROMEDRIVER), log_output=str(tmp_path / "chromedriver.log"))
    driver = webdriver.Chrome(service=service, options=opts)
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": VIEWPORT[0], "height": VIEWPORT[1], "deviceScaleFactor": 1, "mobile": False})
    try:
        yield driver
    finally:
        driver.quit()


class Panel:
    """The page as the tests see it: elements by data-testid, numbers as the page prints them."""

    def __init__(self, driver, url: str):
        self.driver = driver
        self.url = url

    def el(self, testid: str):
        from selenium.webdriver.common.by import By
        return self.driver.find_element(By.CSS_SELECTOR, f'[data-testid="{testid}"]')

    def text(self, testid: str) -> str:
        return self.el(testid).text.strip()

    def number(self, testid: str) -> float | None:
        try:
            return float(self.text(testid))
        except ValueError:
            return None

    def near(self, testid: str, target: float, tol: float) -> bool:
        v = self.number(testid)
        return v is not None and abs(v - target) < tol

    def state(self) -> str:
        """What a failure message shows of the page."""
        parts = []
        for t in ("connection", "safety-state", "omega-top", "omega-bit", "message"):
            try:
                parts.append(f"{t}={self.text(t)!r}")
            except Exception as e:  # noqa: BLE001 - a report, not a check
                parts.append(f"{t}: {type(e).__name__}")
        return ", ".join(parts)

    def wait(self, cond, timeout: float, what: str):
        """Polls `cond` until it returns something truthy (returned) or deadline(timeout) passes."""
        end = time.monotonic() + deadline(timeout)
        while True:
            got = cond()
            if got:
                return got
            if time.monotonic() > end:
                pytest.fail(f"{what}: not within {deadline(timeout):.0f} s; page: {self.state()}")
            time.sleep(POLL)

    def readings(self, testid: str, seconds: float) -> list[float]:
        """The readout `testid` looked at every POLL for `seconds` (a measurement window)."""
        out, end = [], time.monotonic() + seconds
        while time.monotonic() < end:
            v = self.number(testid)
            if v is not None:
                out.append(v)
            time.sleep(POLL)
        assert out, f"{testid} showed no number for {seconds} s; page: {self.state()}"
        return out

    def type(self, testid: str, text: str):
        self.type_into(self.el(testid), text)

    @staticmethod
    def type_into(el, text: str):
        el.clear()
        if text:
            el.send_keys(text)
        assert el.get_attribute("value") == text

    def command(self, testid: str, timeout: float = 10.0) -> tuple[str, str]:
        """Clicks `testid` and waits for the bridge's answer in `message`: (outcome, text), the
        outcome "success" or "refused"."""
        msg = self.el("message")
        seq = int(msg.get_attribute("data-seq"))
        self.el(testid).click()
        self.wait(lambda: int(msg.get_attribute("data-seq")) > seq, timeout, f"an answer to {testid}")
        return msg.get_attribute("data-outcome"), msg.text.strip()

    def reason(self) -> str:
        """The node's own words in `message` (what follows the page's "refused"/"done")."""
        from selenium.webdriver.common.by import By
        return self.el("message").find_element(By.TAG_NAME, "span").text.strip(" —")

    def select_mode(self, mode: str) -> tuple[str, str]:
        from selenium.webdriver.support.ui import Select
        msg = self.el("message")
        seq = int(msg.get_attribute("data-seq"))
        Select(self.el("mode-select")).select_by_value(mode)
        self.wait(lambda: int(msg.get_attribute("data-seq")) > seq, 10, f"an answer to mode {mode}")
        return msg.get_attribute("data-outcome"), msg.text.strip()

    def mode(self) -> str:
        return self.el("mode-select").get_attribute("value")

    def cell(self, col: str, row: int):
        from selenium.webdriver.common.by import By
        return self.el("schedule-table").find_element(
            By.CSS_SELECTOR, f'input[data-col="{col}"][data-row="{row}"]')

    def schedule_from_node(self) -> bool:
        """The table shows the node's last status (not the operator's edits)."""
        return self.el("schedule-table").get_attribute("data-source") == "node"

    def kp0(self) -> float:
        return float(self.cell("kp", 0).get_attribute("value"))

    def js_errors(self) -> list[str]:
        return [e["message"] for e in self.driver.get_log("browser")
                if e.get("level") == "SEVERE" and e.get("source") == "javascript"]


@pytest.fixture
def panel(station, browser):
    """The panel loaded from the bridge, connected, with the readouts showing numbers. A test
    fails if the page threw a JavaScript error."""
    p = Panel(browser, station.url)
    browser.get(station.url)
    if getattr(station, "token", None):  # a bridge started with a token: typed as an operator does
        p.wait(lambda: p.el("token-input").is_displayed(), 10, "the token field")
        p.el("token-input").send_keys(station.token + "\n")
    p.wait(lambda: p.text("connection") == "connected", 20, "connection shows connected")
    p.wait(lambda: p.number("omega-top") is not None and p.number("omega-bit") is not None, 20,
           "the speed readouts show numbers")
    yield p
    errors = p.js_errors()
    assert not errors, f"the page threw: {errors}"


def settled(panel: Panel, testid: str, target: float, tol: float):
    """A condition for Panel.wait: the last second of `testid`'s readings all within tol of target."""
    recent: list[bool] = []

    def cond():
        recent.append(panel.near(testid, target, tol))
        del recent[:-round(1.0 / POLL)]
        return len(recent) == round(1.0 / POLL) and all(recent)
    return cond


def steady(panel: Panel, testid: str, rel: float):
    """A condition for Panel.wait: the last second of `testid`'s readings within rel of their mean."""
    recent: list[float] = []

    def cond():
        v = panel.number(testid)
        recent.append(v if v is not None else float("nan"))
        del recent[:-round(1.0 / POLL)]
        if len(recent) < round(1.0 / POLL) or any(x != x for x in recent):
            return False
        mean = statistics.mean(recent)
        return max(abs(x - mean) for x in recent) <= rel * abs(mean)
    return cond


def settle_at(panel: Panel, setpoint: float, timeout: float = 30.0):
    panel.type("setpoint-input", f"{setpoint:g}")
    outcome, text = panel.command("setpoint-apply")
    assert outcome == "success", text
    panel.wait(settled(panel, "omega-top", setpoint, NEAR), timeout,
               f"omega-top within {NEAR} of {setpoint} for a second")


class TestOnTheRig:
    """The rig as built under one station (the class's): each test puts back the brake and the mode it changed."""

    def test_page_loads_connects_and_the_readouts_update(self, panel):
        assert panel.driver.title == "Drill-string operator station"
        for testid in ("setpoint-input", "setpoint-apply", "wob-input", "wob-apply", "mode-select",
                       "brake-force-input", "brake-ramp-time-input", "brake-sudden", "brake-ramp",
                       "brake-release", "safety-state", "message", "record-toggle", "reset-trip",
                       "schedule-table", "schedule-apply", "record-status", "spectrum-peak"):
            assert panel.el(testid).is_displayed(), f"{testid} is not on screen"
        first = panel.text("omega-top")
        panel.wait(lambda: panel.text("omega-top") != first, 2.0, f"omega-top changes from {first}")
        assert panel.text("safety-state").split(":")[0] in ("normal", "watchdog", "tripped")


    def test_the_charts_redraw_at_20_hz_or_more(self, panel):
        """The bridge sends a sample frame every ~40 ms and the page redraws for the frames that
        bring samples (two within 30 ms are drawn once), so at 20 Hz or more when the frames come
        at 25 Hz. What the page answers for is keeping up: on a machine so loaded that the frames
        come slower, it must still draw four in five of them (window.drillPanel.stats counts both)."""
        stats = "return {...window.drillPanel.stats}"
        first, t0 = panel.driver.execute_script(stats), time.monotonic()
        panel.readings("omega-top", 3.0)
        last, dt = panel.driver.execute_script(stats), time.monotonic() - t0
        rate = (last["redraws"] - first["redraws"]) / dt
        frames = (last["sampleFrames"] - first["sampleFrames"]) / dt
        # 0.8 x 25 frames/s = 20 redraws/s
        assert rate >= 0.8 * min(frames, 25.0), f"{rate:.1f} redraws/s from {frames:.1f} sample frames/s"


    def test_a_setpoint_typed_in_the_page_drives_the_top_drive(self, panel, station):
        panel.type("setpoint-input", f"{SETPOINT:g}")
        outcome, text = panel.command("setpoint-apply")
        assert outcome == "success", text
        panel.wait(settled(panel, "omega-top", SETPOINT, NEAR), 30,
                   f"omega-top within {NEAR} of {SETPOINT} for a second")
        # The page shows the plant: /joint_states says the same.
        omega_top, _ = station.read_joint_states(deadline(5))
        assert abs(omega_top - SETPOINT) < NEAR, (omega_top, panel.state())


    @pytest.mark.parametrize("raw", BAD_SETPOINTS, ids=["empty", "NaN", "negative", "1e6"])
    def test_a_bad_setpoint_is_refused_with_the_reason_and_changes_nothing(self, panel, raw):
        settle_at(panel, BASELINE)
        before = statistics.mean(panel.readings("omega-top", 1.0))
        panel.type("setpoint-input", raw)
        outcome, text = panel.command("setpoint-apply")
        assert outcome == "refused", f"{raw!r} was accepted: {text}"
        assert "refused" in text.lower() and panel.reason(), f"no reason shown for {raw!r}: {text!r}"
        after = panel.readings("omega-top", 2.0)
        assert max(abs(v - before) for v in after) < HELD, (raw, before, min(after), max(after))


    def test_a_sudden_brake_slows_the_bit(self, panel):
        """Lab rig in open loop (as the graph test of the brake): a sudden 1 N on the disc slows the
        bit. The mode the station had and the brake are put back afterwards."""
        mode = panel.mode()
        outcome, text = panel.select_mode("open_loop")
        assert outcome == "success", text
        try:
            panel.type("setpoint-input", "10")
            outcome, text = panel.command("setpoint-apply")
            assert outcome == "success", text
            panel.wait(lambda: (panel.number("omega-bit") or 0) > 8.0, 30, "the bit turning at 10 rad/s")
            panel.wait(steady(panel, "omega-bit", 0.03), 30, "the bit's speed steady within 3 %")
            before = statistics.mean(panel.readings("omega-bit", 1.0))
            panel.type("brake-force-input", "1")
            outcome, text = panel.command("brake-sudden")
            assert outcome == "success", text
            recent: list[float] = []

            def slowed():
                recent.append(panel.number("omega-bit") or 0.0)
                del recent[:-20]  # the last second of readings
                return len(recent) == 20 and statistics.mean(recent) < 0.9 * before

            panel.wait(slowed, 10, f"the bit's speed 10 % below {before:.2f} rad/s")
        finally:
            outcome, text = panel.command("brake-release")
            assert outcome == "success", text
            if mode and mode != panel.mode():
                assert panel.select_mode(mode)[0] == "success"


    def test_mode_select_and_the_gain_schedule_table(self, panel):
        mode = panel.mode()
        outcome, text = panel.select_mode("open_loop")
        assert outcome == "success", text
        panel.wait(lambda: panel.mode() == "open_loop", 5, "the select shows open_loop")
        try:
            cell = panel.wait(lambda: panel.cell("kp", 0).get_attribute("value"), 10, "a kp cell")
            old = float(cell)
            new = round(old * 1.1 + 0.001, 6)
            panel.type_into(panel.cell("kp", 0), f"{new:g}")
            outcome, text = panel.command("schedule-apply")
            assert outcome == "success", text
            panel.wait(lambda: panel.schedule_from_node() and abs(panel.kp0() - new) < 1e-9, 10,
                       f"the table shows the node's kp[0] = {new:g}")
            panel.type_into(panel.cell("kp", 0), "abc")
            outcome, text = panel.command("schedule-apply")
            assert outcome == "refused", f"kp 'abc' was accepted: {text}"
            assert panel.reason(), f"no reason shown: {text!r}"
            # The table shows the node's schedule again, which still has the value set before.
            assert panel.schedule_from_node() and abs(panel.kp0() - new) < 1e-9, panel.kp0()
            panel.type_into(panel.cell("kp", 0), f"{old:g}")
            assert panel.command("schedule-apply")[0] == "success"
        finally:
            if mode and mode != panel.mode():
                assert panel.select_mode(mode)[0] == "success"


    def test_screenshot(self, panel):
        path = os.environ.get("DRILL_PANEL_SCREENSHOT")
        if not path:
            pytest.skip("DRILL_PANEL_SCREENSHOT is not set")
        panel.wait(lambda: "peak —" not in panel.text("spectrum-peak"), 30, "a spectrum with its peak")
        panel.readings("omega-top", 3.0)  # a few seconds of history on the charts
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        assert panel.driver.save_screenshot(path)
        assert Path(path).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def field_panel(graph, node, browser):
    """The panel over the field string (Table 3.1) at 5x real time in lockstep, so that the
    minutes of a stick-slip case take seconds, with a 41 s spectrum window for its 0.2 Hz."""
    from conftest import Station
    st = Station(graph, node, params=[str(ROOT / "params/field.yaml")],
                 plant_args=("-p", "node.lockstep:=true", "-p", "node.real_time_factor:=5.0"),
                 spectrum_args=("-p", "spectrum.window_length:=4096", "-p", "spectrum.period:=1.0"))
    p = Panel(browser, st.url)
    browser.get(st.url)
    p.wait(lambda: p.text("connection") == "connected", 20, "connection shows connected")
    p.wait(lambda: p.number("omega-bit") is not None, 20, "the speed readouts show numbers")
    yield p
    assert not p.js_errors(), p.js_errors()


def test_the_table_3_2_open_loop_load_case_at_the_panel_sticks_and_slips(field_panel):
    """The issue's acceptance case, by clicking: Manual (open loop), 6 rad/s, the Table 3.1
    weight on bit, and the bit readout shows it sticking (below 0.1 rad/s) and slipping past
    twice the setpoint; a screenshot then (DRILL_PANEL_SCREENSHOT_STICK_SLIP); then Auto, and
    the stick-slip is gone."""
    p = field_panel
    outcome, text = p.select_mode("open_loop")
    assert outcome == "success", text
    p.type("setpoint-input", "6")
    outcome, text = p.command("setpoint-apply")
    assert outcome == "success", text
    p.wait(settled(p, "omega-top", 6.0, 0.3), 60, "the top drive at 6 rad/s")
    p.type("wob-input", "97347")
    outcome, text = p.command("wob-apply")
    assert outcome == "success", text
    seen = {"stuck": False, "slipped": False}

    def sticks_and_slips():
        w = p.number("omega-bit")
        if w is not None:
            seen["stuck"] |= w < 0.1
            seen["slipped"] |= w > 12.0
        return seen["stuck"] and seen["slipped"]
    p.wait(sticks_and_slips, 60, "the bit readout sticking and slipping")
    path = os.environ.get("DRILL_PANEL_SCREENSHOT_STICK_SLIP")
    if path:
        p.wait(lambda: "peak —" not in p.text("spectrum-peak"), 30, "a spectrum with its peak")
        p.readings("omega-bit", 8.0)  # 40 s of sim: a few cycles on the charts
        assert p.driver.save_screenshot(path)
    # Auto takes over bumplessly, and its governor keeps the breakaway below the plant's trip
    # wherever in the cycle the click falls (drill_core/tests/mode_transfer.rs): the bit readout
    # then holds within 10 % of the setpoint and the safety state stays normal.
    outcome, text = p.select_mode("gain_scheduled")
    assert outcome == "success", text
    p.wait(lambda: p.mode() == "gain_scheduled", 10, "the mode select showing Auto")
    p.wait(settled(p, "omega-bit", 6.0, 0.6), 90, "the bit readout within 10 % of 6 rad/s for a second")
    assert p.text("safety-state").split(":")[0] == "normal", p.state()
