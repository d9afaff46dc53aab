"""The commands the README and docs/ show, run as a newcomer would, and their figures checked
against real output."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

README = (ROOT / "README.md").read_text()
PARAMETERS = (ROOT / "docs" / "parameters.md").read_text()
THESIS = (ROOT / "docs" / "thesis.md").read_text()
# The README's DDS Security block is run, line by line, by tests/ros/test_security.py.
SECURITY = "## Running with DDS Security"


def shell_blocks(text: str) -> list[str]:
    return re.findall(r"```bash\n(.*?)```", text, flags=re.S)


def block_lines(text: str) -> list[str]:
    lines = []
    for block in shell_blocks(text):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if line:
                lines.append(line)
    return lines


def readme_without_security() -> str:
    head, _, rest = README.partition(SECURITY)
    return head + ("\n## " + rest.split("\n## ", 1)[1] if "\n## " in rest else "")


def documented_pages() -> list[str]:
    return [readme_without_security(), *(p.read_text() for p in sorted((ROOT / "docs").glob("*.md")))]


def user_commands() -> list[str]:
    """The drill_sim and python commands of every bash block in the README and docs/."""
    cmds = []
    for text in documented_pages():
        cmds += [c for c in block_lines(text) if c.startswith(("drill_sim ", "python -m "))]
    return list(dict.fromkeys(cmds))


def test_readme_lists_the_commands_we_test():
    cmds = [c for c in block_lines(readme_without_security()) if c.startswith(("drill_sim ", "python -m "))]
    assert any(c.startswith("drill_sim run") for c in cmds)
    assert any(c.startswith("drill_sim params") for c in cmds)
    assert any("plot_run" in c for c in cmds)
    assert "make test" in README and "make demo" in README


CLI_TOOLS = "tests/ros/test_cli_tools.py::test_the_documented_commands_run"
# Every other line a README or docs/ bash block may show, and the test that runs it.
RUN_ELSEWHERE = {
    "source env.sh": "test_env_sh_puts_the_tools_on_path (below)",
    "make demo": "test_make_demo_writes_what_the_readme_shows (below)",
    "make test": ".ci/run",
    # docs/graph.md's "Command-line tools" block needs a running graph; this test runs it:
    'drill_topic list -t': CLI_TOOLS,
    'drill_topic info /joint_states -v': CLI_TOOLS,
    'drill_topic echo /joint_states --once': CLI_TOOLS,
    'drill_topic echo /drill/safety --once --field state_name': CLI_TOOLS,
    'drill_topic hz /joint_states --duration 3': CLI_TOOLS,
    'drill_topic pub /drill/speed_setpoint std_msgs/msg/Float64 "{data: 8.0}" --once': CLI_TOOLS,
    'drill_param list /drill_controller': CLI_TOOLS,
    'drill_param describe /drill_controller wob_regulation.threshold': CLI_TOOLS,
    'drill_param set /drill_controller wob_regulation.threshold 0.8': CLI_TOOLS,
    'drill_param get /drill_controller wob_regulation.threshold': CLI_TOOLS,
    'drill_service list -t': CLI_TOOLS,
    'drill_service call /drill/trigger_brake drill_msgs/srv/TriggerBrake "{mode: MODE_RAMP, force: 1.0, ramp_time: 0.5}"': CLI_TOOLS,
}


def test_every_command_shown_is_run_by_a_test():
    shown = [c for text in documented_pages() for c in block_lines(text)]
    assert shown
    untested = [c for c in shown if not c.startswith(("drill_sim ", "python -m ")) and c not in RUN_ELSEWHERE]
    assert not untested, f"commands shown in a bash block that no test runs: {untested}"
    assert "make test" in (ROOT / ".ci" / "run").read_text()
    security = (ROOT / "tests" / "ros" / "test_security.py").read_text()
    assert SECURITY in README and SECURITY in security and "def test_readme_commands_are_the_ones_tested" in security


@pytest.mark.parametrize("cmd", user_commands())
def test_readme_command_runs(cmd: str, scratch: Path):
    argv = shlex.split(cmd)
    if argv[0] == "python":
        argv[0] = sys.executable
    # Commands run in order within one scratch dir, so plot_run finds the CSV run made;
    # re-create what it needs when run alone.
    if "plot_run" in cmd:
        subprocess.run(
            ["drill_sim", "run", "--params", "params/field.yaml", "--mu", "0.4", "--load-at", "2",
             "--duration", "100", "--csv", "bags/fig_3_13.csv"],
            cwd=scratch, check=True, capture_output=True,
        )
    r = subprocess.run(argv, cwd=scratch, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"{cmd}\n{r.stderr}"
    for out in re.findall(r"(?:--csv|-o) (\S+)", cmd):
        p = scratch / out
        assert p.exists() and p.stat().st_size > 1000, f"{cmd} did not write {out}"


def test_env_sh_puts_the_tools_on_path():
    r = subprocess.run(
        ["bash", "-c", "source env.sh && command -v drill_sim && python -c 'import drill_experiments'"],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().endswith("target/release/drill_sim")


def test_params_table_is_the_one_the_code_declares():
    table = subprocess.run(
        ["drill_sim", "params", "--format", "markdown"], capture_output=True, text=True, check=True
    ).stdout.strip()
    m = re.search(r"<!-- params-table:start -->\n(.*?)\n<!-- params-table:end -->", PARAMETERS, re.S)
    assert m, "docs/parameters.md lost its params table markers"
    assert m.group(1).strip() == table, "docs/parameters.md's table differs from `drill_sim params --format markdown`"


# `make` runs `make setup`, which two pytest-xdist workers must not run at once.
@pytest.mark.xdist_group("make")
def test_make_demo_writes_what_the_readme_shows(tmp_path: Path):
    """`make demo` end to end: the batch reproductions, then the ROS graph driven by the rclpy
    scripts with one bag per run, and analyze's report, whose path is the last line printed."""
    out = tmp_path / "demo"
    r = subprocess.run(
        ["make", "-s", "demo", f"DEMO_DIR={out}"], cwd=ROOT, capture_output=True, text=True,
        timeout=1500,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = out / "report.md"
    assert r.stdout.strip().splitlines()[-1] == str(report)
    png = out / "batch" / "fig_3_13.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = (out / "batch" / "fig_3_13.summary.txt").read_text()
    # docs/thesis.md quotes the summary; every quoted line must be what the demo really prints.
    quoted = re.search(r"```text\n(linear natural frequency.*?)```", THESIS, re.S).group(1)
    for line in quoted.strip().splitlines():
        assert line in summary, f"docs/thesis.md quotes a line the demo does not print:\n{line}\n---\n{summary}"
    # One bag per run: 5 scenarios, 18 sweep runs, 6 section 4.12 runs and the distributed
    # string's well run, each readable by rosbags.
    bags = sorted(p.parent for p in out.glob("*/*/metadata.yaml"))
    assert len(bags) == 30, bags
    assert all((b / "experiment.yaml").is_file() for b in bags)
    text = report.read_text()
    for heading in ("## Speed sweep against Table 4.6", "## Rig experiment (section 4.12)",
                    "## Scenarios against Fig. 3.13", "## The distributed string, live",
                    "## Differences from the thesis"):
        assert heading in text, heading
    figures = re.findall(r"!\[[^\]]*\]\((figures/[^)]+\.png)\)", text)
    assert len(figures) >= 15 and all((out / f).read_bytes()[:4] == b"\x89PNG" for f in figures)
    assert "figures/depth_time_well_b_stiff_pi.png" in figures, figures
    # The README shows this report first, and docs/thesis.md's sweep table has the report's
    # Table 4.6 rows.
    assert "## What `make demo` shows" in README and "bags/demo/report.md" in README
    sweep = text[text.index("## Speed sweep against Table 4.6"):]
    rpms = re.findall(r"^\| (\d+) \| (\d\.\d{3}) \|", sweep, re.M)[:6]
    assert [r for r, _ in rpms] == ["47", "100", "170", "216", "260", "340"], rpms
    for rpm, hz in rpms:
        assert re.search(rf"^\| {rpm} \| {hz} \|", THESIS, re.M), (rpm, hz)