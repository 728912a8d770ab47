"""Herdable objects: the Strombom et al. (2014) shepherding model, vectorised over the flock.

Strombom, D. et al. (2014) "Solving the shepherding problem: heuristics for herding autonomous,
interacting agents", J. R. Soc. Interface 11: 20140719.

Each agent ``i`` is *alarmed* when any robot is within ``detection_radius`` r_s. An alarmed agent
moves ``speed * dt`` along the unit vector of

    H' = h H + c C + rho_a R_a + rho_s R_s + e eps

where ``H`` is its previous heading, ``C`` the unit vector to the centre of mass of its
``n_neighbors`` nearest other agents, ``R_a`` the normalised sum of unit vectors away from agents
within ``interaction_radius`` r_a, ``R_s`` the normalised sum of unit vectors away from every robot
within r_s and ``eps`` a random unit vector. An unalarmed agent only steps away from agents within
r_a (at ``speed``) and, with probability ``1 - (1 - graze_probability) ** (dt / 0.1)`` per tick,
takes a grazing step at ``graze_speed`` in a random direction; otherwise it stands still.

Forbidden regions (``avoid_forbidden``, on by default): an agent closer than ``forbidden_radius``
to a forbidden region adds ``rho_f R_f`` to H' (``repulsion_forbidden``; R_f the unit vector away
from the region's nearest boundary point; an unalarmed agent steps at ``speed`` along
rho_a R_a + rho_f R_f), and the part of its move that points into the region is dropped, so the
flock slides around a pond rather than wading through; a move that would still end inside a
forbidden region is cancelled. Agents farther than ``forbidden_radius`` from every forbidden region
move exactly as without the option.

Internally 2D vectors are complex numbers (x + iy): one numpy operation per vector operation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from ..world.model import HerdingParams, Region
from .keep_out import KeepOut

_EPS = 1e-12
_MIN_D = 1e-3
"""Distances are floored at this (m) when weighting, so a coincident pair adds (almost) nothing."""
_DENSE_MAX = 128
"""Flocks up to this size use the full distance matrix; larger ones a k-d tree."""


def unit_rows(v: np.ndarray) -> np.ndarray:
    """Each row of ``v`` scaled to length 1; zero rows stay zero.

    Args:
        v: (K, 2) vectors (any unit).

    Returns:
        (K, 2) unit vectors (dimensionless), or zeros where the row had zero length.

    Example:
        directions = unit_rows(goals - positions)
    """
    n = np.hypot(v[:, 0], v[:, 1])
    n[n <= _EPS] = np.inf
    return v / n[:, None]


def _unit(z: np.ndarray) -> np.ndarray:
    """Complex vectors scaled to modulus 1; zeros stay zero."""
    n = np.abs(z)
    n[n <= _EPS] = np.inf
    return z / n


def _as_complex(points: np.ndarray) -> np.ndarray:
    """(K, 2) float points as (K,) complex x + iy (a view when possible)."""
    return np.ascontiguousarray(points, dtype=np.float64).view(np.complex128)[:, 0]


def _away(
    z: np.ndarray, sources: np.ndarray, diff: np.ndarray, d: np.ndarray, within: np.ndarray
) -> np.ndarray:
    """Unit vector of the sum of unit vectors from the ``within`` sources to each point.

    ``z`` (P,) complex points, ``sources`` (S, 2) float, ``diff`` (P, S) complex z_i - s_j,
    ``d`` (P, S) its modulus (overwritten).
    """
    np.maximum(d, _MIN_D, out=d)
    w = np.divide(within, d, out=d)  # 1/|z_i - s_j| where within, else 0
    # sum_j w_ij (z_i - s_j) = z_i * sum_j w_ij - (W @ S)_i
    return _unit(z * w.sum(axis=1) - _as_complex(w @ sources))


class Herd:
    """State and update rule of a flock of herdable agents (Strombom et al. 2014).

    Args:
        params: Model parameters (``world.herding``).
        count: Number of agents M.
        n_robots: Number of robots N (sizes the work buffers).
        dt: Time step in seconds.
        rng: Random generator; the only source of randomness of the flock.
        forbidden: Forbidden regions the agents keep out of (``world.forbidden_regions``); ignored
            when ``params.avoid_forbidden`` is off.

    Example:
        herd = Herd(world.herding, 50, len(world.robots), world.dt, np.random.default_rng(0))
    """

    def __init__(
        self,
        params: HerdingParams,
        count: int,
        n_robots: int,
        dt: float,
        rng: np.random.Generator,
        forbidden: Sequence[Region] = (),
    ) -> None:
        self.params = params
        self.keep_out = KeepOut(forbidden if params.avoid_forbidden else ())
        """The forbidden regions the agents avoid (none when ``avoid_forbidden`` is off)."""
        self.dt = float(dt)
        self.rng = rng
        self._h = np.zeros(count, dtype=np.complex128)
        self.alarmed = np.zeros(count, dtype=bool)
        """(M,) True for agents that had a robot within r_s at the last step."""
        self.graze_chance = 1.0 - (1.0 - params.graze_probability) ** (self.dt / 0.1)
        """Probability that an unalarmed agent grazes during one tick."""
        self._buf_diff = np.empty((count, n_robots), dtype=np.complex128)
        self._buf_d = np.empty((count, n_robots))

    @property
    def heading(self) -> np.ndarray:
        """(M, 2) heading memory H: unit direction of each agent's last move (zeros at start)."""
        return self._h.view(np.float64).reshape(-1, 2).copy()

    def _robot_repulsion(self, z: np.ndarray, robots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Alarm flags (M,) and the unit vectors R_s away from robots within r_s (M,) complex."""
        zr = _as_complex(robots)
        diff = np.subtract(z[:, None], zr[None, :], out=self._buf_diff)
        d = np.abs(diff, out=self._buf_d)
        within = d < self.params.detection_radius
        alarmed = within.any(axis=1)
        if not alarmed.any():
            return alarmed, np.zeros_like(z)
        return alarmed, _away(z, robots, diff, d, within)

    def _neighbours_dense(
        self, z: np.ndarray, agents: np.ndarray, who: np.ndarray | slice, n_who: int
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """R_a (M,) and C for the agents ``who`` (W,), complex, from the full distance matrix."""
        diff = z[:, None] - z[None, :]
        d = np.abs(diff)
        np.fill_diagonal(d, np.inf)  # an agent is not its own neighbour
        within = d < self.params.interaction_radius
        ra = _away(z, agents, diff, d.copy(), within) if within.any() else np.zeros_like(z)
        if n_who == 0:
            return ra, None
        m = len(z)
        if m < 2:
            return ra, np.zeros(n_who, dtype=np.complex128)
        k = min(self.params.n_neighbors, m - 1)
        idx = np.argpartition(d[who], k - 1, axis=1)[:, :k]
        centre = z[idx].sum(axis=1)
        centre *= 1.0 / k
        centre -= z[who]
        return ra, _unit(centre)

    def _neighbours_tree(
        self, z: np.ndarray, agents: np.ndarray, who: np.ndarray | slice, n_who: int
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """R_a (M,) and C for the agents ``who`` (W,), complex, with a k-d tree."""
        m = len(z)
        tree = cKDTree(agents, balanced_tree=False, compact_nodes=False)
        pairs = tree.query_pairs(self.params.interaction_radius, output_type="ndarray")
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            u = _unit(z[i] - z[j])  # coincident agents: zero
            rx = np.bincount(i, u.real, m) - np.bincount(j, u.real, m)
            ry = np.bincount(i, u.imag, m) - np.bincount(j, u.imag, m)
            ra = _unit(rx + 1j * ry)
        else:
            ra = np.zeros_like(z)
        if n_who == 0:
            return ra, None
        k = min(self.params.n_neighbors, m - 1) + 1  # self included
        _, idx = tree.query(agents[who], k=k)
        zw = z[who]
        return ra, _unit((z[idx].sum(axis=1) - zw) / (k - 1) - zw)

    def step(self, agents: np.ndarray, robots: np.ndarray) -> np.ndarray:
        """New agent positions after one tick (before collisions); updates ``heading``.

        Args:
            agents: (M, 2) agent positions in metres at the start of the tick.
            robots: (N, 2) robot positions in metres at the start of the tick.

        Returns:
            (M, 2) new agent positions in metres (a new array).

        Example:
            new_positions = herd.step(object_positions, robot_positions)
        """
        p = self.params
        m = len(agents)
        if m == 0:
            return np.array(agents, dtype=np.float64)
        agents = np.ascontiguousarray(agents, dtype=np.float64)
        z = _as_complex(agents)
        rnd = self.rng.random((3, m))
        if len(robots):
            alarmed, rs = self._robot_repulsion(z, robots)
        else:
            alarmed, rs = np.zeros(m, dtype=bool), np.zeros_like(z)
        self.alarmed = alarmed
        n_who = int(np.count_nonzero(alarmed))
        who: np.ndarray | slice = slice(None) if n_who == m else np.flatnonzero(alarmed)
        if m <= _DENSE_MAX:
            ra, centre = self._neighbours_dense(z, agents, who, n_who)
        else:
            ra, centre = self._neighbours_tree(z, agents, who, n_who)
        step = p.speed * self.dt
        near = self.keep_out.near(z, p.forbidden_radius) if self.keep_out else []
        rf = self._away_from_forbidden(z, near) if near else None
        if centre is not None:
            h_new = np.exp((2j * math.pi) * rnd[0, who])
            h_new *= p.noise
            h_new += p.inertia * self._h[who]
            h_new += p.attraction * centre
            h_new += p.repulsion_agents * ra[who]
            h_new += p.repulsion_robots * rs[who]
            if rf is not None:
                h_new += p.repulsion_forbidden * rf[who]
            h_new = _unit(h_new)
        if n_who == m:
            self._h = h_new  # every agent moved along its new heading
            move = h_new * step
        else:
            calm = ra
            if rf is not None:  # unalarmed agents near a forbidden region also step away from it
                calm = ra.copy()
                by_region = ~alarmed & (rf != 0)
                calm[by_region] = _unit(
                    p.repulsion_agents * ra[by_region] + p.repulsion_forbidden * rf[by_region]
                )
            move = calm * step  # unalarmed agents only step away from close neighbours
            if n_who:
                move[who] = h_new * step
            graze = ~alarmed & (rnd[1] < self.graze_chance)
            if graze.any():
                move[graze] += (p.graze_speed * self.dt) * np.exp(2j * math.pi * rnd[2, graze])
            if rf is None:
                self._set_heading(move)
        if rf is not None:
            move = self._keep_out(z, move, near)
            self._set_heading(move)
        return (z + move).view(np.float64).reshape(m, 2)

    def _set_heading(self, move: np.ndarray) -> None:
        """Heading memory H: the direction of each agent's move, unchanged where it did not move."""
        length = np.abs(move)
        moved = length > 0.0
        self._h = np.where(moved, move / np.where(moved, length, 1.0), self._h)

    @staticmethod
    def _away_from_forbidden(
        z: np.ndarray, near: list[tuple[np.ndarray, np.ndarray]]
    ) -> np.ndarray:
        """R_f (M,) complex: unit vector away from the forbidden regions near each agent (else 0)."""
        rf = np.zeros_like(z)
        for idx, out in near:
            np.add.at(rf, idx, out)
        return _unit(rf)

    def _keep_out(
        self, z: np.ndarray, move: np.ndarray, near: list[tuple[np.ndarray, np.ndarray]]
    ) -> np.ndarray:
        """``move`` without its parts that point into a near forbidden region; moves that would
        still end inside one (from outside) are cancelled."""
        move = move.copy()
        for idx, out in near:
            inward = (move[idx] * np.conj(out)).real
            into = inward < 0.0
            if into.any():
                move[idx[into]] -= inward[into] * out[into]
        ends_in = self.keep_out.inside(z + move) & ~self.keep_out.inside(z)
        move[ends_in] = 0.0
        return move
