"""The planar 7-segment, 9-DOF walking model of Nataraj & van den Bogert (2017), "gait2dem".

Sources: ``data/gait2d_parameters.yaml`` (copied from ``shared/data/gait2d_parameters.yaml``:
Winter's 75 kg / 1.80 m subject, the gait2d contact law and passive joint moments) and the
conformance set ``data/walker9_reference_accelerations.npz`` (copied from
``shared/data/walker9_reference_accelerations.npz``: 40 states and inputs of the ORIGINAL
model with its accelerations and ground reactions); the paper is
``shared/papers/nataraj_vandenbogert_2017_lqr_walking.md`` (section 2.1).

Generalized coordinates ``q`` (the original model's, unchanged; ``JOINT_NAMES``):

* ``hip_x``, ``hip_y``: the hip joint in the ground frame, m (x forward, y up, ground at y = 0);
* ``trunk``: ABSOLUTE trunk angle, rad, counter-clockwise (+z) positive, 0 upright;
* ``hip_r, knee_r, ankle_r, hip_l, knee_l, ankle_l``: RELATIVE joint angles, rad, each the
  counter-clockwise rotation of the distal segment relative to the proximal one, so hip + =
  flexion, knee + = hyperextension (flexion is negative), ankle + = dorsiflexion; all 0 standing.

Segment frames have their origin at the proximal joint and y from the distal to the proximal
end, so the knee is at ``(0, -thigh.length)`` in the thigh frame and the ankle at
``(0, -shank.length)`` in the shank frame; centres of mass and foot contact points are given in
these frames (YAML ``segments``, ``contact_points_foot_frame``). The Pinocchio chain is the
coordinates themselves: prismatic x, prismatic y, revolute z (trunk) at the hip, and per leg three
revolute z joints, so Pinocchio's ``q`` IS the model's ``q`` (no coordinate map).

Applied forces, all entering as generalized forces (``Walker9Model.generalized_forces``):

* Contact (``exo_plant.models.contact``) at the 10 points of the original model
  (``CONTACT_POINT_NAMES``): heel and toe of each foot, and the trunk centre of mass, hip, knees
  and ankles, "so that a fallen model does not sink into the ground". Each point force is
  world-frame and enters as ``J_p(q)^T F`` (``J_p`` the point's world-aligned linear Jacobian).
  The law's weak ``-y`` term acts on every point at every height, so all 10 points change the
  accelerations even in flight (leaving out the six non-foot points changes the conformance
  accelerations by up to 5.9 m/s^2 or rad/s^2).
* Passive joint moments (YAML ``passive_joint_moments``, ``passive_joint_moments`` below) on the
  six joints, switchable (``passive=True`` for the plant; the conformance set has none).
* The original 9 inputs (``acceleration_full``): ``Fx, Fy`` world-frame at the TRUNK centre of
  mass (0.3155 m above the hip, on the trunk), a torque on the trunk from the ground (conjugate to
  ``trunk`` alone), and the six joint torques (each acts + on the distal and - on the proximal
  segment, so it is exactly the generalized force of its relative angle).

Model protocol, with one deviation: the model is actuated at the six joints only; trunk and base
are unactuated. So ``nq = 9`` but ``nu = 6``: every ``u`` (``acceleration``, ``rhs``,
``linearize``'s ``B``) holds the six joint torques in ``JOINT_NAMES[3:]`` order, N m, and the hip
force of ``acceleration(..., hip_force_x_n)`` is the original input ``Fx`` (the fore-aft hip
perturbation of the paper's section 2.5 is applied there, as in the original model).
``inverse_dynamics`` returns the 9 generalized forces; ``inverse_dynamics_joint`` splits them into
the six joint torques and the base residual a consistent motion has to make zero.

Conformance (``exo_plant/test/test_model_walker9.py``): with ``passive=False`` the accelerations
match the original model's to 3e-12 relative (max over the 40 states of
``max|err| / max|qdd_ref|``; 5e-12 component-wise) with the YAML taken literally; no deviation
from it was needed. ``R[:, 9:]`` are the original model's ground-reaction outputs, identified
from the data:
``[Fx_r, Fy_r, Mz_r, Fx_l, Fy_l, Mz_l]``, the world-frame force summed over a foot's heel and toe
and its moment about the GROUND ORIGIN (not the ankle; the ankle point's own contact force is not
counted: its weak ``-y`` pull would show as a 0.07 N mismatch); ``ground_reaction`` reproduces
them to 4e-12 relative (5e-8 N or N m absolute on values up to 1e5). The centre of pressure of a
foot on the ground is ``x = Mz / Fy``. One ``rhs`` evaluation costs about 50 us.

Integration: the contact is stiff (about 3.6e4 N/m per loaded point in standing) and its
friction is nearly viscous below ``v0`` (``mu Fy / (2 v0)``, about 9e3 N s/m per loaded
point), so standing has eigenvalues down to -1.14e4 1/s: classical RK4 (stable to
``h |lambda| < 2.785``) needs steps of 0.24 ms or less in stance. Measured at the standing
equilibrium of the tests: RK4 at 1 ms and 0.5 ms diverges, at 0.2 ms and 0.1 ms it holds the
posture to 1e-13 rad over 0.5 s. The original model was integrated implicitly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml

from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.models.contact import ContactLaw, contact_force, contact_partials

GRAVITY_M_S2 = 9.81
NQ = 9
NU = 6

JOINT_NAMES: tuple[str, ...] = (
    "hip_x",
    "hip_y",
    "trunk",
    "hip_r",
    "knee_r",
    "ankle_r",
    "hip_l",
    "knee_l",
    "ankle_l",
)

# The original model's stick-figure order; contact acts on all ten.
CONTACT_POINT_NAMES: tuple[str, ...] = (
    "trunk_com",
    "hip",
    "knee_r",
    "ankle_r",
    "heel_r",
    "toe_r",
    "knee_l",
    "ankle_l",
    "heel_l",
    "toe_l",
)
_TRUNK_COM = 0
_FOOT_POINTS = ((4, 5), (8, 9))  # heel, toe of the right and the left foot

PARAMETERS_RESOURCE = "data/gait2d_parameters.yaml"


@dataclass(frozen=True)
class Segment:
    """One rigid segment in its own frame (origin at the proximal joint, y distal to proximal)."""

    mass_kg: float
    inertia_kg_m2: float
    com_m: tuple[float, float]
    length_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mass_kg", "inertia_kg_m2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "must be finite and > 0")
        if len(self.com_m) != 2 or not all(math.isfinite(c) for c in self.com_m):
            raise ParameterError("com_m", self.com_m, "must be 2 finite coordinates (x, y)")
        if not (math.isfinite(self.length_m) and self.length_m >= 0.0):
            raise ParameterError("length_m", self.length_m, "must be finite and >= 0")


@dataclass(frozen=True)
class PassiveJointMoments:
    """Passive joint-moment constants (YAML ``passive_joint_moments``); ranges (min, max), rad.

    Per joint, ``M = -K1 theta - B thetadot - K2 (theta - max)^2 [theta > max]
    + K2 (theta - min)^2 [theta < min]``: weak stiffness and damping about zero and a quadratic
    stop at each end of the range of motion. The paper quotes 1 N m/rad, 1 N m s/rad and
    1000 N m/rad; the YAML's values (from the original model code) are used.
    """

    k1_n_m_rad: float
    k2_n_m_rad2: float
    b_n_m_s_rad: float
    hip_range_rad: tuple[float, float]
    knee_range_rad: tuple[float, float]
    ankle_range_rad: tuple[float, float]

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name.endswith("_range_rad"):
                if len(value) != 2 or not all(math.isfinite(v) for v in value):
                    raise ParameterError(f.name, value, "must be 2 finite angles (min, max)")
                if not value[0] < value[1]:
                    raise ParameterError(f.name, value, "min must be < max")
            elif not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f.name, value, "must be finite and >= 0")

    def limits_rad(self) -> tuple[FloatArray, FloatArray]:
        """Lower and upper limits of the six joints in ``JOINT_NAMES[3:]`` order."""
        ranges = (self.hip_range_rad, self.knee_range_rad, self.ankle_range_rad) * 2
        lower, upper = np.array(ranges, dtype=float).T
        return lower, upper


def passive_joint_moments(
    theta: FloatArray,
    thetad: FloatArray,
    p: PassiveJointMoments,
    limits: tuple[FloatArray, FloatArray] | None = None,
) -> FloatArray:
    """Passive moments of the six joints (``PassiveJointMoments``' law), N m.

    Args:
        theta: The six relative joint angles, rad (``JOINT_NAMES[3:]``).
        thetad: Their rates, rad/s.
        p: The law's constants.
        limits: ``p.limits_rad()``, passed in by callers on a hot path.

    Returns:
        The six moments, N m, acting like joint torques.
    """
    lower, upper = p.limits_rad() if limits is None else limits
    over = np.maximum(theta - upper, 0.0)
    under = np.minimum(theta - lower, 0.0)
    moments: FloatArray = (
        -p.k1_n_m_rad * theta - p.b_n_m_s_rad * thetad - p.k2_n_m_rad2 * (over**2 - under**2)
    )
    return moments


def passive_joint_stiffness(
    theta: FloatArray, p: PassiveJointMoments, limits: tuple[FloatArray, FloatArray] | None = None
) -> FloatArray:
    """``dM/dtheta`` of ``passive_joint_moments`` (diagonal), N m/rad; ``dM/dthetadot = -B``."""
    lower, upper = p.limits_rad() if limits is None else limits
    over = np.maximum(theta - upper, 0.0)
    under = np.minimum(theta - lower, 0.0)
    return -p.k1_n_m_rad - 2.0 * p.k2_n_m_rad2 * (over - under)


def _section(mapping: Mapping[str, Any], key: str, where: str) -> Any:
    if not isinstance(mapping, Mapping) or key not in mapping:
        raise ParameterError(f"{where}.{key}", None, "missing from the parameter file")
    return mapping[key]


def _number(mapping: Mapping[str, Any], key: str, where: str) -> float:
    # PyYAML reads "5.0e7" (no exponent sign) as a string, so numbers go through float().
    value = _section(mapping, key, where)
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{where}.{key}", value, "must be a number") from None


def _pair(
    mapping: Mapping[str, Any], key: str, where: str, scale: float = 1.0
) -> tuple[float, float]:
    value = _section(mapping, key, where)
    try:
        x, y = (float(v) * scale for v in value)
    except (TypeError, ValueError):
        raise ParameterError(f"{where}.{key}", value, "must be a pair of numbers") from None
    return x, y


@dataclass(frozen=True)
class Walker9Params:
    """Physical parameters of walker9, SI units; ``from_yaml()`` gives the package's YAML."""

    trunk: Segment
    thigh: Segment
    shank: Segment
    foot: Segment
    heel_m: tuple[float, float]
    toe_m: tuple[float, float]
    contact: ContactLaw
    passive: PassiveJointMoments
    gravity_m_s2: float = GRAVITY_M_S2

    def __post_init__(self) -> None:
        for name in ("thigh", "shank"):
            length = getattr(self, name).length_m
            if not length > 0.0:
                raise ParameterError(f"{name}.length_m", length, "must be > 0")
        for name in ("heel_m", "toe_m"):
            point = getattr(self, name)
            if len(point) != 2 or not all(math.isfinite(c) for c in point):
                raise ParameterError(name, point, "must be 2 finite coordinates (x, y)")
        if not (math.isfinite(self.gravity_m_s2) and self.gravity_m_s2 >= 0.0):
            raise ParameterError("gravity_m_s2", self.gravity_m_s2, "must be finite and >= 0")

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> Walker9Params:
        """Parameters from a gait2d YAML file (default: the package's copy, see module docstring).

        Raises:
            ParameterError: a missing entry, a non-number, or a value breaking a rule.
        """
        if path is None:
            text = resources.files("exo_plant").joinpath(PARAMETERS_RESOURCE).read_text()
        else:
            text = Path(path).read_text()
        doc = yaml.safe_load(text)
        segs = _section(doc, "segments", "yaml")

        def segment(name: str, with_length: bool) -> Segment:
            s = _section(segs, name, "segments")
            where = f"segments.{name}"
            return Segment(
                mass_kg=_number(s, "mass", where),
                inertia_kg_m2=_number(s, "inertia", where),
                com_m=_pair(s, "com", where),
                length_m=_number(s, "length", where) if with_length else 0.0,
            )

        points = _section(doc, "contact_points_foot_frame", "yaml")
        law = _section(doc, "contact", "yaml")
        passive = _section(doc, "passive_joint_moments", "yaml")
        rom = _section(passive, "range_of_motion_deg", "passive_joint_moments")
        rom_where = "passive_joint_moments.range_of_motion_deg"
        deg = math.pi / 180.0
        return cls(
            trunk=segment("trunk", False),
            thigh=segment("thigh", True),
            shank=segment("shank", True),
            foot=segment("foot", False),
            heel_m=_pair(points, "heel", "contact_points_foot_frame"),
            toe_m=_pair(points, "toe", "contact_points_foot_frame"),
            contact=ContactLaw(
                stiffness_n_m3=_number(law, "stiffness_k", "contact"),
                damping_s_m=_number(law, "damping_b", "contact"),
                friction_mu=_number(law, "friction_mu", "contact"),
                velocity_v0_m_s=_number(law, "velocity_v0", "contact"),
            ),
            passive=PassiveJointMoments(
                k1_n_m_rad=_number(passive, "K1", "passive_joint_moments"),
                k2_n_m_rad2=_number(passive, "K2", "passive_joint_moments"),
                b_n_m_s_rad=_number(passive, "B", "passive_joint_moments"),
                hip_range_rad=_pair(rom, "hip", rom_where, deg),
                knee_range_rad=_pair(rom, "knee", rom_where, deg),
                ankle_range_rad=_pair(rom, "ankle", rom_where, deg),
            ),
        )

    def scaled(self, mass_scale: float) -> Walker9Params:
        """A copy with every segment's mass AND inertia times ``mass_scale`` (uniform density).

        Raises:
            ParameterError: ``mass_scale`` not finite and > 0.
        """
        if not (math.isfinite(mass_scale) and mass_scale > 0.0):
            raise ParameterError("mass_scale", mass_scale, "must be finite and > 0")

        def scale(s: Segment) -> Segment:
            return replace(
                s, mass_kg=s.mass_kg * mass_scale, inertia_kg_m2=s.inertia_kg_m2 * mass_scale
            )

        return replace(
            self,
            trunk=scale(self.trunk),
            thigh=scale(self.thigh),
            shank=scale(self.shank),
            foot=scale(self.foot),
        )


def _inertia(s: Segment) -> pin.Inertia:
    """Spatial inertia about the joint frame; only the z moment matters in the plane."""
    izz = s.inertia_kg_m2
    return pin.Inertia(s.mass_kg, np.array([s.com_m[0], s.com_m[1], 0.0]), np.diag([izz] * 3))


def _translation(x: float, y: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, 0.0]))


