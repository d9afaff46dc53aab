"""Reading one recorded drill bag (rosbag2 directory + ``experiment.yaml``) into numpy arrays.

The bag layout is the recorder's contract: ``/joint_states`` with ``top_drive_joint`` and
``bit_joint``, ``/drill/string_torsion``, ``/drill/torque_on_bit`` and a few ``std_msgs/Float64``
topics, all with the plant's simulated time in their header stamps. Every array here is on that
sim-time axis, never on the recorder's wall-clock log time.

Bags are read with rosbags' ``AnyReader`` from the definitions embedded in the file, so no type
needs registering. A recorder that was killed leaves no ``metadata.yaml`` and an MCAP file
without footer, which rosbags refuses; such a file is read record by record with ``mcap``'s
stream reader up to its last complete chunk, and the bag's notes say so.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator

import numpy as np

from ..live import topics

# The sweep's brake modes, named as drill_sim's (`drill_sim programme`: none, sudden, ramp).
BRAKE_MODES = ("none", "sudden", "ramp")
# Spellings the recorder scripts or the thesis might use for the same brake mode: older bags'
# experiment.yaml says "ramped" (drill_sim's alias), Table 4.6 calls the linear-actuator brake
# "force brake".
_BRAKE_ALIASES = {"": "none", "off": "none", "no": "none", "ramped": "ramp",
                  "force": "ramp", "linear": "ramp", "step": "sudden"}

JOINT_TOP = "top_drive_joint"
JOINT_BIT = "bit_joint"
TOPICS = (topics.JOINT_STATES, topics.STRING_TORSION, topics.TORQUE_ON_BIT,
          topics.WEIGHT_ON_BIT, topics.SPEED_SETPOINT, topics.DRIVE_COMMAND)


class BagError(Exception):
    """A bag that cannot be analysed; the message is one line, the reason."""


@dataclass
class Experiment:
    """What ``experiment.yaml`` says about the run (absent keys are None)."""

    kind: str                      # sweep | rig | scenario | unknown
    name: str
    params_file: str | None = None  # the params files, as "a.yaml + b.yaml"
    params_files: tuple[str, ...] = ()  # the same, one per file, in the order applied
    controller: str | None = None
    controlled: bool | None = None
    setpoint: float | None = None  # [rad/s]
    rpm: float | None = None
    brake_mode: str = "none"
    brake_force: float | None = None
    brake_ramp_time: float | None = None
    brake_at: float | None = None  # [s] sim time
    load_wob: float | None = None
    load_at: float | None = None   # [s] sim time
    window: tuple[float, float] | None = None
    raw: dict[str, Any] = field(default_factory=dict)

    @property
    def disturbance_at(self) -> float | None:
        """Sim time of the last disturbance (brake or load), the start of the interesting part."""
        times = [t for t in (self.brake_at, self.load_at) if t is not None]
        return max(times) if times else None


@dataclass
class BagData:
    """Arrays of one bag, each topic as a dict of equal-length arrays with its own ``t`` [s]."""

    path: Path
    experiment: Experiment
    joints: dict[str, np.ndarray]    # t, omega_top, omega_bit, theta_top, theta_bit, motor_torque, bit_torque
    torsion: dict[str, np.ndarray]   # t, twist, string_torque
    tob: dict[str, np.ndarray]       # t, torque_on_bit, weight_on_bit, bit_speed
    setpoint: dict[str, np.ndarray]  # t, setpoint (t mapped from log time, see _log_to_sim)
    wob: dict[str, np.ndarray]       # t, wob (idem)
    notes: list[str] = field(default_factory=list)


def find_bags(paths: Iterable[Path]) -> list[Path]:
    """Bag directories under the given paths, sorted and without duplicates.

    A bag directory is one that holds ``metadata.yaml``, or (a bag whose recorder was killed
    before it wrote ``metadata.yaml``) an ``experiment.yaml`` or an ``.mcap`` file. A path that
    does not exist is returned as is, so that reading it reports the problem.
    """
    found: list[Path] = []
    for p in paths:
        p = Path(p)
        if not p.is_dir():
            found.append(p)
            continue
        hits = [d for d in [p, *sorted(q for q in p.rglob("*") if q.is_dir())] if _is_bag_dir(d)]
        # A bag's own subfolders are not bags; a run folder that is itself a bag is one.
        found.extend(hits if hits else [p])
    seen: set[Path] = set()
    unique = []
    for d in found:
        key = d.resolve()
        if key not in seen:
            seen.add(key)
            unique.append(d)
    return unique


def _is_bag_dir(d: Path) -> bool:
    return ((d / "metadata.yaml").exists() or (d / "experiment.yaml").exists()
            or any(d.glob("*.mcap")))


def _load_yaml(path: Path) -> Any:
    # ruamel.yaml comes with rosbags, so this adds no dependency.
    from ruamel.yaml import YAML, YAMLError
    try:
        return YAML(typ="safe", pure=True).load(path.read_text())
    except (OSError, UnicodeDecodeError) as e:
        raise BagError(f"{path.name}: {e.__class__.__name__}: {e}") from None
    except YAMLError as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else e.__class__.__name__
        raise BagError(f"{path.name} is not valid YAML ({first})") from None


def _float(v: Any) -> float | None:
    if v is None:
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        raise BagError(f"experiment.yaml: {v!r} is not a number") from None


def read_experiment(bag_dir: Path) -> Experiment:
    """Parses ``experiment.yaml``; a bag without one is kind ``unknown`` named after its folder."""
    path = bag_dir / "experiment.yaml"
    if not path.exists():
        return Experiment(kind="unknown", name=bag_dir.name)
    doc = _load_yaml(path)
    if not isinstance(doc, dict):
        raise BagError("experiment.yaml is not a mapping")
    brake = doc.get("brake") or {}
    load = doc.get("load") or {}
    if not isinstance(brake, dict) or not isinstance(load, dict):
        raise BagError("experiment.yaml: brake and load must be mappings")
    mode = str(brake.get("mode", "none") or "none").strip().lower()
    mode = _BRAKE_ALIASES.get(mode, mode)
    if mode not in BRAKE_MODES:
        raise BagError(f"experiment.yaml: unknown brake mode {brake.get('mode')!r}")
    window = doc.get("window")
    if window is not None:
        if not (isinstance(window, (list, tuple)) and len(window) == 2):
            raise BagError(f"experiment.yaml: window must be [start, end], got {window!r}")
        window = (_float(window[0]), _float(window[1]))
        if not window[1] > window[0]:
            raise BagError(f"experiment.yaml: empty window {list(window)}")
    given = doc.get("params_file")
    if given is None:
        files: tuple[str, ...] = ()
    elif isinstance(given, str):
        files = (given,)
    elif isinstance(given, list) and all(isinstance(x, str) for x in given):
        files = tuple(given)
    else:
        raise BagError(f"experiment.yaml: params_file must be a file name or a list of them, got {given!r}")
    controlled = doc.get("controlled")
    return Experiment(
        kind=str(doc.get("experiment", "unknown")),
        name=str(doc.get("name", bag_dir.name)),
        params_file=" + ".join(files) or None,
        params_files=files,
        controller=doc.get("controller"),
        controlled=None if controlled is None else bool(controlled),
        setpoint=_float(doc.get("setpoint")),
        rpm=_float(doc.get("rpm")),
        brake_mode=mode,
        brake_force=_float(brake.get("force")),
        brake_ramp_time=_float(brake.get("ramp_time")),
        brake_at=_float(brake.get("applied_at")) if mode != "none" else None,
        load_wob=_float(load.get("weight_on_bit")),
        load_at=_float(load.get("applied_at")),
        window=window,
        raw=doc,
    )


def _stamp(msg: Any) -> float:
    s = msg.header.stamp
    return s.sec + s.nanosec * 1e-9


class _Columns:
    """Collects rows of one topic and turns them into arrays sorted by time."""

    def __init__(self, *names: str) -> None:
        self.names = ("t", *names)
        self.rows: list[tuple[float, ...]] = []

    def add(self, *row: float) -> None:
        self.rows.append(row)

    def arrays(self) -> dict[str, np.ndarray]:
        data = np.asarray(self.rows, dtype=float).reshape(-1, len(self.names))
        data = data[np.argsort(data[:, 0], kind="stable")]
        return {n: data[:, i] for i, n in enumerate(self.names)}


def _joint_values(msg: Any) -> tuple[float, ...]:
    names = list(msg.name)
    try:
        top, bit = names.index(JOINT_TOP), names.index(JOINT_BIT)
    except ValueError:
        raise BagError(f"{topics.JOINT_STATES} lacks {JOINT_TOP} or {JOINT_BIT} (names: {names})") from None

    def get(arr: Any, i: int) -> float:
        return float(arr[i]) if len(arr) > i else math.nan

    return (get(msg.velocity, top), get(msg.velocity, bit), get(msg.position, top),
            get(msg.position, bit), get(msg.effort, top), get(msg.effort, bit))


def _messages_rosbags(bag_dir: Path) -> Iterator[tuple[str, int, Any]]:
    """(topic, log time [ns], message) of the topics we use, via rosbags."""
    from rosbags.highlevel import AnyReader
    with AnyReader([bag_dir]) as reader:
        conns = [c for c in reader.connections if c.topic in TOPICS]
        for conn, log_ns, raw in reader.messages(connections=conns):
            yield conn.topic, log_ns, reader.deserialize(raw, conn.msgtype)


def _messages_stream(files: list[Path], notes: list[str]) -> Iterator[tuple[str, int, Any]]:
    """The same from MCAP files without summary (a killed recorder), up to the first damage."""
    from mcap.exceptions import EndOfFile, McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    store = get_typestore(Stores.EMPTY)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    registered: set[str] = set()
    for f in files:
        count = 0
        try:
            with f.open("rb") as fh:
                for rec in StreamReader(fh).records:
                    if isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        channels[rec.id] = rec
                    elif isinstance(rec, Message):
                        ch = channels.get(rec.channel_id)
                        if ch is None or ch.topic not in TOPICS:
                            continue
                        schema = schemas[ch.schema_id]
                        if schema.name not in registered:
                            if schema.encoding != "ros2msg":
                                raise BagError(f"{f.name}: schema encoding {schema.encoding!r}, "
                                               "expected ros2msg")
                            store.register(get_types_from_msg(schema.data.decode(), schema.name))
                            registered.add(schema.name)
                        count += 1
                        yield ch.topic, rec.log_time, store.deserialize_cdr(rec.data, schema.name)
        except (McapError, EOFError, ValueError, KeyError, struct.error) as e:
            if count == 0:
                what = (f"ends before its first complete chunk (truncated, {e.__class__.__name__})"
                        if isinstance(e, (EOFError, EndOfFile)) else f"is damaged ({_one_line(e)})")
                raise BagError(f"{f.name} {what}: no message could be read") from None
            notes.append(f"{f.name} ends early ({e.__class__.__name__}); read its first "
                         f"{count} messages")


def _mcap_files(bag_dir: Path) -> list[Path]:
    return sorted(bag_dir.glob("*.mcap"))


def _sources(bag_dir: Path, notes: list[str]) -> list[tuple[str, Any]]:
    """Ways to read the bag, best first: rosbags, then (if it fails) the raw MCAP records."""
    meta = bag_dir / "metadata.yaml"
    files = _mcap_files(bag_dir)
    if not meta.exists():
        if not files:
            raise BagError("no metadata.yaml and no .mcap file: not a bag, and no bag under it")
        notes.append("no metadata.yaml (recorder killed?): read the MCAP records directly")
        return [("mcap", lambda: _messages_stream(files, notes))]
    doc = _load_yaml(meta)
    if not isinstance(doc, dict) or not isinstance(doc.get("rosbag2_bagfile_information"), dict):
        raise BagError("metadata.yaml lacks rosbag2_bagfile_information (truncated?)")
    for rel in doc["rosbag2_bagfile_information"].get("relative_file_paths") or []:
        if not (bag_dir / rel).exists():
            raise BagError(f"metadata.yaml lists {rel}, which is missing")
    sources: list[tuple[str, Any]] = [("rosbags", lambda: _messages_rosbags(bag_dir))]
    if files:
        sources.append(("mcap", lambda: _messages_stream(files, notes)))
    return sources


def _log_to_sim(log_s: np.ndarray, stamp_s: np.ndarray) -> tuple[float, float]:
    """Slope and offset mapping log (wall) time to sim time, fitted on stamped messages.

    std_msgs/Float64 carries no stamp, so its only time is the recorder's receive time; the
    plant may run faster or slower than wall time, hence a line, not a constant offset.
    """
    if len(log_s) >= 2 and np.ptp(log_s) > 0:
        slope, offset = np.polyfit(log_s - log_s[0], stamp_s, 1)
        return float(slope), float(offset - slope * log_s[0])
    if len(log_s):
        return 1.0, float(stamp_s[0] - log_s[0])
    return 1.0, 0.0


def _one_line(e: BaseException) -> str:
    text = str(e).strip()
    return f"{e.__class__.__name__}: {text.splitlines()[0]}" if text else e.__class__.__name__


def _collect(messages: Iterator[tuple[str, int, Any]]) -> tuple[tuple, list[float]]:
    joints = _Columns("omega_top", "omega_bit", "theta_top", "theta_bit", "motor_torque", "bit_torque")
    torsion = _Columns("twist", "string_torque")
    tob = _Columns("torque_on_bit", "weight_on_bit", "bit_speed")
    floats: dict[str, list[tuple[float, float]]] = {topics.SPEED_SETPOINT: [],
                                                    topics.WEIGHT_ON_BIT: []}
    js_log: list[float] = []
    for topic, log_ns, msg in messages:
        if topic == topics.JOINT_STATES:
            joints.add(_stamp(msg), *_joint_values(msg))
            js_log.append(log_ns * 1e-9)
        elif topic == topics.STRING_TORSION:
            torsion.add(_stamp(msg), msg.twist_angle, msg.string_torque)
        elif topic == topics.TORQUE_ON_BIT:
            tob.add(_stamp(msg), msg.torque_on_bit, msg.weight_on_bit, msg.bit_speed)
        elif topic in floats:
            floats[topic].append((log_ns * 1e-9, float(msg.data)))
    return (joints, torsion, tob, floats), js_log


def read_bag(bag_dir: Path) -> BagData:
    """Reads one bag directory; raises BagError with a one-line reason if it cannot be used."""
    bag_dir = Path(bag_dir)
    if not bag_dir.exists():
        raise BagError("no such directory")
    if not bag_dir.is_dir():
        raise BagError("not a directory (a bag is a folder with metadata.yaml)")
    experiment = read_experiment(bag_dir)
    notes: list[str] = []
    sources = _sources(bag_dir, notes)
    for i, (how, messages) in enumerate(sources):
        try:
            cols, js_log = _collect(messages())
            break
        except BagError:
            raise
        except Exception as e:  # rosbags raises many unrelated types for a damaged file
            reason = _one_line(e)
            if i + 1 == len(sources):
                raise BagError(f"{how} cannot read it ({reason})") from None
            notes.append(f"{how} refused the bag ({reason}); read its MCAP records directly")
    joints, torsion, tob, floats = cols
    if len(joints.rows) < 2:
        raise BagError(f"{len(joints.rows)} {topics.JOINT_STATES} messages, need at least 2")
    j = joints.arrays()
    slope, offset = _log_to_sim(np.asarray(js_log), np.asarray([r[0] for r in joints.rows]))

    def mapped(topic: str, name: str) -> dict[str, np.ndarray]:
        rows = np.asarray(floats[topic], dtype=float).reshape(-1, 2)
        return {"t": slope * rows[:, 0] + offset, name: rows[:, 1]}

    return BagData(path=bag_dir, experiment=experiment, joints=j, torsion=torsion.arrays(),
                   tob=tob.arrays(), setpoint=mapped(topics.SPEED_SETPOINT, "setpoint"),
                   wob=mapped(topics.WEIGHT_ON_BIT, "wob"), notes=notes)
