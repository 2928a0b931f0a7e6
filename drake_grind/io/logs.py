"""Recorded runs read in: a CSV (columns named by a small YAML map) or a ROS 2 bag
(``geometry_msgs/WrenchStamped``, ``PoseStamped``, ``sensor_msgs/JointState``, read with
``rosbags``), checked once here, converted to SI.

A log needs a time, a force (the normal force, or the raw F/T wrench) and where the tool
is (its position along the tool axis, the TCP pose, or the joint positions).

The column map (``--map columns.yaml``; every key optional, these are the defaults, which
are the names of drake_grind's own ``signals.csv``)::

    time: t_s                 # column of the sample times
    force: force_N            # normal force along the tool axis, compression positive
    wrench: [wrench_raw_Fx_N, wrench_raw_Fy_N, wrench_raw_Fz_N,
             wrench_raw_Tx_Nm, wrench_raw_Ty_Nm, wrench_raw_Tz_Nm]   # the raw reading
    position: position_m      # along the tool axis, into the part
    tcp: [tcp_x, tcp_y, tcp_z]          # TCP position in the robot base
    tcp_abc: [tcp_A, tcp_B, tcp_C]      # TCP orientation, KUKA A, B, C
    joints: [q1, q2, q3, q4, q5, q6]
    units: {time: s, force: N, torque: Nm, length: m, angle: rad}
    topics: {wrench: /wrench, pose: /tcp_pose, joints: /joint_states}   # bags only
"""

from __future__ import annotations

import dataclasses as dc
import math
from pathlib import Path

import numpy as np
import yaml

__all__ = ["RecordedLog", "LogError", "read_log", "read_csv_log", "read_bag_log",
           "read_column_map", "write_bag", "check_log", "DEFAULT_MAP"]

DEFAULT_MAP = {
    "time": "t_s",
    "force": "force_N",
    "wrench": [f"wrench_raw_{c}" for c in ("Fx_N", "Fy_N", "Fz_N", "Tx_Nm", "Ty_Nm", "Tz_Nm")],
    "position": "position_m",
    "tcp": ["tcp_x", "tcp_y", "tcp_z"],
    "tcp_abc": ["tcp_A", "tcp_B", "tcp_C"],
    "joints": [f"q{i}" for i in range(1, 7)],
    "units": {"time": "s", "force": "N", "torque": "Nm", "length": "m", "angle": "rad"},
    "topics": {"wrench": "/wrench", "pose": "/tcp_pose", "joints": "/joint_states"},
}
_UNITS = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9},
    "force": {"N": 1.0, "kN": 1e3, "mN": 1e-3},
    "torque": {"Nm": 1.0, "Nmm": 1e-3, "kNm": 1e3},
    "length": {"m": 1.0, "mm": 1e-3},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
}
#: A time step longer than this many times the median is a gap in the record.
GAP_FACTOR = 5.0


class LogError(ValueError):
    """A log that cannot be replayed as it is: one line naming the file and what is wrong."""


@dc.dataclass
class RecordedLog:
    """A recorded run in SI units; the signals it lacks are None.

    Attributes
    ----------
    source : str
    t : ndarray (N,), s
    force : ndarray (N,) or None
        Normal force along the tool axis, compression positive, N.
    wrench : ndarray (N, 6) or None
        Raw F/T reading ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in the sensor frame, N and N m.
    position : ndarray (N,) or None
        Tool position along the tool axis, into the part, m.
    tcp_xyz : ndarray (N, 3) or None
        TCP position in the robot base, m.
    tcp_R : ndarray (N, 3, 3) or None
        TCP orientation in the robot base.
    joints : ndarray (N, k) or None
        Joint positions, rad.
    """

    source: str
    t: np.ndarray
    force: np.ndarray | None = None
    wrench: np.ndarray | None = None
    position: np.ndarray | None = None
    tcp_xyz: np.ndarray | None = None
    tcp_R: np.ndarray | None = None
    joints: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.t.size)

    def tool_axis_position(self, x0: float = 0.0) -> np.ndarray:
        """Position along the tool axis, m: the logged one, or the TCP's travel along its
        axis at the first sample, from ``x0``: ``x0 + (p - p_0) . z_0``."""
        if self.position is not None:
            return self.position
        if self.tcp_xyz is None:
            raise LogError(f"{self.source}: no position along the tool axis and no TCP pose "
                           "(give 'position', 'tcp' and 'tcp_abc', or a pose topic); "
                           "joint positions need the arm's kinematics (replay_log does it)")
        z0 = self.tcp_R[0][:, 2] if self.tcp_R is not None else np.array([0.0, 0.0, -1.0])
        return x0 + (self.tcp_xyz - self.tcp_xyz[0]) @ z0


