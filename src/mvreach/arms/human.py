"""A 7-DOF human-like arm (paper section 3, figure 10): 3 shoulder joints, elbow, forearm, 2 wrist joints.

Convention (the angle definitions of the UE-ADL recordings, ``shared/data/ue-adl``)
---------------------------------------------------------------------------------------
Base frame: origin at the shoulder (glenohumeral) centre, fixed to the trunk, axes as the recordings' lab
frame: **x to the subject's right, y forward, z up**. The same frame is used for both sides.

Zero posture: the recordings' static calibration pose, idealised: the arm straight and horizontal, pointing
forward (+y), thumb up (forearm neutral, palm facing the body midline), wrist straight. Upper arm, forearm
and hand then lie on the +y axis: elbow at ``(0, upper_arm, 0)``, wrist at ``(0, upper_arm + forearm, 0)``,
hand point (fingertip) at ``(0, upper_arm + forearm + hand_length, 0)``.

Joints of the right arm (``side="right"``), each a rotation about an axis of the moving segment (intrinsic
angles), listed with the axis it has in the zero posture and the motion a positive angle makes:

====  ====================================  =====  ==========================================================
q     name                                  axis   positive angle
====  ====================================  =====  ==========================================================
q1    shoulder_horizontal_adduction         +z     hand swings toward the midline (horizontal adduction)
q2    shoulder_flexion                      +x     arm rises (flexion); negative lowers it (extension)
q3    shoulder_external_rotation            +y     humerus turns outward about its long axis (external)
q4    elbow_flexion                         +x     forearm folds up toward the upper arm (flexion)
q5    forearm_supination                    +y     thumb turns outward, palm up (supination)
q6    wrist_flexion                         +z     hand bends toward the palm (flexion)
q7    wrist_radial_deviation                +x     hand bends toward the thumb (radial deviation)
====  ====================================  =====  ==========================================================

The shoulder is thus the intrinsic Z-X'-Y'' Euler sequence ``R = Rz(q1) Rx(q2) Ry(q3)``; the elbow and
forearm add ``Rx(q4) Ry(q5)`` at the elbow, the wrist ``Rz(q6) Rx(q7)`` at the wrist. The left arm
(``side="left"``) is the mirror image in the sagittal plane x = 0: every angle keeps its anatomical meaning,
so the axes of q1, q3, q5 and q6 become -z, -y, -y, -z and ``fk_left(q) = diag(-1, 1, 1) fk_right(q)``.

How this was matched to the recordings: their shoulder columns (horizontal abd-adduction, flexion-extension,
internal-external rotation) are the intrinsic Z-X-Y angles of the upper-arm marker cluster relative to the
acromion cluster, both taken relative to the static pose, with the signs above (reproduced from the raw
markers of ADL001 to a mean 0.2 deg; the signs of q1 and q3 mirrored on the left). The recordings' elbow is the
angle between the forearm and upper-arm long axes; their pronation-supination, wrist flexion and deviation are
rotations about the forearm long axis, the vertical and the lateral axis of the static pose, again positive
as tabled (agreement 1-5 deg). Those angles come from skin-marker clusters relative to a static pose that is
not exactly this idealised one (e.g. the calibration elbow is not fully straight), so they can fall outside
the anatomical limits below and do not reproduce the measured hand positions exactly.

Segment lengths (defaults) are Winter's segment-length ratios of body height H (D. A. Winter, *Biomechanics
and Motor Control of Human Movement*, 4th ed., Wiley 2009, fig. 4.1, after Drillis & Contini 1966): upper arm
0.186 H (shoulder to elbow), forearm 0.146 H (elbow to wrist), hand 0.108 H (wrist to fingertip), for
H = 1.75 m. Use :meth:`HumanArm.from_height` for another height or pass measured lengths.

Joint limits (defaults, :data:`HUMAN_LIMITS_DEG`) are the active ranges of motion of healthy adults from the
American Academy of Orthopaedic Surgeons, *Joint Motion: Method of Measuring and Recording* (1965), converted
to the zero posture above: horizontal adduction 135 deg from the side = 45 deg past straight ahead,
horizontal abduction 45 deg behind the side = 135 deg from straight ahead; flexion 180 deg and extension
60 deg from the hanging arm = +90 / -150 deg from horizontal; internal / external rotation 70 / 90 deg;
elbow flexion 150 deg (plus 10 deg of hyperextension, common in healthy adults); pronation / supination
80 / 80 deg; wrist extension / flexion 70 / 80 deg; ulnar / radial deviation 30 / 20 deg. The limits are
boxes on these Euler-type angles; the law itself ignores them (see :mod:`mvreach.arms.ik`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, choice, positive_scalar
from mvreach.arms.base import check_joint_limits, check_joint_positions
from mvreach.core.threads import share_out

#: Segment-length ratios of body height (Winter 2009, fig. 4.1): upper arm, forearm, hand (to fingertip).
WINTER_LENGTH_RATIOS: tuple[float, float, float] = (0.186, 0.146, 0.108)
#: Body height [m] behind the default segment lengths.
DEFAULT_HEIGHT = 1.75

HUMAN_JOINT_NAMES: tuple[str, ...] = (
    "shoulder_horizontal_adduction",
    "shoulder_flexion",
    "shoulder_external_rotation",
    "elbow_flexion",
    "forearm_supination",
    "wrist_flexion",
    "wrist_radial_deviation",
)

#: Default joint limits [deg], rows in joint order, columns (lower, upper); see the module docstring.
HUMAN_LIMITS_DEG: tuple[tuple[float, float], ...] = (
    (-135.0, 45.0),
    (-150.0, 90.0),
    (-70.0, 90.0),
    (-10.0, 150.0),
    (-80.0, 80.0),
    (-70.0, 80.0),
    (-30.0, 20.0),
)

_X, _Y, _Z = np.eye(3)
_AXES_RIGHT = np.array([_Z, _X, _Y, _X, _Y, _Z, _X])
_MIRROR = np.diag([-1.0, 1.0, 1.0])


def _cross_matrices(axes: FloatArray) -> FloatArray:
    """Skew matrices [w] with [w] v = w x v, for unit ``axes`` (n, 3) -> (n, 3, 3)."""
    x, y, z = axes.T
    zero = np.zeros_like(x)
    return np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=-1).reshape(-1, 3, 3)


@dataclass(frozen=True, eq=False)
class HumanArm:
    """Seven-DOF human-like arm with product-of-exponentials kinematics, vectorised over batches of postures.

    Parameters
    ----------
    upper_arm, forearm, hand_length : float
        Segment lengths [m]: shoulder to elbow, elbow to wrist, and the hand segment, wrist to the hand point
        (fingertip).
        Defaults: Winter's ratios 0.186, 0.146, 0.108 of a body height of 1.75 m.
    side : {"right", "left"}
        Which arm; the left one is the mirror image of the right in the plane x = 0.
    limits : array_like, shape (7, 2), optional
        Joint limits [rad]; default :data:`HUMAN_LIMITS_DEG` converted to radians.

    Attributes
    ----------
    n_joints, joint_names, limits, hand_dim
        The :class:`~mvreach.arms.base.Arm` protocol (7 joints, hand position in 3-D).
    shoulder_joints : tuple of int
        ``(0, 1, 2)``, the shoulder joints of the 7-DOF sigma mapping (paper section 3).
    elbow_joint : int
        ``3``.

    Notes
    -----
    Base frame, zero posture and the sign of every angle: see the module docstring (the UE-ADL recordings'
    convention). Instances compare by identity (``eq=False``), so they can be hashed.

    Examples
    --------
    >>> arm = HumanArm()
    >>> arm.fk(np.zeros(7)).round(4)      # straight ahead, arm length 0.77 m
    array([0.  , 0.77, 0.  ])
    """

    upper_arm: float = WINTER_LENGTH_RATIOS[0] * DEFAULT_HEIGHT
    forearm: float = WINTER_LENGTH_RATIOS[1] * DEFAULT_HEIGHT
    hand_length: float = WINTER_LENGTH_RATIOS[2] * DEFAULT_HEIGHT
    side: str = "right"
    limits: FloatArray = None  # type: ignore[assignment]
    joint_names: tuple[str, ...] = field(init=False, default=HUMAN_JOINT_NAMES)
    n_joints: int = field(init=False, default=7)
    hand_dim: int = field(init=False, default=3)
    shoulder_joints: tuple[int, ...] = field(init=False, default=(0, 1, 2))
    elbow_joint: int = field(init=False, default=3)
    _axes: FloatArray = field(init=False, repr=False, compare=False)
    _points: FloatArray = field(init=False, repr=False, compare=False)
    _hand_point: FloatArray = field(init=False, repr=False, compare=False)
    _skew: FloatArray = field(init=False, repr=False, compare=False)
    _skew_squared: FloatArray = field(init=False, repr=False, compare=False)
    _axis_index: np.ndarray = field(init=False, repr=False, compare=False)
    _axis_sign: FloatArray = field(init=False, repr=False, compare=False)
    _lengths: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lengths = [positive_scalar(name, getattr(self, name)) for name in ("upper_arm", "forearm", "hand_length")]
        side = str(choice("side", self.side, ("right", "left")))  # a numpy str becomes a str
        if self.limits is None:
            limits = np.radians(np.array(HUMAN_LIMITS_DEG))
        else:
            limits = check_joint_limits(self.limits, 7)
        upper_arm, forearm, hand_length = lengths
        axes = _AXES_RIGHT if side == "right" else -_AXES_RIGHT @ _MIRROR  # mirrored axial vectors
        elbow, wrist = upper_arm * _Y, (upper_arm + forearm) * _Y
        points = np.array([np.zeros(3)] * 3 + [elbow] * 2 + [wrist] * 2)
        for name, value in zip(("upper_arm", "forearm", "hand_length", "side"), (*lengths, side), strict=True):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "limits", limits)
        object.__setattr__(self, "_axes", axes)
        object.__setattr__(self, "_skew", _cross_matrices(axes))
        object.__setattr__(self, "_skew_squared", self._skew @ self._skew)
        object.__setattr__(self, "_points", points)
        object.__setattr__(self, "_hand_point", (upper_arm + forearm + hand_length) * _Y)
        object.__setattr__(self, "_axis_index", np.argmax(np.abs(axes), axis=1).astype(np.int64))
        object.__setattr__(self, "_axis_sign", axes[np.arange(7), np.argmax(np.abs(axes), axis=1)].copy())
        object.__setattr__(self, "_lengths", np.array(lengths, dtype=np.float64))

    @classmethod
    def from_height(cls, height: float, side: str = "right", limits: ArrayLike | None = None) -> HumanArm:
        """Arm with Winter's segment-length ratios of body ``height`` [m] (0.186, 0.146, 0.108 H)."""
        h = positive_scalar("height", height)
        ratios = WINTER_LENGTH_RATIOS
        return cls(ratios[0] * h, ratios[1] * h, ratios[2] * h, side=side, limits=limits)  # type: ignore[arg-type]

    @property
    def body_axes(self) -> tuple[str, str, str]:
        """The base-frame axes that point lateral (to the arm's side), forward and up
        (:mod:`mvreach.arms.body_frame`): ``("x", "y", "z")``, ``("-x", "y", "z")`` for a left arm."""
        return ("x", "y", "z") if self.side == "right" else ("-x", "y", "z")

    @property
    def reach(self) -> float:
        """Distance [m] from the shoulder to the hand point with the arm straight (the largest reach)."""
        return float(self.upper_arm + self.forearm + self.hand_length)

    def _chain(self, q: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """World joint axes and points (..., 7, 3), hand rotation (..., 3, 3) and position (..., 3)."""
        q = check_joint_positions(self, "q", q)
        batch = q.shape[:-1]
        # Rodrigues, all joints at once: exp([w] t) = I + sin t [w] + (1 - cos t) [w]^2
        sin, cos = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
        local = np.eye(3) + sin * self._skew + (1.0 - cos) * self._skew_squared  # (..., 7, 3, 3)
        offsets = self._points - np.einsum("...kij,kj->...ki", local, self._points)  # (I - R) p
        # space-frame product of exponentials: joint i moves with the exponentials of joints 1..i-1
        rotations = np.empty((*batch, 8, 3, 3))
        translations = np.empty((*batch, 8, 3))
        rotations[..., 0, :, :] = np.eye(3)
        translations[..., 0, :] = 0.0
        for i in range(7):
            rotations[..., i + 1, :, :] = rotations[..., i, :, :] @ local[..., i, :, :]
            translations[..., i + 1, :] = translations[..., i, :] + np.einsum(
                "...ij,...j->...i", rotations[..., i, :, :], offsets[..., i, :]
            )
        before = rotations[..., :7, :, :]
        axes = np.einsum("...kij,kj->...ki", before, self._axes)
        points = np.einsum("...kij,kj->...ki", before, self._points) + translations[..., :7, :]
        rotation = rotations[..., 7, :, :]
        hand = rotation @ self._hand_point + translations[..., 7, :]
        return axes, points, rotation, hand

    def fk(self, q: ArrayLike) -> FloatArray:
        """Hand point (fingertip) position relative to the shoulder, shape ``(..., 3)`` [m].

        The product of exponentials of :meth:`fk_pose`, compiled, posture by posture (about 0.4 us a posture
        instead of 2.4-3.5 us vectorized), on mvreach's threads for many postures (a batch's hand paths); the
        same numbers as :meth:`fk_pose` to rounding.

        Parameters
        ----------
        q : array_like, shape (..., 7)
            Joint angles [rad] in the order of :attr:`joint_names`.
        """
        angles = as_float_array("q", q)
        if angles.ndim == 0 or angles.shape[-1] != 7:
            check_joint_positions(self, "q", angles)  # raises, with the message of every arm
        flat = np.ascontiguousarray(angles.reshape(-1, 7), dtype=np.float64)
        return self.fk_unchecked(flat).reshape(*angles.shape[:-1], 3)

    def fk_unchecked(self, q: FloatArray) -> FloatArray:
        """:meth:`fk` of postures already checked: ``q`` a C-contiguous float64 array (M, 7) of finite angles
        [rad]; the hand points (M, 3) [m]. For callers that checked the postures (the natural duration of
        :func:`mvreach.reach`), as ``FeedbackLaw.step`` is the law's unchecked call."""
        hand = np.empty((q.shape[0], 3))
        chain = (self._axis_index, self._axis_sign, self._lengths)
        if q.shape[0] > _PARALLEL_POSTURES:
            share_out(_hand_points_of, q.shape[0], True, q, *chain, hand)
        else:  # the calling thread, as share_out would run it, without its dispatch (a controller's two postures)
            _hand_points(q, *chain, hand)
        return hand

    def fk_pose(self, q: ArrayLike) -> FloatArray:
        """Pose of the hand frame, shape ``(..., 4, 4)`` (rotation; position [m]).

        The hand frame is parallel to the base frame in the zero posture and moves with the hand.
        """
        _, _, rotation, hand = self._chain(q)
        pose = np.zeros((*hand.shape[:-1], 4, 4))
        pose[..., :3, :3] = rotation
        pose[..., :3, 3] = hand
        pose[..., 3, 3] = 1.0
        return pose

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Position Jacobian of the hand point, shape ``(..., 3, 7)`` [m/rad], in the base frame."""
        axes, points, _, hand = self._chain(q)
        return np.swapaxes(np.cross(axes, hand[..., None, :] - points), -1, -2)

    def pose_jacobian(self, q: ArrayLike) -> FloatArray:
        """Jacobian of the hand's linear (rows 0-2, [m/rad]) and angular (rows 3-5) velocity, ``(..., 6, 7)``.

        Both are in the base frame, the linear part at the hand point (Pinocchio's ``LOCAL_WORLD_ALIGNED``).
        """
        axes, points, _, hand = self._chain(q)
        linear = np.cross(axes, hand[..., None, :] - points)
        return np.swapaxes(np.concatenate([linear, axes], axis=-1), -1, -2)

    def joint_axes(self, q: ArrayLike) -> FloatArray:
        """Unit rotation axes of the joints in the base frame at posture ``q``, shape ``(..., 7, 3)``.

        Row i is the axis about which a positive ``q[i]`` turns the distal segments (right-hand rule), as used
        by the 7-DOF sigma mapping: rows 0-2 are the shoulder axes, row 3 the elbow axis.
        """
        return self._chain(q)[0]

    def joint_frames(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """A point on each joint axis [m] and the unit axis, both ``(..., 7, 3)`` in the base frame.

        The points are the shoulder centre (joints 0-2), the elbow (3, 4) and the wrist (5, 6); the axes are
        those of :meth:`joint_axes`. This is the interface of :func:`mvreach.sigma.spatial`.

        Compiled, posture by posture (about 5 us for the start and goal of a motion, checks included, instead of
        about 100 us vectorized); the same numbers as :meth:`joint_axes` and the other methods to rounding.
        """
        angles = check_joint_positions(self, "q", q)
        points, axes = self.joint_frames_unchecked(np.ascontiguousarray(angles.reshape(-1, 7), dtype=np.float64))
        shape = (*angles.shape[:-1], 7, 3)
        return points.reshape(shape), axes.reshape(shape)

    def joint_frames_unchecked(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`joint_frames` of postures already checked: ``q`` a C-contiguous float64 array (M, 7) of finite
        angles [rad]; the points and axes (M, 7, 3). For callers that checked the postures (``sigma="auto"`` of
        :func:`mvreach.reach`), as :meth:`fk_unchecked` is :meth:`fk`'s."""
        points, axes = np.empty((q.shape[0], 7, 3)), np.empty((q.shape[0], 7, 3))
        _joint_frames(q, self._axis_index, self._axis_sign, self._lengths, points, axes)
        return points, axes

    def segment_points(self, q: ArrayLike) -> FloatArray:
        """Shoulder, elbow, wrist and hand point positions [m], shape ``(..., 4, 3)`` (for drawing)."""
        _, points, _, hand = self._chain(q)
        return np.stack([points[..., 0, :], points[..., 3, :], points[..., 5, :], hand], axis=-2)

    def upper_arm_direction(self, q: ArrayLike) -> FloatArray:
        """Unit vector from the shoulder to the elbow in the base frame, shape ``(..., 3)``."""
        _, points, _, _ = self._chain(q)
        return points[..., 3, :] / self.upper_arm


#: Postures above which :meth:`HumanArm.fk` shares the work out over threads.
_PARALLEL_POSTURES = 20_000


@nb.njit(cache=True, nogil=True)
def _hand_points_of(first, last, q, axis, sign, lengths, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`_hand_points` of the postures first ... last - 1, without the GIL."""
    _hand_points(q[first:last], axis, sign, lengths, out[first:last])


@nb.njit(cache=True, nogil=True)
def _hand_points(q, axis, sign, lengths, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Hand points (M, 3) of postures q (M, 7), posture by posture, nested from the hand in: in the zero posture
    the segments lie on +y and every joint axis is a signed coordinate axis (``axis`` (7,) its index, ``sign``
    (7,) its sign), so the product of exponentials of :meth:`HumanArm._chain` is
    ``R1 R2 R3 (u e_y + R4 R5 (f e_y + R6 R7 h e_y))`` for the lengths (u, f, h), each ``Ri`` a plane rotation."""
    v = np.empty(3)
    for m in range(q.shape[0]):
        v[0], v[1], v[2] = 0.0, lengths[2], 0.0
        for i in range(6, -1, -1):
            if i == 4:
                v[1] += lengths[1]
            elif i == 2:
                v[1] += lengths[0]
            angle = sign[i] * q[m, i]
            sin, cos = math.sin(angle), math.cos(angle)
            a = (axis[i] + 1) % 3  # the plane (a, b) the rotation about axis[i] turns: x -> (y, z), y -> (z, x), ...
            b = (axis[i] + 2) % 3
            first, second = v[a], v[b]
            v[a] = cos * first - sin * second
            v[b] = sin * first + cos * second
        out[m, 0], out[m, 1], out[m, 2] = v[0], v[1], v[2]


@nb.njit(cache=True, nogil=True)
def _joint_frames(q, axis, sign, lengths, points, axes):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Joint points and unit axes (M, 7, 3) of postures q (M, 7), posture by posture, as :meth:`HumanArm._chain`:
    the world rotation R_i of joint i is the product of the plane rotations of joints 0 ... i - 1 (``axis`` (7,)
    the index of each joint's coordinate axis, ``sign`` (7,) its sign), so its axis is ``sign[i]`` times column
    ``axis[i]`` of R_i; the shoulder joints sit at the origin, the elbow joints at ``u R_3 e_y`` and the wrist
    joints ``f R_5 e_y`` further on, for the lengths (u, f)."""
    rotation = np.empty((3, 3))
    point = np.empty(3)
    for m in range(q.shape[0]):
        rotation[:] = 0.0
        rotation[0, 0] = rotation[1, 1] = rotation[2, 2] = 1.0
        point[:] = 0.0
        for i in range(7):
            if i == 3 or i == 5:  # the elbow, the wrist: one segment (along e_y at the zero posture) further
                length = lengths[0] if i == 3 else lengths[1]
                for k in range(3):
                    point[k] += length * rotation[k, 1]
            for k in range(3):
                points[m, i, k] = point[k]
                axes[m, i, k] = sign[i] * rotation[k, axis[i]]
            angle = sign[i] * q[m, i]
            sin, cos = math.sin(angle), math.cos(angle)
            a = (axis[i] + 1) % 3  # the plane (a, b) the rotation about axis[i] turns: x -> (y, z), y -> (z, x), ...
            b = (axis[i] + 2) % 3
            for k in range(3):  # R <- R exp([sign e_axis] q): columns a and b turn
                first, second = rotation[k, a], rotation[k, b]
                rotation[k, a] = cos * first + sin * second
                rotation[k, b] = cos * second - sin * first
