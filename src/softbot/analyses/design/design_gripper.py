"""Inverse design of a gripper: finger designs, finger count, base placement and the voltage that hold an
object with a required safety factor.

1. **Screen** (batched): every finger (m blocks from the candidate designs) at every base angle is
   solved free and hanging at the ramp's top voltage (``analyses.chain_batch``, gravity along the tilted
   base). A finger whose tip does not swing past the object's face never presses on it and is
   discarded; the others are ranked by a linear estimate of the force they can press with at the top
   voltage, overshoot / compliance (the tip's horizontal compliance J H⁻¹ Jᵀ of the free equilibrium).
   The estimate only orders the candidates; it is never reported as a force.
2. **Verify** (forward): the best-ranked candidates, for each finger count and base gap, are solved by
   the grasp analysis (``analyses.grasp.grasp``: path following to contact, sticking-contact KKT). The
   chosen voltage is the lowest of the ramp where the grasp force reaches safety × F_req; the grasp is
   then solved again on the ramp ending there, and the candidate is kept only if that forward solve
   converged, did not separate and holds with the asked margin. Its margin F_gr / F_req − 1 is reported.

Base gap ``auto`` puts the face at mid-stroke of the free fingertip (``analyses.grasp.auto_base_x``);
given gaps are tried as they are.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot.analyses.block_envelope import block_flags
from softbot.analyses.chain_batch import solve_design_chains
from softbot.analyses.design.design_chain import design_table
from softbot.analyses.grasp import auto_base_x, grasp
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.designs import design
from softbot.models.gripper import Gripper, finger_frame, make_finger, required_force
from softbot.results import Flag, dataset_attrs, header, json_ready

if TYPE_CHECKING:
    import xarray as xr

METHOD = ("batched free-finger screen (linear force estimate), then forward grasp solves "
          "(path following to contact, sticking-contact KKT) at the chosen voltage")


@dataclass(frozen=True)
class GripperDesign:
    ids: tuple[int, ...]
    n_fingers: int
    base_angle: float  # rad
    base_gap: float  # m, between the finger bases
    voltage: float  # V, lowest ramp voltage holding with the margin
    grasp_force: float  # N per finger at ``voltage`` (forward solve)
    required_force: float  # N
    margin: float  # F_gr / F_req − 1
    touch_voltage: float | None
    converged: bool
    flags: tuple[Flag, ...] = ()  # the fingers' block envelope on the forward solve (breakdown, strain, ...)

    def as_dict(self) -> dict[str, Any]:
        return {"ids": list(self.ids), "fingers": self.n_fingers, "base_angle_deg": float(np.degrees(self.base_angle)),
                "base_gap_mm": self.base_gap * 1e3, "voltage_kV": self.voltage / 1e3,
                "grasp_force_N": self.grasp_force, "required_force_N": self.required_force,
                "margin": self.margin,
                "touch_voltage_kV": None if self.touch_voltage is None else self.touch_voltage / 1e3,
                "converged": self.converged, "flags": [f.as_dict() for f in self.flags]}


@dataclass(frozen=True)
class GripperDesignResult:
    object_mass: float
    object_width: float
    friction: float
    safety: float
    designs: tuple[GripperDesign, ...]  # best first: lowest voltage, then largest margin
    screened: int
    verified: int
    rejected: tuple[str, ...]
    seconds: float
    method: str = METHOD
    flags: tuple[Flag, ...] = ()

    @property
    def converged(self) -> bool:
        return bool(self.designs) and all(d.converged for d in self.designs)

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({
            "object_mass_kg": self.object_mass, "object_width_m": self.object_width, "friction": self.friction,
            "safety": self.safety, "designs": [d.as_dict() for d in self.designs], "screened": self.screened,
            "verified": self.verified, "rejected": list(self.rejected), "seconds": self.seconds,
        })}

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        d = self.designs
        return xr.Dataset(
            {
                "fingers": ("rank", np.array([c.n_fingers for c in d], dtype=int), {"units": ""}),
                "base_angle": ("rank", np.array([c.base_angle for c in d]), {"units": "rad"}),
                "base_gap": ("rank", np.array([c.base_gap for c in d]), {"units": "m"}),
                "voltage": ("rank", np.array([c.voltage for c in d]), {"units": "V"}),
                "grasp_force": ("rank", np.array([c.grasp_force for c in d]), {"units": "N"}),
                "margin": ("rank", np.array([c.margin for c in d]), {"units": ""}),
            },
            attrs={**dataset_attrs(self), "safety": self.safety},
        )


def _force_estimate(table: blk.BlockParams, index: np.ndarray, beta: float, v_top: float,
                    half_width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free hanging fingers at 0 V and v_top: (tip X at 0 V, at v_top, linear force estimate) in the
    world frame of a finger whose base is at X = 0."""
    gdir = (float(np.sin(beta)), 0.0, float(np.cos(beta)))
    phi = np.zeros(index.shape)
    R = jnp.asarray(finger_frame(beta))
    x0 = np.asarray(solve_design_chains(table, index, phi, 0.0, gravity_dir=gdir).tip @ R.T)[:, 0]
    top = solve_design_chains(table, index, phi, v_top, gravity_dir=gdir)
    x1 = np.asarray(top.tip @ R.T)[:, 0]
    comp = np.asarray(_compliance(table, jnp.asarray(index), top.theta, jnp.asarray(v_top), jnp.asarray(gdir), R))
    ok = np.asarray(top.ok)
    return x0, np.where(ok, x1, np.nan), comp