def read_column_map(path) -> dict:
    """The column map of ``path`` (YAML) over :data:`DEFAULT_MAP`.

    Raises
    ------
    LogError
        No such file, not a mapping, an unknown key or unit (naming it and the allowed).
    """
    m = {k: (dict(v) if isinstance(v, dict) else v) for k, v in DEFAULT_MAP.items()}
    if path is None:
        return m
    p = Path(path)
    if not p.is_file():
        raise LogError(f"--map {p}: no such file")
    data = yaml.safe_load(p.read_text()) or {}
    if not isinstance(data, dict):
        raise LogError(f"--map {p}: must be a mapping of keys to column names")
    for k, v in data.items():
        if k not in DEFAULT_MAP:
            raise LogError(f"--map {p}: unknown key {k!r}; allowed: {', '.join(DEFAULT_MAP)}")
        if k in ("units", "topics"):
            if not isinstance(v, dict):
                raise LogError(f"--map {p}: {k} must be a mapping")
            for kk, vv in v.items():
                if k == "units":
                    if kk not in _UNITS:
                        raise LogError(f"--map {p}: units.{kk} unknown; allowed: "
                                       f"{', '.join(_UNITS)}")
                    if vv not in _UNITS[kk]:
                        raise LogError(f"--map {p}: units.{kk} must be one of "
                                       f"{', '.join(_UNITS[kk])}, got {vv!r}")
                elif kk not in DEFAULT_MAP["topics"]:
                    raise LogError(f"--map {p}: topics.{kk} unknown; allowed: "
                                   f"{', '.join(DEFAULT_MAP['topics'])}")
            m[k].update(v)
        else:
            m[k] = v
    return m


def _scale(m: dict, quantity: str) -> float:
    return _UNITS[quantity][m["units"][quantity]]


def read_csv_log(path, column_map: dict | None = None) -> RecordedLog:
    """A CSV log (a header row of column names, ``#`` comments) through a column map.

    Raises
    ------
    LogError
        Missing columns (named, with those the file has), non-numeric cells.
    """
    m = column_map or read_column_map(None)
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    row, header = _header_row(path)
    names = [c.strip() for c in header.strip().split(",")]
    try:
        data = np.loadtxt(path, delimiter=",", comments="#", skiprows=row + 1, ndmin=2)
    except ValueError as e:
        raise LogError(f"{path}: a cell is not a number ({str(e).splitlines()[0]})") from None
    if data.shape[1] != len(names):
        raise LogError(f"{path}: {len(names)} column names but {data.shape[1]} values a row")
    cols = {n: data[:, i] for i, n in enumerate(names)}

    def take(key, required=False):
        want = m.get(key)
        if want is None:
            return None
        want = [want] if isinstance(want, str) else list(want)
        missing = [w for w in want if w not in cols]
        if missing:
            if required or len(missing) < len(want):
                raise LogError(f"{path}: missing column(s) {', '.join(map(repr, missing))} "
                               f"(map key '{key}'); the file has: {', '.join(names)}")
            return None
        a = np.column_stack([cols[w] for w in want])
        return a[:, 0] if isinstance(m[key], str) else a

    t = take("time", required=True) * _scale(m, "time")
    force = take("force")
    wrench = take("wrench")
    if force is None and wrench is None:
        raise LogError(f"{path}: missing the force: no column {m['force']!r} (map key 'force') "
                       f"nor the wrench columns (map key 'wrench'); the file has: "
                       f"{', '.join(names)}")
    if force is not None:
        force = force * _scale(m, "force")
    if wrench is not None:
        wrench = np.column_stack([wrench[:, :3] * _scale(m, "force"),
                                  wrench[:, 3:] * _scale(m, "torque")])
    position = take("position")
    tcp = take("tcp")
    abc = take("tcp_abc")
    joints = take("joints")
    if position is None and tcp is None and joints is None:
        raise LogError(f"{path}: missing where the tool is: no column {m['position']!r} (map "
                       "key 'position'), nor the TCP ('tcp', 'tcp_abc') nor joint columns "
                       f"('joints'); the file has: {', '.join(names)}")
    R = None
    if tcp is not None:
        tcp = tcp * _scale(m, "length")
        if abc is None:
            raise LogError(f"{path}: the TCP position needs its orientation too: missing "
                           f"column(s) {', '.join(map(repr, m['tcp_abc']))} (map key 'tcp_abc')")
        from drake_grind.models.gravity import kuka_abc_to_rotation

        R = np.array([kuka_abc_to_rotation(*row) for row in abc * _scale(m, "angle")])
    if position is not None:
        position = position * _scale(m, "length")
    if joints is not None:
        joints = joints * _scale(m, "angle")
    return RecordedLog(source=str(path), t=t, force=force, wrench=wrench, position=position,
                       tcp_xyz=tcp, tcp_R=R, joints=joints)


