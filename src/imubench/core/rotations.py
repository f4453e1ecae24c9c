"""Quaternions, Euler angles and angular rates (pure numpy/scipy).

Every quaternion is scalar-first ``[w, x, y, z]`` and every function accepts arrays of
shape ``(..., 4)``. A quaternion ``q_ab`` rotates frame-b coordinates into frame a::

    v_a = q_ab v_b q_ab*        q_ac = q_ab * q_bc

scipy's :class:`~scipy.spatial.transform.Rotation` does the conversions; it is always
called with ``scalar_first=True``. The Hamilton product, conjugate and sign handling are
written here because they must keep the sign of ``q`` (scipy may change it).

Euler angles use one convention, the InertiaCube3's and the paper's eq. 13: intrinsic
Z-Y'-X'' (yaw, pitch, roll), ``R_ab = Rz(yaw) Ry(pitch) Rx(roll)``, returned in the order
``[yaw, pitch, roll]``. See :func:`to_euler_zyx` for what happens at +-90 deg pitch.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core.errors import ImubenchError

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

FloatArray = NDArray[np.float64]

#: Relative tolerance on ``|q|`` accepted (and renormalised) by :func:`normalized`.
UNIT_NORM_TOLERANCE = 1e-2


def _rotation_class() -> type[Rotation]:
    """scipy's ``Rotation``, imported on first use: importing ``scipy.spatial`` takes 0.35 s, which a command
    that needs no Euler angles or matrices (the command line's help, the fast method) does not pay."""
    from scipy.spatial.transform import Rotation

    return Rotation


def as_rotation(q: ArrayLike) -> Rotation:
    """scipy ``Rotation`` of scalar-first quaternions ``q_ab`` (same frames, a <- b)."""
    return _rotation_class().from_quat(np.asarray(q, dtype=float), scalar_first=True)


def from_rotation(rotation: Rotation) -> FloatArray:
    """Scalar-first quaternions of a scipy ``Rotation`` (sign as scipy returns it)."""
    return rotation.as_quat(scalar_first=True)


def random(n: int, rng: np.random.Generator) -> FloatArray:
    """``n`` rotations uniform on SO(3) drawn from ``rng``, scalar-first (n, 4): four normal draws per rotation,
    normalised, read as ``x, y, z, w``. These are the very draws and bits of scipy's ``Rotation.random`` (a test holds
    them equal), without the 0.3 s import of ``scipy.spatial`` that a simulation needs for nothing else."""
    s = rng.normal(size=(n, 4))
    s = s / np.sqrt(np.sum(s * s, axis=1, keepdims=True))
    return s[:, [3, 0, 1, 2]]


#: Rows of a long series that :func:`multiply` multiplies at a time.
_CHUNK = 8192


def _in_blocks(fn=None, *, item_ndim: int = 1):
    """``fn`` of one (N, 4) array (or (N, 3, 3) with ``item_ndim=2``), applied a block of rows at a time when N
    is large (the same values: the functions work row by row; the blocks' temporaries stay in the cache)."""
    if fn is None:
        return functools.partial(_in_blocks, item_ndim=item_ndim)

    @functools.wraps(fn)
    def blocked(q, *args, **kwargs):
        arr = np.asarray(q, dtype=float)
        if arr.ndim != item_ndim + 1 or len(arr) <= _CHUNK:
            return fn(arr, *args, **kwargs)
        first = fn(arr[:_CHUNK], *args, **kwargs)
        out = np.empty((len(arr), *first.shape[1:]))
        out[:_CHUNK] = first
        for lo in range(_CHUNK, len(arr), _CHUNK):
            out[lo : lo + _CHUNK] = fn(arr[lo : lo + _CHUNK], *args, **kwargs)
        return out

    return blocked


def multiply(q_ab: ArrayLike, q_bc: ArrayLike) -> FloatArray:
    """Hamilton product ``q_ac = q_ab * q_bc`` (broadcasts over leading axes, keeps signs)."""
    a = np.asarray(q_ab, dtype=float)
    b = np.asarray(q_bc, dtype=float)
    shape = np.broadcast_shapes(a.shape, b.shape)
    if len(shape) == 2 and shape[0] > _CHUNK:  # long series: in blocks whose temporaries stay in the cache (2x faster)
        a, b = np.broadcast_to(a, shape), np.broadcast_to(b, shape)
        out = np.empty(shape)
        for lo in range(0, shape[0], _CHUNK):
            out[lo : lo + _CHUNK] = multiply(a[lo : lo + _CHUNK], b[lo : lo + _CHUNK])
        return out
    w1, x1, y1, z1 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    w2, x2, y2, z2 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    out[..., 1] = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    out[..., 2] = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    out[..., 3] = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    return out


def conjugate(q_ab: ArrayLike) -> FloatArray:
    """Conjugate ``q_ba`` of unit quaternions ``q_ab`` (the inverse rotation, b <- a)."""
    out = np.array(q_ab, dtype=float, copy=True)
    out[..., 1:] *= -1.0
    return out


def rotate(q_ab: ArrayLike, v_b: ArrayLike) -> FloatArray:
    """Rotate vectors from frame b into frame a: ``v_a = q_ab v_b q_ab*`` (shape ``(..., 3)``)."""
    q = np.asarray(q_ab, dtype=float)
    v = np.asarray(v_b, dtype=float)
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def normalized(
    q: ArrayLike, *, source: str | None = None, tolerance: float = UNIT_NORM_TOLERANCE
) -> FloatArray:
    """Unit quaternions from nearly-unit input; anything else is an error.

    A quaternion whose norm differs from 1 by more than ``tolerance`` (zero, NaN,
    a scaled integer encoding, a wrong column) raises :class:`ImubenchError` naming the
    first bad sample instead of being silently rescaled.
    """
    arr = np.asarray(q, dtype=float)
    if arr.shape[-1:] != (4,):
        raise ImubenchError(f"expected quaternions of shape (..., 4), got {arr.shape}", source=source)
    with np.errstate(over="ignore", invalid="ignore"):  # huge input -> inf norm -> rejected below
        norm = np.linalg.norm(arr, axis=-1)
    bad = ~(np.abs(norm - 1.0) <= tolerance)  # also catches NaN and inf
    if np.any(bad):
        idx = np.unravel_index(int(np.argmax(bad)), bad.shape)
        sample = int(idx[0]) if idx else None
        raise ImubenchError(
            f"expected a unit quaternion [w, x, y, z] (norm 1 +- {tolerance}), got norm {norm[idx]:.6g}",
            source=source,
            sample=sample,
        )
    return arr / norm[..., None]


def continuous(q: ArrayLike, *, in_place: bool = False) -> FloatArray:
    """Pick the hemisphere sample to sample so that consecutive quaternions have ``dot >= 0``.

    ``q`` and ``-q`` are the same rotation; a series that flips sign is still correct as
    rotations but breaks interpolation and differences. The first sample keeps its sign.
    A new array, or ``q`` itself changed with ``in_place`` (a float64 array the caller owns).
    """
    arr = np.asarray(q, dtype=float)
    if arr.ndim != 2 or len(arr) < 2:
        return arr if in_place else arr.copy()
    dots = np.einsum("ij,ij->i", arr[1:], arr[:-1])
    flips = np.concatenate([[1.0], np.where(dots < 0.0, -1.0, 1.0)])
    signs = np.cumprod(flips)[:, None]
    if in_place:
        arr *= signs
        return arr
    return arr * signs


def angle(q: ArrayLike) -> FloatArray:
    """Rotation angle in radians, in [0, pi], of each quaternion (same for ``q`` and ``-q``).

    Computed as ``2 atan2(|v|, |w|)``, accurate for small and large angles alike.
    """
    arr = np.asarray(q, dtype=float)
    return 2.0 * np.arctan2(np.linalg.norm(arr[..., 1:], axis=-1), np.abs(arr[..., 0]))


def angle_between(q_ab: ArrayLike, q_ab_other: ArrayLike) -> FloatArray:
    """Angle in radians of the rotation that takes one estimate of ``q_ab`` to the other."""
    return angle(multiply(conjugate(q_ab), q_ab_other))


def rms_angle_between(q_ab: ArrayLike, q_ab_other: ArrayLike, *, degrees: bool = False) -> float:
    """The RMS of :func:`angle_between` over the samples of two estimates of ``q_ab`` (N, 4): radians unless ``degrees``."""
    out = np.sqrt(np.mean(angle_between(q_ab, q_ab_other) ** 2))
    return float(np.degrees(out) if degrees else out)


def mean_rotation(q: ArrayLike) -> FloatArray:
    """The rotation nearest all of ``q`` (N, 4), whatever their signs: the top eigenvector of ``sum q q^T``
    (Markley's average, as scipy's ``Rotation.mean``, here on scalar-first quaternions)."""
    arr = np.asarray(q, dtype=float)
    return np.linalg.eigh(arr.T @ arr)[1][:, 3]


def from_euler_zyx(ypr: ArrayLike, *, degrees: bool = False) -> FloatArray:
    """Quaternions ``q_ab`` from intrinsic ZYX Euler angles ``[yaw, pitch, roll]``.

    ``R_ab = Rz(yaw) Ry(pitch) Rx(roll)``: the rotation of the paper's eq. 13 and of the
    InertiaCube3 output. Radians unless ``degrees``.
    """
    angles = np.asarray(ypr, dtype=float)
    if angles.shape[-1:] != (3,) or angles.ndim > 2:
        raise ImubenchError(f"expected [yaw, pitch, roll] or an (N, 3) array of them, got shape {angles.shape}")
    half = 0.5 * (np.radians(angles) if degrees else angles)
    cy, cp, cr = np.cos(half[..., 0]), np.cos(half[..., 1]), np.cos(half[..., 2])
    sy, sp, sr = np.sin(half[..., 0]), np.sin(half[..., 1]), np.sin(half[..., 2])
    # qz(yaw) qy(pitch) qx(roll) multiplied out: scipy's from_euler("ZYX") to the bit here (a test holds them within an ulp),
    # without importing scipy.spatial (0.3 s) for it
    return np.stack([cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr, cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr], axis=-1)


@_in_blocks
def to_euler_zyx(q_ab: ArrayLike, *, degrees: bool = False) -> FloatArray:
    """Intrinsic ZYX Euler angles ``[yaw, pitch, roll]`` of quaternions ``q_ab``.

    Ranges: yaw and roll in [-pi, pi], pitch in [-pi/2, pi/2] (degrees if asked). At
    exactly +-90 deg pitch (gimbal lock) yaw and roll are not separable: the whole
    rotation about the vertical is reported as yaw and roll is set to 0, as scipy does;
    the returned angles still give back the same rotation through :func:`from_euler_zyx`.
    Near the singularity yaw and roll individually become ill-conditioned, so Euler
    errors there are large even when the rotation error is small.
    """
    # scipy's as_euler (Bernardes & Viollet 2022) for this one sequence, in numpy: scipy.spatial takes 0.2 s to
    # import, and every score needs Euler angles (tests hold the two equal, at gimbal lock too)
    q = np.asarray(q_ab, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    a, b, c, d = w - y, x + z, y + w, z - x
    half_sum, half_diff = np.arctan2(b, a), np.arctan2(d, c)
    second = 2.0 * np.arctan2(np.hypot(c, d), np.hypot(a, b))
    at_zero, at_pi = np.abs(second) <= 1e-7, np.abs(second - np.pi) <= 1e-7
    regular = ~(at_zero | at_pi)
    yaw = np.where(regular, half_sum + half_diff, np.where(at_zero, 2.0 * half_sum, 2.0 * half_diff))
    roll = np.where(regular, half_sum - half_diff, 0.0)  # at gimbal lock the whole turn about the vertical is yaw
    out = (np.stack([yaw, second - np.pi / 2, roll], axis=-1) + np.pi) % (2 * np.pi) - np.pi
    return np.degrees(out) if degrees else out


def from_matrix(r_ab: ArrayLike) -> FloatArray:
    """Quaternions ``q_ab`` of rotation matrices ``R_ab`` (``v_a = R_ab v_b``), shape (..., 3, 3).

    scipy's ``Rotation.from_matrix`` in numpy (tests hold the two equal): a matrix whose rows are not
    orthonormal to 1e-12 is replaced by the nearest rotation (``U V^T`` of its SVD), then Shepperd's
    method picks the largest of the four quaternion components to divide by, robust for every angle
    including 180 deg (unlike the paper's eq. 3, which divides by ``4 q0``). A matrix with a determinant
    of 0 or less (a reflection) is an error. The result has ``w >= 0``.
    """
    m = np.asarray(r_ab, dtype=float)
    if m.shape[-2:] != (3, 3):
        raise ImubenchError(f"expected rotation matrices of shape (..., 3, 3), got {m.shape}")
    flat = m.reshape(-1, 3, 3)
    det = np.linalg.det(flat)
    if not (det > 0).all():
        k = int(np.argmax(~(det > 0)))
        raise ImubenchError(f"expected a rotation matrix, got determinant {det[k]:.6g} (a reflection or a null frame) at matrix {k}")
    return _quaternions_of(flat).reshape(m.shape[:-2] + (4,))


@_in_blocks(item_ndim=2)
def _quaternions_of(flat: FloatArray) -> FloatArray:
    """:func:`from_matrix` of (N, 3, 3) proper matrices."""
    flat = flat.copy()  # the nearest rotations replace the matrices that are not orthonormal
    gram = flat @ flat.transpose(0, 2, 1)
    orthogonal = np.isclose(gram, np.eye(3), rtol=1e-5, atol=1e-12).all(axis=(1, 2))
    if not orthogonal.all():
        u, _, vt = np.linalg.svd(flat[~orthogonal])
        flat[~orthogonal] = u @ vt
    trace = flat[:, 0, 0] + flat[:, 1, 1] + flat[:, 2, 2]
    choice = np.argmax(np.stack([flat[:, 0, 0], flat[:, 1, 1], flat[:, 2, 2], trace], axis=-1), axis=-1)
    r = flat
    cases = (  # [x, y, z, w] dividing by x, y, z or w
        (1 - trace + 2 * r[:, 0, 0], r[:, 1, 0] + r[:, 0, 1], r[:, 2, 0] + r[:, 0, 2], r[:, 2, 1] - r[:, 1, 2]),
        (r[:, 1, 0] + r[:, 0, 1], 1 - trace + 2 * r[:, 1, 1], r[:, 2, 1] + r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0]),
        (r[:, 2, 0] + r[:, 0, 2], r[:, 2, 1] + r[:, 1, 2], 1 - trace + 2 * r[:, 2, 2], r[:, 1, 0] - r[:, 0, 1]),
        (r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1], 1 + trace),
    )
    xyzw = np.empty((len(flat), 4))
    for c, values in enumerate(cases):
        rows = choice == c
        for j in range(4):
            xyzw[rows, j] = values[j][rows]
    xyzw /= np.linalg.norm(xyzw, axis=1, keepdims=True)
    q = xyzw[:, [3, 0, 1, 2]]
    return np.where(q[:, :1] < 0.0, -q, q)


