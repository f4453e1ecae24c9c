"""Small valid recordings of every format, for the contract and corruption tests."""

import numpy as np
from scipy.spatial.transform import Rotation

from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries, Recording
from imubench.io import broad, repoimu

N = 40


def attitude(seed=1, irregular=False, gaps=True):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.02, 0.09, N)) if irregular else np.arange(N) * 0.01 + 3.0
    q = Rotation.random(N, random_state=rng).as_quat(scalar_first=True)
    keep = np.ones(N, bool)
    if gaps:
        keep[[5, 6, 20]] = False
    return AttitudeSeries(
        t[keep], q[keep], "vicon_world", "lframe", clock="vicon", gap_t_s=t[~keep],
        masks={"movement": rng.random(keep.sum()) > 0.5} if gaps else {},
    )


def imu(seed=2, mag=True):
    rng = np.random.default_rng(seed)
    t = np.arange(N) / 200.0
    gyr = rng.normal(0, 2, (N, 3))
    acc = rng.normal(0, 1, (N, 3)) + [0, 0, 9.81]
    m = rng.normal(0, 5, (N, 3)) + [20, 0, -40] if mag else None
    return ImuSeries(t, gyr, acc, m, frame="wb3", clock="wb3")


def wb3_imu(seed=5, n=N):
    """A WB-3 stream on its ADC grid (whole counts of every sensor)."""
    from imubench.io import wb3_protocol as protocol

    rng = np.random.default_rng(seed)
    counts = {"gyr": rng.integers(0, 4096, (n, 3)), "acc": rng.integers(1900, 2200, (n, 3)), "mag": rng.integers(1900, 2200, (n, 3))}
    counts["acc"][:, 2] = 2048 + 1024  # about 9.8 m/s^2 up
    t = 100.0 + np.arange(n) / 200.0
    phys = {k: protocol.to_physical(v, k) for k, v in counts.items()}
    return ImuSeries(t, phys["gyr"], phys["acc"], phys["mag"], frame=protocol.SENSOR, clock="wb3")


def markers(seed=3):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-2, 2, (N, 4, 3))
    pos[3, 1] = np.nan
    pos[10:14, 2] = np.nan
    return MarkerSeries(np.arange(N) / 100.0, pos, ("V0", "V1", "V2", "V3"), frame="vicon_world")


def broad_pair(seed=4):
    i = imu(seed)
    q = Rotation.random(N, random_state=np.random.default_rng(seed)).as_quat(scalar_first=True)
    keep = np.ones(N, bool)
    keep[[0, 1, 17]] = False
    opt = AttitudeSeries(i.t_s[keep], q[keep], broad.PARENT, broad.CHILD, gap_t_s=i.t_s[~keep],
                         masks={"movement": np.arange(keep.sum()) > 5})
    return i, opt


def repoimu_pair(seed=6):
    """A raw IMU and a reference attitude on the same stamps, as a RepoIMU trial holds them."""
    i = imu(seed)
    q = Rotation.random(len(i.t_s), random_state=np.random.default_rng(seed)).as_quat(scalar_first=True)
    return i, AttitudeSeries(i.t_s, q, "repoimu_world", "repoimu_stick")


def write_example(fmt, path):
    """Write a valid file of format ``fmt`` at ``path``; returns what was written."""
    from imubench import io

    if fmt == "broad-hdf5":
        pair = broad_pair()
        broad.write(*pair, path)
        return pair
    if fmt == "ros-bag":
        return write_bag(imu(), path)
    if fmt == "euroc":
        return write_euroc(imu(mag=False), path)
    if fmt == "repoimu":
        pair = repoimu_pair()
        repoimu.write(Recording({"vicon": pair[1], "imu": pair[0]}), path)
        return pair
    series = {"attitude-csv": attitude(), "imu-csv": imu(), "ic3-log": attitude(irregular=True, gaps=False),
              "vicon-csv": markers(), "c3d": markers(), "wb3-can": wb3_imu(), "tum": attitude(gaps=False)}[fmt]
    io.write(series, path, format=fmt)
    return series


def ros_messages(typestore):
    """The message classes of a ROS 2 (Humble) type store that the bag tests write."""
    names = ("sensor_msgs/msg/Imu", "sensor_msgs/msg/MagneticField", "geometry_msgs/msg/PoseStamped", "std_msgs/msg/Header",
             "builtin_interfaces/msg/Time", "geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion", "geometry_msgs/msg/Pose",
             "geometry_msgs/msg/Point")
    return {n.rsplit("/", 1)[-1]: typestore.types[n] for n in names}


