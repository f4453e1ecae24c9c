"""The documents' passages that quote benchmark figures: each a template (the passage as the document shows it,
each figure a ``{source_index:format}`` field) and its sources, a result file and the words that find the
figures there (:func:`figures_of.passage` renders one). Edit a passage here, then render the documents again:
``python -m cogapp -r -I bench README.md docs/*.md``."""

PASSAGES = {
    "README-1": (  # README.md
        r"""The main job ({s2_0:.1f} s after the install, and `--method both` {s2_1:.1f} s, bench/results/speed_table.md) writes `out/paper/report.md` with the tables and
figures, `tables.md`, `tables.csv`, `results.json` and the figures as PNG and PDF. As a lab
would, it calibrates the rig (a seed) on its free-rotation trial B and scores every trial with
the rig's rotations: nothing is fitted to the devices' output, so the **rig** row is the absolute
error. Beside it, the fitted fast method (which absorbs each filter's mean error), the errors with
the simulation's true clock and alignment, and the paper's own measurements. The rig's scores
carry 95 % intervals of the device's error (a bootstrap of the samples and of the alignment's own
uncertainty, reflected about the score so that a number is the interval's centre, the bias an uncertain
alignment adds taken out; the report prints how often they hold the true error): over 20 seeds they hold the
true error on {s0_1:.0f} % of the rig's cells (at nominal 90 and 99 %: {s0_0:.0f} and {s0_2:.0f} % of the rig's cells).
A fitted score carries no interval: the fit absorbs the device's mean error and lag, so it is a
lower bound of the device's error, and the table says so. Over 20 seeds the true error is at or
above the fitted total on {s1_0:.0f} % of {s1_1:.0f} cells, and above its roll, pitch and yaw on {s1_2:.0f} % of {s1_3:.0f}
([bench/results/interval_coverage.md](bench/results/interval_coverage.md),
`python bench/interval_coverage.py --seeds 20`); for example trial C (Table V):
""",
        {
            "s2": ("speed_table.md", r"""\| imubench paper --method fast \(whole process\) \| ([\d.]+) \|[^\n]*\n\| imubench paper --method both \(whole process\) \| ([\d.]+) \|"""),
            "s0": ("interval_coverage.md", r"""\| rig \(absolute\) \| (\d+)% of \d+ \| (\d+)% of \d+ \| (\d+)% of \d+ \|"""),
            "s1": ("interval_coverage.md", r"""\| fast \(fitted\) \| (\d+)% of (\d+) \| (\d+)% of (\d+) \|"""),
        },
    ),
    "tutorial-1": (  # docs/tutorial.md
        r"""Under a minute (docs/results.md's speed table: {s3_0:.1f} s; {s3_1:.1f} s with `--method both`): trials A-D are simulated in the virtual lab, the WB-3's raw data go through the
WB-3 EKF, the InertiaCube3 model reports its own attitude; the rig (the seed) is calibrated on
trial B, every trial is scored with the rig's rotations and, beside, with the fitted fast method,
and `out/paper/report.md` gathers the paper's Tables III-VI and the figures. Read the tables this
way: each row is one way of scoring the same recordings. **rig (absolute)** fits nothing to the
devices' output: its errors are what to publish from a session with a calibrated rig. Its 95 %
intervals bootstrap the samples and the alignment's own uncertainty; above the tables, the report
says in how many cells they hold the simulation's true error (bench/interval_coverage.py measures
it over 20 seeds: {s0_0:.0f} % of the rig's cells, against the 95 % they are meant to be). **fast
(fitted)** fits both rotations to the attitudes and absorbs each filter's mean error (its
single-axis trials' roll, pitch and yaw are undefined: the fit splits one rotation arbitrarily
between the frames). It has no interval: a fit absorbs the device's mean error, so its score is a
lower bound of the device's error (over 20 seeds the true error is at or above the fitted total on
{s1_0:.0f} % of the cells), and the table labels it so. **true** are the same device's errors with the
simulation's true clock and frames. The report's "What each way of scoring hides" gives the gaps.
`--method both` adds the paper's GA+DTW and its way of scoring along the DTW warp ({s4_0:.1f} s in
bench/results/speed_table.md).
""",
        {
            "s3": ("speed_table.md", r"""\| imubench paper --method fast \(whole process\) \| ([\d.]+) \|[^\n]*\n\| imubench paper --method both \(whole process\) \| ([\d.]+) \|"""),
            "s0": ("interval_coverage.md", r"""\| rig \(absolute\) \| \d+% of \d+ \| (\d+)% of \d+ \|"""),
            "s1": ("interval_coverage.md", r"""\| fast \(fitted\) \| (\d+)% of \d+ \|"""),
            "s4": ("speed_table.md", r"""\| imubench paper --method both \(whole process\) \| ([\d.]+) \|"""),
        },
    ),
    "tutorial-2": (  # docs/tutorial.md
        r"""**A fitted alignment hides part of the error.** `--method fast` fits both rotations to the
attitudes, so it absorbs the filter's mean error (mostly its heading offset) and its lag: the
score comes out smaller than the truth, by {s2_5:.1f}-{s2_13:.0f} deg for the WB-3 EKF. Scoring held-out seconds
(`--fit-on 0:25`) does not cure it: the mean error is absorbed wherever it is fitted. What cures
it is an alignment that takes nothing from the filter's output:
""",
        {
            "s2": ("sync_physics.md", r"""\| A \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| A \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| B \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| B \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| C \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| C \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| D \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| D \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / """),
        },
    ),
    "results-1": (  # docs/results.md
        r"""| field | meaning |
| --- | --- |
| `reference.n_samples` | reference samples with an attitude |
| `reference.n_gaps` | reference samples without one (occluded markers, NaN rows) |
| `align` | how devices were brought onto the reference clock and frames (`none`: they already were) |
| `mask`, `n_masked_samples` | the reference samples selected for scoring: a mask name, `START:END` intervals in seconds, or `null` for all |
| `devices.NAME.status` | `ok`, or `failed` when the device's alignment failed its acceptance test (below): its metrics are then `null` and kept only under `devices.NAME.unreliable`, and `imubench score` exits with status 3 |
| `devices.NAME.rms_deg` | the paper's RMS roll, pitch and yaw errors: ZYX Euler angles of device minus reference, wrapped into [-180, 180) |
| `devices.NAME.total_rmse_deg` | RMS of the rotation angle of `q_dev * conj(q_ref)` (BROAD) |
| `devices.NAME.heading_rmse_deg` | RMS of its part about the vertical, `2 atan(|z/w|)` (BROAD) |
| `devices.NAME.inclination_rmse_deg` | RMS of its tilt part, `2 acos(sqrt(w^2 + z^2))` (BROAD) |
| `devices.NAME.stats_deg` | `total`, `heading`, `inclination`: the `rmse`, `mean`, `std` (ddof 0), `median`, `p95`, `min`, `max` and `sse` (sum of squares, deg^2) of the per-sample error angles over the same samples as the RMS; the total's are evo_ape's `-r angle_deg` statistics on the same samples (tests/test_over_time.py) |
| `devices.NAME.relative_deg` | per window (`--relative`, default `1s,10s`; `100f` is 100 samples): the relative orientation error over the window (the angle of `(q_ref[i]* q_ref[j])* (q_dev[i]* q_dev[j])`, a rotation-only evo_rpe `-r angle_deg`), `n_pairs` and the same statistics; `Nf` windows take evo's consecutive pairs (`--delta N --delta_unit f`) and equal evo_rpe's; `Ts` windows pair each sample with the first one `T` s later, consecutively, and leave out a window that holds a hole (a gap, a masked span) |
| `devices.NAME.by_motion` | the total error's statistics (`n_samples` and the same as `stats_deg`) `at_rest` and `moving`: the reference's angular rate, a 1 s moving mean of the angle between consecutive attitudes, under or over `threshold_rad_s` (0.1; `--rest-rad-s`, `Thresholds.rest_rad_s`) |
| `devices.NAME.settling` | the total error's convergence and recovery (`imubench.measures.over_time.settling`): its moving RMS over `smooth_s` (0.5 s) is settled where it stays at or under `threshold_deg` (2; `--settle-deg`) for `hold_s` (2 s, or to the end; `--settle-hold`), a stretch over it shorter than `min_excursion_s` (0: none; `--min-excursion`) taken as under it; `convergence_s` from the first sample the device's output covers to the first settled stretch (null: never), over every sample it covers whatever the mask (a mask of movement would hide a filter's start-up), and each later `excursions` entry's `start_s`, `recovery_s` (until settled again; null: not by the end) and `peak_deg`. Read them from an absolute score (physics, a rig): on the virtual lab's `magnet` trial the rig's land on the truth's, where a fitted alignment puts the WB-3 EKF's convergence at 6.1 s against the truth's 16.7 s (`tests/test_over_time.py`) |
| `devices.NAME.consistency` | for an estimator that states its attitude covariance (the `wb3` EKFs): the NEES `d^T P^-1 d` of its error `d` (the rotation vector of `q_ref^-1 q_dev`, body frame) against its covariance `P` rotated into the same frame by `q_body` and interpolated onto the scored samples (`imubench.measures.metrics.nees`): `mean_nees` (`dof` 3 if the covariance is right), its `ci` at `level` (a t interval on the log of a moving-block bootstrap's draws, ten blocks: {s2_1:.1f} % and {s2_3:.1f} % coverage at nominal 95 % on independent and correlated errors, {s2_0:,.0f} recordings each, bench/results/known_answers.md), `fraction_outside_95` (the samples outside the chi-square 95 % bounds; 0.05 if right), `verdict` (`consistent`: the interval holds 3; `overconfident`: above it; `conservative`: below; `undecided`: too few samples). A fitted alignment absorbs the mean error, so read it from the truth or an absolute score |
| `devices.NAME.heading_drift` | the signed heading error's least-squares slope against time, `rate_deg_per_min`, with its `ci_deg_per_min` at `level` (a moving-block bootstrap, blocks of an eighth of the `span_s`, at least 10 s, and a t interval on its standard error; it holds the slope at its level when the error's correlation time is well under a block: {s4_1:.1f} % of {s4_0:,.0f} known recordings at nominal 95 %, bench/results/known_answers.md) |
| `devices.NAME.n_samples` | masked reference samples the device covers: the RMS values are over these |
| `devices.NAME.n_outside_overlap` | masked reference samples outside the device's time span (not extrapolated) |
| `devices.NAME.clock_at_start` | `t_dev_s`, the device's first stamp (its clock), and `offset_s`, the clock offset `t_ref - t_dev` there: on an epoch clock (bags, TUM) `alignment.clock.offset_s` is the offset at `t_dev = 0` in 1970, and the terminal prints this one, in milliseconds |
| `devices.NAME.n_in_device_gaps` | masked reference samples inside a device gap or an interval longer than `--max-interval` |
| `data_attribution` | licences of the data the result was made from |
| `provenance` | what made the result: `imubench` (the version), `estimator` (`name`, `params`, the raw `devices` it ran on; `null` without one), `method` (`name`, `settings` (`null`: the defaults), the `held` devices and `hold`, `fit_on_s`, `body_from`, the `rig`'s recording, the `acceptance` thresholds), `mask_unhealthy`, `inputs`: every file read, with its `path`, `bytes` and `sha256`, and `timing_s`: the wall time of each stage in seconds, in the order they ran (`read reference`, `markers`, `read NAME` per device, with `--filter` `estimator set-up` (its kernels loaded, or compiled on a first run), `digests`, `estimate`, `health`, `align` (beside a fitted method, the absolute alignments too: physics or the rig's; the devices a thread each where the methods allow), `score`, `absolute` (scoring with those) or `gyro check`, `cross-validation`, and from the command line `write samples` and `plots`; the JSON's own writing is not in it; a reference file over 1 MB is read, and its markers fitted, by a second process while the devices are read, so `read reference` and `markers` overlap the `read NAME` stages and `estimator set-up`) |
| `data_health` | what the data-health checks found (below), one object per finding: `stream` (`reference`, a device, or `NAME (raw)`), `check`, `message`, `count` (samples concerned), `n_samples`, `spans_s` (the first 20 `[start, end]` on the stream's `clock`), `maskable`, `masked` (left out with `--mask-unhealthy`); `[]` when nothing was found |
| `devices.NAME.alignment` | `null` for `align: none`; else the alignment applied (below) |
| `devices.NAME.true_errors` | simulated folders only: the same metrics with the true clock and alignment |
| `devices.NAME.truth_error` | simulated folders only: `world_deg`, `body_deg` (rotation errors), `north_deg` (q_world's heading about the true up, signed) and `tilt_deg` (the angle between the up it puts in the reference world and the true one), `offset_ms`, `drift_ppm` (estimate minus truth) |
| `devices.NAME.score_sigma` | with an absolute alignment (physics, a rig): `total_deg`, the total RMSE's 1-sigma from the alignment's stated uncertainty; `parts_deg`, each quantity's share (`offset_s`, `drift_ppm`, `world_deg`, `tilt_deg`, `body_deg`: the total recomputed with the samples moved by its 1-sigma, the larger move of the two signs; and `rig_disagrees` where the rig check found the rig otherwise than this recording measures it: the total's move with the recording's own values); `sigmas`, the 1-sigmas as stated. Over `acceptance.max_score_sigma_deg` (0.5 deg; `--score-tolerance`) the device fails (`alignment_uncertain`) |
| `devices.NAME.cross_validation` | with `--fit-on` only: `fit_on_s` (the intervals the alignment was fitted on) and `in_sample` / `held_out`, each the metrics above over the masked reference samples inside / outside them |
""",
        {
            "s2": ("known_answers.md", r"""\| NEES \([^|]*\| independent[^|]*\| \d+ of (\d+) \| ([\d.]+) % \+- [\d.]+ \|\n\| NEES \([^|]*\| AR\(1\) errors[^|]*\| \d+ of (\d+) \| ([\d.]+) % \+- [\d.]+ \|"""),
            "s4": ("known_answers.md", r"""\| heading drift rate \([^|]*\| 0.3 deg/min[^|]*\| \d+ of (\d+) \| ([\d.]+) % \+- [\d.]+ \|"""),
        },
    ),
    "results-2": (  # docs/results.md
        r"""**Acceptance.** Every fitted alignment is tested (`imubench.sync.Acceptance`); one that fails
any test is `failed`, and a score made with it is not a score. The figures of good fits (trials A-D,
3 seeds, and BROAD 02 and 07) and of a device from another recording, with how many of those runs
each test fails, are `python bench/acceptance_margins.py --seeds 3`'s
([bench/results/acceptance_margins.md](../bench/results/acceptance_margins.md)); every run with
another recording's device failed at least one test (`peak_correlation` on all {s22_0:.0f}):
""",
        {
            "s22": ("acceptance_margins.md", r"""\| `peak_correlation` \| [^|]*\|[^|]*\|[^|]*\|[^|]*\| (\d+) of \d+ \|"""),
        },
    ),
    "results-3": (  # docs/results.md
        r"""| test | fails when | good fits | a device from another recording |
| --- | --- | --- | --- |
| `peak_correlation` | the rate magnitudes correlate below 0.7 at the clock's peak | {lo0:.3f}-{hi0:.3f} | {lo2:.3f}-{hi2:.3f} |
| `clock` | the clock windows' offsets scatter more than 10 ms plus half a device sample interval (1-sigma) | {lo4:.2f}-{hi4:.2f} ms | {lo6:.2f}-{hi6:.2f} ms ({s18_5:.0f} of {s18_6:.0f} fail); the 7 fast fits that gave up (`gave_up`) have no clock spread |
| `residual` | reference and aligned device differ by more than 30 deg RMS (rotations fitted: fast, GA+DTW) | {lo8:.2f}-{hi8:.2f} deg | {lo10:.2f}-{hi10:.2f} deg ({s19_5:.0f} of {s19_6:.0f} fail) |
| `inliers` | under half the pairs lie within 20 deg of the fit (fast) | {lo12:.3f}-{hi12:.3f} | {lo14:.3f}-{hi14:.3f} ({s20_5:.0f} of {s20_6:.0f} fail) |
| `gyro_residual` | the gyro differs from the reference's rates by more than 0.5 rad/s RMS (physics, rig) | {lo16:.3f}-{hi16:.3f} rad/s | {lo18:.3f}-{hi18:.3f} rad/s |
| `rates_mirrored`, `rates_disagree` | the gyro's rates are the reference's mirrored (the best linear map between them has a negative determinant), or one rotation leaves more than 30 % of the gyro's motion unexplained (physics, rig; and a fitted method of a raw device, through the physics beside it): quaternion order, conjugation, axis swaps, sign flips | det +1, 1-8 % left | det -1 on each mistake of BROAD 02 |
| `permutation` | attitudes only (fast): the pair refitted with the quaternions of either stream read in x, y, z, w order or conjugated leaves under half the residual (checked above 1 deg RMS) | | BROAD 02 with either stream's quaternions in x, y, z, w order or the reference conjugated: 3 of 3 fail it ([bench/results/input_mistakes.md](../bench/results/input_mistakes.md)) |
| `frames_disagree`, `field_disturbed`, `hard_iron_changed`, `north_not_identified`, `body_not_identified` | physics: what this recording does not identify (docs/sync.md, "What the data do not identify fails loudly"); each with the fix (calibrate a rig, then `--rig`) | | BROAD 10 and 30 |
""",
        {
            "s17": ("acceptance_margins.md", r"""\| `peak_correlation` \| [^|]* \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of \d+ \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of (\d+) \|"""),
            "s18": ("acceptance_margins.md", r"""\| `clock` \| [^|]* \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of \d+ \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of (\d+) \|"""),
            "s19": ("acceptance_margins.md", r"""\| `residual` \| [^|]* \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of \d+ \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of (\d+) \|"""),
            "s20": ("acceptance_margins.md", r"""\| `inliers` \| [^|]* \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of \d+ \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of (\d+) \|"""),
            "s21": ("acceptance_margins.md", r"""\| `gyro_residual` \| [^|]* \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of \d+ \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of (\d+) \|"""),
        },
        {
            "lo0": lambda f: min(f["s17_0"], f["s17_1"]),
            "hi0": lambda f: max(f["s17_0"], f["s17_1"]),
            "lo2": lambda f: min(f["s17_3"], f["s17_4"]),
            "hi2": lambda f: max(f["s17_3"], f["s17_4"]),
            "lo4": lambda f: min(f["s18_0"], f["s18_1"]),
            "hi4": lambda f: max(f["s18_0"], f["s18_1"]),
            "lo6": lambda f: min(f["s18_3"], f["s18_4"]),
            "hi6": lambda f: max(f["s18_3"], f["s18_4"]),
            "lo8": lambda f: min(f["s19_0"], f["s19_1"]),
            "hi8": lambda f: max(f["s19_0"], f["s19_1"]),
            "lo10": lambda f: min(f["s19_3"], f["s19_4"]),
            "hi10": lambda f: max(f["s19_3"], f["s19_4"]),
            "lo12": lambda f: min(f["s20_0"], f["s20_1"]),
            "hi12": lambda f: max(f["s20_0"], f["s20_1"]),
            "lo14": lambda f: min(f["s20_3"], f["s20_4"]),
            "hi14": lambda f: max(f["s20_3"], f["s20_4"]),
            "lo16": lambda f: min(f["s21_0"], f["s21_1"]),
            "hi16": lambda f: max(f["s21_0"], f["s21_1"]),
            "lo18": lambda f: min(f["s21_3"], f["s21_4"]),
            "hi18": lambda f: max(f["s21_3"], f["s21_4"]),
        },
    ),
    "results-4": (  # docs/results.md
        r"""On trials A-D and BROAD 02 and 07 nothing is found but BROAD's `reference_clock` (on 10 and 30:
the optical stream's own gaps, and on 30 the magnet); the virtual lab's `gapfill` trial has its
two filled spans found by `gap_filled` (and within {s23_0:.3f} s by `reference_rate`, where the
fill departs from the motion, over 20 seeds: bench/results/failure_modes.md), and its marker swap as a `glitch`;
`magnet` and `iron` have their `magnetic_disturbance` found (tests/test_real_lab.py); with the gyro of trial B limited to
300/300/200 deg/s the saturation is found, and `--mask-unhealthy` lowers the true error
(tests/test_robustness.py).
""",
        {
            "s23": ("failure_modes.md", r"""\| gapfill \| wb3 \| rig \|[^\n]*\| ([\d.]+) / [\d.]+ \|"""),
        },
    ),
    "results-5": (  # docs/results.md
        r"""The uncertainties of `physics` (docs/sync.md, "Every 1-sigma from the whole problem"): `offset_s`
and `drift_ppm` from the joint fit of the clock and the gyro's linear model, the residuals' correlation counted (a Newey-West
sandwich over `clock_correlation_s`); `body_deg` from a window jackknife of the gyro's frame
(the device frame, so no misalignment of its own) and a model error of the gyro fit's residual, plus
the stated prior (`misalignment_prior_deg`, 0.5 deg) where one sensor alone sees a direction
(single-axis motion: the gyro's axis and gravity about it); `tilt_deg` from the vertical's
jackknife and model error, or the level prior's 1 deg where the recording does not tell; `world_deg`
(north) from the field fit (its noise, the offset's prior where the data do not see it, a window
jackknife), the magnetometer's misalignment prior where its frame is not fitted, and the vertical's,
q_body's and the clock's carried in. `bench/sync_physics.py` and `bench/failure_modes.py` measure how
often they cover the truth. `body_definition_deg` is not a 1-sigma of the gyro's
frame but how far the device's other sensors put the frame: the larger of the accelerometer's tilt
at rest (`gravity_to_vertical_deg`) and the magnetometer's frame (`gyro_to_mag_frame_deg`). An
alignment that defines the frame otherwise (one that fits a filter's attitudes, as a dataset's
own or the fast method does) lands within the hypot of the two figures
(`python bench/body_definition.py --seeds 10`: {s55_8:.0f} % of {s55_4:.0f} virtual-lab runs, every BROAD run; a
1-sigma would hold 61 %). A rig keeps its calibration's.
""",
        {
            "s55": ("body_definition.md", r"""\| BROAD, the dataset's q_body \| (\d+) \|[^\n]* \| (\d+) of \d+ \(\d+%\) \|\n\| BROAD, the fast method's \| (\d+) \|[^\n]* \| (\d+) of \d+ \(\d+%\) \|\n\| virtual lab [^|]*\| (\d+) \| ([\d.]+) \(([\d.]+)-([\d.]+)\) \|(?: [^|]*\|){3} \d+ of \d+ \((\d+)%\) \|"""),
        },
    ),
    "results-6": (  # docs/results.md
        r"""The paired test (`imubench.measures.metrics.paired_rms_difference`) takes the samples both runs scored and draws the
same blocks of consecutive samples from both (a tenth of the samples, at least one second), 2,000 times:
`difference_deg` is RMS(run) - RMS(baseline), `ci_deg` its interval at `level` (0.95), a t interval (blocks
less one degrees of freedom) on the draws' standard error. On errors correlated in time with a known
difference (AR(1), correlation times of 1/300 and 1/60 of the recording) it holds the truth in {s3_1:.1f} and
{s3_3:.1f} % of {s3_0:,.0f} recordings (bench/results/known_answers.md). The verdict is
"no difference" when the interval lies inside +-`margin_deg` (`--margin`, 0.05 deg), the better run's
name when it excludes 0, else "undecided" (more data would tell). On the virtual lab's 60 s `lowrot` trial
the WB-3 EKF against itself turned by zero-mean noise is "no difference", and against itself 0.2 deg worse
the better one is named (`tests/test_compare.py`).
""",
        {
            "s3": ("known_answers.md", r"""\| paired RMS difference \([^|]*\| AR\(1\), 3,000 samples, correlation 10[^|]*\| \d+ of (\d+) \| ([\d.]+) % \+- [\d.]+ \|\n\| paired RMS difference \([^|]*\| AR\(1\), 3,000 samples, correlation 50[^|]*\| \d+ of (\d+) \| ([\d.]+) % \+- [\d.]+ \|"""),
        },
    ),
    "results-paired-power": (  # docs/results.md
        r"""That interval is about this recording's samples, not about the filters: a filter's error wanders over
tens of seconds (VQF forgets its bias estimate over 100 s), so the blocks of one recording are no independent draws
of it. Measured on the virtual lab (trial B, 60 s, {s0_0:.0f} seeds): two runs of one filter that differ only in their
sensor noise get an interval that holds 0 in {s0_1:.0f} % (VQF 9D) and {s3_1:.0f} % (the WB-3 EKF) of the seed pairs with
ten blocks, where it should in 95; with one of the two made 0.5 deg worse in RMS, the worse is named in {s0_2:.0f} and
{s3_2:.0f} %. Longer blocks hold the level better and name less (three blocks: {s1_1:.0f} and {s4_1:.0f} % held, {s1_2:.0f} and
{s4_2:.0f} % named); Politis and White's automatic block (`imubench.core.intervals.optimal_block`) holds it least
({s2_1:.0f} and {s5_1:.0f} %). On 60 s no block rule gives both, 90 % held and 80 % named, for either filter, nor on 50 s
({s6_0:.0f} seeds: ten blocks hold {s6_1:.0f} and {s7_1:.0f} %); on 200 s ({s8_0:.0f} seeds) ten blocks hold {s8_1:.0f} and {s9_1:.0f} % and
name {s8_2:.0f} and {s9_2:.0f} %: the WB-3 EKF's error forgets within a minute, VQF's does not. What keeps its level and has power is
the test across recordings (compare's aggregate, each recording one draw): five seeds taken as five recordings, its
interval holds 0 in {s10_1:.0f} of {s10_0:.0f} and {s11_1:.0f} of {s11_0:.0f} groups, and names the worse in {s10_2:.0f} and
{s11_2:.0f} (60 s; [bench/results/paired_power_60s.md](../bench/results/paired_power_60s.md),
`python bench/paired_power.py --seeds 40 --duration 60`; `--seeds 100` for 50 s, `--duration 200`). Compare filters
over recordings; a verdict within one says what it saw there.
""",
        {
            "s0": ("paired_power_60s.md", r"""\| vqf9d \| ten blocks \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s1": ("paired_power_60s.md", r"""\| vqf9d \| three blocks \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s2": ("paired_power_60s.md", r"""\| vqf9d \| Politis-White \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s3": ("paired_power_60s.md", r"""\| wb3 \| ten blocks \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s4": ("paired_power_60s.md", r"""\| wb3 \| three blocks \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s5": ("paired_power_60s.md", r"""\| wb3 \| Politis-White \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s6": ("paired_power.md", r"""\| vqf9d \| ten blocks \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s7": ("paired_power.md", r"""\| wb3 \| ten blocks \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s8": ("paired_power_200s.md", r"""\| vqf9d \| ten blocks \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s9": ("paired_power_200s.md", r"""\| wb3 \| ten blocks \| \d+ \| \d+ of (\d+) \| \d+ of \d+ \((\d+)%\) \| [-\d.]+ deg \| \d+ of \d+ \((\d+)%\)"""),
            "s10": ("paired_power_60s.md", r"""\| vqf9d \| (\d+) \| (\d+) of \d+ \| (\d+) of \d+ \|"""),
            "s11": ("paired_power_60s.md", r"""\| wb3 \| (\d+) \| (\d+) of \d+ \| (\d+) of \d+ \|"""),
        },
    ),
    "results-7": (  # docs/results.md
        r"""As in the paper, the WB-3 EKF is more accurate than the InertiaCube3 in the dynamic trials. The
fitted score of the WB-3 is under half its true error (0.63 against 1.39 deg), where the rig's is
within 0.02 deg of it: the fit absorbed the WB-3's mean heading error
([docs/sync.md](sync.md) measures it). Roll, pitch and yaw of a fitted single-axis trial are
undefined (the fit splits one rotation arbitrarily between the frames). The report says where the
virtual lab and the paper rank the devices differently, with numbers. The same alignments are
there for your recordings: `imubench score DIR --method physics`, and `imubench calibrate` then
`imubench score DIR --rig RIG.json`.
`imubench paper --method both` adds the paper's GA+DTW and its way of scoring along the DTW warp,
both lower bounds too (over 5 seeds the true error is at or above their totals on {s0_0:.0f} % and {s0_4:.0f} %
of {s0_1:.0f} cells, above their roll, pitch and yaw on {s0_2:.0f} % and {s0_5:.0f} % of {s0_3:.0f}:
[bench/results/interval_coverage_both.md](../bench/results/interval_coverage_both.md));
`--seeds N` more seeds (rigs); `--wb3-rate 100` the WB-3 at 100 Hz, as the paper also ran it.
`imubench batch grid.toml` runs a whole grid of trials and seeds or recording folders,
estimators, parameters and methods on Dask (`imubench batch --help` shows the file).
""",
        {
            "s0": ("interval_coverage_both.md", r"""\| GA\+DTW \(fitted\) \| (\d+)% of (\d+) \| (\d+)% of (\d+) \|\n\| paper-style: along the DTW warp \| (\d+)% of \d+ \| (\d+)% of \d+ \|"""),
        },
    ),
    "results-8": (  # docs/results.md
        r"""| figure | value | command |
| --- | --- | --- |
| robustness audit: {s53_0:.0f} damaged or hostile inputs through the CLI (cut files, implausible values, deep JSON, pipes, paths out of the folder, foreign devices, saturation, holes, clock jumps, epoch times; a symlink loop, a key given twice, an integer-typed BROAD gyro, a blank line inside Vicon data, batch params for no estimator) | {s53_3:.0f} refused naming the file, {s53_2:.0f} flagged, {s53_1:.0f} accepted (one at the same score; `score --json` into a missing folder, which now makes it); 0 tracebacks, 0 hangs, 0 silently wrong scores | `python bench/robustness_audit.py` ({s53_4:.0f} s) |
| gross input mistakes on BROAD 02 (reference x, y, z, w or conjugated, gyro x/y swapped or z flipped; attitudes only: either stream reordered or conjugated) x none / fast / physics; 0.3 ms stamp jitter through VQF, Madgwick, Mahony, imufusion | every mistake fails on every method (`rates_mirrored`, `physics check`, `permutation`), none scored ok; jittered within {s12_0:.4f} deg of regular stamps (goal 0.01) | `python bench/input_mistakes.py` ({s13_0:.0f} s) |
| `imubench audit` on BROAD 02, 07, 10, 30 | offset {s7_0:.2f} +- {s7_1:.2f} ms (1/240 s = 4.17), spread {s7_2:.2f} ms; "differs" on all four; a copy 6 samples late and one turned 2 deg found as such (the copies: `pytest tests/test_real_lab.py`) | `python bench/audit_broad.py` (`imubench audit data/broad`, {s8_0:.1f} s; [bench/results/audit_broad.md](../bench/results/audit_broad.md)) |
| markers to attitude, 0.1 mm marker noise, 4-marker L-frame (RMS / p95 error) | three-marker {s51_0:.4f} / {s51_1:.4f} deg, fit {s51_2:.4f} / {s51_3:.4f} deg (fit {s51_4:.0f} % lower) | `python bench/markers_accuracy.py` |
| BROAD trial 02, VQF 9D, total RMSE (our harness vs the dataset's own formulas) | 1.381651 vs 1.381651 deg | `pytest tests/test_cli.py` |
| simulate and write trial A (100 s; truth at 1 kHz, Vicon, WB-3, InertiaCube3), library call | {s5_0:.1f} ms (median of 3; [bench/results/pytest_speed.md](../bench/results/pytest_speed.md)) | `python bench/pytest_speed.py` |
| InertiaCube3 output intervals, trial A (Fig. 6: 77 % at 25 ms, > 12 % over 80 ms) | 77.0 % in 22.5-27.5 ms, 12.7 % over 80 ms (seed 0) | `pytest tests/test_sim_devices.py` |
| WB-3 EKF kernel speed (trial A, 20,000 samples), beside VQF | {s36_0:.3f} us/sample ({rt:,.0f}x real time at 200 Hz; goal 1.0, over), VQF {s36_1:.2f} us/sample in the same run (pytest-benchmark, [bench/results/pytest_speed.md](../bench/results/pytest_speed.md)) | `python bench/pytest_speed.py` |
| WB-3 EKF kernel vs filterpy reference, every sample | equal to 1e-9 on every sample (the round-off itself, about 1e-15, depends on the CPU and is not held by a test) | `pytest tests/test_wb3_filter.py` |
| estimator accuracy, synthetic A-D (true alignment) and BROAD 02/07 | [bench/results/estimators_accuracy.md](../bench/results/estimators_accuracy.md): the R-adaptive EKF with its best common floor (3e-3 g^2) against the best common fixed R: {s26_0:.0f} / {s26_1:+.0f} / {s26_2:+.0f} / {s26_3:.0f} % total RMSE in A / B / C / D; the floor that ships (1e-4 g^2, untuned: docs/estimators.md) costs {s30_0:+.0f} / {s30_1:+.0f} / {s30_2:+.0f} / {s30_3:+.0f} % against the best fixed R of each trial | `python bench/estimators_accuracy.py --seeds 3` |
| fast sync/alignment, trial B, 20 seeds, ideal device in arbitrary frames with Vicon gaps (p95) | 200 Hz: rotations {s52_5:.3f} / {s52_6:.3f} deg, offset {s52_7:.2f} ms, drift {s52_8:.1f} ppm, {s52_9:.2f} s max; InertiaCube3 timing: {s52_0:.3f} / {s52_1:.3f} deg, {s52_2:.2f} ms, {s52_3:.1f} ppm, {s52_4:.2f} s (goals 0.05 deg, 0.5 ms, 2 ppm, 0.5 s) | `python bench/sync_accuracy.py --seeds 20` |
| GA+DTW speed, trial A (10,001 samples, 500 x 200) | {ga_0:.1f} s with the default +-25-sample band on a clean device (the true attitude plus 0.5 deg noise; goal 10 s, over), [bench/results/speed_table.md](../bench/results/speed_table.md); on the trial's own devices, in the same run, {s64_0:.1f} s (WB-3 EKF) and {s64_1:.1f} s (InertiaCube3) | `python bench/speed_table.py --repeat 5` |
| `imubench paper` run time (4 trials, 1 seed; rig calibration and rig scores included) | `--method both` {s32_0:.1f} s (goal 90 s), `--method fast` {pf_0:.1f} s, [bench/results/speed_table.md](../bench/results/speed_table.md) | `python bench/speed_table.py --repeat 5` |
| scored minus true error (validity), A-D, 5 seeds, mean \|.\| | WB-3 EKF: fast {s31_0:.2f}, physics {s31_1:.2f}, rig {s31_2:.3f}, GA+DTW {s31_3:.2f}, paper-style (along the warp) {s31_4:.2f} deg; VQF 9D: {s25_0:.2f} / {s25_1:.2f} / {s25_2:.3f} / {s25_3:.2f} / {s25_4:.2f}; InertiaCube3 model: fast {s25_5:.2f}, rig {s25_6:.2f}; ideal device: fast {s25_7:.3f} | `python bench/sync_validity.py --seeds 5` (20 min) |
| physics and rig against the truth, 20 seeds (mean \|scored - true\| total RMSE) | WB-3 EKF: physics on trial B {s54_0:.3f} deg (fast {s54_1:.2f}); rig on A / C / D {s24_0:.3f} / {s24_4:.3f} / {s24_8:.3f} deg (fast {s24_1:.2f} / {s24_5:.2f} / {s24_9:.2f}); InertiaCube3 with the rig {s24_2:.2f} / {s24_6:.2f} / {s24_10:.2f} (fast {s24_3:.2f} / {s24_7:.2f} / {s24_11:.2f}); clock offset 0.02 ms p95; q_world 0.04 deg, q_body 0.01 deg p95 on B; trial D flagged single-axis on 20 of 20 seeds, B on none; physics on the single-axis trials fails (`north_not_identified`) on {lo0:.0f}-{hi0:.0f} of 20 seeds | `python bench/sync_physics.py --seeds 20` |
| speed, 10,000 samples (medians): three-marker, fit, SLERP, metrics, Vicon CSV read; a BROAD trial read | {s6_0:.1f} ms, {s6_1:.1f} ms, {s6_2:.1f} ms, {s6_3:.1f} ms, {s6_4:.1f} ms; {s6_5:.1f} ms ([bench/results/pytest_speed.md](../bench/results/pytest_speed.md)) | `python bench/pytest_speed.py` |
""",
        {
            "s53": ("robustness_audit.md", r"""# Robustness audit: (\d+) damaged or hostile inputs\n\n`python bench/robustness_audit.py`: (\d+) accepted, (\d+) flagged, (\d+) refused \((\d+) s\)"""),
            "s12": ("input_mistakes.md", r"""\| vqf9d \| [\d.]+ \| [\d.]+ \| \+([\d.]+) \|"""),
            "s13": ("input_mistakes.md", r"""\((\d+) s\.\) Data"""),
            "s7": ("audit_broad.md", r"""- offset: ([-\d.]+) \+- ([\d.]+) ms \(weighted mean over 4 recording\(s\), spread ([\d.]+)\); the dataset's claim differs on 4"""),
            "s8": ("audit_broad.md", r"""--out DIR`, ([\d.]+) s as a whole process"""),
            "s51": ("markers_accuracy.md", r"""\| three-marker \(eq. 1-3\) \| ([\d.]+) \| ([\d.]+) \|\n\| fit, layout measured \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?fit, layout measured: RMS error (\d+) % lower"""),
            "s5": ("pytest_speed.md", r"""\| test_speed_sim.py::test_simulate_and_write_trial_a(?:\[[^]]*\])? \| \d+ \| [\d.]+ m?s \| ([\d.]+) m?s \|"""),
            "s36": ("pytest_speed.md", r"""\| test_speed_estimators.py::test_wb3_kernel \| [^\n]*\| ([\d.]+) us \|[\s\S]*?\| test_speed_estimators.py::test_baseline\[vqf9d\] \| [^\n]*\| ([\d.]+) us \|"""),
            "s26": ("estimators_accuracy.md", r"""\| A \|[^\n]*\| [-+][\d.]+ \(([-+]\d+) %\) \|\n\| B \|[^\n]*\| [-+][\d.]+ \(([-+]\d+) %\) \|\n\| C \|[^\n]*\| [-+][\d.]+ \(([-+]\d+) %\) \|\n\| D \|[^\n]*\| [-+][\d.]+ \(([-+]\d+) %\) \|"""),
            "s30": ("estimators_accuracy.md", r"""\| A \|[^\n]*\(([-+]\d+) %\) \| [^\n]*\n\| B \|[^\n]*\(([-+]\d+) %\) \| [^\n]*\n\| C \|[^\n]*\(([-+]\d+) %\) \| [^\n]*\n\| D \|[^\n]*\(([-+]\d+) %\) \| """),
            "s52": ("sync_accuracy.md", r"""\| ic3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| 20/20 \| ([\d.]+) \| [\d.]+ \|\n\| wb3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| 20/20 \| ([\d.]+) \|"""),
            "s64": ("speed_table.md", r"""\| GA\+DTW trial A as simulated \(seed 0\), the WB-3 EKF's attitudes, runtime_s \| ([\d.]+) \|[^\n]*\n\| GA\+DTW trial A as simulated \(seed 0\), the InertiaCube3's, runtime_s \| ([\d.]+) \|"""),
            "s32": ("speed_table.md", r"""\| imubench paper --method both \(whole process\) \| ([\d.]+) \|"""),
            "s31": ("sync_validity.md", r"""\| WB-3 EKF \| fast \|[^\n]*\| ([\d.]+) \|\n\| WB-3 EKF \| physics \|[^\n]*\| ([\d.]+) \|\n\| WB-3 EKF \| rig \|[^\n]*\| ([\d.]+) \|\n\| WB-3 EKF \| ga-dtw \|[^\n]*\| ([\d.]+) \|\n\| WB-3 EKF \| warped \|[^\n]*\| ([\d.]+) \|"""),
            "s25": ("sync_validity.md", r"""\| (?:VQF 9D) \| fast \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| physics \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| rig \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| ga-dtw \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| warped \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| fast \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| rig \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:ideal device) \| fast \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|"""),
            "s54": ("sync_physics.md", r"""\| B \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / """),
            "s24": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| A \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| A \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| C \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| C \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| D \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| D \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / """),
            "s28": ("sync_physics.md", r"""\| A \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| A \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| C \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| C \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| D \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| D \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)"""),
            "s6": ("pytest_speed.md", r"""\| test_speed_core.py::test_three_marker_attitude_10k(?:\[[^]]*\])? \| \d+ \| [\d.]+ m?s \| ([\d.]+) m?s \|[^\n]*\n\| test_speed_core.py::test_fit_attitude_10k(?:\[[^]]*\])? \| \d+ \| [\d.]+ m?s \| ([\d.]+) m?s \|[^\n]*\n\| test_speed_core.py::test_slerp_irregular_to_10k(?:\[[^]]*\])? \| \d+ \| [\d.]+ m?s \| ([\d.]+) m?s \|[^\n]*\n\| test_speed_core.py::test_metrics_10k(?:\[[^]]*\])? \| \d+ \| [\d.]+ m?s \| ([\d.]+) m?s \|[^\n]*\n\| test_speed_core.py::test_read_vicon_csv_10k(?:\[[^]]*\])? \| \d+ \| [\d.]+ m?s \| ([\d.]+) m?s \|[^\n]*\n\| test_speed_core.py::test_read_broad_trial(?:\[[^]]*\])? \| \d+ \| [\d.]+ m?s \| ([\d.]+) m?s \|"""),
            "ga": ("speed_table.md", r"""\| GA\+DTW trial A \(10001 samples, 500 x 200\), runtime_s \| ([\d.]+) \|"""),
            "pf": ("speed_table.md", r"""\| imubench paper --method fast \(whole process\) \| ([\d.]+) \|"""),
        },
        {
            "rt": lambda f: round(1e6 / (f["s36_0"] * 200.0), -2),
            "lo0": lambda f: min(f["s28_14"], f["s28_2"]),
            "hi0": lambda f: max(f["s28_14"], f["s28_2"]),
        },
    ),
    "results-9": (  # docs/results.md
        r"""| work | measured | goal | result file |
