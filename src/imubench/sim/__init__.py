"""The MuJoCo virtual lab: the tripod L-frame model and exact kinematic-playback truth.

This subpackage is the only place imubench imports MuJoCo.
"""
