"""The MuJoCo virtual lab: the tripod L-frame, trials, device models and recording folders.

The data path: a trial file (:mod:`~imubench.sim.trial`) -> joint motion
(:mod:`~imubench.sim.motion`) -> 1 kHz truth by kinematic playback
(:mod:`~imubench.sim.playback`) -> device recordings (:mod:`~imubench.sim.devices`) -> a
recording folder (:mod:`~imubench.sim.simulate`), a stretch of the truth at a time. This
subpackage is the only place imubench imports MuJoCo (and only when a model is played back).
"""

from imubench.sim.simulate import Simulation, simulate, write_folder, write_trial
from imubench.sim.trial import Trial, builtin_trials, load_trial, parse_overrides

__all__ = ["Simulation", "Trial", "builtin_trials", "load_trial", "parse_overrides", "simulate", "write_folder", "write_trial"]