def _header_row(path: Path) -> tuple[int, str]:
    """The index and text of the first line that is neither blank nor a ``#`` comment."""
    with open(path) as f:
        for i, line in enumerate(f):
            if line.strip() and not line.lstrip().startswith("#"):
                return i, line
    raise LogError(f"{path}: empty (no header row)")


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


_MSGTYPES = {"wrench": "geometry_msgs/msg/WrenchStamped", "pose": "geometry_msgs/msg/PoseStamped",
             "joints": "sensor_msgs/msg/JointState"}


def _stamp(msg, fallback_ns: int) -> float:
    s = msg.header.stamp
    ns = int(s.sec) * 1_000_000_000 + int(s.nanosec)
    return (ns if ns > 0 else fallback_ns) * 1e-9


def read_bag_log(path, column_map: dict | None = None) -> RecordedLog:
    """A ROS 2 bag (a folder with ``metadata.yaml``) read with ``rosbags``: the wrench
    topic (``WrenchStamped``: the raw reading), the TCP pose (``PoseStamped``) and/or the
    joints (``JointState``), on the wrench's sample times (the pose and joints held at
    their latest sample). Times are the header stamps (the bag's time where a stamp is 0).

    Raises
    ------
    LogError
        Not a bag; a named topic missing (listing the topics the bag has, with types).
    """
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise LogError("reading a ROS 2 bag needs rosbags: pip install -e '.[ros]'") from None
    m = column_map or read_column_map(None)
    topics = m["topics"]
    path = Path(path)
    try:
        reader = AnyReader([path], default_typestore=_typestore())
        reader.open()
    except Exception as e:  # rosbags raises its own error types
        raise LogError(f"{path}: not a readable ROS 2 bag ({e})") from None
    try:
        have = {c.topic: c.msgtype for c in reader.connections}
        listing = ", ".join(f"{k} ({v})" for k, v in sorted(have.items())) or "none"
        if topics["wrench"] not in have:
            raise LogError(f"{path}: no wrench topic {topics['wrench']!r} "
                           f"({_MSGTYPES['wrench']}); the bag has: {listing} "
                           "(name yours in --map: topics: {wrench: ...})")
        if topics["pose"] not in have and topics["joints"] not in have:
            raise LogError(f"{path}: no pose topic {topics['pose']!r} nor joints topic "
                           f"{topics['joints']!r}; the bag has: {listing}")
        for key in ("wrench", "pose", "joints"):
            topic = topics[key]
            if topic in have and have[topic] != _MSGTYPES[key]:
                raise LogError(f"{path}: topic {topic!r} is {have[topic]}, expected "
                               f"{_MSGTYPES[key]}")
        series = {"wrench": ([], []), "pose": ([], []), "joints": ([], [])}
        by_topic = {topics[k]: k for k in series if topics[k] in have}
        conns = [c for c in reader.connections if c.topic in by_topic]
        for conn, ts, raw in reader.messages(connections=conns):
            key = by_topic[conn.topic]
            msg = reader.deserialize(raw, conn.msgtype)
            times, values = series[key]
            times.append(_stamp(msg, ts))
            if key == "wrench":
                f, tq = msg.wrench.force, msg.wrench.torque
                values.append([f.x, f.y, f.z, tq.x, tq.y, tq.z])
            elif key == "pose":
                p, q = msg.pose.position, msg.pose.orientation
                values.append([p.x, p.y, p.z, q.w, q.x, q.y, q.z])
            else:
                values.append(list(msg.position))
    finally:
        reader.close()
    t = np.asarray(series["wrench"][0], dtype=float)
    order = np.argsort(t, kind="stable")
    if np.any(order != np.arange(t.size)):
        bad = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise LogError(f"{path}: {topics['wrench']}: stamps are not increasing at message "
                       f"{bad} (t = {t[bad]:.6f} s after {t[bad - 1]:.6f} s)")
    wrench = np.asarray(series["wrench"][1], dtype=float).reshape(-1, 6)

    def held(key):
        ts, vs = series[key]
        if not ts:
            return None
        ts = np.asarray(ts, dtype=float)
        vs = np.asarray(vs, dtype=float)
        k = np.clip(np.searchsorted(ts, t + 1e-12, side="right") - 1, 0, ts.size - 1)
        return vs[k]

    pose, joints = held("pose"), held("joints")
    tcp = R = None
    if pose is not None:
        from pydrake.common.eigen_geometry import Quaternion
        from pydrake.math import RotationMatrix

        tcp = pose[:, :3]
        R = np.array([RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix()
                      for q in pose[:, 3:]])
    return RecordedLog(source=str(path), t=t, wrench=wrench, tcp_xyz=tcp, tcp_R=R,
                       joints=joints)