| --- | --- | --- | --- |
| fast method, real 3-minute BROAD recordings (286 Hz), alignment `runtime_s` | {s39_0:.3f} s (02), {s39_1:.3f} s (07) | <= 0.2 s (over) | speed_table.md |
| the same, whole process: `imubench score --reference B#optical --device wb3=ATT.csv --method fast` | {s40_0:.3f} s (02), {s40_1:.3f} s (07); qmt's `syncOptImu` + `alignOptImuByMinimizingRmse` take {s41_0:.1f} s and {s41_1:.1f} s on the same recordings ({r02:.0f}x and {r07:.0f}x the whole imubench process) | <= 1.0 s, 100x qmt | speed_table.md, qmt_compare.md |
| a fit that cannot succeed (BROAD 07, 90 s, gyro clipped at 2 rad/s) | {s42_1:.3f} s, reported failed (a good fit of all of 07's 3 minutes: {s42_0:.3f} s) | no slower than a good fit | speed_table.md |
| 1 h, Vicon 200 Hz, WB-3 CAN log 200 Hz, InertiaCube3: `simulate` | {s43_0:.1f} s, {s43_1:.0f} MB ({s43_2:.0f} MB with its Vicon writer) | <= 20 s, <= 1000 MB (over in time) | hour.md |
| the same: `estimate --filter wb3` on the CAN log | {s43_3:.1f} s, {s43_4:.0f} MB ({s43_5:.0f} MB with its second writer) | <= 5 s, <= 500 MB (over in time and memory) | hour.md |
| the same: `score DIR --filter wb3 --method fast` | {s43_6:.1f} s, {s43_7:.0f} MB; the fast method {s43_8:.2f} s (WB-3) and {s43_9:.2f} s (InertiaCube3) | <= 10 s, <= 1000 MB (over in time); the fast method <= 2 s | hour.md |
| the same with the WB-3 at 1 kHz (a raw IMU CSV): `simulate`, `estimate`, `score` | {s44_0:.1f} s, {s44_1:.0f} MB; {s44_2:.1f} s, {s44_3:.0f} MB ({s44_4:.0f} MB with its second writer); {s44_5:.1f} s, {s44_6:.0f} MB; the fast method {s44_7:.2f} s on the WB-3 | <= 1500 MB each (the score over); the fast method <= 2 s (over) | hour_wb3_1000hz.md |
| GA+DTW, trial A (10,001 samples, 500 x 200), a clean device (the true attitude plus 0.5 deg noise) | {s38_0:.1f} s | <= 10 s (over) | speed_table.md |
| the same trial as simulated (seed 0): the WB-3 EKF's attitudes, the InertiaCube3's | {s63_0:.1f} s, {s63_1:.1f} s | <= 10 s (over) | speed_table.md |
| GA+DTW on a real 3-minute recording at 286 Hz (BROAD 02; the fitness at 95 Hz), whole evaluation | {s45_0:.1f} s, with a progress bar | <= 60 s | speed_table.md |
| `imubench paper --method both` | {s46_0:.1f} s | <= 90 s{over} | speed_table.md |
| WB-3 EKF kernel | {s37_0:.3f} us/sample (VQF {s37_1:.2f} in the same run) | <= 1.0 us/sample (over) | pytest_speed.md |
| `imubench --help` | {s47_0:.3f} s | fast | speed_table.md |
""",
        {
            "s39": ("speed_table.md", r"""\| fast method, 02 [^|]*\| ([\d.]+) \|[\s\S]*?\| fast method, 07 [^|]*\| ([\d.]+) \|"""),
            "s40": ("speed_table.md", r"""\| whole process: score 02 --device wb3=ATT.csv --method fast \| ([\d.]+) \|[\s\S]*?\| whole process: score 07 --device wb3=ATT.csv --method fast \| ([\d.]+) \|"""),
            "s41": ("qmt_compare.md", r"""\| 02_undisturbed_slow_rotation_B \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|[^\n]*\n\| 07_undisturbed_fast_rotation_B \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|"""),
            "s42": ("speed_table.md", r"""\| fast method, 07 [^|]*\| ([\d.]+) \|[\s\S]*?\| fast method, a fit that cannot succeed [^|]*\| ([\d.]+) \|"""),
            "s43": ("hour.md", r"""\| `imubench simulate [^|]*\| ([\d.]+) \| (\d+) \| (\d+) \|[^\n]*\n\| `imubench estimate [^|]*\| ([\d.]+) \| (\d+) \| (\d+) \|[^\n]*\n\| `imubench score [^|]*\| ([\d.]+) \| (\d+) \| \d+ \|[\s\S]*?wb3: ([\d.]+) s[^)]*\); ic3: ([\d.]+) s"""),
            "s44": ("hour_wb3_1000hz.md", r"""\| `imubench simulate [^|]*\| ([\d.]+) \| (\d+) \| \d+ \|[^\n]*\n\| `imubench estimate [^|]*\| ([\d.]+) \| (\d+) \| (\d+) \|[^\n]*\n\| `imubench score [^|]*\| ([\d.]+) \| (\d+) \| \d+ \|[\s\S]*?wb3: ([\d.]+) s"""),
            "s38": ("speed_table.md", r"""\| GA\+DTW trial A \(10001 samples, 500 x 200\), runtime_s \| ([\d.]+) \|"""),
            "s63": ("speed_table.md", r"""\| GA\+DTW trial A as simulated \(seed 0\), the WB-3 EKF's attitudes, runtime_s \| ([\d.]+) \|[^\n]*\n\| GA\+DTW trial A as simulated \(seed 0\), the InertiaCube3's, runtime_s \| ([\d.]+) \|"""),
            "s45": ("speed_table.md", r"""\| GA\+DTW on BROAD 02 [^|]*\| ([\d.]+) \|"""),
            "s46": ("speed_table.md", r"""\| imubench paper --method both \(whole process\) \| ([\d.]+) \|"""),
            "s37": ("pytest_speed.md", r"""\| test_speed_estimators.py::test_wb3_kernel \| [^\n]*\| ([\d.]+) us \|[\s\S]*?\| test_speed_estimators.py::test_baseline\[vqf9d\] \| [^\n]*\| ([\d.]+) us \|"""),
            "s47": ("speed_table.md", r"""\| imubench --help \| ([\d.]+) \|"""),
        },
        {
            "r02": lambda f: f["s41_0"] / f["s40_0"],
            "r07": lambda f: f["s41_1"] / f["s40_1"],
            "over": lambda f: " (over)" if f["s46_0"] > 90 else "",
        },
    ),
    "results-10": (  # docs/results.md
        r"""Every score's JSON says where its time went (`provenance.timing_s`: reading each stream, the marker fit,
the estimate, the alignment, the score, the absolute score, the samples file and the plots);
[bench/results/hour.md](../bench/results/hour.md) and [hour_600.md](../bench/results/hour_600.md) have the table for a
1-hour and a 10-minute session (the 1-hour score: markers {s35_0:.1f} s, reading the CAN log {s35_1:.1f} s, align {s35_2:.1f} s, score {s35_3:.1f} s,
absolute {s35_4:.1f} s). Short of the goals: the hour's `score`,
`simulate` and `estimate` in time and `estimate` in memory, the 1 kHz WB-3's fast method and its
`score` in memory, and in the last speed-table run the fast method on BROAD, its whole process,
the EKF kernel and GA+DTW on trial A. A fit that cannot succeed now fails at the
gross clock (flag `gave_up`), faster than a good fit.
""",
        {
            "s35": ("hour.md", r"""\| markers \| ([\d.]+) \|\n\| read wb3 \| ([\d.]+) \|[\s\S]*?\| align \| ([\d.]+) \|\n\| score \| ([\d.]+) \|\n\| absolute \| ([\d.]+) \|"""),
        },
    ),
    "results-11": (  # docs/results.md
        r"""Issue 26 judges its goals as ratios against commit 6e1bdee measured in one run: `python bench/versus.py`
