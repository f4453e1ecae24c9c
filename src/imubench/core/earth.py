"""Earth frames fixed by gravity and the magnetic field, and the field itself.

A magnetometer-aided attitude filter defines its earth frame by two directions: up (against
gravity) and magnetic north (the horizontal part of the field). Filters differ only in how
they name the axes:

==========  ===========================  =============================================
convention  axes x, y, z                 used by
==========  ===========================  =============================================
``enu``     east, north, up              VQF, ahrs Mahony, BROAD
``ned``     north, east, down            InertiaCube3, aerospace
``nwu``     north, west, up              the WB-3 EKF (the paper's GL frame), ahrs Madgwick
==========  ===========================  =============================================

The Vicon world is z-up; magnetic north lies at ``north_heading_rad`` in it, measured from
the world's +x axis towards +y. :func:`q_world_earth` gives the rotation
``q_world_earth`` that takes earth-frame coordinates into Vicon-world coordinates.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core.errors import ImubenchError
from imubench.core.rotations import from_matrix

CONVENTIONS = ("enu", "ned", "nwu")


def north_up_east(north_heading_rad: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Unit vectors of magnetic north, up and east in the z-up Vicon world."""
    north = np.array([np.cos(north_heading_rad), np.sin(north_heading_rad), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    return north, up, np.cross(north, up)


def q_world_earth(convention: str, north_heading_rad: float) -> NDArray[np.float64]:
    """``q_world_earth``: rotates coordinates of the ``convention`` earth frame into the Vicon world."""
    north, up, _ = north_up_east(north_heading_rad)
    return q_world_earth_from(convention, north, up)


def q_world_earth_from(convention: str, north_world: ArrayLike, up_world: ArrayLike) -> NDArray[np.float64]:
    """``q_world_earth`` of the ``convention`` earth frame whose up and magnetic north are the given
    directions in world coordinates: ``up_world`` is made a unit vector and ``north_world`` its
    horizontal part (any vertical part, such as the field's dip, is removed)."""
    up = np.asarray(up_world, dtype=float)
    up = up / np.linalg.norm(up)
    north = np.asarray(north_world, dtype=float)
    north = north - (north @ up) * up
    if np.linalg.norm(north) < 1e-9:
        raise ImubenchError("magnetic north is vertical here: the earth frame's heading is undefined")
    north = north / np.linalg.norm(north)
    east = np.cross(north, up)
    axes = {"enu": (east, north, up), "ned": (north, east, -up), "nwu": (north, -east, up)}
    if convention not in axes:
        raise ImubenchError(f"unknown earth frame convention {convention!r}: expected one of {CONVENTIONS}")
    return from_matrix(np.column_stack(axes[convention]))


def q_between(to_convention: str, from_convention: str) -> NDArray[np.float64]:
    """``q_to_from``: rotates coordinates of the ``from_convention`` earth frame into those of the
    ``to_convention`` frame with the same up and north (e.g. ``q_between("enu", "nwu")`` is 90 deg about up)."""
    from imubench.core.rotations import conjugate, multiply

    return multiply(conjugate(q_world_earth(to_convention, 0.0)), q_world_earth(from_convention, 0.0))


def renamed(frame: str, convention: str) -> str:
    """The name of the earth frame ``frame`` (``enu`` or ``<anything>_enu``, likewise ned, nwu) in another ``convention``:
    ``wb3ekf_nwu`` -> ``wb3ekf_enu``."""
    if convention_of(frame) is None:
        raise ImubenchError(f"the earth frame {frame!r} names no convention (enu, ned, nwu): it cannot be given in another one")
    if convention not in CONVENTIONS:
        raise ImubenchError(f"unknown earth frame convention {convention!r}: expected one of {CONVENTIONS}")
    head, sep, _ = frame.rpartition("_")
    return f"{head}{sep}{convention}" if sep else convention


def convention_of(frame: str) -> str | None:
    """The convention of an earth frame named ``enu`` or ``<anything>_enu`` (likewise ned, nwu), else None."""
    suffix = frame.rsplit("_", 1)[-1].lower()
    return suffix if suffix in CONVENTIONS else None


def field_world_uT(strength_uT: float, inclination_rad: float, north_heading_rad: float) -> NDArray[np.float64]:
    """The Earth's field in the Vicon world, microtesla: ``inclination_rad`` > 0 dips below the horizon (north)."""
    north, up, _ = north_up_east(north_heading_rad)
    return strength_uT * (np.cos(inclination_rad) * north - np.sin(inclination_rad) * up)


def dip_deg(field_uT: ArrayLike, up: ArrayLike) -> float:
    """The field's dip below the plane perpendicular to ``up`` (a unit vector, the field's coordinates), degrees."""
    f, u = np.asarray(field_uT, dtype=float), np.asarray(up, dtype=float)
    return float(np.degrees(np.arctan2(-(f @ u), np.linalg.norm(f - (f @ u) * u))))


def up_in(convention: str) -> NDArray[np.float64]:
    """The up direction in a ``convention`` earth frame's coordinates (+z, or -z for ``ned``)."""
    if convention not in CONVENTIONS:
        raise ImubenchError(f"unknown earth frame convention {convention!r}: expected one of {CONVENTIONS}")
    return np.array([0.0, 0.0, -1.0 if convention == "ned" else 1.0])


def heading_and_tilt_deg(q_world: ArrayLike, q_world_true: ArrayLike, convention: str) -> tuple[float, float]:
    """How far ``q_world`` (``q_refworld_earth`` of a ``convention`` earth frame) is from ``q_world_true``, split as
    the estimator's earth frame is built: its heading about the true up (the twist, degrees, signed) and the angle
    between the up it puts in the reference world and the true one (degrees)."""
    from imubench.core.rotations import conjugate, multiply, rotate

    up_earth = up_in(convention)
    up_true = rotate(q_world_true, up_earth)
    d = multiply(np.asarray(q_world, dtype=float), conjugate(q_world_true))
    twist = 2.0 * np.arctan2(float(np.dot(d[1:], up_true)), float(d[0]))
    twist = (twist + np.pi) % (2.0 * np.pi) - np.pi
    tilt = np.arccos(np.clip(float(np.dot(rotate(q_world, up_earth), up_true)), -1.0, 1.0))
    return float(np.degrees(twist)), float(np.degrees(tilt))