def read_log(path, column_map=None) -> RecordedLog:
    """A CSV file or a ROS 2 bag (a folder, or its ``.db3`` / ``.mcap``)."""
    p = Path(path)
    m = column_map if isinstance(column_map, dict) else read_column_map(column_map)
    if p.is_dir() or p.suffix in (".db3", ".mcap"):
        return read_bag_log(p.parent if p.is_file() else p, m)
    if not p.exists():
        raise LogError(f"{p}: no such file or folder")
    return read_csv_log(p, m)


def check_log(log: RecordedLog, *, f_d: float | None = None, period: float | None = None
              ) -> None:
    """The checks a log passes before it is replayed.

    Raises
    ------
    LogError
        Non-finite values (signal and row), time not increasing (row), a gap (a step
        longer than :data:`GAP_FACTOR` times the median; row and length), or units that
        look wrong (a force far above a tool's rating or far below ``f_d``, a position
        or TCP spanning metres, a sample spacing of seconds against a millisecond
        controller), each saying which unit to set in the map.
    """
    src, t = log.source, log.t
    if t.size < 2:
        raise LogError(f"{src}: {t.size} sample(s); a replay needs at least 2")
    for name in ("t", "force", "wrench", "position", "tcp_xyz", "joints"):
        a = getattr(log, name)
        if a is None:
            continue
        bad = ~np.isfinite(np.asarray(a, dtype=float).reshape(t.size, -1)).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise LogError(f"{src}: {name} is not finite at row {i} (t = {t[i]!r})")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise LogError(f"{src}: time is not increasing at row {i} (t = {t[i]:.6f} s after "
                       f"{t[i - 1]:.6f} s); sort the log or fix its clock")
    med = float(np.median(dt))
    if period is not None and med > 100.0 * period and med >= 0.1:
        raise LogError(f"{src}: samples {med:g} apart against a {period:g} s controller: is the "
                       "time in ms? set units: {time: ms} in --map")
    gaps = np.flatnonzero(dt > GAP_FACTOR * med)
    if gaps.size:
        i = int(gaps[0]) + 1
        raise LogError(f"{src}: a gap of {dt[i - 1]:.6g} s before row {i} (t = {t[i]:.6f} s; "
                       f"the median step is {med:.6g} s, {gaps.size} gap(s) in all): samples "
                       "were lost; replay a continuous record")
    forces = log.force if log.force is not None else (
        np.linalg.norm(log.wrench[:, :3], axis=1) if log.wrench is not None else None)
    if forces is not None:
        peak = float(np.max(np.abs(forces)))
        if peak > 5.0e3:
            raise LogError(f"{src}: the force reaches {peak:.6g} N, beyond any grinding tool's "
                           "rating: is it in mN? set units: {force: mN} in --map")
        if f_d is not None and 0.0 < peak < 0.02 * f_d:
            raise LogError(f"{src}: the force stays below {peak:.3g} N against F_d = {f_d:g} N: "
                           "is it in kN? set units: {force: kN} in --map")
    for name in ("position", "tcp_xyz"):
        a = getattr(log, name)
        if a is not None:
            span = float(np.max(np.ptp(np.asarray(a).reshape(t.size, -1), axis=0)))
            big = float(np.max(np.abs(a)))
            if span > 5.0 or big > 10.0:
                raise LogError(f"{src}: {name} spans {span:.6g} (up to {big:.6g}) 'm': is it "
                               "in mm? set units: {length: mm} in --map")


