"""Write the small example files the README's commands use, from the virtual lab (trial D, seed 0, its
first 8 s), deterministically: ``python examples/make_examples.py`` rewrites them byte for byte.

* ``vicon.csv``: a Vicon Nexus CSV export (markers V0-V3, mm, 200 Hz);
* ``imu.csv``: the WB-3's raw IMU data (rad/s, m/s^2, uT) on its own clock;
* ``wb3.csv``, ``ic3.csv``: the WB-3 EKF's and the InertiaCube3's attitudes already synchronised and
  aligned with the reference (``q_vicon_world_lframe`` on the Vicon clock), for ``--align none``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
SECONDS = 8.0


def main() -> None:
    from imubench import io
    from imubench.core.series import ImuSeries, MarkerSeries
    from imubench.estimators import estimate
    from imubench.core.markers import to_attitude
    from imubench.sim import load_trial, simulate
    from imubench.sync import alignment_from_truth

    sim = simulate(load_trial("D"), 0)
    v = sim.vicon
    keep = v.t_s <= SECONDS
    vicon = MarkerSeries(v.t_s[keep], v.positions_m[keep], v.names, frame=v.frame, clock=v.clock)
    w = sim.wb3
    k = (w.t_s >= w.t_s[0]) & (w.t_s <= w.t_s[0] + SECONDS + 2.0)
    imu = ImuSeries(w.t_s[k], w.gyr_rad_s[k], w.acc_m_s2[k], w.mag_uT[k], frame=w.frame, clock=w.clock)
    reference = to_attitude(vicon)
    truth = sim.truth_document()
    for name, attitude in (("wb3", estimate(imu, "wb3")), ("ic3", sim.ic3)):
        al = alignment_from_truth(truth, name, attitude.parent)
        aligned = al.apply(attitude, reference)
        inside = (aligned.t_s >= 0.0) & (aligned.t_s <= SECONDS)
        io.write(aligned.subset(inside), HERE / f"{name}.csv", format="attitude-csv", overwrite=True)
    io.write(vicon, HERE / "vicon.csv", format="vicon-csv", overwrite=True, rate_hz=200.0)
    io.write(imu, HERE / "imu.csv", format="imu-csv", overwrite=True)
    print("wrote", ", ".join(sorted(p.name for p in HERE.glob("*.csv"))), f"({np.count_nonzero(keep)} Vicon frames)")


if __name__ == "__main__":
    main()
