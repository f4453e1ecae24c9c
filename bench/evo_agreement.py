"""imubench score + compare against evo on real data as a user brings it: a TUM pair and a ROS 2 bag (issue 25).

    python bench/evo_agreement.py

For each BROAD trial in data/broad: the optical attitude (the reference) and VQF 9D's estimate (ENU, as evo users
keep an estimate beside ground truth), on an epoch clock (1.7e9 s added, as a bag's), written as two TUM files and
as one ROS 2 bag with two geometry_msgs/PoseStamped topics. Each pair goes through the command line as a user runs
it: ``imubench score --reference REF --device est=EST --method none --relative 100f,1000f --json --samples``, then
``imubench compare`` of that JSON. evo reads the same files (``file_interface.read_tum_trajectory_file``,
``read_bag_trajectory``, ``sync.associate_trajectories``) and computes APE (``-r angle_deg``) and RPE (``--delta 100``
and ``1000 --delta_unit f``). Prints and writes bench/results/evo_agreement.md: the largest difference of each
statistic (rmse, mean, median, std, min, max, sse; the APE also from compare.json) over the trials.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
RESULTS = REPO / "bench" / "results" / "evo_agreement.md"
EPOCH_S = 1.7e9
STATS = ("rmse", "mean", "median", "std", "min", "max", "sse")


def write_pose_bag(path: Path, trajectories: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
    """A ROS 2 bag of geometry_msgs/PoseStamped topics (header stamps in epoch seconds, zero positions)."""
    from formats_data import bag_time, ros_messages
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    m = ros_messages(store)
    with Writer(path, version=8) as writer:
        for topic, (t_s, q) in trajectories.items():
            conn = writer.add_connection(topic, "geometry_msgs/msg/PoseStamped", typestore=store)
            for t, qk in zip(t_s, q):
                sec, ns = bag_time(t)
                pose = m["PoseStamped"](header=m["Header"](stamp=m["Time"](sec=sec, nanosec=ns), frame_id="enu"),
                                        pose=m["Pose"](position=m["Point"](x=0.0, y=0.0, z=0.0),
                                                       orientation=m["Quaternion"](x=float(qk[1]), y=float(qk[2]), z=float(qk[3]), w=float(qk[0]))))
                writer.write(conn, int(round(t * 1e9)), store.serialize_cdr(pose, "geometry_msgs/msg/PoseStamped"))


def evo_statistics(ref, est) -> dict[str, dict[str, float]]:
    from evo.core import metrics, sync

    ref, est = sync.associate_trajectories(ref, est)
    out = {}
    ape = metrics.APE(metrics.PoseRelation.rotation_angle_deg)
    ape.process_data((ref, est))
    out["ape"] = ape.get_all_statistics() | {"n": len(ape.error)}
    for delta in (100, 1000):
        rpe = metrics.RPE(metrics.PoseRelation.rotation_angle_deg, delta=delta, delta_unit=metrics.Unit.frames, all_pairs=False)
        rpe.process_data((ref, est))
        out[f"{delta}f"] = rpe.get_all_statistics() | {"n": len(rpe.error)}
    return out


def imubench_statistics(reference: str, device: str, folder: Path) -> dict[str, dict[str, float]]:
    run = [sys.executable, "-m", "imubench", "-q"]
    subprocess.run([*run, "score", "--reference", reference, "--device", f"est={device}", "--method", "none", "--relative", "100f,1000f",
                    "--json", str(folder / "score.json"), "--samples", str(folder / "samples.csv")], check=True)
    subprocess.run([*run, "compare", str(folder / "score.json"), "--out", str(folder / "compare")], check=True)
    dev = json.loads((folder / "score.json").read_text())["devices"]["est"]
    row = json.loads((folder / "compare" / "compare.json").read_text())["recordings"][0]["rows"][0]
    return {"ape": dev["stats_deg"]["total"] | {"n": dev["n_samples"]}, "compare": row["stats_deg"],
            **{w: dev["relative_deg"][w] | {"n": dev["relative_deg"][w]["n_pairs"]} for w in ("100f", "1000f")}}


def main() -> None:
    from evo.tools import file_interface
    from rosbags.rosbag2 import Reader

    from imubench import estimators, io
    from imubench.core.series import AttitudeSeries, ImuSeries

    start = time.perf_counter()
    worst: dict[tuple[str, str, str], float] = {}
    theirs_sse: dict[tuple[str, str, str], float] = {}
    counts = []
    for path in sorted((REPO / "data" / "broad").glob("*.hdf5")):
        rec = io.read(path)
        optical, imu = rec.pick(AttitudeSeries, "optical"), rec.pick(ImuSeries, "imu")
        est = estimators.estimate(imu, "vqf9d")
        ref = (optical.t_s + EPOCH_S, optical.q_wxyz)
        dev = (est.t_s + EPOCH_S, est.q_wxyz)
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            io.write(AttitudeSeries(*ref, "enu", "body"), d / "ref.tum", format="tum")
            io.write(AttitudeSeries(*dev, "enu", "body"), d / "est.tum", format="tum")
            write_pose_bag(d / "bag", {"/ref": ref, "/est": dev})
            cases = {"TUM": (str(d / "ref.tum"), str(d / "est.tum"),
                             lambda: (file_interface.read_tum_trajectory_file(str(d / "ref.tum")), file_interface.read_tum_trajectory_file(str(d / "est.tum"))))}

            def from_bag():
                with Reader(d / "bag") as reader:
                    return file_interface.read_bag_trajectory(reader, "/ref"), file_interface.read_bag_trajectory(reader, "/est")

            cases["ROS 2 bag"] = (f"{d / 'bag'}#/ref", f"{d / 'bag'}#/est", from_bag)
            for case, (r, e, read) in cases.items():
                (d / case).mkdir()
                ours = imubench_statistics(r, e, d / case)
                theirs = evo_statistics(*read())
                for key in ("ape", "100f", "1000f"):
                    assert ours[key]["n"] == theirs[key]["n"], (path.stem, case, key, ours[key]["n"], theirs[key]["n"])
                    for s in STATS:
                        diff = abs(ours[key][s] - theirs[key][s])
                        worst[(case, key, s)] = max(worst.get((case, key, s), 0.0), diff)
                    theirs_sse[(case, key, "sse")] = min(theirs_sse.get((case, key, "sse"), np.inf), theirs[key]["sse"])
                for s in STATS:
                    worst[(case, "compare", s)] = max(worst.get((case, "compare", s), 0.0), abs(ours["compare"][s] - theirs["ape"][s]))
                theirs_sse[(case, "compare", "sse")] = theirs_sse[(case, "ape", "sse")]
                counts.append(f"{path.stem[:2]} {case}: {theirs['ape']['n']} poses, APE rmse {theirs['ape']['rmse']:.4f} deg")
                print(counts[-1], flush=True)
    wall = time.perf_counter() - start
    lines = ["# imubench against evo on real data as a user brings it", "",
             f"`python bench/evo_agreement.py` ({wall:.0f} s). The four BROAD trials in data/broad: the optical attitude and VQF 9D's "
             "estimate on an epoch clock, as two TUM files and as a ROS 2 bag of two PoseStamped topics, scored from the command line "
             "(`imubench score --method none --relative 100f,1000f --json --samples`, then `imubench compare`) and read by evo 1.x "
             "(APE `-r angle_deg`, RPE `--delta 100` and `1000 --delta_unit f`). The same number of poses and pairs in every case; the "
             "largest absolute difference of each statistic over the four trials, degrees (sse: deg^2):", "",
             "| input | metric | " + " | ".join(STATS) + " |", "| --- | --- |" + " --- |" * len(STATS)]
    for case in ("TUM", "ROS 2 bag"):
        for key, name in (("ape", "APE (score JSON)"), ("compare", "APE (compare.json)"), ("100f", "RPE 100 poses"), ("1000f", "RPE 1000 poses")):
            lines.append(f"| {case} | {name} | " + " | ".join(f"{worst[(case, key, s)]:.1e}" for s in STATS) + " |")
    lines += ["", f"Largest difference of any statistic but sse: {max(v for k, v in worst.items() if k[2] != 'sse'):.1e} deg; of the "
              f"sse, relative: {max(v / theirs_sse[k] for k, v in worst.items() if k[2] == 'sse'):.1e}.", "", *[f"- {c}" for c in counts]]
    write_result(RESULTS, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