def to_matrix(q_ab: ArrayLike) -> FloatArray:
    """Rotation matrices ``R_ab`` of quaternions ``q_ab`` (normalised first, as scipy does; tests compare the two)."""
    q = np.asarray(q_ab, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - z * w)
    out[..., 0, 2] = 2 * (x * z + y * w)
    out[..., 1, 0] = 2 * (x * y + z * w)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - x * w)
    out[..., 2, 0] = 2 * (x * z - y * w)
    out[..., 2, 1] = 2 * (y * z + x * w)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def from_rotvec(rotvec: ArrayLike) -> FloatArray:
    """Quaternions from rotation vectors (axis times angle, radians); ``w >= 0`` for angles up to pi.

    ``[cos(a/2), sin(a/2) v / a]``, with scipy's series below 1e-3 rad: scipy's ``Rotation.from_rotvec``
    to rounding (tests compare the two), without building a ``Rotation`` (this runs in every SLERP)."""
    v = np.asarray(rotvec, dtype=float)
    a = np.sqrt(np.einsum("...i,...i->...", v, v))
    small = a <= 1e-3
    a2 = a * a
    safe = np.where(small, 1.0, a)
    scale = np.where(small, 0.5 - a2 / 48.0 + a2 * a2 / 3840.0, np.sin(0.5 * safe) / safe)
    out = np.empty(v.shape[:-1] + (4,))
    out[..., 0] = np.cos(0.5 * a)
    out[..., 1:] = v * scale[..., None]
    return out


