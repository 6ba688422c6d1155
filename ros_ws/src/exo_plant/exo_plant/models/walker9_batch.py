"""walker9's forward dynamics in closed form, vectorized over a batch of states (numpy only).

The same multibody system as ``Walker9Model`` (whose Pinocchio build is the reference; the two
agree to rounding, ``exo_sim/test/test_walker9_batch.py``), written for many states at once so
that a study (``exo sweep qr``) can integrate tens of walkers in one loop. Planar chain: the hip
point ``o_h = (q0, q1)``; absolute segment angles are sums of the relative coordinates along the
chain (trunk ``q2``; thigh ``q2 + q3``, shank ``+ q4``, foot ``+ q5`` on the right, ``q6 .. q8``
on the left); a point ``p`` carried by a segment with chain ``C`` has the Jacobian column
``e_z x (p - o_j)`` for each angle ``j`` in ``C`` and ``(1, 0)``, ``(0, 1)`` for ``q0``, ``q1``.
Its velocity-product acceleration is ``-sum_s omega_s^2 r_s`` over the segments ``s`` of its path
(``r_s`` the vector the segment spans towards ``p``, ``omega_s`` its absolute rate). Kane's
equations then give ``M qdd = tau - sum_b m_b J_b^T (a_bias_b - g) + J_c^T F_c`` with
``M = sum_b (m_b J_b^T J_b + I_b w_b w_b^T)`` (``w_b`` the 0/1 angular Jacobian of body ``b``).

Forces as the single-state model applies them: the contact law (``contact_force``) at the ten
points of ``CONTACT_POINT_NAMES``, the fore-aft hip force at the trunk's centre of mass, the
passive joint moments (``passive_joint_moments``) and the six joint torques.
"""

from __future__ import annotations

import numpy as np

from exo_core.units import FloatArray
from exo_plant.models.contact import contact_force
from exo_plant.models.walker9 import CONTACT_POINT_NAMES, NQ, Walker9Params, passive_joint_moments

# Bodies: trunk, thigh_r, shank_r, foot_r, thigh_l, shank_l, foot_l.
_N_BODIES = 7


