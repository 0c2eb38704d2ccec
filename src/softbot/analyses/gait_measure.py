"""A walking run's saved states read into a ``Gait`` (speeds, steps, flights, regime, energy
balance) and held against the walk's envelopes: the drive, the stance, the time step, small deflection."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from softbot import validity
from softbot.analyses import gait_stats as gs
from softbot.analyses import walking as wk
from softbot.analyses.frame_envelope import walk_values
from softbot.analyses.gait_results import Gait
from softbot.analyses.gait_steps import SAVES, contact_frequencies
from softbot.analyses.gait_system import Prepared
from softbot.results import Flag
from softbot.units import G


def _gait(p: Prepared, f: float, a: float, out: Any, solver: wk.MoreauJean, n_meas: int, trajectories: bool) -> Gait:
    s1, s2, part, hist, e1, e2 = out
    r = p.robot
    T = 1.0 / f
    q = np.asarray(hist[0])  # (n_full * SAVES, n): the last measured cycles, whole state
    q1 = np.asarray(s1.q)[None]
    foot_x = np.concatenate([q1 @ p.Wt.T, np.asarray(part[0]), q @ p.Wt.T])  # displacements, every save
    com_x = np.concatenate([q1 @ p.com[0], np.asarray(part[1])[:, 0], q @ p.com[0]])
    speed = float(com_x[-1] - com_x[0]) / (n_meas * T)
    per_cycle = np.diff(com_x[::SAVES]) / T  # each measured cycle's mean speed
    st = gs.cycle_stats(per_cycle, f)
    d = np.diff(foot_x, axis=0)
    pos = np.sum(np.maximum(d, 0.0), axis=0) / n_meas
    neg = np.sum(np.maximum(-d, 0.0), axis=0) / n_meas
    mean = (foot_x[-1] - foot_x[0]) / n_meas
    steady = st.cycle_sensitivity <= gs.TOL
    steps = int(s2.steps - s1.steps)
    air = (np.asarray(s2.airborne_steps) - np.asarray(s1.airborne_steps)) / steps
    slip = (np.asarray(s2.slip_steps) - np.asarray(s1.slip_steps)) / steps
    body_air = float(s2.body_airborne_steps - s1.body_airborne_steps) / steps
    longest = float(s2.longest_body_flight) / solver.steps_per_cycle
    # a ballistic flight of duration t rises g t^2 / 8: "jumping" is a hop a person would see
    flight_height = G * (longest * T) ** 2 / 8.0
    jumping = flight_height >= r.jump_height
    contact_time = np.maximum(1.0 - air, 1e-12)
    if jumping:
        regime = "jumping"
    elif np.any(air > 0.01):
        regime = "hopping"
    elif np.all(slip < 1e-9) and abs(speed) < 1e-9:
        regime = "stuck"
    elif np.all(slip / contact_time > 0.95):
        regime = "sliding"
    else:
        regime = "stick-slip"
    work = float(s2.drive_work - s1.drive_work)
    losses = float((s2.damping_loss - s1.damping_loss) + (s2.friction_loss - s1.friction_loss)
                   + (s2.impact_loss - s1.impact_loss) - (s2.projection_energy - s1.projection_energy))
    de = float(e2 - e1)
    e_res = (de - work + losses) / work if abs(work) > 0 else 0.0
    q_meas = np.concatenate([q1, q]) if len(q) == n_meas * SAVES else q
    flags = list(_flags(p, f, a, solver, q_meas))
    nc = gs.not_converged(st.cycle_sensitivity, math.nan, n_meas)
    if nc is not None:
        flags.append(nc)
    traj = None
    if trajectories:  # the last FULL_CYCLES measured cycles, every save
        t = float(s2.t) - np.arange(len(q) - 1, -1, -1) * T / SAVES
        traj = {
            "t": t, "body_x": q @ p.com[0], "body_y": q @ p.com[1], "foot_x": p.xt0 + q @ p.Wt.T,
            "foot_y": p.gap0 + q @ p.Wn.T, "in_contact": np.asarray(hist[1]), "q": q,
        }
    return Gait(
        frequency_hz=float(f), amplitude=float(a), amplitude_unit=r.amplitude_unit, speed=speed,
        speed_spread=st.spread,
        step_positive=pos, step_negative=neg, step_mean=mean, flight_fraction=air,
        body_flight_fraction=body_air, longest_body_flight=longest, flight_height=flight_height,
        jumping=bool(jumping), regime=regime,
        slip_fraction=slip, energy_residual=float(e_res), steady=bool(steady),
        contact_residual=float(s2.residual), steps_per_cycle=solver.steps_per_cycle, n_modes=p.reduced.n,
        flags=tuple(flags), trajectories=traj, measured_cycles=n_meas, speed_sem=st.sem,
        transient_cycles=int(s1.steps) // solver.steps_per_cycle,
        cycle_sensitivity=st.cycle_sensitivity, cycle_speeds=per_cycle,
    )


def _flags(p: Prepared, f: float, a: float, solver: wk.MoreauJean, q: np.ndarray) -> list[Flag]:
    """The walk held against its envelopes (data/validity/piezo.toml, frame.toml), and the stance;
    ``q`` the measured states (``deflection``: the stance's sag and the elastic stroke against small
    deflection, checked in the one frame check with the time step's bounds)."""
    out: list[Flag] = []
    patch = p.robot.patch
    if patch is not None:
        out += validity.PIEZO.check({
            "piezo_voltage": abs(a), "piezo_field": validity.piezo_field(a, patch["thickness"]),
            "coercive_field": patch["coercive_field"],
        })
    if not p.hold_ok:
        out.append(Flag("stance_slips", math.nan, math.nan,
                        "under its own weight a foot needs more than its static friction to hold: the stance "
                        "starts where it has slid, once, to its friction limit (a settling slide, after which "
                        "friction holds it; the walk starts from there)"))
    values: dict[str, float] = deflection(p, q)
    if p.reduced.full_omega.size:
        values["mode_step"] = float(validity.step_ratio(np.max(p.reduced.full_omega), f, solver.steps_per_cycle))
        values["drive_over_modes"] = float(2.0 * np.pi * f / np.max(p.reduced.full_omega))
    w_c = contact_frequencies(p)
    if w_c.size:
        values["contact_step"] = float(validity.step_ratio(np.max(w_c), f, solver.steps_per_cycle))
    return out + list(validity.FRAME.check(values))


def deflection(p: Prepared, q: np.ndarray) -> dict[str, float]:
    """``deflection_ratio`` (largest elastic nodal translation over the thinnest beam's depth) and
    ``rotation`` (largest cross-section rotation, rigid pitch included) of a walk whose measured
    states are ``q`` (``(n_t, n)``, e.g. a gait's ``trajectories["q"]``), the stance ``p.q0`` it starts
    from included: the quantities of frame.toml's ``deflection_not_small`` and ``rotation_not_small``,
    of the motion the walk simulated. Rigid travel does not count (softbot.analyses.frame_envelope.
    elastic_motion gives the split and its reasoning). The states are the saved ones, 50 per drive
    cycle: the peak of the drive harmonic is caught to 1 - cos(pi/50) = 0.2 %."""
    return walk_values(p.robot.model, p.reduced, np.concatenate([p.q0[None, :], np.atleast_2d(q)]))


def deflection_flags(p: Prepared, q: np.ndarray) -> tuple[Flag, ...]:
    """The walk's small-deflection flags (``deflection``), with the names, limits and reasons of
    ``softbot response``'s (softbot.analyses.frame_envelope.deflection_flags): the stance's sag and
    the elastic stroke over the measured (steady) cycles, against one envelope."""
    return validity.FRAME.check(deflection(p, q))