def write_bag(path, t, *, wrench, tcp_xyz=None, tcp_quat=None, joints=None,
              joint_names=None, topics=None, pose_stride: int = 1) -> Path:
    """Write a run as a ROS 2 bag (sqlite3, version 8) with ``rosbags``: ``WrenchStamped``
    at every sample, ``PoseStamped`` and ``JointState`` where given; stamps and bag times
    are ``round(t * 1e9)`` ns. The folder must not exist (rosbags creates it).

    Parameters
    ----------
    t : (N,) s; wrench : (N, 6) N, N m; tcp_xyz : (N, 3) m; tcp_quat : (N, 4) w, x, y, z;
    joints : (N, k) rad. pose_stride : the pose and joints at every ``pose_stride``-th
    sample only (a robot reporting slower than its F/T sensor).
    """
    from rosbags.rosbag2 import Writer

    ts = _typestore()
    topics = {**DEFAULT_MAP["topics"], **(topics or {})}
    Time = ts.types["builtin_interfaces/msg/Time"]
    Header = ts.types["std_msgs/msg/Header"]
    Vector3 = ts.types["geometry_msgs/msg/Vector3"]
    Wrench = ts.types["geometry_msgs/msg/Wrench"]
    WrenchStamped = ts.types["geometry_msgs/msg/WrenchStamped"]
    Point = ts.types["geometry_msgs/msg/Point"]
    Quat = ts.types["geometry_msgs/msg/Quaternion"]
    Pose = ts.types["geometry_msgs/msg/Pose"]
    PoseStamped = ts.types["geometry_msgs/msg/PoseStamped"]
    JointState = ts.types["sensor_msgs/msg/JointState"]
    path = Path(path)
    t = np.asarray(t, dtype=float)
    with Writer(path, version=8) as w:
        cw = w.add_connection(topics["wrench"], WrenchStamped.__msgtype__, typestore=ts)
        cp = w.add_connection(topics["pose"], PoseStamped.__msgtype__, typestore=ts) \
            if tcp_xyz is not None else None
        cj = w.add_connection(topics["joints"], JointState.__msgtype__, typestore=ts) \
            if joints is not None else None
        for i, ti in enumerate(t):
            ns = int(round(ti * 1e9))
            hdr = Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
                         frame_id="tool")
            f = wrench[i]
            msg = WrenchStamped(header=hdr, wrench=Wrench(
                force=Vector3(x=f[0], y=f[1], z=f[2]), torque=Vector3(x=f[3], y=f[4], z=f[5])))
            w.write(cw, ns, ts.serialize_cdr(msg, WrenchStamped.__msgtype__))
            if i % pose_stride:
                continue
            if cp is not None:
                q = tcp_quat[i] if tcp_quat is not None else (1.0, 0.0, 0.0, 0.0)
                p = tcp_xyz[i]
                msg = PoseStamped(header=Header(stamp=hdr.stamp, frame_id="base_link"),
                                  pose=Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                                            orientation=Quat(x=q[1], y=q[2], z=q[3], w=q[0])))
                w.write(cp, ns, ts.serialize_cdr(msg, PoseStamped.__msgtype__))
            if cj is not None:
                names = joint_names or [f"joint_a{k + 1}" for k in range(len(joints[i]))]
                msg = JointState(header=hdr, name=list(names),
                                 position=np.asarray(joints[i], dtype=float),
                                 velocity=np.zeros(0), effort=np.zeros(0))
                w.write(cj, ns, ts.serialize_cdr(msg, JointState.__msgtype__))
    return path