@_in_blocks
def rotvec_between(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The smallest rotation that takes the unit vector ``a`` onto the unit vector ``b`` (both in one frame), as a
    rotation vector (radians) in that frame: about ``a x b``; zero where they are parallel."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    axis = np.cross(a, b)
    sin = float(np.linalg.norm(axis))
    return axis / sin * np.arctan2(sin, float(np.dot(a, b))) if sin > 1e-15 else np.zeros(3)


def to_rotvec(q: ArrayLike) -> FloatArray:
    """Rotation vectors (axis times angle in [0, pi], radians) of unit quaternions.

    ``2 atan2(|v|, |w|)`` along ``sign(w) v``: exact for every angle, including 0 and pi,
    and several times faster than going through scipy's ``Rotation`` (tests compare the two).
    """
    arr = normalized(q)
    v = arr[..., 1:] * np.where(arr[..., :1] < 0.0, -1.0, 1.0)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    w = np.abs(arr[..., :1])
    scale = np.where(n > 1e-12, 2.0 * np.arctan2(n, w) / np.maximum(n, 1e-300), 2.0 / np.maximum(w, 1e-300))
    return v * scale


def angular_rate(t_s: ArrayLike, q_ab: ArrayLike, *, frame: str = "child") -> FloatArray:
    """Angular rate in rad/s of an attitude series ``q_ab(t)``.

    Central differences: the rate at sample k is the rotation vector of
    ``q_ab[k-1]* q_ab[k+1]`` over ``t[k+1] - t[k-1]``, so there is no half-sample delay
    (a backward difference would lag by half a sample). The first and last samples use
    one-sided differences. Irregular timestamps are allowed.

    Args:
        t_s: strictly increasing timestamps, seconds, shape (T,), T >= 2.
        q_ab: attitude quaternions, shape (T, 4).
        frame: ``"child"`` for the rate in frame b (what a gyro strapped to b measures)
            or ``"parent"`` for the same rate expressed in frame a.

    Returns:
        Angular rates, shape (T, 3).
    """
    t = np.asarray(t_s, dtype=float)
    q = continuous(np.asarray(q_ab, dtype=float))
    if len(t) < 2 or len(q) != len(t):
        raise ImubenchError(f"angular_rate needs at least 2 samples with one timestamp each, got {len(t)} and {len(q)}")
    if frame not in ("child", "parent"):
        raise ImubenchError(f"frame must be 'child' or 'parent', got {frame!r}")
    lo = np.concatenate([[0], np.arange(len(t) - 2), [len(t) - 2]])
    hi = np.concatenate([[1], np.arange(2, len(t)), [len(t) - 1]])
    delta = multiply(conjugate(q[lo]), q[hi])  # rotation from lo to hi, in child coordinates
    w_child = to_rotvec(delta) / (t[hi] - t[lo])[:, None]
    if frame == "child":
        return w_child
    return rotate(q, w_child)