def bag_time(t):
    sec = int(np.floor(t))
    return sec, int(round((t - sec) * 1e9))


def write_bag(series, path, *, topic="/imu", mag_topic="/mag", poses=None, pose_topic="/optical", pose_frame="world"):
    """A bag written with rosbags (ROS 1 for a .bag path, else a ROS 2 folder): ``series`` as sensor_msgs/Imu (and
    its field as sensor_msgs/MagneticField on the same stamps), and ``poses`` (an AttitudeSeries) as PoseStamped."""
    from pathlib import Path

    from rosbags.typesys import Stores, get_typestore

    ros1 = Path(path).suffix == ".bag"
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    m = ros_messages(store)

    def header(t, frame):
        sec, ns = bag_time(t)
        stamp = m["Time"](sec=sec, nanosec=ns)
        return m["Header"](seq=0, stamp=stamp, frame_id=frame) if ros1 else m["Header"](stamp=stamp, frame_id=frame)

    def vec(v):
        return m["Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def quat(q):
        return m["Quaternion"](x=float(q[1]), y=float(q[2]), z=float(q[3]), w=float(q[0]))

    if ros1:
        from rosbags.rosbag1 import Writer

        writer, serialize = Writer(path), store.serialize_ros1
    else:
        from rosbags.rosbag2 import Writer

        writer, serialize = Writer(path, version=8), store.serialize_cdr
    zeros = np.zeros(9)
    with writer:
        ci = writer.add_connection(topic, "sensor_msgs/msg/Imu", typestore=store)
        cm = writer.add_connection(mag_topic, "sensor_msgs/msg/MagneticField", typestore=store) if series.mag_uT is not None else None
        cp = writer.add_connection(pose_topic, "geometry_msgs/msg/PoseStamped", typestore=store) if poses is not None else None
        unknown = np.concatenate([[-1.0], np.zeros(8)])
        for k, t in enumerate(series.t_s):
            ns = int(round(t * 1e9)) + 1_000_000
            msg = m["Imu"](header=header(t, series.frame), orientation=quat([1.0, 0, 0, 0]), orientation_covariance=unknown,
                           angular_velocity=vec(series.gyr_rad_s[k]), angular_velocity_covariance=zeros,
                           linear_acceleration=vec(series.acc_m_s2[k]), linear_acceleration_covariance=zeros)
            writer.write(ci, ns, serialize(msg, "sensor_msgs/msg/Imu"))
            if cm is not None:
                mag = m["MagneticField"](header=header(t, series.frame), magnetic_field=vec(series.mag_uT[k] * 1e-6),
                                         magnetic_field_covariance=zeros)
                writer.write(cm, ns, serialize(mag, "sensor_msgs/msg/MagneticField"))
        if poses is not None:
            for t, q in zip(poses.t_s, poses.q_wxyz):
                pose = m["PoseStamped"](header=header(t, pose_frame),
                                        pose=m["Pose"](position=m["Point"](x=0.0, y=0.0, z=0.0), orientation=quat(q)))
                writer.write(cp, int(round(t * 1e9)) + 2_000_000, serialize(pose, "geometry_msgs/msg/PoseStamped"))
    return series


def write_euroc(series, path):
    """A EuRoC/ASL folder ``path/mav0/imu0/data.csv`` of ``series`` (nanosecond stamps)."""
    from pathlib import Path

    folder = Path(path) / "mav0" / "imu0"
    folder.mkdir(parents=True)
    lines = ["#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],"
             "a_RS_S_z [m s^-2]"]
    for t, w, a in zip(series.t_s, series.gyr_rad_s.tolist(), series.acc_m_s2.tolist()):
        lines.append(",".join([str(int(round(t * 1e9))), *map(repr, w), *map(repr, a)]))
    (folder / "data.csv").write_text("\n".join(lines) + "\n")
    return ImuSeries(np.array([int(round(t * 1e9)) for t in series.t_s]) * 1e-9, series.gyr_rad_s, series.acc_m_s2, None,
                     frame="imu0", clock="euroc")


SUFFIX = {"attitude-csv": ".csv", "imu-csv": ".csv", "ic3-log": ".ic3.csv", "vicon-csv": ".csv", "c3d": ".c3d",
          "broad-hdf5": ".hdf5", "wb3-can": ".can.csv", "tum": ".tum", "ros-bag": ".bag", "euroc": "",
          "repoimu": ".csv"}
#: Formats whose example is a folder, not a file (the byte-level corruption tests leave them out).
FOLDERS = {"euroc"}
