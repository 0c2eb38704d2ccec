"""An event-driven SciPy reference for stick–slip systems, used to check and time the JAX engine.

Same problem as ``softbot.analyses.stickslip`` (diagonal mass, smooth forces, contacts sliding on
their own coordinate with direction-dependent friction) restricted to prescribed normal forces.
Each contact is in one mode: stick (velocity held at 0), slide forward or slide backward; in each
mode the motion is a smooth ODE integrated by ``scipy.integrate.solve_ivp`` (DOP853), and the mode
switches are located as events: a slide ends where its velocity reaches zero, a stick ends where the
force needed to hold it reaches the static bound. Between events nothing is approximated, so on a
small case it is the exact solution to the ODE tolerance.

Forces here are plain NumPy callables ``force(t, x, v) -> (n,)``, ``normal_force(t, x, v) ->
(n_contacts,)``: the baseline does not pay for JAX dispatch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

NpForce = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class ReferenceResult:
    t: np.ndarray
    x: np.ndarray  # (len(t), n)
    events: int
    method: str = "solve_ivp DOP853, event-located stick/slip switches"


def reference_simulate(
    mass: np.ndarray,
    force: NpForce,
    normal_force: NpForce,
    friction: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    tangent_dof: tuple[int, ...],
    x0: np.ndarray,
    v0: np.ndarray,
    t_eval: np.ndarray,
    rtol: float = 1e-10,
    atol: float = 1e-13,
    max_events: int = 200_000,
    max_step: float | None = None,
) -> ReferenceResult:
    """Integrate over ``t_eval``; ``friction`` = (mu_s_fwd, mu_s_bwd, mu_k_fwd, mu_k_bwd).

    ``max_step`` bounds the solver's step (default: 1/50 of the spacing of ``t_eval``). It matters:
    while everything sticks the state may not change at all, the error control then takes huge
    steps, and an event function that rises and falls within one step would be missed.
    """
    msf, msb, mkf, mkb = (np.broadcast_to(np.asarray(c, float), (len(tangent_dof),)) for c in friction)
    m = np.asarray(mass, float)
    n = len(m)
    td = np.asarray(tangent_dof, int)
    x = np.array(x0, float)
    v = np.array(v0, float)
    t = float(t_eval[0])
    t_end = float(t_eval[-1])

    def decide(t: float, x: np.ndarray, v: np.ndarray, c: int) -> int:
        if v[td[c]] > 0:
            return 1
        if v[td[c]] < 0:
            return -1
        f = force(t, x, v)[td[c]]
        nf = max(normal_force(t, x, v)[c], 0.0)
        if f > msf[c] * nf:
            return 1
        if f < -msb[c] * nf:
            return -1
        return 0

    modes = np.array([decide(t, x, v, c) for c in range(len(td))])
    out_t: list[np.ndarray] = []
    out_x: list[np.ndarray] = []
    events = 0
    pending = np.asarray(t_eval, float)
    if max_step is None:
        max_step = (t_end - t) / (50.0 * max(len(pending) - 1, 1))

    while True:
        mode = modes.copy()

        def rhs(t: float, y: np.ndarray, mode: np.ndarray = mode) -> np.ndarray:
            xx, vv = y[:n], y[n:].copy()
            vv[td[mode == 0]] = 0.0
            f = force(t, xx, vv)
            nf = np.maximum(normal_force(t, xx, vv), 0.0)
            fr = np.where(mode > 0, -mkf * nf, np.where(mode < 0, mkb * nf, -f[td]))
            a = f.copy()
            a[td] += fr
            return np.concatenate([vv, a / m])

        evs: list[tuple[int, str, Any]] = []
        for c in range(len(td)):
            i = int(td[c])
            if mode[c] != 0:
                def ev(t: float, y: np.ndarray, i: int = i) -> float:
                    return y[n + i]

                ev.terminal = True  # type: ignore[attr-defined]
                ev.direction = -float(mode[c])  # type: ignore[attr-defined]
                evs.append((c, "stop", ev))
            else:
                def up(t: float, y: np.ndarray, c: int = c, i: int = i, mode: np.ndarray = mode) -> float:
                    vv = y[n:].copy()
                    vv[td[mode == 0]] = 0.0
                    return force(t, y[:n], vv)[i] - msf[c] * max(normal_force(t, y[:n], vv)[c], 0.0)

                def down(t: float, y: np.ndarray, c: int = c, i: int = i, mode: np.ndarray = mode) -> float:
                    vv = y[n:].copy()
                    vv[td[mode == 0]] = 0.0
                    return force(t, y[:n], vv)[i] + msb[c] * max(normal_force(t, y[:n], vv)[c], 0.0)

                up.terminal = True  # type: ignore[attr-defined]
                up.direction = 1.0  # type: ignore[attr-defined]
                down.terminal = True  # type: ignore[attr-defined]
                down.direction = -1.0  # type: ignore[attr-defined]
                evs.append((c, "slip+", up))
                evs.append((c, "slip-", down))

        seg_eval = pending[(pending >= t) & (pending <= t_end)]
        sol = solve_ivp(
            rhs, (t, t_end), np.concatenate([x, v]), method="DOP853", rtol=rtol, atol=atol, max_step=max_step,
            events=[e for _, _, e in evs] or None, dense_output=True,
        )
        if sol.status < 0:
            raise RuntimeError(f"reference integration failed: {sol.message}")
        t_stop = float(sol.t[-1])
        keep = seg_eval[seg_eval <= t_stop]
        if len(keep):
            out_t.append(keep)
            out_x.append(sol.sol(keep)[:n].T)
        pending = pending[pending > t_stop]
        y = sol.y[:, -1]
        x, v = y[:n].copy(), y[n:].copy()
        v[td[mode == 0]] = 0.0
        if sol.status == 0 or t_stop >= t_end:
            break
        events += 1
        if events > max_events:
            raise RuntimeError(f"reference integration stopped after {max_events} events (chattering)")
        fired = [k for k, ts in enumerate(sol.t_events) if len(ts)]
        for k in fired:
            c, what, _ = evs[k]
            i = int(td[c])
            if what == "stop":
                v[i] = 0.0
                modes[c] = 0
                f = force(t_stop, x, v)[i]
                nf = max(normal_force(t_stop, x, v)[c], 0.0)
                if f > msf[c] * nf:
                    modes[c] = 1
                elif f < -msb[c] * nf:
                    modes[c] = -1
            else:
                modes[c] = 1 if what == "slip+" else -1
        t = t_stop
    return ReferenceResult(t=np.concatenate(out_t), x=np.concatenate(out_x), events=events)