installs 6e1bdee in an environment of its own and runs each command with it and with this checkout,
interleaved, best of 2 ([bench/results/versus_6e1bdee_600s.md](../bench/results/versus_6e1bdee_600s.md)).
On a 10-minute session the ratios (base / this) are `simulate` {s56_0:.2f}x,
`estimate` {s56_1:.2f}x and `score --method fast` {s56_2:.2f}x, far short of issues 26's and 41's 2.5x; on the
attitudes of a 3-minute BROAD recording {s56_3:.2f}x (issue 41's goal: 1.6x; the gross-mistake check refits the pair's
common quaternion mistakes, now four at once) and on GA+DTW with the WB-3 EKF on trial A
{s56_4:.2f}x (the GA's code unchanged since 6e1bdee). This machine's speed moves from one run to the next by more
than most of these ratios' distance from 1. On an hour ([versus_6e1bdee_3600s.md](../bench/results/versus_6e1bdee_3600s.md), best of 2): `simulate`
{s57_0:.2f}x, `estimate` {s57_1:.2f}x, `score --method fast` {s57_2:.2f}x, against the issue's 2x, 2x and 3x (the devices of so
long a recording are scored one after the other: in threads, the hour's score went over its 1 GB). What this round
changed, each with the same outputs to the bit (tested; and all {s58_0:.0f} documented commands, with the {s58_1:.0f} files they
write, give what they gave at d37f447: [same_outputs_d37f447.md](../bench/results/same_outputs_d37f447.md)): `score` reads a long reference,
and fits its markers (a thread per core), in a second process while it reads the devices and sets the filter up;
`estimate` reads the raw file in a second process while the filter is set up; the devices' fits, their absolute
alignments and their scores run a thread each where the method allows; `simulate` plays each stretch with two
threads; the gross-mistake check computes each stream's rates once. The first WB-3 estimate after installing takes {s61_0:.1f}x the second (goal 1.3x): the editable install
compiles the WB-3 kernel into numba's cache ([build_backend/imubench_build.py](build_backend/imubench_build.py)),
so the install step takes {s62_1:.1f} s against 6e1bdee's {s62_0:.1f} s. The test suite runs on every core: {s60_2:.0f} min {s60_3:.0f} s from a fresh
clone against 6e1bdee's {s60_0:.0f} min {s60_1:.0f} s (see "Tests" above).
Why issue 26 stopped there: the same bits pinned the numpy calls themselves (numpy's AVX-512 sine,
cosine and arctangent are not the C library's that a compiled kernel would call, and even sharing one FFT between two
products changed a last bit, through numpy's reuse of temporaries). Issue 41 withdrew that rule: outputs are now held
to stated tolerances (`bench/same_outputs.py`). What remains in the way: the imports (Python, numpy, numba and its
registries, cantools, pyarrow) are a large share of the 10-minute `score`'s goal of about 2 s; MuJoCo's `mj_inverse`
dominates `simulate`; threads gain little on numpy work that holds the GIL between calls; GA+DTW's kernel runs on
both cores already. qmt, the comparison's peer, is in the `bench` extra (`bench/qmt_compare.py`).
The outputs differ from 6e1bdee's: the virtual lab's sensor model changed since (docs/virtual_lab.md).
""",
        {
            "s56": ("versus_6e1bdee_600s.md", r"""\| simulate \(600 s trial\) \| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| estimate [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| score DIR [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| score BROAD 02 [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| score trial A [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|"""),
            "s57": ("versus_6e1bdee_3600s.md", r"""\| simulate \(3600 s trial\) \| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| estimate [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| score DIR [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|"""),
            "s58": ("same_outputs_d37f447.md", r"""- Commands: (\d+) run, \1 with the same exit status and output.\n- Files: (\d+) written [^;]*; \d+ byte for byte the same, \d+ the same but for run times, the run's folder, row order or a PDF's creation date, 0 PNG figures with some pixels different, 0 different, 0 in one run only"""),
            "s61": ("versus_6e1bdee_600s.md", r"""The first WB-3 estimate after installing takes ([\d.]+)x the second with this checkout"""),
            "s62": ("versus_6e1bdee_600s.md", r"""\| `pip install --no-deps -e` [^|]*\| ([\d.]+) \| ([\d.]+) \|"""),
            "s60": ("suite_time.md", r"""\| 6e1bdee \(the base\) \| [^|]* \| [^|]* \| (\d+) min ([\d.]+) s \|[^\n]*\n\| \w+ \(this\) \| `[^`]*-n auto[^`]*` \| [^|]* \| (\d+) min ([\d.]+) s \|"""),
        },
    ),
    "results-12": (  # docs/results.md
        r"""GA+DTW's early abandoning changes nothing (a test holds the GA equal with and
without it, to the last bit). GA+DTW's fitness at most 100 Hz is a deviation from the paper;
on trial B with the Vicon at 200 Hz it made the rotations no worse (median {s15_4:.2f} deg against
{s15_2:.2f} deg) and the offset {s15_3:.1f} ms either way, with one seed of three at {s15_1:.1f} ms against {s15_0:.1f} ms
(`python bench/ga_dtw_rate.py --seeds 3`, [bench/results/ga_dtw_rate.md](../bench/results/ga_dtw_rate.md)).
""",
        {
            "s15": ("ga_dtw_rate.md", r"""\| 200 Hz \(paper\) \| 0 \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|[\s\S]*?\| <= 100 Hz \(default\) \| 0 \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|[\s\S]*?200 Hz: median q_world ([\d.]+) deg, q_body [\d.]+ deg, offset ([\d.]+) ms[\s\S]*?<= 100 Hz: median q_world ([\d.]+) deg, q_body [\d.]+ deg, offset ([\d.]+) ms"""),
        },
    ),
    "results-13": (  # docs/results.md
        r"""| piece | where | status |
| --- | --- | --- |
| rotations core: scalar-first quaternions, `q_ab` frames, ZYX Euler, sign continuity, SLERP resampling, angular rate | `src/imubench/core/` | done |
| data types: attitude, raw IMU, marker series, recordings (frozen, validated) | `src/imubench/core/series.py` | done |
| markers to attitude: the paper's eq. 1-3 and a least-squares rigid fit, gaps flagged | `src/imubench/core/markers.py` | done |
| metrics: paper's RMS roll/pitch/yaw, BROAD total/heading/inclination | `src/imubench/measures/metrics.py` | done |
| compare, tune and read filters (issue 25): `imubench tune CONFIG.toml` (a parameter grid, or an optuna TPE search over ranges, with the defaults, over simulated trials scored against their truth and recordings scored by physics or a rig; resumable batch jobs on Dask; each recording's best, BROAD's TAGP, the region within 0.5 deg, a figure per parameter), `imubench compare` (score JSONs with their samples, samples files, batch folders; a table per recording with fitted and absolute scores apart, evo's statistics and the p95, a paired moving-block bootstrap test against the first run, Markdown, CSV, LaTeX, JSON, a figure of errors over time, box plots and the ECDF), relative orientation errors over windows (`--relative 100f,1s`), the heading drift rate with its interval, convergence and recovery times, errors at rest and in motion, the NEES of a stated covariance (the WB-3 EKF's), `estimate --out x.tum`, a magnetometer in arbitrary units (`--mag-units arbitrary`) | `src/imubench/measures/over_time.py`, `report/compare.py`, `metrics.py`, `tune.py` | done: on the four BROAD trials as TUM pairs and ROS 2 bags, `score` and `compare` equal evo's APE and RPE (100 and 1000 poses) to {s50_0:.1f}e-{s50_1:.0f} deg ([bench/results/evo_agreement.md](../bench/results/evo_agreement.md), `python bench/evo_agreement.py`); the WB-3 EKF tuned over trials A-D (2 seeds) and BROAD 02 and 07: TAGP {s33_0:.3f} deg against the defaults' {s33_1:.3f} ([bench/results/tune_wb3.md](../bench/results/tune_wb3.md), `python bench/tune_wb3.py`), and by TPE (optuna, 24 points) over A-D and all four BROAD trials by the rig: TAGP {s48_0:.3f} deg against the defaults' {s48_1:.3f} ([bench/results/tune_search_wb3.md](../bench/results/tune_search_wb3.md), `python bench/tune_wb3.py --search`); the WB-3 EKF's mean NEES (3 if its covariance were right) is {s49_0:.1f} to {s49_1:.1f} on trials A-D and {s49_2:.1f} to {s49_3:.1f} on BROAD: overconfident on every one ([bench/results/nees_wb3.md](../bench/results/nees_wb3.md), `python bench/nees_wb3.py`); convergence and recovery times from the rig land on the truth's; bags read in bulk: a BROAD-sized ROS 2 bag in {s34_0:.2f} s ({s34_1:.2f} s message by message; [bench/results/rosbag_read.md](../bench/results/rosbag_read.md), `python bench/rosbag_read.py`) |
| file formats: Vicon Nexus CSV, C3D, attitude CSV, raw IMU CSV, InertiaCube3 log, BROAD HDF5, WB-3 CAN logs (BLF, ASC, python-can CSV, candump) | `src/imubench/io/` | done |
| `imubench score` (files or a recording folder; `--method none\|truth\|fast\|ga-dtw`), `imubench estimate` | `src/imubench/cli/` | done |
| MuJoCo virtual lab: tripod L-frame, trials A-D (+ `pitch90`, `static`), Vicon / WB-3 / InertiaCube3 models, clocks, mounting, earth frames, `imubench simulate` | `sim_models/`, `src/imubench/sim/` | done ([docs/virtual_lab.md](virtual_lab.md)) |
| estimators: the paper's WB-3 EKF (R-adaptive and fixed R; filterpy reference and a numba kernel equal to it), VQF, Madgwick, Mahony, imufusion, an InertiaCube3-like Euler filter; entry points for your own | `src/imubench/estimators/` | done ([docs/estimators.md](estimators.md)) |
| synchronisation and alignment: the fast method (clock from rates and rotation increments, closed-form rotations on SO(3), robust refinement, single-axis and drift flags, uncertainties) and the paper's GA+DTW (compiled banded DTW, tested against dtaidistance); `imubench score --method fast\|ga-dtw`, `--alignment FILE`, `--body-from gyro`, `--fit-on` (cross-validated) | `src/imubench/sync/` | done ([docs/sync.md](sync.md)); the drift goal (2 ppm) is missed: {lo0:.0f}-{hi0:.0f} ppm, near the information in 50 s of data |
| honest alignment: `--method physics` (clock from the raw gyro with the declared sensor latency out, `q_body` from the gyro (its frame is the device frame; gravity about a single motion axis; the magnetometer's frame a check), `q_world` from the vertical and the measured north; nothing from the estimator's output), `imubench calibrate` and `--rig RIG.json` (a rig's rotations and field held for its other recordings); every fitted score with the absolute one beside it and the mean error the fit absorbed; per-axis errors only where defined; single-axis detection on smoothed rates | `src/imubench/sync/physics/`, `rig.py`, `evaluate.py` | done ([docs/sync.md](sync.md)); the WB-3 with a rig {lo2:.3f}-{hi2:.3f} deg from the truth (goal 0.1), q_body on trial B {s11_0:.2f} deg p95 (goal 0.6); short: the InertiaCube3 with a rig {lo4:.3f}-{hi4:.3f} deg (goal 0.2), though its score states a 1-sigma (median {sig_lo:.2f}-{sig_hi:.2f} deg) that holds its distance from the true error within 2 on {in_lo:.0f}-{in_hi:.0f} of 20 seeds, and fails the gate on {fail_lo:.0f}-{fail_hi:.0f} of 20 |
| `imubench paper`: trials A-D end to end, each rig calibrated on its trial B; Tables III-VI with the rig (absolute, with bootstrap intervals), fitted and paper-style (DTW-warped) scores as lower bounds, the true errors and the paper's; what each way of scoring hides, where the ranking differs from the paper's; figures (Fig. 6, 10, 11, errors, clocks), report.md; the WB-3 at 200 or 100 Hz | `src/imubench/report/` | done ([docs/tutorial.md](tutorial.md)); on BROAD the fast method finds 2.2 ms and 0.6 deg where the goal is 1 ms and 0.5 deg (held by `tests/test_doc_figures.py`, which computes them) |
| one evaluation path: recording -> estimate -> align -> score, with the alignment methods in one registry; `imubench score`, `paper` and `batch` all call it | `src/imubench/pipeline/evaluation.py` | done ([docs/architecture.md](architecture.md)) |
| `imubench batch CONFIG.toml`: a grid of (trials x seeds, or recording folders) x estimators x parameters x methods on Dask (local cluster or `--scheduler`), a row per scored device as CSV and Parquet, finished jobs skipped on rerun, failing jobs isolated | `src/imubench/experiments/batch.py` | done |
| real recordings (issue 22): physics gated by what the data identify (`frames_disagree` never averaged, `field_disturbed` from what repeats where the device returns, or a 95th percentile over 4 deg, `hard_iron_changed`, `north_not_identified`, `body_not_identified`; each fails with the fix), gross input mistakes on every method (`rates_mirrored`/`rates_disagree` from the raw gyro, `permutation` for attitudes alone, frames assumed under `--method none` said), gap-filled reference spans (`gap_filled` from the markers' own signature, `reference_rate` against the gyro) and magnetic disturbances as maskable data-health findings, jittered host stamps run at their fitted rate, BROAD's 1/240 s clock (`--reference-delay broad`), `imubench audit`, `calibrate --reference/--device`, the failure modes as virtual-lab trials | `sync/physics/`, `sync/gross.py`, `audit.py`, `report/audit.py`, `sim_models/trials/` | done ([docs/sync.md](sync.md)); carried on by issue 37 (the next row) |
| confident only where the data can say (issue 37): every stated 1-sigma carries what the recording does not identify (a direction of the field or the world's tilt seen too weakly is held at its prior, with the prior's 1-sigma; north carries the vertical's, q_body's and the clock's), and is carried through the score (`score_sigma`); a score it moves by more than 0.5 deg fails (`alignment_uncertain`, `--score-tolerance`); the vertical measured by the accelerometer (`world_tilted`, `tilt_not_identified`); `calibrate` refuses a weak rig unless `--accept-weak`; a rig is checked against what the recording identifies (`rig_disagrees`); `--method none` tests its claim (`claim_wrong`); real files as they come (a stamp given twice, quaternions 10 % off unit norm, a host's jittered stamps: findings, not refusals); the virtual lab's `tilted` and `translation` trials | `src/imubench/sync/physics/`, `score_sigma.py`, `absolute.py`, `core/series.py` | partly: the figures under Measured figures (written from their result files); left: a 95th percentile of the field's heading over 4 deg still counts as disturbed whatever repeats, the InertiaCube3 with a rig meets its goal only by its stated 1-sigma, the rig's clock on BROAD 30 is 3 of its sigmas from the dataset's, and a rig from BROAD 07 is refused on most trials (its north 1-sigma, 0.74 deg, is mostly the vertical's, 0.19 deg, times the dip's 2.6) |
| the house (issue 23): layers bottom to top with nothing importing upward and no cycle (a test holds it), one registry per extension point with entry points (alignment methods, formats, estimators, health checks, subcommands; [examples/plugin](../examples/plugin) adds one of each), the pipeline as its steps, one module per subcommand, the drivers on top | `src/imubench/core/registry.py`, `sync/methods.py`, `io/format.py`, `health/`, `cli/`, `hwdrivers/commands.py` | done ([docs/architecture.md](architecture.md)) |
| every figure backed (issue 24): every result file names the command, commit, date and machine that wrote it (`bench/provenance.py`; 7 older files' provenance recovered from git, and saying so); documented figures rendered from their result files (issue 39), the trial C table against the main job's tables, the tutorial's BROAD figures and others against the tests that compute them), speed rows from their result files, one run each; the intervals' measured coverage said, and held at 90-99 % (`imubench.measures.known_answers`, `bench/known_answers.py`); tests that fail when their claim breaks (independent scorers with scipy, truth errors recomputed, bootstrap coverage on a known process, symmetric2 against its recursion) | `tests/test_doc_figures.py`, `tests/test_doc_results.py`, `tests/test_score_folder.py`, `tests/test_metrics.py`, `bench/same_outputs.py` | partly: the rig's intervals hold {s27_0:.0f} % of the truth, against 95 %; fitted scores are printed as lower bounds without intervals (held on {s27_1:.0f} % of totals, {s27_2:.0f} % of axes); some speed result files are from earlier runs on another machine (their footers say which) |
| a house with a face (issue 38): the pipeline one package entered by its face (`imubench.pipeline`), no module loose at the root, no package-level cycle (the layering test ranks every package, registry strings counted); the drivers a plugin of the command line (`imubench.commands` entry points, nothing under `src/imubench` names them); physics as the rooms of its concepts (`sync/physics/`); results typed to the leaf (`AbsoluteScore`, `CrossValidation`, `TruthError`, `ScoreSigma`, `SensorLatency`; records built by keyword); no flag named below the command line (an error's `option`, the CLI prints the flag); an experiment module beside the report; the estimator registry with a contract; a README of 200 lines; no module over 600 lines | `src/imubench/pipeline/`, `sync/physics/`, `experiments/`, `tests/test_layering.py` | done: the README's and the tutorial's commands give the same numbers before and after this issue's last part ([bench/results/same_outputs_issue38.md](../bench/results/same_outputs_issue38.md), `python bench/same_outputs.py`) |
| tests that catch bugs (issue 39): the suite passes on any x86-64 CPU (no test holds a last-bit figure; the README's generic-CPU command); every built-in health check tripped just past its documented threshold and quiet inside it; compare's verdict, the p95, the 95 % level, the fast method's drift sign and offset 1-sigma, physics' 3-sigma frame agreement held by tests that fail when planted wrong; tolerances at 2x the documented accuracy; mutation testing in slices (`bench/mutation.py`, mutmut); the rig's intervals debiased so that each holds its number | `tests/test_health_checks.py`, `bench/mutation.py`, `metrics.debiased_rms_ci` | partly: the mutation slices' scores per module in [bench/results/mutation.md](../bench/results/mutation.md) (`python bench/mutation.py --slice NAME`): the core slice over the 85 % goal as a whole, with intervals and wahba under it; sync_fast, sync_physics, io and over_time not run to the end; the tests written against the survivors found two bugs (a CAN log holding a frame with no payload failed with an IndexError in the bulk reader; a marker never seen made the fill check warn) (`--budget SECONDS` stops a slice and counts what it checked: mutation.md says how much of each module it reached; sync_fast's mutants take over two hours on 2 cores); the documents' figures rendered from the result files (passages, cogapp; the regular-expression claims gone); `imubench paper --seeds 12`'s intervals in [bench/results/paper_intervals.md](../bench/results/paper_intervals.md) |
| a filter developer's whole loop (issue 40): `tune` with `method = "none"` and `mask = "movement"` (each point's error on a trial is `score --method none --mask movement`'s), a grid point that is the defaults or given twice run once, the region read against the spread the grid found; `compare` with BROAD's heading and inclination beside the total; `estimate --frame enu|ned|nwu`; the convergence from a filter's first output whatever the mask; the levels the settling and the rest split decide by (`--settle-deg`, `--settle-hold`, `--min-excursion`, `--rest-rad-s`); BROAD's group means by a trial's name (its `trials.json`'s, all 39 checked) or `--group NAME=PATTERN`, in `tune` and in `compare` across recordings, with a ranking on the recordings every run scored and a t test over recordings against the first; `--runs`, `--component` (the tests and figures too); a bar chart of the group means; the per-recording figure's legend under its panel, each kind of scoring its own hue; the absolute score's per-sample errors in the samples file, so absolute runs are tested too; the paired test's level and power measured on the virtual lab (within a recording it does not hold its level, Politis and White's block less than ten blocks; across recordings it does: `bench/paired_power.py`); a stated covariance in the attitude CSV (`cov_*`), so any filter's NEES; RepoIMU trials (`io/repoimu.py`); `imubench batch --dataset DIR` (a dataset's folder in one command); `bench/leaderboard.py` (six filters on the shipped trials, as given, absolute and fitted) | `experiments/tune.py`, `experiments/batch.py`, `report/compare.py`, `report/aggregate.py`, `pipeline/groups.py`, `io/repoimu.py`, `io/attitude_csv.py`, `measures/over_time.py` | blocked on one item: a paired test within one recording that holds its level and has power, which the virtual lab says no block rule gives (a filter's error wanders over its slowest time constant, VQF's 100 s: [bench/results/paired_power_60s.md](../bench/results/paired_power_60s.md)); compare says so, and its test across recordings holds both; the rest done |
| speed with outputs to a stated tolerance (issue 41): a score's start without scipy.special (a closed-form t quantile); a run of one subcommand builds its parser alone; the permutation check's four refits a thread each; random rotations and ZYX Euler angles in numpy (scipy's draws and formula within an ulp), so a simulation and an InertiaCube3 log no longer import scipy.spatial; long tables of numbers (250,000 cells or more) written by pyarrow's CSV writer, two threads a block at a time (the same numbers read back); the vertical fit's design built once for both its passes (the same bits); qmt in the `bench` extra and `bench/qmt_compare.py` in one run; `bench/same_outputs.py` holds numbers to their stated tolerances (degrees 1e-6, seconds 1e-9, ppm 1e-6, a quaternion 1e-7 deg) and printed figures exactly | `core/intervals.py`, `core/rotations.py`, `io/table_writer.py`, `cli/main.py`, `sync/gross.py`, `bench/same_outputs.py`, `bench/qmt_compare.py` | open: the ratios against 6e1bdee are short of every goal (the 3-minute score, the 10-minute session, the hour, GA+DTW); the fast method is less accurate than qmt on the rotations |
| robustness (issue 14): data-health checks on every stream (`data_health`, `--mask-unhealthy`), acceptance tests that mark a failed alignment (`status: failed`, exit 3), `--align none` across earth conventions, estimators restarted across holes in the raw data, epoch timestamps, ASC milliseconds, readers that refuse pipes, deep JSON, implausible values and paths outside the folder, atomic files and folders, batch `--force` / Ctrl-C / crashed workers, swing draws without rejection | `src/imubench/health/`, `sync/alignment.py`, `io/`, `batch.py`, `sim/motion.py` | done ([docs/results.md](results.md)) |
| speed and scale (issue 15): the fast method's clock fit with closed-form derivatives, start-up without the heavy libraries, CAN logs packed, unpacked and grouped in bulk (equal to cantools and to the streaming decoder), long tables parsed as they are read and written by two processes, the simulator a stretch at a time (MuJoCo's `mj_inverse` from a compiled loop on its own thread), GA+DTW early abandoning (exact), fitness at most 100 Hz, progress bar and `--band`, the EKF kernel's sparse algebra | `sync/fast.py`, `core/`, `sim/`, `io/tables.py`, `io/table_writer.py`, `io/wb3_protocol.py`, `io/can_log.py`, `sync/dtw_kernel.py`, `estimators/wb3_kernel.py` | done: see "Speed and scale" below; short of its goals: the hour's score ({s16_0:.1f} s, goal 10 s) and, in the last speed-table run, the fast method on BROAD, the EKF kernel and GA+DTW on trial A |
| speed where users feel it (issue 26): where the time goes in every result (`provenance.timing_s`), a long reference or raw file read by a second process while other work goes on, the devices' fits and scores a thread each, the marker fit a thread per core, two playback threads, the WB-3 kernel compiled at install, a failing fit failing fast (`gave_up`); `bench/versus.py` against 6e1bdee, every output the same to the bit | `io/parallel.py`, `core/threads.py`, `loading.py`, `evaluate.py`, `build_backend/` | blocked: the first run after installing, a failing fit, GA+DTW on the trial's own devices and the suite's run time meet their goals; the ratios of the 10-minute session, the hour, BROAD and GA+DTW are short of them and cannot be reached with every output the same to the bit (issue 41 carries them on, to stated tolerances; see "Speed and scale" below) |
| your own data (issue 16): `score --plot DIR` (attitudes, errors, their distribution, synchronisation), `--samples FILE.csv\|.parquet`, mean/std/median/p95/max beside the RMS, `--format table\|plain\|csv\|json`, provenance (version, estimator, method, input digests) in the JSON, ROS 1/2 bags, TUM and EuRoC readers, `batch` over recording folders, BROAD files and bags with a table and a figure per recording, paper intervals that hold the alignment's uncertainty with their coverage measured and printed, `examples/` and a test that runs every README and tutorial command block | `src/imubench/report/score_plots.py`, `report/batch.py`, `io/rosbag.py`, `io/tum.py`, `io/euroc.py`, `tests/test_docs_run.py` | done |
| hardware: the WB-3 CAN protocol as a DBC (cantools), driver for any python-can interface (reconnects, silence, bad frames counted), recorder that flushes as it goes (`imubench record wb3`), emulator (`imubench emulate wb3`); InertiaCube3 ctypes binding of the isense library with layouts by version, ring buffer, recorder (`imubench record ic3`); tests on python-can's virtual bus and a stand-in isense library built from C | `hwdrivers/` | done ([docs/hardware.md](hardware.md)); real-device tests run with `pytest --hardware` |
""",
        {
            "s50": ("evo_agreement.md", r"""any statistic but sse: ([\d.]+)e-(\d+) deg"""),
            "s33": ("tune_wb3.md", r"""mean ([\d.]+) deg; the defaults: ([\d.]+) deg"""),
            "s48": ("tune_search_wb3.md", r"""mean ([\d.]+) deg; the defaults: ([\d.]+) deg"""),
            "s49": ("nees_wb3.md", r"""Mean NEES, defaults: trials A-D ([\d.]+) to ([\d.]+), BROAD ([\d.]+) to ([\d.]+)\."""),
            "s34": ("rosbag_read.md", r"""\| io.read of the bag \(bulk\) \| ([\d.]+) \|[^\n]*\n\| io.read of the bag, every message deserialised \(before\) \| ([\d.]+) \|"""),
            "s9": ("sync_accuracy.md", r"""\| ic3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| 20/20 \| ([\d.]+) \| [\d.]+ \|\n\| wb3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| 20/20 \| ([\d.]+) \|"""),
            "s10": ("sync_physics.md", r"""\| A \| wb3 \| ([\d.]+) / [^\n]*\n\| A \| InertiaCube3 model \| [\d.]+ /[^\n]*\n[^\n]*\n\| C \| wb3 \| [\d.]+ /[^\n]*\n\| C \| InertiaCube3 model \| ([\d.]+) /[^\n]*\n[^\n]*\n\| D \| wb3 \| ([\d.]+) /[^\n]*\n\| D \| InertiaCube3 model \| ([\d.]+) /"""),
            "s11": ("sync_physics.md", r"""\| B \| wb3 \| [^|]*\|[^|]*\|[^|]*\|[^|]*\|[^|]*\|[^|]*\| ([\d.]+) / [\d.]+ \|"""),
            "s27": ("interval_coverage.md", r"""\| rig \(absolute\) \| \d+% of \d+ \| (\d+)% of \d+ \|[\s\S]*?\| fast \(fitted\) \| (\d+)% of \d+ \| (\d+)% of \d+ \|"""),
            "s16": ("hour.md", r"""\| `imubench score [^|]*\| ([\d.]+) \|"""),
            "ia": ("sync_physics.md", r"""\| A \| InertiaCube3 model \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \| (\d+) of 20 \| (\d+) of 20 \|"""),
            "ic": ("sync_physics.md", r"""\| C \| InertiaCube3 model \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \| (\d+) of 20 \| (\d+) of 20 \|"""),
            "id": ("sync_physics.md", r"""\| D \| InertiaCube3 model \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \| (\d+) of 20 \| (\d+) of 20 \|"""),
        },
        {
            "sig_lo": lambda f: min(f["ia_0"], f["ic_0"], f["id_0"]),
            "sig_hi": lambda f: max(f["ia_0"], f["ic_0"], f["id_0"]),
            "in_lo": lambda f: min(f["ia_1"], f["ic_1"], f["id_1"]),
            "in_hi": lambda f: max(f["ia_1"], f["ic_1"], f["id_1"]),
            "fail_lo": lambda f: 20 - max(f["ia_2"], f["ic_2"], f["id_2"]),
            "fail_hi": lambda f: 20 - min(f["ia_2"], f["ic_2"], f["id_2"]),
            "lo0": lambda f: min(f["s9_8"], f["s9_3"]),
            "hi0": lambda f: max(f["s9_8"], f["s9_3"]),
            "lo2": lambda f: min(f["s10_0"], f["s10_2"]),
            "hi2": lambda f: max(f["s10_0"], f["s10_2"]),
            "lo4": lambda f: min(f["s10_1"], f["s10_3"]),
            "hi4": lambda f: max(f["s10_1"], f["s10_3"]),
        },
    ),
    "results-14": (  # docs/results.md
        r"""The second set-up command runs the whole suite on every core (pytest-xdist's `-n auto`; each idle worker takes
the next test, `--dist worksteal`): the tests took {s59_5:.0f} min {s59_6:.1f} s on 2 cores from a fresh clone, against {s59_7:.0f} min {s59_8:.1f} s
one after the other (`python -m pytest`, quicker for a single test or file) and 6e1bdee's {s59_0:.0f} min {s59_1:.1f} s for its {s59_2:.0f}
tests, after an install of {s59_3:.0f} min {s59_4:.1f} s ([bench/results/suite_time.md](../bench/results/suite_time.md),
`python bench/suite_time.py`). The property tests
(hypothesis: corrupted files of every format must give only the project's error, naming the
line) draw the same examples on every run, so CI is deterministic; `python -m pytest -m fuzz`
runs them alone with 50 times the examples, freshly drawn, for a deliberate search
(`HYPOTHESIS_PROFILE=fuzz` does the same over the whole suite). `-m slow` selects the long
benchmarks kept out of the default run; `--hardware` the tests that need a real WB-3 or
InertiaCube3.
""",
        {
            "s59": ("suite_time.md", r"""\| 6e1bdee \(the base\) \| [^|]* \| [^|]* \| (\d+) min ([\d.]+) s \| (\d+) passed[^|]*\|\n\| \w+ \(this\) \| `[^`]*-n auto[^`]*` \| (\d+) min ([\d.]+) s \| (\d+) min ([\d.]+) s \| \d+ passed[^|]*\|\n\| \w+ \(this\) \| `\.venv/bin/python -m pytest` \| \(installed\) \| (\d+) min ([\d.]+) s \|"""),
        },
    ),
    "estimators-1": (  # docs/estimators.md
        r"""**Which floor ships, and what it costs.** The default `acc_var_floor_g2` is 1e-4 g^2: the
smallest floor that keeps eq. 12's covariance positive at rest, not a tuned value, so that
`--filter wb3` is the paper's filter as written. It is not the best one.
`python bench/estimators_accuracy.py --seeds 3` (bench/results/estimators_accuracy.md) puts the
shipped default {s1_2:.0f}, {s1_6:.0f}, {s1_10:.0f} and {s1_14:.0f} % above the best fixed R of each of trials A, B, C and D (total
RMSE {s1_0:.2f}, {s1_4:.2f}, {s1_8:.2f}, {s1_12:.2f} deg against {s1_1:.2f}, {s1_5:.2f}, {s1_9:.2f}, {s1_13:.2f}), and on BROAD 02 and 07 at {s2_0:.2f}
and {s2_1:.2f} deg against {s2_2:.2f} and {s2_3:.2f} for the best fixed R of each. The best common floor over A-D,
3e-3 g^2, is within {s3_3:.0f} % of the best common fixed R on A, C and D ({s3_3:.0f} % below to {s3_2:.0f} % above) and
{s3_1:.0f} % above it on B; pass `--param acc_var_floor_g2=3e-3` for it.
""",
        {
            "s1": ("estimators_accuracy.md", r"""\| A \| ([\d.]+) \| [^|]* \| [\d.]+ \| ([\d.]+) \([^)]*\) \| [\d.]+ \| [-+][\d.]+ \(\+?(-?\d+) %\) \| [-+][\d.]+ \(\+?(-?\d+) %\) \|\n\| B \| ([\d.]+) \| [^|]* \| [\d.]+ \| ([\d.]+) \([^)]*\) \| [\d.]+ \| [-+][\d.]+ \(\+?(-?\d+) %\) \| [-+][\d.]+ \(\+?(-?\d+) %\) \|\n\| C \| ([\d.]+) \| [^|]* \| [\d.]+ \| ([\d.]+) \([^)]*\) \| [\d.]+ \| [-+][\d.]+ \(\+?(-?\d+) %\) \| [-+][\d.]+ \(\+?(-?\d+) %\) \|\n\| D \| ([\d.]+) \| [^|]* \| [\d.]+ \| ([\d.]+) \([^)]*\) \| [\d.]+ \| [-+][\d.]+ \(\+?(-?\d+) %\) \| [-+][\d.]+ \(\+?(-?\d+) %\) \|"""),
            "s2": ("estimators_accuracy.md", r"""## BROAD trials[^\n]*\n[\s\S]*?\| wb3 R-adaptive \(default\) \| ([\d.]+) / [\d.]+ / [\d.]+ \| ([\d.]+) /[\s\S]*?per trial 02_undisturbed_slow_rotation_B: ([\d.]+) \([^)]*\), 07_undisturbed_fast_rotation_B: ([\d.]+)"""),
            "s3": ("estimators_accuracy.md", r"""\| A \|[^\n]*\| [-+][\d.]+ \([-+](\d+) %\) \|\n\| B \|[^\n]*\| [-+][\d.]+ \([-+](\d+) %\) \|\n\| C \|[^\n]*\| [-+][\d.]+ \([-+](\d+) %\) \|\n\| D \|[^\n]*\| [-+][\d.]+ \([-+](\d+) %\) \|"""),
        },
    ),
    "estimators-2": (  # docs/estimators.md
        r"""**Its stated covariance, and how far to trust it.** The `wb3` estimators hand the score their
attitude covariance (`AttitudeSeries.cov_rad2`): `4 Xi^T P_qq Xi` from the quaternion block of the
state's covariance, `Xi = Q_L(q)[:, 1:]`, the covariance of the error `d` with `q_true^-1 q = exp(d)` in
sensor coordinates. The score reports its NEES (`consistency` in the JSON: `results.md`). On data
whose noise is exactly the filter's model it is consistent (mean NEES 2-5, `tests/test_consistency.py`).
On the virtual lab and on BROAD it is not: `python bench/nees_wb3.py`
([bench/results/nees_wb3.md](../bench/results/nees_wb3.md)) finds the defaults' mean NEES {s4_0:.1f} to {s4_1:.1f}
on trials A-D against the truth and {s4_2:.1f} to {s4_3:.1f} on the four BROAD trials, every one **overconfident**
(its stated 1-sigma {lo:.1f}-{hi:.0f} times too small: the square root of a third of the NEES); the tuned parameters
(acc_var_floor_g2 0.01) bring it to {s5_0:.1f} to {s5_1:.1f} on A-D, still overconfident, and not on BROAD ({s5_2:.1f} to {s5_3:.1f}). Read the covariance as a relative confidence, not as an error bar.
""",
        {
            "s4": ("nees_wb3.md", r"""Mean NEES, defaults: trials A-D ([\d.]+) to ([\d.]+), BROAD ([\d.]+) to ([\d.]+)\."""),
            "s5": ("nees_wb3.md", r"""Mean NEES, tuned \(TAGP\): trials A-D ([\d.]+) to ([\d.]+), BROAD ([\d.]+) to ([\d.]+)\."""),
        },
        {
            "lo": lambda f: min(f["s4_0"], f["s4_2"]) ** 0.5 / 3 ** 0.5,
            "hi": lambda f: max(f["s4_1"], f["s4_3"]) ** 0.5 / 3 ** 0.5,
        },
    ),
    "estimators-3": (  # docs/estimators.md
        r"""Speed, `python bench/pytest_speed.py` ([bench/results/pytest_speed.md](../bench/results/pytest_speed.md),
pytest-benchmark's `bench/test_speed_estimators.py`), trial A's 20,000 WB-3 samples, mean per sample:
kernel {s0_0:.3f} us ({rt:,.0f}x real time at 200 Hz), filterpy reference {s0_1:.3f} us, vqf {s0_2:.3f} us, imufusion
{s0_3:.3f} us (its Python-level loop).
""",
        {
            "s0": ("pytest_speed.md", r"""\| test_speed_estimators.py::test_wb3_kernel \| [^\n]*\| ([\d.]+) us \|\n\| test_speed_estimators.py::test_wb3_filterpy_reference \| [^\n]*\| ([\d.]+) us \|\n\| test_speed_estimators.py::test_baseline\[vqf9d\] \| [^\n]*\| ([\d.]+) us \|\n\| test_speed_estimators.py::test_baseline\[imufusion\] \| [^\n]*\| ([\d.]+) us \|"""),
        },
        {
            "rt": lambda f: round(1e6 / (f["s0_0"] * 200.0), -2),
        },
    ),
    "sync-1": (  # docs/sync.md
        r"""**What a fitted alignment hides.** `fast` and `ga-dtw` fit both rotations (and the clock) to
the attitudes. Write a filter's output as `E(t) q_true`: the fit absorbs the mean of `E`
(mostly the heading offset a magnetometer's residual offset and axis misalignment cause)
and the filter's lag, so the score measures only `E`'s spread about its mean. With the WB-3
EKF the fast method under-reports the total error by {s2_5:.2f} deg (trial B) to {s2_13:.2f} deg (trial D)
on average over 20 seeds, with VQF 9D by {lo0:.2f}-{hi0:.2f} deg (bench/results/sync_physics.md); held-out
scoring (`--fit-on`) does not cure it (the mean is absorbed wherever it is fitted). `physics` and
`rig` fit nothing to the output: the rig recovers the true error to {lo2:.3f}-{hi2:.3f} deg on trials A, C
and D, physics to {lo4:.3f}-{hi4:.3f} deg on trial B (below).
""",
        {
            "s2": ("sync_physics.md", r"""\| A \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| A \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| B \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| B \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| C \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| C \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| D \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| D \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / """),
            "s3": ("sync_physics.md", r"""\| A \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| A \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| B \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| B \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| C \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| C \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| D \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| D \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| A \| wb3 \| ([\d.]+) / [\s\S]*?\| A \| vqf9d \| ([\d.]+) / [\s\S]*?\| C \| wb3 \| ([\d.]+) / [\s\S]*?\| C \| vqf9d \| ([\d.]+) / [\s\S]*?\| D \| wb3 \| ([\d.]+) / [\s\S]*?\| D \| vqf9d \| ([\d.]+) / """),
        },
        {
            "lo0": lambda f: min(f["s2_7"], f["s2_15"]),
            "hi0": lambda f: max(f["s2_7"], f["s2_15"]),
            "lo2": lambda f: min(f["s3_16"], f["s3_21"]),
            "hi2": lambda f: max(f["s3_16"], f["s3_21"]),
            "lo4": lambda f: min(f["s3_4"], f["s3_6"]),
            "hi4": lambda f: max(f["s3_4"], f["s3_6"]),
        },
    ),
    "sync-2": (  # docs/sync.md
        r"""**Cross-validated scoring** (`--fit-on START:END`): the alignment is fitted on those
reference seconds only; the JSON reports, per device, the in-sample and the held-out errors
beside the whole score. This tells how stable the fit is, not how large the estimator's
error is: the fitted rotations absorb its mean error on the held-out seconds as much as on
the fitted ones (`python bench/held_out.py --seeds 5`, the WB-3 EKF fitted on each recording's first
half: on trial C the held-out half scores {s4_4:.2f} deg against its true {s4_5:.2f} deg, and the held-out score is
below the truth on {s4_8:.0f} of {s4_9:.0f} recordings of A-D; bench/results/held_out.md).
""",
        {
            "s4": ("held_out.md", r"""\| A \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| B \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| C \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| D \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?Held-out below the truth on (\d+) of (\d+) recordings"""),
        },
    ),
    "sync-3": (  # docs/sync.md
        r"""* The gross offset of step 1 above is removed first; the device is resampled by SLERP onto
  the reference's timestamps.
* Fitness (eq. 18 made sign-correct): the banded DTW of `q_ref` and `q_world q_dev q_body`
  with the local distance `d^2 = min(|p - q|^2, |p + q|^2) = 2 - 2 |p . q|`, step pattern
  symmetric2 (horizontal and vertical steps weigh 1, diagonal 2, so every path's weights
  sum to n + m), and `sqrt(D / (n + m))`: the RMS quaternion distance along the warp.
  Sakoe-Chiba band +-0.25 s (+-25 samples at 100 Hz), sized to the leftover warp after the
  gross offset (a few ms of offset error, device lag and drift); a warp path that reaches the
  band edge while the L-frame moves is flagged (at rest every warp costs the same, and the
  path wanders to the band edge freely: the report's clock figure shows it).
* GA: population 500, 200 generations; the better half survives, the other half is bred:
  two parents from the better half, each gene a SLERP blend of theirs with a uniform random
  weight (crossover); then, with probability 0.5, a random rotation whose RMS angle decays
  from 10 to 0.05 deg over the generations (the mutation is imubench's; the paper names
  none). 50,500 fitness evaluations.
* The compiled kernel (`dtw_kernel.py`, numba) evaluates 16 candidates per innermost loop
  with the rotation fused in, blocks of candidates in parallel on both cores, distance
  only; the warp path is computed for the winner alone. A test holds the kernel equal to
  dtaidistance (symmetric1 mode; dtaidistance's `window=w+1` is our band `w`).
* **Early abandoning.** A child survives the next generation only if its fitness is below the
  worst of the kept half, so its DTW stops once the least cost in a row of the band exceeds
  that (no step lowers a path's cost, and every path crosses every row; a margin covers the
  rounding of `2 - 2 |p . q|`). Every fitness the kernel returns is the full evaluation's,
  bit for bit, and every abandoned one is above the threshold, so the survivors, the winner
  and the history are exactly those of the full evaluation: `tests/test_sync_ga_dtw.py` runs
  the GA both ways with one seed and compares them to the last bit. The kernel abandons 16
  candidates together (they share its innermost loop), so it saves most in the early
  generations, where the children are far off (late on, children lose to the threshold
  narrowly, late in their DTW).
* **Fitness at most 100 Hz (a deviation from the paper).** A reference faster than 100 Hz is
  thinned to every k-th sample for the fitness (`GaDtwSettings.max_rate_hz`; None for the
  reference's own rate). The cost of DTW grows with the square of the rate (the samples and
  the band's width both grow), so BROAD's 286 Hz optical reference takes 1/8 of the time. Its
  measured effect on accuracy is under "Measured" below.
* **Progress and band.** `imubench score --method ga-dtw` shows a progress bar with the
  generations done and the time remaining; `--band S` sets the band, and the `band_edge`
  warning names it.
* The clock is the straight line through the winner's warp path, weighted by the squared
  angular rate (at rest every warp costs the same).
* Uncertainties: the rotations' from the curvature of the DTW cost at the winner (a
  finite-difference Hessian over the six rotation-vector perturbations, `cov = 2 s^2 H^-1`),
  the clock's from the path regression. Both are optimistic: the GA's convergence, not the
  noise, limits the rotations, and DTW is not a clock estimator (bench/results/ga_dtw_choices.md:
  offset errors of {s32_0:.1f} ms on an ideal device).
""",
        {
            "s32": ("ga_dtw_choices.md", r"""\| 0.25 \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|"""),
        },
    ),
    "sync-4": (  # docs/sync.md
        r"""Against the goals: physics on trial B with the WB-3 EKF, {s19_0:.3f} deg, meets 0.1; the rig on A, C,
D with the WB-3 EKF, {lo0:.3f}-{hi0:.3f} deg, meets 0.1, and its per-axis RMS lie within 0.3 deg of the
true ones on {s19_2:.0f} % of (seed, axis), {s19_6:.2f} deg at worst (its vertical is measured on trial B, not taken
as the level world's +z, and carries that measurement's 0.01 deg) (the fast method's are undefined: its
single-axis split is open). The device frame is the gyro's (the orthonormal frame nearest its
axes; the WB-3 model's gyro is non-orthogonal about it) and physics measures it from the
polar decomposition of the gyro's linear model, which no spread of the motion over the axes
biases (a Wahba fit, or an average with the magnetometer's frame, would). The InertiaCube3 with the rig is
within {s20_4:.2f} deg of the truth on trial C and misses the 0.2 goal on A ({s20_0:.2f}) and D ({s20_8:.2f}), against
the fast method's {lo2:.2f}-{hi2:.2f} under-report; its per-axis RMS lie within 0.3 deg on {lo4:.0f}-{hi4:.0f} % of (seed,
axis), {s20_11:.1f} deg at worst. What is left is mostly its static heading error (about 1 deg, Table II)
at the calibration trial's one rest orientation, which stays in `q_body`; fitting `q_body` on
every sample instead takes part of its dynamic error. Physics on the single-axis trials ({lo6:.2f}-{hi6:.2f} deg) is flagged
`field_axis_unobservable` and `tilt_not_identified` on every seed, and fails (`north_not_identified`: north's 1-sigma over
2 deg; the flag `magnetic_field_unusable` in bench/results/sync_physics.md) on {lo8:.0f}-{hi8:.0f} of 20 seeds: a single axis leaves the field along it to the prior, and q_world is
{lo10:.1f}-{hi10:.1f} deg off at p95; a rotation about a horizontal axis leaves the world's tilt to the level prior.
""",
        {
            "s19": ("sync_physics.md", r"""\| B \| wb3 \| ([\d.]+) / [\s\S]*?## Rig calibration[\s\S]*?\| A \| wb3 \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / undefined \|[\s\S]*?\| D \| wb3 \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / undefined \|"""),
            "s20": ("sync_physics.md", r"""\| A \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / [\s\S]*?\| C \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / [\s\S]*?\| D \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / """),
            "s11": ("sync_physics.md", r"""\| A \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| A \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| C \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| C \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| D \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| D \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)"""),
            "s21": ("sync_physics.md", r"""\| A \| wb3 \|(?: [^|]*\|){5} ([\d.]+) / [\s\S]*?\| D \| wb3 \|(?: [^|]*\|){5} ([\d.]+) / """),
        },
        {
            "lo0": lambda f: min(f["s19_1"], f["s19_4"]),
            "hi0": lambda f: max(f["s19_1"], f["s19_4"]),
            "lo2": lambda f: min(f["s20_5"], f["s20_9"]),
            "hi2": lambda f: max(f["s20_5"], f["s20_9"]),
            "lo4": lambda f: min(f["s20_10"], f["s20_6"]),
            "hi4": lambda f: max(f["s20_10"], f["s20_6"]),
            "lo6": lambda f: min(f["s11_0"], f["s11_15"]),
            "hi6": lambda f: max(f["s11_0"], f["s11_15"]),
            "lo8": lambda f: min(f["s11_14"], f["s11_2"]),
            "hi8": lambda f: max(f["s11_14"], f["s11_2"]),
            "lo10": lambda f: min(f["s21_0"], f["s21_1"]),
            "hi10": lambda f: max(f["s21_0"], f["s21_1"]),
        },
    ),
    "sync-5": (  # docs/sync.md
        r"""Physics clock and rotations (WB-3 EKF; p95 over 20 seeds): offset at mid-recording {s6_18:.2f} ms on
every trial (the clock is fitted with the gyro's linear model, so its gains and non-orthogonality
do not leak into it), at most {s6_37:.2f} ms at device time 0; drift {lo0:.1f}-{hi0:.1f}
ppm; `q_world` {s6_21:.2f} deg on trial B (goal 1 deg), {lo2:.2f}-{hi2:.2f} deg on the single-axis trials (flagged,
and failed where north is not identified); `q_body` {s6_22:.2f} deg on trial B, {lo4:.2f}-{hi4:.2f} deg on the
single-axis trials. Stated 1-sigma uncertainties cover the error on {lo6:.0f}-{hi6:.0f} % of seeds (offset),
{lo8:.0f}-{hi8:.0f} % (q_world) and {s22_5:.0f} % (q_body on trial B; {lo10:.0f}-{hi10:.0f} % on the single-axis trials) against 68, 68
and 61 % nominal. The offset's 1-sigma comes from the joint fit of the clock with the gyro's linear model, the
residuals' correlation counted (a Newey-West sandwich): over the failure modes' 20 seeds it covers the error within 2 on
{fp_0:.0f} % of the passing physics runs and {fr_0:.0f} % of the rig's (`bench/results/failure_modes.md`:
the median error is {s23_0:.2f} times the offset's stated 1-sigma), where ten windows' offsets with the gyro's model held covered far less; on the paper's
single-axis trials C and A it covers less ({pc_1:.0f} and {pa_1:.0f} % within 1): what moves their clock by up to {pa_0:.2f}-{pc_0:.2f} ms is common to the
whole recording, and nothing the recording itself holds measures it. q_body's counts as a model error only the gyro fit's
residual beyond the sensors' noise (its mean square less the one at rest, which the jackknife counts already): its median
error is {s23_2:.2f} times q_body's 1-sigma, within 2 on {s23_1:.0f} % of the passing physics runs and {s23_4:.0f} % of the rig's. North's, which
carries what the vertical leaves, is generous ({s23_3:.2f} times its 1-sigma): far below anything a score shows. Run time {lo12:.2f}-{hi12:.2f} s per device.
""",
        {
            "s6": ("sync_physics.md", r"""\| A \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| A \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| B \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| B \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| C \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| C \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| D \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| D \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|"""),
            "s22": ("sync_physics.md", r"""\| A \| wb3 \|[^\n]*\| (\d+) % / (\d+) % / (\d+) % \|[\s\S]*?\| B \| wb3 \|[^\n]*\| (\d+) % / (\d+) % / (\d+) % \|[\s\S]*?\| C \| wb3 \|[^\n]*\| (\d+) % / (\d+) % / (\d+) % \|[\s\S]*?\| D \| wb3 \|[^\n]*\| (\d+) % / (\d+) % / (\d+) % \|"""),
            "s23": ("failure_modes.md", r"""- physics offset: [^\n]*median error / 1-sigma ([\d.]+)\n- physics body: [^\n]*within 2 \d+ \((\d+)%\); [^\n]*median error / 1-sigma ([\d.]+)\n- physics north: [^\n]*median error / 1-sigma ([\d.]+)\n[\s\S]*?- rig body: [^\n]*within 2 \d+ \((\d+)%\)"""),
            "s7": ("sync_physics.md", r"""\| A \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| A \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| B \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| B \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| C \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| C \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| D \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| D \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|"""),
            "fp": ("failure_modes.md", r"""- physics offset: within 1-sigma \d+ of \d+ \(\d+%\), within 2 \d+ \((\d+)%\)"""),
            "fr": ("failure_modes.md", r"""- rig offset: within 1-sigma \d+ of \d+ \(\d+%\), within 2 \d+ \((\d+)%\)"""),
            "pc": ("sync_physics.md", r"""\| C \| wb3 \| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|(?:[^|]*\|){3} (\d+) % /"""),
            "pa": ("sync_physics.md", r"""\| A \| wb3 \| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|(?:[^|]*\|){3} (\d+) % /"""),
        },
        {
            "lo0": lambda f: min(f["s6_2"], f["s6_38"]),
            "hi0": lambda f: max(f["s6_2"], f["s6_38"]),
            "lo2": lambda f: min(f["s6_3"], f["s6_57"]),
            "hi2": lambda f: max(f["s6_3"], f["s6_57"]),
            "lo4": lambda f: min(f["s6_40"], f["s6_58"]),
            "hi4": lambda f: max(f["s6_40"], f["s6_58"]),
            "lo6": lambda f: min(f["s22_6"], f["s22_9"]),
            "hi6": lambda f: max(f["s22_6"], f["s22_9"]),
            "lo8": lambda f: min(f["s22_4"], f["s22_7"]),
            "hi8": lambda f: max(f["s22_4"], f["s22_7"]),
            "lo10": lambda f: min(f["s22_8"], f["s22_2"]),
            "hi10": lambda f: max(f["s22_8"], f["s22_2"]),
            "lo12": lambda f: min(f["s7_44"], f["s7_8"]),
            "hi12": lambda f: max(f["s7_44"], f["s7_8"]),
        },
    ),
    "sync-6": (  # docs/sync.md
        r"""Physics and the rig put the clock {lo0:.2f}-{hi0:.2f} ms from the files' synchronisation on every shipped
trial, the same with every filter. That is not the IMU's own delay (an earlier version of this
page said so). BROAD's optical attitude is a SLERP up-sampling of 120 Hz frames (its steps are
constant inside each 1/120 s interval), synchronised by the authors with qmt's `syncOptImu`, whose
optical rate is a backward difference stored at the later sample: it lags half a frame, 1/(2 x
120 Hz) = 4.17 ms. Run on the recovered 120 Hz frames it reproduces the files' synchronisation
(found with qmt 0.2.4, which imubench does not depend on), and with a central difference it moves
by half a frame. In the virtual lab (truth known; Vicon
at 120 Hz SLERP-resampled to 285.714 Hz as BROAD is) the physics clock lands within 0.1 ms of the
truth, and a backward-difference rate lags 1/240 s (`tests/test_real_lab.py` holds both, so no
later change can bring that lag in). No gyro-based method can see an IMU's own delay: it is the
declared latency's to take out.
""",
        {
            "s24": ("audit_broad.md", r"""\| 10_\w+ \| -([\d.]+) \+- [\d.]+ ms[\s\S]*?\| 30_\w+ \| -([\d.]+) \+- """),
        },
        {
            "lo0": lambda f: min(f["s24_1"], f["s24_0"]),
            "hi0": lambda f: max(f["s24_1"], f["s24_0"]),
        },
    ),
    "sync-7": (  # docs/sync.md
        r"""Reading a BROAD file says so (a `reference_clock` finding of the reference), and
`imubench score ... --reference-delay broad` adds the 1/240 s to the optical stamps (any number
of seconds is taken too; off by default; the JSON's `provenance.reference_delay_s` records it).
`imubench audit data/broad --out out/audit` measures it per recording: {s0_0:.2f} ms +- {s0_1:.2f}
(weighted mean of the four; spread {s0_2:.2f} ms), the dataset's claim "differs" on every one.
""",
        {
            "s0": ("audit_broad.md", r"""- offset: ([-\d.]+) \+- ([\d.]+) ms \(weighted mean over 4 recording\(s\), spread ([\d.]+)\)"""),
        },
    ),
    "sync-8": (  # docs/sync.md
        r"""Single-axis detection (the rotation axes' spread of the smoothed reference rates under 0.05):
A, C, D flagged on {s30_0:.0f} of 20 seeds each (spread {lo0:.4f}-{hi0:.4f}), B on none ({lo2:.2f}-{hi2:.2f}); the rates are
smoothed first because on the raw rates trial D's spread had once escaped the cut-off.
""",
        {
            "s30": ("sync_physics.md", r"""\| A \| (\d+) of 20 \| [\d.]+ / [\d.]+ \|\n\| B \| 0 of 20 \| ([\d.]+) / ([\d.]+) \|\n\| C \| 20 of 20 \| ([\d.]+) / [\d.]+ \|\n\| D \| 20 of 20 \| [\d.]+ / ([\d.]+) \|"""),
        },
        {
            "lo0": lambda f: min(f["s30_3"], f["s30_4"]),
            "hi0": lambda f: max(f["s30_3"], f["s30_4"]),
            "lo2": lambda f: min(f["s30_1"], f["s30_2"]),
            "hi2": lambda f: max(f["s30_1"], f["s30_2"]),
        },
    ),
    "sync-9": (  # docs/sync.md
        r"""| device timing | world deg p95 | body deg p95 | offset ms p95 | drift ppm p95 | runtime s max |
| --- | --- | --- | --- | --- | --- |
| InertiaCube3-like: irregular host reads (Fig. 6), 1 ms stamp jitter | {s13_0:.3f} | {s13_1:.3f} | {s13_2:.2f} | {s13_3:.1f} (identified 20/20) | {s13_4:.2f} (median {s13_5:.2f}) |
| WB-3-like: 200 Hz, 0.2 ms jitter | {s13_6:.3f} | {s13_7:.3f} | {s13_8:.2f} | {s13_9:.1f} (identified 20/20) | {s13_10:.2f} (median {s13_11:.2f}) |
""",
        {
            "s13": ("sync_accuracy.md", r"""\| ic3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| \d+/\d+ \| ([\d.]+) \| ([\d.]+) \|\n\| wb3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| \d+/\d+ \| ([\d.]+) \| ([\d.]+) \|"""),
        },
    ),
    "sync-10": (  # docs/sync.md
        r"""Against the goals (0.05 deg, 0.5 ms, 2 ppm, 0.5 s): both streams meet the rotation goal;
the 200 Hz stream meets the offset, and both the runtime (the slowest of 20 runs took
{slowest:.2f} s); the InertiaCube3-like stream misses the offset ({s25_0:.2f} ms); both miss the drift
({s25_2:.0f} ppm and {s25_1:.0f} ppm). The drift is limited by the information in 50 s of data (the stamps' jitter
and the device's noise over so few samples): 2 ppm at the 95th percentile is out of reach
without a longer recording.
""",
        {
            "s25": ("sync_accuracy.md", r"""\| ic3 \| [\d.]+ \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?\| wb3 \| [\d.]+ \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|"""),
            "rt": ("sync_accuracy.md", r"""\| ic3 \| [\d.]+ \| [\d.]+ \| [\d.]+ \| [\d.]+ \| 20/20 \| ([\d.]+) \|[\s\S]*?\| wb3 \| [\d.]+ \| [\d.]+ \| [\d.]+ \| [\d.]+ \| 20/20 \| ([\d.]+) \|"""),
        },
        {
            "slowest": lambda f: max(f["rt_0"], f["rt_1"]),
        },
    ),
    "sync-11": (  # docs/sync.md
        r"""Speed (`python bench/speed_table.py`, bench/results/speed_table.md; docs/results.md's "Speed and
scale" has every row): the fast method at most {s26_0:.2f} s per device on trial B with the InertiaCube3's
timing and {s26_1:.2f} s at 200 Hz (the slowest of 20 seeds: `bench/sync_accuracy.py`), {lo0:.2f}-{hi0:.2f} s on a
3-minute BROAD recording at 286 Hz (qmt's synchronisation and alignment take {lo2:.0f}-{hi2:.0f} s there:
`bench/qmt_compare.py`), {lo4:.2f}-{hi4:.2f} s on an hour at 200 Hz (bench/results/hour.md); GA+DTW (500 x 200,
50,500 evaluations) on trial A (10,001 samples) {s15_0:.1f} s with the default band of +-25 samples on a
clean device (the true attitude plus 0.5 deg noise; on the trial's own devices, in the same run,
{s31_0:.1f} s with the WB-3 EKF and {s31_1:.1f} s with the InertiaCube3), and {s16_0:.1f} s on BROAD 02 (3 minutes at 286 Hz, the fitness at 95 Hz); on trial A the DTW
kernel thus takes about {ns:.2f} ns per cell and candidate ({ga_0:.1f} s over 50,500 evaluations of 10,001 x 51
cells; wall time, both cores).
""",
        {
            "s26": ("sync_accuracy.md", r"""\| ic3 \|(?: [^|]*\|){5} ([\d.]+) \|[\s\S]*?\| wb3 \|(?: [^|]*\|){5} ([\d.]+) \|"""),
            "s27": ("speed_table.md", r"""\| fast method, 02 [^|]*\| ([\d.]+) \|[\s\S]*?\| fast method, 07 [^|]*\| ([\d.]+) \|"""),
            "s28": ("qmt_compare.md", r"""\| 02_\w+ \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|[^\n]*\n\| 07_\w+ \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|"""),
            "s17": ("hour.md", r"""wb3: ([\d.]+) s \(within the goal; alignment ok\); ic3: ([\d.]+) s"""),
            "s15": ("speed_table.md", r"""\| GA\+DTW trial A \(10001 samples, 500 x 200\), runtime_s \| ([\d.]+) \|"""),
            "s31": ("speed_table.md", r"""\| GA\+DTW trial A as simulated \(seed 0\), the WB-3 EKF's attitudes, runtime_s \| ([\d.]+) \|[^\n]*\n\| GA\+DTW trial A as simulated \(seed 0\), the InertiaCube3's, runtime_s \| ([\d.]+) \|"""),
            "s16": ("speed_table.md", r"""\| GA\+DTW on BROAD 02 \(286 Hz, 3 min; fitness at 95 Hz\), whole evaluation \| ([\d.]+) \|"""),
            "ga": ("speed_table.md", r"""\| GA\+DTW trial A \(10001 samples, 500 x 200\), runtime_s \| ([\d.]+) \|"""),
        },
        {
            "ns": lambda f: f["ga_0"] * 1e9 / (50500 * 10001 * 51),
            "lo0": lambda f: min(f["s27_0"], f["s27_1"]),
            "hi0": lambda f: max(f["s27_0"], f["s27_1"]),
            "lo2": lambda f: min(f["s28_1"], f["s28_0"]),
            "hi2": lambda f: max(f["s28_1"], f["s28_0"]),
            "lo4": lambda f: min(f["s17_1"], f["s17_0"]),
            "hi4": lambda f: max(f["s17_1"], f["s17_0"]),
        },
    ),
    "sync-12": (  # docs/sync.md
        r"""GA+DTW's fitness at most 100 Hz, `python bench/ga_dtw_rate.py --seeds 3` (trial B with the Vicon
at 200 Hz, the InertiaCube3's timing, 0.3 deg noise; [bench/results/ga_dtw_rate.md](../bench/results/ga_dtw_rate.md)):
at 100 Hz the rotations were no worse (median {s14_4:.3f} / {s14_5:.3f} deg against {s14_0:.3f} / {s14_1:.3f} deg at
200 Hz) and the offset the same (median {s14_6:.2f} against {s14_2:.2f} ms), but one seed of three missed the
offset by {s29_1:.1f} ms where the full rate missed it by {s29_0:.1f} ms: DTW's clock is coarse at either rate. The
run time fell from {s14_3:.0f} s to {s14_7:.0f} s. Set `max_rate_hz=None` for the paper's own rate.
""",
        {
            "s14": ("ga_dtw_rate.md", r"""200 Hz: median q_world ([\d.]+) deg, q_body ([\d.]+) deg, offset ([\d.]+) ms, runtime ([\d.]+) s\n\n<= 100 Hz: median q_world ([\d.]+) deg, q_body ([\d.]+) deg, offset ([\d.]+) ms, runtime ([\d.]+) s"""),
            "s29": ("ga_dtw_rate.md", r"""\| 200 Hz \(paper\) \| 0 \|(?: [^|]*\|){2} ([\d.]+) \|[\s\S]*?\| <= 100 Hz \(default\) \| 0 \|(?: [^|]*\|){2} ([\d.]+) \|"""),
        },
    ),
    "sync-13": (  # docs/sync.md
        r"""| band | world deg | body deg | offset error ms | runtime s |
| --- | --- | --- | --- | --- |
| +-0.25 s (default) | {s18_0:.3f} | {s18_1:.3f} | {s18_2:.2f} | {s18_3:.1f} |
| +-0.5 s | {s18_4:.3f} | {s18_5:.3f} | {s18_6:.2f} | {s18_7:.1f} |
| +-1.0 s | {s18_8:.3f} | {s18_9:.3f} | {s18_10:.2f} | {s18_11:.1f} |
""",
        {
            "s18": ("ga_dtw_choices.md", r"""\| 0.25 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|\n\| 0.5 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|\n\| 1.0 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|"""),
        },
    ),
    "sync-14": (  # docs/sync.md
        r"""A wider band does not make it more accurate (the GA's convergence decides that, and with two seeds
its spread is what the column shows), only slower; it must hold the leftover warp, which the edge
check verifies. One fitness evaluation at N = 10,000: full DTW with dtaidistance {s12_0:.2f} s ({s12_1:.1f} hours
for the GA's 50,500 evaluations on one core), banded with dtaidistance {s12_2:.4f} s ({s12_3:.0f} s), imubench's
batched kernel {s12_4:.4f} s ({s12_5:.0f} s, both cores). The GA's clock from the warp path is coarse
(offset errors of milliseconds, above): DTW is not a clock estimator.
""",
        {
            "s12": ("ga_dtw_choices.md", r"""\| dtaidistance, full DTW \(one core\) \| ([\d.]+) \| ([\d.]+) h \|\n\| dtaidistance, band \+-50 \(one core\) \| ([\d.]+) \| (\d+) s \|\n\| imubench kernel, band \+-50 \(both cores, batched\) \| ([\d.]+) \| (\d+) s \|"""),
        },
    ),
    "sync-15": (  # docs/sync.md
        r"""With a device whose error has zero mean, the fitted methods score the true error ({s8_34:.3f} deg fast,
{s8_39:.3f} deg GA+DTW): a fitted method costs nothing by itself. With an estimator in the loop, any
alignment fitted to its attitudes absorbs its mean error and under-reports it: by {s8_4:.1f} deg (WB-3
EKF), {s8_14:.1f} deg (VQF 9D) and {s8_24:.1f} deg (InertiaCube3 model) on average, GA+DTW as much as the fast
method (its band holds the warp to the leftover clock error). Scoring along the warp path, as the
paper does, hides more again ({s8_9:.1f}, {s8_19:.1f} and {s8_29:.1f} deg): DTW pairs away part of the lag. Physics,
from the raw sensors alone, more than halves the WB-3 EKF's gap and is within {s9_1:.3f} deg on the
free-rotation trial B, but on the single-axis trials the magnetometer offset along the motion
axis cannot be told from the field (flagged); the rig, calibrated on trial B and held, is within
{s9_9:.3f} deg for the WB-3 EKF and VQF 9D, and {s9_14:.2f} deg for the InertiaCube3 model (its static
heading error at the calibration trial's rest, above).
The raw-gyro route (`--body-from gyro`, `python bench/sync_validity.py --seeds 2 --methods
fast,fast-gyro`) changes this by 0.03 deg at most (the WB-3 EKF: {s10_0:.2f} / {s10_1:.2f} / {s10_2:.2f} / {s10_3:.2f} deg in A-D):
the absorbed part is the filter's heading offset, which enters through `q_world`, and the
device's earth frame exists only through its filter, so no rate-based route separates them.
Measuring magnetic north in the Vicon world does: that is the physics method and the rig
calibration above. Held-out scoring (`--fit-on`) is no cure: fitted on the first half, the held-out
half of trials A, C and D scores {s5_0:.2f} / {s5_4:.2f} / {s5_6:.2f} deg against {s5_1:.2f} / {s5_5:.2f} / {s5_7:.2f} deg true (means of
5 seeds); on trial B, whose free rotation spreads the error, {s5_2:.2f} deg against {s5_3:.2f} deg true.
""",
        {
            "s8": ("sync_validity.md", r"""\| (?:WB-3 EKF) \| fast \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:WB-3 EKF) \| warped \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| fast \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| warped \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| fast \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| warped \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:ideal device) \| fast \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:ideal device) \| ga-dtw \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|"""),
            "s9": ("sync_validity.md", r"""\| (?:VQF 9D) \| physics \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| rig \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| rig \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|"""),
            "s10": ("sync_validity_fast_fast-gyro.md", r"""\| (?:WB-3 EKF) \| fast-gyro \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| [\d.]+ \|"""),
            "s5": ("held_out.md", r"""\| A \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| B \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| C \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| D \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|"""),
        },
    ),
    "virtual_lab-1": (  # docs/virtual_lab.md
        r"""Threads share the work: the playback of the next stretch (MuJoCo's own `mj_inverse`, called
from a loop compiled by numba, equal to the bindings' Python loop to the bit, without the GIL;
two threads play the two halves of each stretch), the writing of the last one to `truth.h5`
(h5py releases the GIL while it writes), and the devices' recording of this one. A long trial's Vicon CSV is written by a forked process while
the WB-3's log is written. The hour of `bench/hour.py` (Vicon 200 Hz, WB-3 CAN log, InertiaCube3)
simulates in {s0_0:.1f} s with a peak of {s0_1:.0f} MB ({s0_2:.0f} MB summed over both processes); with the WB-3
at 1 kHz, {s1_0:.0f} MB (bench/results/hour.md, hour_wb3_1000hz.md: one run each).
""",
        {
            "s0": ("hour.md", r"""\| `imubench simulate [^|]*\| ([\d.]+) \| (\d+) \| (\d+) \|"""),
            "s1": ("hour_wb3_1000hz.md", r"""\| `imubench simulate [^|]*\| [\d.]+ \| (\d+) \|"""),
        },
    ),
    "virtual_lab-2": (  # docs/virtual_lab.md
        r"""A rotation ("swing") is `A sin^4(pi t / T)`: out and back, with angle, rate, angular
acceleration and jerk all zero at both ends, so the angular acceleration is continuous.
Each draws its amplitude uniformly and its peak rate log-uniformly from the trial's
ranges; signs alternate and pauses between rotations are random (Dirichlet shares of the
time the rotations leave). Every draw is used, so the stated laws are the ones sampled and
every seed gives a trial: where the drawn rotations would take more than 90 % of the active
time, all peak rates of that joint are multiplied by one common factor (>= 1) that makes them
fit, and a factor over 1.5 is an error (the stated ranges would not describe the motion). The
built-in ranges are chosen so that the factor is over 1 on only {s2_0:.1f} / {s2_1:.1f} / {s2_3:.1f} % of seeds of A, C
and D ({s2_4:.1f} % of `pitch90`) and at most {s2_2:.3f} over 1,000 seeds (bench/results/simulate_seeds.md) (a test checks every seed; `python bench/simulate_seeds.py` runs the whole virtual
lab on them). Free motion is a sum of sinusoids faded in and out by a quintic smoothstep (C2).
The frame rests for `rest_s` at the start and the end. Peak rates stop at 300 deg/s, the
WB-3's z-gyro range (Table I), on most seeds: a faster rotation saturates that gyro for some
mountings, as it would for real, and the data-health check says so.
""",
        {
            "s2": ("simulate_seeds.md", r"""\| A \| \d+ \| 0 \|  \| ([\d.]+)% \|[^\n]*\n\| B [^\n]*\n\| C \| \d+ \| 0 \|  \| ([\d.]+)% \| ([\d.]+) \|\n\| D \| \d+ \| 0 \|  \| ([\d.]+)% \|[^\n]*\n\| pitch90 \| \d+ \| 0 \|  \| ([\d.]+)% \|"""),
        },
    ),
    "virtual_lab-3": (  # docs/virtual_lab.md
        r"""Magnitudes, truth-aligned (`python bench/estimators_accuracy.py --seeds 3`,
[bench/results/estimators_accuracy.md](../bench/results/estimators_accuracy.md)): the InertiaCube3
model's total RMSE is {s3_0:.2f} / {s3_1:.2f} / {s3_2:.2f} / {s3_3:.2f} deg in trials A / B / C / D, of the size of the
paper's Tables III-VI; it fails near 90 deg pitch (`pitch90`: over 8 deg RMS where the pitch passes
80 deg, `tests/test_sim_devices.py`).
""",
        {
            "s3": ("estimators_accuracy.md", r"""\| InertiaCube3 model \(device\) \| ([\d.]+) \([^)]*\) \| ([\d.]+) \([^)]*\) \| ([\d.]+) \([^)]*\) \| ([\d.]+) """),
        },
    ),
    "hardware-1": (  # docs/hardware.md
        r"""| speed | raw log | frames sent / received | lost frames | decoded = sent | wall time | CPU (emulator + recorder) | emulator, worst lateness |
| --- | --- | --- | --- | --- | --- | --- | --- |
| real rate | BLF | {s0_0:,.0f} / {s0_1:,.0f} | {s0_2:.0f} | yes (IMU CSV and raw log; attitude within {s0_3:.3f} deg) | {s0_6:.1f} s | {s0_7:.0f} s (about a tenth of a core) | {s0_5:.0f} ms |
| real rate | ASC | 486,000 / 486,000 | 0 | yes (IMU CSV and raw log) | {s0_14:.1f} s | {s0_15:.0f} s | {s0_13:.0f} ms |
| as fast as possible | BLF | 486,000 / 486,000 | 0 | yes (IMU CSV and raw log) | {s0_22:.0f} s (emulator {s0_20:.0f} s) | {s0_23:.0f} s | - |
""",
        {
            "s0": ("wb3_can.md", r"""\| 10 min \| 1\.0 \| \.blf \| \d+ \| (\d+) \| (\d+) \| (\d+) \| \d+ \| True / True \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?\| 10 min \| 1\.0 \| \.asc \| \d+ \| (\d+) \| (\d+) \| (\d+) \| \d+ \| True / True \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?\| 10 min \| max \| \.blf \| \d+ \| (\d+) \| (\d+) \| (\d+) \| \d+ \| True / True \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|"""),
        },
    ),
    "formats-1": (  # docs/formats.md
        r"""Any CAN log python-can reads (`.blf`, `.asc`, python-can CSV `.can.csv`, candump `.log`),
decoded with the WB-3 DBC ([hardware.md](hardware.md)): stream `imu` (raw gyro, specific
force and field in the frame `wb3_sensor`, SI units, at the host time of each sample's
first frame) and, when the log has attitude frames, stream `attitude` (the on-board EKF's
`q_wb3_onboard_nwu_wb3_sensor`). The decoder's counts (lost frames from the sample counter,
malformed, unknown and error frames, gaps, saturation) are in `metadata["wb3_can"]`, with
`decoded` (`bulk` for a log without gaps, `frame by frame` for the others), with
`absolute_time` (false for a BLF whose writer was killed: its times are relative to the
first frame) and `truncated_last_line` (a text log cut mid-line, read without that line).
`io.write(imu, "x.can.csv", attitude=q)` writes one; values must be whole WB-3 counts
(`quantise=True` rounds), and BLF refuses times before 1990, which it cannot store. A
python-can CSV log is read in 8 MB blocks by pyarrow's CSV reader and written a column at a
time (tests hold both equal to python-can's own reader and writer, byte for byte); a line
not as python-can writes it sends the file to python-can's reader, which names it. An hour
at 200 Hz (2.9 million frames) reads in {s0_0:.2f} s (`bench/hour.py`: bench/results/hour.md).
""",
        {
            "s0": ("hour.md", r"""\| read wb3 \| ([\d.]+) \|"""),
        },
    ),
    "conventions-1": (  # docs/conventions.md
        r"""Measured (`python bench/markers_accuracy.py`: 20 seeds x 10,000 random orientations,
0.1 mm noise per coordinate): three-marker {s0_0:.4f} deg RMS ({s0_1:.4f} deg p95), fit
{s0_2:.4f} deg RMS ({s0_3:.4f} deg p95): the fit is {s0_4:.0f} % better with this 4-marker frame, and it
keeps working when one marker is hidden. It is the default (`--marker-method fit`).
""",
        {
            "s0": ("markers_accuracy.md", r"""\| three-marker \(eq. 1-3\) \| ([\d.]+) \| ([\d.]+) \|\n\| fit, layout measured \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?fit, layout measured: RMS error (\d+) % lower"""),
        },
    ),
    "sync-validity-table": (  # docs/sync.md
        r"""| device | method | A | B | C | D | mean abs |
| --- | --- | --- | --- | --- | --- | --- |
| WB-3 EKF | fast | {v0_0:.2f} | {v0_1:.2f} | {v0_2:.2f} | {v0_3:.2f} | {v0_4:.2f} |
| WB-3 EKF | physics | {v1_0:.2f} | {v1_1:+.2f} | {v1_2:.2f} | {v1_3:.2f} | {v1_4:.2f} |
| WB-3 EKF | rig | {v2_0:+.3f} | {v2_1:+.3f} | {v2_2:+.3f} | {v2_3:+.3f} | **{v2_4:.3f}** |
| WB-3 EKF | GA+DTW | {v3_0:.2f} | {v3_1:.2f} | {v3_2:.2f} | {v3_3:.2f} | {v3_4:.2f} |
| WB-3 EKF | paper-style (along the warp) | {v4_0:.2f} | {v4_1:.2f} | {v4_2:.2f} | {v4_3:.2f} | {v4_4:.2f} |
| VQF 9D | fast | {v5_0:.2f} | {v5_1:.2f} | {v5_2:.2f} | {v5_3:.2f} | {v5_4:.2f} |
| VQF 9D | physics | {v6_0:.2f} | {v6_1:+.2f} | {v6_2:.2f} | {v6_3:.2f} | {v6_4:.2f} |
| VQF 9D | rig | {v7_0:+.3f} | {v7_1:+.3f} | {v7_2:+.3f} | {v7_3:+.3f} | **{v7_4:.3f}** |
| VQF 9D | GA+DTW | {v8_0:.2f} | {v8_1:.2f} | {v8_2:.2f} | {v8_3:.2f} | {v8_4:.2f} |
| VQF 9D | paper-style | {v9_0:.2f} | {v9_1:.2f} | {v9_2:.2f} | {v9_3:.2f} | {v9_4:.2f} |
| InertiaCube3 model | fast | {v10_0:.2f} | {v10_1:.2f} | {v10_2:.2f} | {v10_3:.2f} | {v10_4:.2f} |
| InertiaCube3 model | rig | {v11_0:.2f} | {v11_1:.2f} | {v11_2:+.2f} | {v11_3:+.2f} | **{v11_4:.2f}** |
| InertiaCube3 model | GA+DTW | {v12_0:.2f} | {v12_1:.2f} | {v12_2:.2f} | {v12_3:.2f} | {v12_4:.2f} |
| InertiaCube3 model | paper-style | {v13_0:.2f} | {v13_1:.2f} | {v13_2:.2f} | {v13_3:.2f} | {v13_4:.2f} |
| ideal device | fast | {v14_0:.3f} | {v14_1:.3f} | {v14_2:+.3f} | {v14_3:+.3f} | {v14_4:.3f} |
| ideal device | GA+DTW | {v15_0:+.3f} | {v15_1:+.3f} | {v15_2:+.3f} | {v15_3:+.3f} | {v15_4:.3f} |
""",
        {
            "v0": ("sync_validity.md", r"""\| WB\-3\ EKF \| fast \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v1": ("sync_validity.md", r"""\| WB\-3\ EKF \| physics \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v2": ("sync_validity.md", r"""\| WB\-3\ EKF \| rig \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v3": ("sync_validity.md", r"""\| WB\-3\ EKF \| ga\-dtw \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v4": ("sync_validity.md", r"""\| WB\-3\ EKF \| warped \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v5": ("sync_validity.md", r"""\| VQF\ 9D \| fast \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v6": ("sync_validity.md", r"""\| VQF\ 9D \| physics \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v7": ("sync_validity.md", r"""\| VQF\ 9D \| rig \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v8": ("sync_validity.md", r"""\| VQF\ 9D \| ga\-dtw \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v9": ("sync_validity.md", r"""\| VQF\ 9D \| warped \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v10": ("sync_validity.md", r"""\| InertiaCube3\ model \| fast \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v11": ("sync_validity.md", r"""\| InertiaCube3\ model \| rig \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v12": ("sync_validity.md", r"""\| InertiaCube3\ model \| ga\-dtw \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v13": ("sync_validity.md", r"""\| InertiaCube3\ model \| warped \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v14": ("sync_validity.md", r"""\| ideal\ device \| fast \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
            "v15": ("sync_validity.md", r"""\| ideal\ device \| ga\-dtw \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([-+][\d.]+) \([^)]*\) \| ([\d.]+) \|"""),
        },
    ),
    "sync-physics-table": (  # docs/sync.md
        r"""| trial | WB-3 EKF: physics | WB-3 EKF: rig | WB-3 EKF: fast | VQF 9D: physics / rig / fast | InertiaCube3 model: rig / fast |
| --- | --- | --- | --- | --- | --- |
| A | {fAw_0:.2f} ({fAw_1:.2f}) | {rAw_0:.3f} ({rAw_1:.3f}) | {fAw_2:.2f} ({fAw_3:.2f}) | {fAv_0:.2f} / {rAv_0:.3f} / {fAv_2:.2f} | {rAi_0:.2f} ({rAi_1:+.2f}) / {rAi_2:.2f} ({rAi_3:.2f}) |
| B | **{fBw_0:.3f}** ({fBw_1:.3f}) | (calibration trial) | {fBw_2:.2f} ({fBw_3:.2f}) | {fBv_0:.3f} / - / {fBv_2:.2f} | - |
| C | {fCw_0:.2f} ({fCw_1:.2f}) | {rCw_0:.3f} ({rCw_1:.3f}) | {fCw_2:.2f} ({fCw_3:.2f}) | {fCv_0:.2f} / {rCv_0:.3f} / {fCv_2:.2f} | {rCi_0:.2f} ({rCi_1:+.2f}) / {rCi_2:.2f} ({rCi_3:.2f}) |
| D | {fDw_0:.2f} ({fDw_1:.2f}) | {rDw_0:.3f} ({rDw_1:.3f}) | {fDw_2:.2f} ({fDw_3:.2f}) | {fDv_0:.2f} / {rDv_0:.3f} / {fDv_2:.2f} | {rDi_0:.2f} ({rDi_1:+.2f}) / {rDi_2:.2f} ({rDi_3:.2f}) |
""",
        {
            "fAw": ("sync_physics.md", r"""\| A \| wb3 \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "fAv": ("sync_physics.md", r"""\| A \| vqf9d \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rAw": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| A \| wb3 \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rAv": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| A \| vqf9d \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rAi": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| A \| InertiaCube3 model \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "fBw": ("sync_physics.md", r"""\| B \| wb3 \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "fBv": ("sync_physics.md", r"""\| B \| vqf9d \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "fCw": ("sync_physics.md", r"""\| C \| wb3 \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "fCv": ("sync_physics.md", r"""\| C \| vqf9d \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rCw": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| C \| wb3 \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rCv": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| C \| vqf9d \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rCi": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| C \| InertiaCube3 model \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "fDw": ("sync_physics.md", r"""\| D \| wb3 \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "fDv": ("sync_physics.md", r"""\| D \| vqf9d \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rDw": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| D \| wb3 \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rDv": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| D \| vqf9d \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
            "rDi": ("sync_physics.md", r"""## Rig calibration[\s\S]*?\| D \| InertiaCube3 model \| ([\d.]+) / ([-+][\d.]+) \| ([\d.]+) / ([-+][\d.]+) \|"""),
        },
    ),
}