class Walker9Batch:
    """``acceleration(q, qd, u, hip_force)`` for ``B`` states at once, rows of the arrays."""

    def __init__(self, params: Walker9Params, passive: bool = True, contact: bool = True) -> None:
        self.params = p = params
        self.passive = passive
        self.contact = contact
        self._limits = p.passive.limits_rad()
        segs = (p.trunk, p.thigh, p.shank, p.foot, p.thigh, p.shank, p.foot)
        self._mass = np.array([s.mass_kg for s in segs])
        self._mass2 = np.repeat(self._mass, 2)  # per Jacobian row (x, y of each body)
        # Angular Jacobians (constant): the angle coordinates in each body's chain.
        chains = ((2,), (2, 3), (2, 3, 4), (2, 3, 4, 5), (2, 6), (2, 6, 7), (2, 6, 7, 8))
        w = np.zeros((_N_BODIES, NQ))
        for b, chain in enumerate(chains):
            w[b, list(chain)] = 1.0
        inertia = np.array([s.inertia_kg_m2 for s in segs])
        self._m_rot = np.einsum("b,bi,bj->ij", inertia, w, w)
        # Points: 7 centres of mass, then the 10 contact points; the joint whose origin each
        # angle column refers to is given per coordinate (below); mask: which columns apply.
        point_chains = (
            *chains,
            (2,),  # trunk_com
            (),  # hip
            (2, 3),  # knee_r (on the thigh)
            (2, 3, 4),  # ankle_r (on the shank)
            (2, 3, 4, 5),  # heel_r
            (2, 3, 4, 5),  # toe_r
            (2, 6),
            (2, 6, 7),
            (2, 6, 7, 8),
            (2, 6, 7, 8),
        )
        mask = np.zeros((len(point_chains), NQ))
        for i, chain in enumerate(point_chains):
            mask[i, list(chain)] = 1.0
        self._mask = mask
        self._base_columns = np.zeros((len(point_chains), 2, NQ))  # d p / d (q0, q1) = I
        self._base_columns[:, 0, 0] = self._base_columns[:, 1, 1] = 1.0
        # Segment vectors (local offset, segment): the trunk's centre of mass, then per side
        # the thigh's centre of mass, hip -> knee, the shank's centre of mass, knee -> ankle,
        # the foot's centre of mass, ankle -> heel, ankle -> toe. Segments: trunk, then thigh,
        # shank, foot of the right and the left side; their absolute angles are sums of q[2:].
        local = [p.trunk.com_m]
        seg = [0]
        for first in (1, 4):
            local += [
                p.thigh.com_m,
                (0.0, -p.thigh.length_m),
                p.shank.com_m,
                (0.0, -p.shank.length_m),
                p.foot.com_m,
                p.heel_m,
                p.toe_m,
            ]
            seg += [first, first, first + 1, first + 1, first + 2, first + 2, first + 2]
        self._vec_local = np.array(local).T.copy()  # (2, 15)
        self._vec_seg = np.array(seg)
        self._chain = np.zeros((7, 7))  # coordinate q[2 + i] -> segment j
        for j, chain in enumerate(chains):
            for coord in chain:
                self._chain[coord - 2, j] = 1.0
        # Paths (rows: 7 centres of mass, the 10 contact points, the origins of the joints
        # q2 .. q8) as sums of segment vectors.
        paths = [[0]]
        side_paths: list[list[list[int]]] = [[], [], []]
        for off in (1, 8):
            thigh_c, knee, shank_c, ankle, foot_c, heel, toe = range(off, off + 7)
            side_paths[0] += [[thigh_c], [knee, shank_c], [knee, ankle, foot_c]]
            side_paths[1] += [[knee], [knee, ankle], [knee, ankle, heel], [knee, ankle, toe]]
            side_paths[2] += [[], [knee], [knee, ankle]]
        rows = (
            paths
            + side_paths[0]
            + [[0], []]
            + side_paths[1][:4]
            + side_paths[1][4:]
            + [[]]
            + side_paths[2]
        )
        self._paths = np.zeros((len(rows), len(local)))
        for i, path in enumerate(rows):
            self._paths[i, path] = 1.0
        self._gravity = np.array([0.0, -p.gravity_m_s2])

    def _kinematics(
        self, q: FloatArray, qd: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions (B, 17, 2), bias accelerations (B, 17, 2) and joint origins (B, 9, 2).

        Every point is the hip plus a sum of segment vectors (``self._paths``); each vector is a
        local offset turned by its segment's absolute angle, and contributes ``-omega^2`` times
        itself to the bias acceleration.
        """
        theta = q[:, 2:] @ self._chain  # (B, 7) absolute segment angles
        omega = qd[:, 2:] @ self._chain
        cos, sin = np.cos(theta)[:, self._vec_seg], np.sin(theta)[:, self._vec_seg]
        lx, ly = self._vec_local
        vec = np.stack((lx * cos - ly * sin, lx * sin + ly * cos), axis=-1)  # (B, 15, 2)
        hip = q[:, None, :2]
        every = hip + self._paths @ vec  # (B, 24, 2): 17 points, then 7 joint origins
        bias = -(self._paths[:17] @ (omega[:, self._vec_seg, None] ** 2 * vec))
        origins = np.concatenate((np.zeros((q.shape[0], 2, 2)), every[:, 17:]), axis=1)
        return every[:, :17], bias, origins

    def _jacobians(self, positions: FloatArray, origins: FloatArray) -> FloatArray:
        """``J`` (B, P, 2, 9) of every point: ``e_z x (p - o_j)`` on its chain, then the base."""
        jx = (origins[:, None, :, 1] - positions[:, :, None, 1]) * self._mask
        jy = (positions[:, :, None, 0] - origins[:, None, :, 0]) * self._mask
        jac: FloatArray = np.stack((jx, jy), axis=2) + self._base_columns
        return jac

    def acceleration(
        self, q: FloatArray, qd: FloatArray, u: FloatArray, hip_force_x_n: FloatArray
    ) -> FloatArray:
        """``qdd`` (B, 9) for six joint torques per row ``u`` (B, 6) and hip forces (B,)."""
        positions, biases, origins = self._kinematics(q, qd)
        jac = self._jacobians(positions, origins)
        n = q.shape[0]
        jb = jac[:, :_N_BODIES].reshape(n, 2 * _N_BODIES, NQ)
        jc = jac[:, _N_BODIES:].reshape(n, 2 * len(CONTACT_POINT_NAMES), NQ)
        jbt = jb.transpose(0, 2, 1)
        mass = jbt @ (jb * self._mass2[:, None]) + self._m_rot
        weight = ((self._gravity - biases[:, :_N_BODIES]) * self._mass[:, None]).reshape(n, -1)
        tau = (jbt @ weight[..., None])[..., 0]
        tau[:, 3:] += u
        if self.passive:
            tau[:, 3:] += passive_joint_moments(
                q[:, 3:], qd[:, 3:], self.params.passive, self._limits
            )
        forces = np.zeros((n, len(CONTACT_POINT_NAMES), 2))
        if self.contact:
            vel = (jc @ qd[..., None]).reshape(n, -1, 2)
            fx, fy = contact_force(
                positions[:, _N_BODIES:, 1], vel[..., 0], vel[..., 1], self.params.contact
            )
            forces[..., 0], forces[..., 1] = fx, fy
        forces[:, 0, 0] += hip_force_x_n
        tau += (jc.transpose(0, 2, 1) @ forces.reshape(n, -1, 1))[..., 0]
        qdd: FloatArray = np.linalg.solve(mass, tau[..., None])[..., 0]
        return qdd

    def rhs(self, x: FloatArray, u: FloatArray, hip_force_x_n: FloatArray) -> FloatArray:
        """``[qd, qdd]`` rows for states ``x`` (B, 18)."""
        q, qd = x[:, :NQ], x[:, NQ:]
        return np.concatenate((qd, self.acceleration(q, qd, u, hip_force_x_n)), axis=1)