class Walker9Model:
    """gait2dem in Pinocchio; ``u`` = six joint torques (``nu = 6``, ``nq = 9``), see the module.

    Args:
        params: Physical parameters (default ``Walker9Params.from_yaml()``).
        passive: Add the passive joint moments (the plant: yes; the conformance check: no).
        contact: Apply the contact law (off only for tests of the free multibody system).
    """

    name = "walker9"
    joint_names = JOINT_NAMES
    actuated: tuple[int, ...] = (3, 4, 5, 6, 7, 8)  # the six joints; base and trunk are free
    # RK4 needs h <= 0.24 ms at the standing equilibrium (friction near zero slip: -1.14e4 1/s).
    default_substeps = 5
    # The compiled Rosenbrock-W step (walker9_kernel) is stable at 1 ms, but accurate enough for
    # every scenario only at 0.25 ms: the golden runs' RMS errors within 0.7 % of a converged RK4
    # (20 substeps), where RK4 at 5 substeps is within 12.6 %; at 0.5 ms the pushed `step` run
    # takes another branch (docs/models/walker9.md). Eight dynamics evaluations per 1 ms
    # instead of RK4's twenty, compiled: the default; RK4 stays the reference.
    default_substeps_rosenbrock = 4
    default_integrator = "rosenbrock"
    # End of a run, m: the first time the hip is below it the plant stops cleanly. Set below
    # both fall rules so that the scores can report the first time of each: the paper's (hip
    # height off its optimal curve by more than 20 SD, a band whose lower edge is 0.63 to
    # 0.67 m; section 2.5) and the hip below 0.75 m (exo_scoring.walker9).
    fall_height_m = 0.6

    def __init__(
        self, params: Walker9Params | None = None, passive: bool = True, contact: bool = True
    ) -> None:
        self.params = p = params if params is not None else Walker9Params.from_yaml()
        self.passive = passive
        self.contact = contact
        self._limits = p.passive.limits_rad()
        for limit in self._limits:
            limit.setflags(write=False)
        model = pin.Model()
        model.name = "walker9"
        model.gravity = pin.Motion(np.array([0.0, -p.gravity_m_s2, 0.0, 0.0, 0.0, 0.0]))
        identity = pin.SE3.Identity()
        j = model.addJoint(0, pin.JointModelPX(), identity, "hip_x")
        j = model.addJoint(j, pin.JointModelPY(), identity, "hip_y")
        trunk = model.addJoint(j, pin.JointModelRZ(), identity, "trunk")
        model.appendBodyToJoint(trunk, _inertia(p.trunk), identity)
        at: dict[str, tuple[int, pin.SE3]] = {
            "trunk_com": (trunk, _translation(*p.trunk.com_m)),
            "hip": (trunk, identity),
        }
        for side in ("r", "l"):
            hip = model.addJoint(trunk, pin.JointModelRZ(), identity, f"hip_{side}")
            model.appendBodyToJoint(hip, _inertia(p.thigh), identity)
            knee = model.addJoint(
                hip, pin.JointModelRZ(), _translation(0.0, -p.thigh.length_m), f"knee_{side}"
            )
            model.appendBodyToJoint(knee, _inertia(p.shank), identity)
            ankle = model.addJoint(
                knee, pin.JointModelRZ(), _translation(0.0, -p.shank.length_m), f"ankle_{side}"
            )
            model.appendBodyToJoint(ankle, _inertia(p.foot), identity)
            at[f"knee_{side}"] = (knee, identity)
            at[f"ankle_{side}"] = (ankle, identity)
            at[f"heel_{side}"] = (ankle, _translation(*p.heel_m))
            at[f"toe_{side}"] = (ankle, _translation(*p.toe_m))
        self._frames = tuple(
            model.addFrame(pin.Frame(n, at[n][0], 0, at[n][1], pin.FrameType.OP_FRAME))
            for n in CONTACT_POINT_NAMES
        )
        self.pin_model = model
        self._data = model.createData()
        self._joint_ids = tuple(range(1, model.njoints))  # joint id of velocity index i is i + 1
        # Second derivatives of the point positions (linearize): for revolute joints j, k both
        # supporting point i, d2 p_i / dq_j dq_k = -(p_i - c_m) with c_m the origin of the deeper
        # of the two (velocity indices grow along a branch); zero if either is prismatic.
        deeper = np.zeros((len(CONTACT_POINT_NAMES), NQ, NQ), dtype=np.intp)
        mask = np.zeros(deeper.shape, dtype=bool)
        for i, n in enumerate(CONTACT_POINT_NAMES):
            revolute = [
                model.joints[s].idx_v
                for s in model.supports[at[n][0]]
                if s > 0 and model.joints[s].shortname() == "JointModelRZ"
            ]
            for a in revolute:
                for b in revolute:
                    deeper[i, a, b] = max(a, b)
                    mask[i, a, b] = True
        self._hess_deeper = deeper
        self._hess_mask = mask

    @property
    def nq(self) -> int:
        """Nine generalized coordinates (and velocities)."""
        return NQ

    @property
    def nu(self) -> int:
        """Six inputs: the joint torques; the base and the trunk are unactuated."""
        return NU

    @property
    def total_mass_kg(self) -> float:
        """Mass of all seven segments, kg."""
        return float(sum(inertia.mass for inertia in self.pin_model.inertias))

    def with_options(
        self, passive: bool | None = None, contact: bool | None = None
    ) -> Walker9Model:
        """The same walker with the passive moments and/or the contact switched."""
        return Walker9Model(
            self.params,
            self.passive if passive is None else passive,
            self.contact if contact is None else contact,
        )

    # --- kinematics -----------------------------------------------------------------------------

    def _points(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Contact-point positions ``(10, 2)`` and stacked linear Jacobians ``(20, 9)``.

        Rows of the Jacobian are ``x_0, y_0, x_1, y_1, ...`` in ``CONTACT_POINT_NAMES`` order,
        world-aligned (``LOCAL_WORLD_ALIGNED``), so ``J^T F`` is the generalized force of
        world-frame point forces.
        """
        model, data = self.pin_model, self._data
        pin.computeJointJacobians(model, data, q)
        frame, get = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.getFrameJacobian
        jac = np.array([get(model, data, f, frame) for f in self._frames])[:, :2].reshape(-1, NQ)
        # Every point hangs on the trunk joint, whose axis passes through the hip (q0, q1), so
        # the trunk column is ez x (p - hip) = (-(p_y - q1), p_x - q0): the positions come with
        # the Jacobian (reading data.oMf costs more than the rest of this method).
        pos = np.column_stack((q[0] + jac[1::2, 2], q[1] - jac[0::2, 2]))
        return pos, jac

    def contact_point_positions(self, q: FloatArray) -> FloatArray:
        """The 10 points of ``CONTACT_POINT_NAMES`` in the ground frame, ``(10, 2)``, m."""
        return self._points(q)[0]

    def _point_hessians(self, pos: FloatArray) -> FloatArray:
        """``d2 p_i / dq_j dq_k``, shape ``(10, 9, 9, 2)``, at the last ``_points`` call's ``q``."""
        origins = np.array([self._data.oMi[j].translation[:2] for j in self._joint_ids])
        diff = pos[:, np.newaxis, np.newaxis, :] - origins[self._hess_deeper]
        return np.where(self._hess_mask[..., np.newaxis], -diff, 0.0)

    # --- forces ---------------------------------------------------------------------------------

    def _inputs9(self, u: FloatArray, hip_force_x_n: float) -> FloatArray:
        if np.shape(u) != (NU,):
            raise ParameterError(
                "u", np.shape(u), f"walker9 takes the {NU} joint torques {JOINT_NAMES[3:]}"
            )
        inputs = np.zeros(NQ)
        inputs[0] = hip_force_x_n
        inputs[3:] = u
        return inputs

    def _point_forces(
        self, pos: FloatArray, jac: FloatArray, qd: FloatArray, inputs9: FloatArray
    ) -> FloatArray:
        """World forces on the 10 points, ``(20,)`` like ``jac``'s rows: contact plus Fx, Fy."""
        forces = np.zeros(2 * len(CONTACT_POINT_NAMES))
        if self.contact:
            vel = jac @ qd
            fx, fy = contact_force(pos[:, 1], vel[0::2], vel[1::2], self.params.contact)
            forces[0::2] = fx
            forces[1::2] = fy
        forces[2 * _TRUNK_COM] += inputs9[0]
        forces[2 * _TRUNK_COM + 1] += inputs9[1]
        return forces

    def generalized_forces(self, q: FloatArray, qd: FloatArray, inputs9: FloatArray) -> FloatArray:
        """All applied generalized forces but gravity: inputs, contact and (if on) passive.

        Args:
            q: Generalized coordinates (9).
            qd: Generalized velocities (9).
            inputs9: The original inputs ``Fx, Fy`` (N, world, at the trunk centre of mass),
                trunk torque (N m) and the six joint torques (N m).

        Returns:
            The generalized forces conjugate to ``q`` (N for hip_x/hip_y, N m for angles).
        """
        tau = np.zeros(NQ)
        tau[2] = inputs9[2]
        tau[3:] = inputs9[3:]
        if self.passive:
            tau[3:] += passive_joint_moments(q[3:], qd[3:], self.params.passive, self._limits)
        if self.contact or inputs9[0] != 0.0 or inputs9[1] != 0.0:
            pos, jac = self._points(q)
            tau += jac.T @ self._point_forces(pos, jac, qd, inputs9)
        return tau

    def ground_reaction(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """The original model's GRF output ``[Fx_r, Fy_r, Mz_r, Fx_l, Fy_l, Mz_l]`` (N, N m).

        Each foot's heel + toe contact forces, world frame, and their moment about the ground
        origin (``R[:, 9:]`` of the conformance set; centre of pressure ``x = Mz / Fy``). Zero
        when the contact is switched off.
        """
        out = np.zeros(6)
        if not self.contact:
            return out
        pos, jac = self._points(q)
        forces = self._point_forces(pos, jac, qd, np.zeros(NQ)).reshape(-1, 2)
        for side, points in enumerate(_FOOT_POINTS):
            idx = list(points)
            f, r = forces[idx], pos[idx]
            out[3 * side : 3 * side + 2] = f.sum(axis=0)
            out[3 * side + 2] = float(np.sum(r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]))
        return out

    # --- dynamics -------------------------------------------------------------------------------

    def acceleration_full(self, q: FloatArray, qd: FloatArray, inputs9: FloatArray) -> FloatArray:
        """``qdd`` for the original model's 9 inputs (see ``generalized_forces``), by ABA."""
        tau = self.generalized_forces(q, qd, inputs9)
        return np.asarray(pin.aba(self.pin_model, self._data, q, qd, tau)).copy()

    def acceleration(
        self, q: FloatArray, qd: FloatArray, u: FloatArray, hip_force_x_n: float = 0.0
    ) -> FloatArray:
        """``qdd`` (9) for the six joint torques ``u`` and the fore-aft hip force (input Fx)."""
        return self.acceleration_full(q, qd, self._inputs9(u, hip_force_x_n))

    def internal_state(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``[q, qd]``: Pinocchio's coordinates are the model's."""
        return np.concatenate((q, qd))

    def generalized_state(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Split ``[q, qd]``."""
        return x[:NQ].copy(), x[NQ:].copy()

    def rhs(self, u: FloatArray, hip_force_x_n: float) -> Callable[[FloatArray], FloatArray]:
        """``xdot = [qd, qdd]`` with the six torques ``u`` and the hip force held constant."""
        inputs = self._inputs9(u, hip_force_x_n)
        model, data, aba = self.pin_model, self._data, pin.aba
        forces = self.generalized_forces

        def f(x: FloatArray) -> FloatArray:
            q, v = x[:NQ], x[NQ:]
            return np.concatenate((v, aba(model, data, q, v, forces(q, v, inputs))))

        return f

    compiled_integrators: tuple[str, ...] = ("rosenbrock",)
    """The integrators a plant steps in compiled form; ``rk4`` stays on ``rhs`` (Pinocchio), the
    reference the golden RK4 cases were recorded with (``compiled_step("rk4")`` equals it to
    1e-11)."""

    def compiled_step(
        self, integrator: str
    ) -> Callable[[FloatArray, FloatArray, float, float, int], FloatArray]:
        """``step(x, u, hip_force_x_n, h, steps) -> x`` of ``walker9_kernel`` by ``integrator``.

        The same dynamics as ``rhs`` (Kane's closed form, equal to Pinocchio's to 1e-14,
        ``test_walker9_kernel``), compiled; ``rk4`` there is the reference scheme to round-off.
        """
        from functools import partial

        from exo_plant.integrators import INTEGRATORS
        from exo_plant.models import walker9_kernel

        if integrator not in INTEGRATORS:
            raise ParameterError("integrator", integrator, f"must be one of {INTEGRATORS}")
        tables = walker9_kernel.kernel_tables(self.params, self.passive, self.contact)
        return partial(walker9_kernel.step, tables, INTEGRATORS.index(integrator))

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """The 9 generalized forces, beyond contact, passive moments and gravity, giving ``qdd``.

        Entries 3..8 are the joint torques; entries 0..2 (N, N, N m) are what the unactuated base
        would need: zero exactly when ``(q, qd, qdd)`` is reachable by joint torques alone.
        """
        tau = np.asarray(pin.rnea(self.pin_model, self._data, q, qd, qdd)).copy()
        return tau - self.generalized_forces(q, qd, np.zeros(NQ))

    def inverse_dynamics_joint(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``(six joint torques, base residual [N, N, N m])`` of ``inverse_dynamics``."""
        tau = self.inverse_dynamics(q, qd, qdd)
        return tau[3:].copy(), tau[:3].copy()

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """Joint-space inertia (CRBA, symmetrized), 9 x 9."""
        m = pin.crba(self.pin_model, self._data, q)
        return np.asarray(np.triu(m) + np.triu(m, 1).T)

    def linearize(
        self, q: FloatArray, qd: FloatArray, u: FloatArray, hip_force_x_n: float = 0.0
    ) -> tuple[FloatArray, FloatArray]:
        """``A`` (18 x 18) and ``B`` (18 x 6, w.r.t. the six joint torques), contact included.

        Pinocchio's ABA derivatives hold the generalized force ``tau`` constant; ``tau`` here
        depends on the state, so ``A = [[0, I], [f_q + M^-1 tau_q, f_v + M^-1 tau_v]]``. For point
        forces ``F_i(p_i, v_i)`` with ``v_i = J_i qd``: ``tau_v = sum J_i^T F_v J_i`` and
        ``tau_q = sum J_i^T (F_p J_i + F_v dv_i/dq) + sum_d F_id d2 p_id / dq2``, with
        ``dv_i/dq = (d2 p_i / dq2) qd`` and the analytic planar Hessian of ``_point_hessians``;
        the law's partials come from ``contact_partials``. The passive moments add their
        diagonal stiffness and ``-B``.
        """
        inputs = self._inputs9(u, hip_force_x_n)
        pos, jac = self._points(q)
        tau_q = np.zeros((NQ, NQ))
        tau_v = np.zeros((NQ, NQ))
        forces = np.zeros(2 * len(CONTACT_POINT_NAMES))
        if self.contact or hip_force_x_n != 0.0:
            hess = self._point_hessians(pos)
            jx, jy = jac[0::2], jac[1::2]
            if self.contact:
                vel = jac @ qd
                c = contact_partials(pos[:, 1], vel[0::2], vel[1::2], self.params.contact)
                forces[0::2], forces[1::2] = c.fx, c.fy
                dvel = np.einsum("ijkd,k->idj", hess, qd)  # (10, 2, 9): dv_i / dq
                dfx_dq = (
                    c.dfx_dy[:, None] * jy
                    + c.dfx_dxd[:, None] * dvel[:, 0]
                    + c.dfx_dyd[:, None] * dvel[:, 1]
                )
                dfy_dq = c.dfy_dy[:, None] * jy + c.dfy_dyd[:, None] * dvel[:, 1]
                tau_q += jx.T @ dfx_dq + jy.T @ dfy_dq
                dfx_dv = c.dfx_dxd[:, None] * jx + c.dfx_dyd[:, None] * jy
                dfy_dv = c.dfy_dyd[:, None] * jy
                tau_v += jx.T @ dfx_dv + jy.T @ dfy_dv
            forces[2 * _TRUNK_COM] += hip_force_x_n
            tau_q += np.einsum("ijkd,id->jk", hess, forces.reshape(-1, 2))
        if self.passive:
            pp = self.params.passive
            tau_q[3:, 3:] += np.diag(passive_joint_stiffness(q[3:], pp, self._limits))
            tau_v[3:, 3:] -= pp.b_n_m_s_rad * np.eye(NU)
        tau = self.generalized_forces(q, qd, inputs)
        f_q, f_v, m_inv = pin.computeABADerivatives(self.pin_model, self._data, q, qd, tau)
        m_inv = np.triu(m_inv) + np.triu(m_inv, 1).T
        a = np.zeros((2 * NQ, 2 * NQ))
        a[:NQ, NQ:] = np.eye(NQ)
        a[NQ:, :NQ] = f_q + m_inv @ tau_q
        a[NQ:, NQ:] = f_v + m_inv @ tau_v
        b = np.zeros((2 * NQ, NU))
        b[NQ:, :] = m_inv[:, 3:]
        return a, b

    def energy(self, q: FloatArray, qd: FloatArray) -> tuple[float, float]:
        """Kinetic and gravitational potential energy, J (potential zero at ground height).

        The contact law stores no potential energy here (it is not conservative: its damping is
        multiplicative and its weak linear term acts at every height).
        """
        kinetic = pin.computeKineticEnergy(self.pin_model, self._data, q, qd)
        potential = pin.computePotentialEnergy(self.pin_model, self._data, q)
        return float(kinetic), float(potential)