@jax.jit
def _compliance(table: blk.BlockParams, index: jax.Array, theta: jax.Array, v: jax.Array, gdir: jax.Array,
                R: jax.Array) -> jax.Array:
    def one(idx: jax.Array, th: jax.Array) -> jax.Array:
        blocks = jax.tree_util.tree_map(lambda a: a[idx], table)
        chain = ch.Chain(blocks=blocks, phi=jnp.zeros(idx.shape[0]), gravity_dir=gdir, base_rotation=jnp.eye(3))
        _, H = ch.energy_derivatives(th, v, jnp.asarray(0.0), jnp.zeros(3), chain)
        J = jax.jacfwd(lambda t: (R @ ch.points(t, chain)[0][-1])[0])(th)
        return J @ jnp.linalg.solve(H, J)

    return jax.vmap(one)(index, theta)


def design_gripper(
    object_mass: float,
    object_width: float,
    friction: float,
    safety: float,
    ids: list[int],
    m: int,
    fingers: list[int],
    base_angles: list[float],
    base_gaps: list[float | None],
    voltages: np.ndarray,
    top_k: int = 3,
    verify: int | None = None,
) -> GripperDesignResult:
    """Candidates (see the module docstring), best first; ``base_gaps`` None entries mean auto."""
    t0 = time.perf_counter()
    table = design_table(ids)
    index = np.array(list(itertools.product(range(len(ids)), repeat=m)), dtype=np.int64)
    half = object_width / 2
    v_top = float(voltages[-1])
    ranked = _screened(table, index, ids, base_angles, v_top, half)
    n_verify = verify if verify is not None else max(3 * top_k, 6)
    found: list[GripperDesign] = []
    rejected: list[str] = []
    verified = 0
    for _, chosen, beta in ranked[:n_verify]:
        values = [dict(zip(("D", "L", "lambda1"), design(i), strict=True)) for i in chosen]
        blocks = [blk.make_block(b) for b in values]
        finger = make_finger(blocks, beta)
        for nf in fingers:
            for gap in base_gaps:
                label = f"{','.join(map(str, chosen))} x{nf} at {np.degrees(beta):g} deg, gap " + (
                    "auto" if gap is None else f"{gap * 1e3:g} mm")
                try:
                    bx = auto_base_x(finger, beta, v_top, half) if gap is None else gap / 2
                except ValueError as exc:
                    rejected.append(f"{label}: {exc}")
                    continue
                g = Gripper(finger=finger, n_fingers=nf, base_angle=beta, base_x=bx, object_half_width=half,
                            object_mass=object_mass, friction=friction)
                f_req = required_force(g)
                verified += 1
                r = grasp(g, voltages)
                need = safety * f_req
                ks = np.flatnonzero(r.in_contact & np.isfinite(r.normal_force) & (r.normal_force >= need))
                if not r.converged or r.separated or ks.size == 0:
                    why = "did not converge" if not r.converged else (
                        "separated" if r.separated else f"reaches {r.grasp_force:.3g} N < {need:.3g} N")
                    rejected.append(f"{label}: {why}")
                    continue
                kv = int(ks[0])
                rv = grasp(g, voltages[: kv + 1])  # the forward solve on the ramp that ends at the chosen voltage
                ok = rv.converged and not rv.separated and rv.grasp_force >= need
                if not ok:
                    rejected.append(f"{label}: the forward solve to {voltages[kv] / 1e3:.4g} kV does not hold")
                    continue
                # the force rests on the fingers' blocks: their envelope (film breakdown, NiTi strain) goes with it
                flags = block_flags(values, rv.voltage, object_mass * blk.G / nf, rv.theta)
                found.append(GripperDesign(ids=chosen, n_fingers=nf, base_angle=beta, base_gap=2 * bx,
                                           voltage=float(voltages[kv]), grasp_force=float(rv.grasp_force),
                                           required_force=f_req, margin=float(rv.grasp_force / f_req - 1),
                                           touch_voltage=rv.touch_voltage, converged=rv.converged, flags=flags))
    found.sort(key=lambda d: (d.voltage, -d.margin))
    kept = tuple(found[:top_k])
    worst = _worst_flags(kept, friction)
    return GripperDesignResult(object_mass=object_mass, object_width=object_width, friction=friction, safety=safety,
                               designs=kept, screened=len(index) * len(base_angles), verified=verified,
                               rejected=tuple(rejected), seconds=time.perf_counter() - t0,
                               flags=tuple(worst.values()))


def _screened(table: Any, index: np.ndarray, ids: list[int], base_angles: list[float], v_top: float,
              half: float) -> list[tuple[float, tuple[int, ...], float]]:
    """Every (blocks, base angle) whose estimated force is finite, by that estimate, largest first:
    (estimate, IDs, base angle)."""
    ranked: list[tuple[float, tuple[int, ...], float]] = []
    for beta in base_angles:
        x0, x1, comp = _force_estimate(table, index, beta, v_top, half)
        stroke = x0 - x1  # the tip moves toward the object (−X for the right-hand finger) as voltage rises
        est = np.where((stroke > 0) & np.isfinite(comp) & (comp > 0), 0.5 * stroke / np.maximum(comp, 1e-300), -np.inf)
        for k in np.flatnonzero(np.isfinite(est)):
            ranked.append((float(est[k]), tuple(ids[i] for i in index[k]), beta))
    ranked.sort(key=lambda r: -r[0])
    return ranked


def _worst_flags(kept: tuple[GripperDesign, ...], friction: float) -> dict[str, Flag]:
    """The friction's envelope flag and each kind of the reported designs' flags once, at its worst."""
    from softbot import validity

    worst: dict[str, Flag] = {f.name: f for f in validity.BLOCKS.check({"friction": friction})}
    for d in kept:
        for f in d.flags:
            if f.name not in worst or abs(f.value - f.limit) > abs(worst[f.name].value - worst[f.name].limit):
                worst[f.name] = f
    return worst
