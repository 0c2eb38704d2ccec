"""What a walk answers: ``Gait``, the steady walk at one drive, and ``SpeedCurve``, gaits along a
drive-frequency range (both ``softbot.results.Result``s; softbot.analyses.gait runs them)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from softbot.results import Flag, dataset_attrs, header, json_ready

if TYPE_CHECKING:
    import xarray as xr


@dataclass(frozen=True)
class Gait:
    """The steady walk at one drive (a ``softbot.results.Result``; ``converged`` is ``steady``)."""

    frequency_hz: float
    amplitude: float
    amplitude_unit: str
    speed: float
    speed_spread: float  # standard deviation of the measured cycles' speeds (chaotic gaits scatter)
    step_positive: np.ndarray
    step_negative: np.ndarray
    step_mean: np.ndarray
    flight_fraction: np.ndarray
    body_flight_fraction: float
    longest_body_flight: float
    flight_height: float
    jumping: bool
    regime: str
    slip_fraction: np.ndarray
    energy_residual: float
    steady: bool
    contact_residual: float
    steps_per_cycle: int
    n_modes: int
    flags: tuple[Flag, ...] = ()
    trajectories: dict[str, Any] | None = field(default=None, repr=False)
    method: str = "walking engine (Moreau-Jean time stepping, modal reduction of the free frame)"
    # the statistics that make the number hold (softbot.analyses.gait_stats); added fields, defaults last
    measured_cycles: int = 0
    transient_cycles: int = 0  # cycles run from the stance before the measured ones
    speed_sem: float = math.nan  # standard error of the mean speed (batch means)
    cycle_sensitivity: float = 0.0  # running mean after half vs all measured cycles, relative
    dt_sensitivity: float = math.nan  # mean speed with half the time step vs this one, relative (NaN: not run)
    speed_fine: float = math.nan  # the mean speed with half the time step (NaN: not run)
    cycle_speeds: np.ndarray | None = field(default=None, repr=False)  # each measured cycle's mean speed

    @property
    def not_converged(self) -> bool:
        return any(f.name == "not_converged" for f in self.flags)

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            **header(self),
            "frequency_hz": self.frequency_hz,
            "amplitude": self.amplitude,
            "amplitude_unit": self.amplitude_unit,
            "speed_mm_s": 1e3 * self.speed,
            "speed_spread_mm_s": 1e3 * self.speed_spread,
            "speed_sem_mm_s": 1e3 * self.speed_sem,
            "measured_cycles": self.measured_cycles,
            "transient_cycles": self.transient_cycles,
            "cycle_sensitivity": self.cycle_sensitivity,
            "dt_sensitivity": self.dt_sensitivity,
            "speed_half_step_mm_s": 1e3 * self.speed_fine,
            "step_um": (1e6 * self.step_mean).tolist(),
            "step_positive_um": (1e6 * self.step_positive).tolist(),
            "step_negative_um": (1e6 * self.step_negative).tolist(),
            "flight_fraction": self.flight_fraction.tolist(),
            "slip_fraction": self.slip_fraction.tolist(),
            "body_flight_fraction": self.body_flight_fraction,
            "longest_body_flight_periods": self.longest_body_flight,
            "flight_height_um": 1e6 * self.flight_height,
            "jumping": self.jumping,
            "lift_off": bool(np.any(self.flight_fraction > 0.0)),
            "regime": self.regime,
            "energy_residual": self.energy_residual,
            "steady": self.steady,
            "contact_residual_m_s": self.contact_residual,
            "steps_per_cycle": self.steps_per_cycle,
            "n_modes": self.n_modes,
        }
        if self.trajectories is not None:
            d["trajectories"] = {k: np.asarray(v).tolist() for k, v in self.trajectories.items()
                                 if k in ("t", "body_x", "body_y", "foot_x", "foot_y", "in_contact")}
        return json_ready(d)

    as_dict = to_json  # the name the CLI and the studies used before the one protocol

    @property
    def converged(self) -> bool:
        return self.steady

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        def scalar(v: float, units: str) -> tuple[tuple[()], float, dict[str, str]]:
            return (), float(v), {"units": units}

        per_foot = {"step": (self.step_mean, "m"), "step_positive": (self.step_positive, "m"),
                    "step_negative": (self.step_negative, "m"), "flight_fraction": (self.flight_fraction, ""),
                    "slip_fraction": (self.slip_fraction, "")}
        data: dict[str, Any] = {k: ("foot", np.asarray(v), {"units": u}) for k, (v, u) in per_foot.items()}
        data.update(
            frequency=scalar(self.frequency_hz, "Hz"), speed=scalar(self.speed, "m/s"),
            speed_spread=scalar(self.speed_spread, "m/s"), speed_sem=scalar(self.speed_sem, "m/s"),
            cycle_sensitivity=scalar(self.cycle_sensitivity, ""), dt_sensitivity=scalar(self.dt_sensitivity, ""),
            body_flight_fraction=scalar(self.body_flight_fraction, ""),
            longest_body_flight=scalar(self.longest_body_flight, ""),  # in drive periods
            flight_height=scalar(self.flight_height, "m"),
            energy_residual=scalar(self.energy_residual, ""), contact_residual=scalar(self.contact_residual, "m/s"),
        )
        attrs = {**dataset_attrs(self), "amplitude": self.amplitude, "amplitude_unit": self.amplitude_unit,
                 "regime": self.regime, "jumping": int(self.jumping), "steady": int(self.steady),
                 "steps_per_cycle": self.steps_per_cycle, "n_modes": self.n_modes,
                 "measured_cycles": self.measured_cycles}
        return xr.Dataset(data, attrs=attrs)


@dataclass(frozen=True)
class SpeedCurve:
    """Gaits along a drive-frequency range at one amplitude (a ``softbot.results.Result``): the speed
    curve and its peak; ``converged`` where every gait is steady."""

    gaits: tuple[Gait, ...]

    @property
    def method(self) -> str:
        return self.gaits[0].method

    @property
    def converged(self) -> bool:
        return all(g.steady for g in self.gaits)

    @property
    def speeds(self) -> np.ndarray:
        return np.array([g.speed for g in self.gaits])

    @property
    def peak(self) -> int:
        return int(np.argmax(self.speeds))

    @property
    def peak_at_edge(self) -> bool:
        return self.peak in (0, len(self.gaits) - 1)

    @property
    def tied_peaks(self) -> tuple[int, ...]:
        """The other peaks (local maxima not next to the peak) whose speed is within ``TIE_SIGMAS``
        combined standard errors of the peak's: the model then does not say which of them is the
        fastest. A chaotic gait's speed is a mean over its measured cycles; another arithmetic (another
        CPU) takes another trajectory and may put the largest value on the other peak (the crawler
        prototype's 240 and 530 Hz peaks do so)."""
        v, k = self.speeds, self.peak
        sem = np.array([g.speed_sem if math.isfinite(g.speed_sem) else 0.0 for g in self.gaits])
        out = []
        for i in range(len(v)):
            if abs(i - k) <= 1:
                continue
            local = (i == 0 or v[i] >= v[i - 1]) and (i == len(v) - 1 or v[i] >= v[i + 1])
            if local and v[k] - v[i] <= TIE_SIGMAS * math.hypot(sem[k], sem[i]):
                out.append(i)
        return tuple(out)

    @property
    def flags(self) -> tuple[Flag, ...]:
        out = [peak_at_edge_flag(self.gaits[self.peak].frequency_hz, "Hz")] if self.peak_at_edge else []
        for i in self.tied_peaks:
            g, pk = self.gaits[i], self.gaits[self.peak]
            out.append(Flag("peak_ambiguous", g.frequency_hz, pk.frequency_hz,
                            f"the peak at {g.frequency_hz:g} Hz ({1e3 * g.speed:.3g} ± {1e3 * g.speed_sem:.2g} mm/s) "
                            f"ties with the fastest at {pk.frequency_hz:g} Hz ({1e3 * pk.speed:.3g} ± "
                            f"{1e3 * pk.speed_sem:.2g} mm/s) within {TIE_SIGMAS:g} standard errors: which is the "
                            "fastest is not determined (another arithmetic may pick the other)"))
        seen = {f.name for f in out}
        for g in self.gaits:  # each kind of bound once, at its first frequency
            for f in g.flags:
                if f.name not in seen:
                    seen.add(f.name)
                    out.append(f)
        return tuple(out)

    def to_json(self) -> dict[str, Any]:
        g0, k = self.gaits[0], self.peak
        return json_ready({
            **header(self),
            "freq_hz": [g.frequency_hz for g in self.gaits],
            "speed_mm_s": (1e3 * self.speeds).tolist(),
            "step_um": [float(1e6 * np.mean(g.step_mean)) for g in self.gaits],
            "jumping": [g.jumping for g in self.gaits],
            "steady": [g.steady for g in self.gaits],
            "regime": [g.regime for g in self.gaits],
            "speed_spread_mm_s": [1e3 * g.speed_spread for g in self.gaits],
            "speed_sem_mm_s": [1e3 * g.speed_sem for g in self.gaits],
            "cycle_sensitivity": [g.cycle_sensitivity for g in self.gaits],
            "not_converged": [g.not_converged for g in self.gaits],
            "measured_cycles": g0.measured_cycles,
            "peak": {"freq_hz": self.gaits[k].frequency_hz, "speed_mm_s": 1e3 * float(self.speeds[k]),
                     "at_edge": self.peak_at_edge, "speed_sem_mm_s": 1e3 * self.gaits[k].speed_sem,
                     "dt_sensitivity": self.gaits[k].dt_sensitivity,
                     "tied_freq_hz": [self.gaits[i].frequency_hz for i in self.tied_peaks],
                     "not_converged": self.gaits[k].not_converged},
            "amplitude": g0.amplitude,
            "amplitude_unit": g0.amplitude_unit,
        })

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        g0 = self.gaits[0]
        return xr.Dataset(
            {"speed": ("frequency", self.speeds, {"units": "m/s"}),
             "step": ("frequency", [float(np.mean(g.step_mean)) for g in self.gaits], {"units": "m"}),
             "jumping": ("frequency", [int(g.jumping) for g in self.gaits], {"units": ""}),
             "steady": ("frequency", [int(g.steady) for g in self.gaits], {"units": ""}),
             "speed_spread": ("frequency", [g.speed_spread for g in self.gaits], {"units": "m/s"}),
             "speed_sem": ("frequency", [g.speed_sem for g in self.gaits], {"units": "m/s"}),
             "regime": ("frequency", [g.regime for g in self.gaits], {"units": ""})},
            coords={"frequency": ("frequency", [g.frequency_hz for g in self.gaits], {"units": "Hz"})},
            attrs={**dataset_attrs(self), "amplitude": g0.amplitude, "amplitude_unit": g0.amplitude_unit},
        )


TIE_SIGMAS = 2.0  # two peaks closer than this many combined standard errors tie (about 95 %)


def peak_at_edge_flag(value: float, unit: str) -> Flag:
    """The flag of a peak search whose largest value sits at an end of the searched range."""
    return Flag("peak_at_edge", float(value), float(value),
                f"the fastest speed sits at an end of the searched range ({value:g} {unit}): no peak inside it; "
                "widen the window")
