"""What a simulated trajectory returns: per-stage events, the time histories, the checks.

:class:`SimulationResult` holds one flight of :func:`recopt.simulator.simulate` (its stages
as :class:`StageResult`, its sampled histories, the load check against DLL) and turns it into
the JSON of ``recopt simulate --json``; :class:`MachWarning` is the warning of a flight that
leaves the subsonic regime.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

#: relative slack of the load check against DLL: a design sized at DLL on its computed
#: loads (the fills marched with fixed steps) re-flies within a few 1e-9 of it (the two
#: integrations' errors), and 1e-6 is the slack within which a re-flight meets DLL, as the
#: optimizers' re-evaluations judge their constraints
LOAD_RTOL = 1e-6

__all__ = ["MachWarning", "StageResult", "HISTORY_COLUMNS", "SimulationResult", "LOAD_RTOL",
           "largest"]


def largest(a: float, b: float) -> float:
    """The larger of two Mach numbers, NaN if either is: where the standard atmosphere
    gives no speed of sound (outside its tables) the Mach number is unknown."""
    return math.nan if math.isnan(a) or math.isnan(b) else max(a, b)

class MachWarning(UserWarning):
    """The trajectory leaves the subsonic regime the report's technique assumes."""



@dataclass
class StageResult:
    """One operating stage of a simulated trajectory (report units)."""

    stage: int  #: operating stage number (1-based)
    parachute: int  #: parachute stage it belongs to
    drag_area: float  #: canopy drag area of the stage (C_D S)_Rn [ft^2]
    #: "cutter" (time), "q" (disreef at q_DRn), "final" (q_F reached) or "ground"
    end_trigger: str
    t_start: float  #: opening time from deployment [s]
    t_end: float  #: end time from deployment [s]
    altitude_start: float  #: [ft]
    altitude_end: float  #: [ft]
    q_start: float  #: dynamic pressure at opening [psf]
    q_end: float  #: dynamic pressure at the end [psf]
    peak_load: float  #: largest drag force during the stage (canopy + payload) [lbf]
    assumed_load: float  #: the closed form's X_S q_start (C_D S)_R + q_start (C_D S)_M/S [lbf]
    peak_g: float  #: peak_load / W_T [g]
    mach_max: float  #: largest Mach number during the stage [-]
    fill_time: float  #: filling time of the stage, 0 for the step model [s]
    speed_end: float  #: [ft/s]
    flight_path_angle_end: float  #: below the horizontal [deg]
    downrange_end: float  #: [ft]
    altitude_loss: float  #: cumulative from deployment, ALT_0 - h [ft]
    #: largest drag force of the canopy alone, q (C_D S)(t), during the stage [lbf]
    peak_canopy_load: float = math.nan

    @property
    def dt(self) -> float:
        """Duration of the stage. [s]"""
        return self.t_end - self.t_start

    @property
    def dz(self) -> float:
        """Altitude lost during the stage. [ft]"""
        return self.altitude_start - self.altitude_end


#: column of ``SimulationResult.history`` -> (attribute, unit kind; None: a stage number)
HISTORY_COLUMNS = {
    "t": ("time", "time"),
    "x": ("downrange", "length"),
    "altitude": ("altitude", "length"),
    "V": ("speed", "velocity"),
    "gamma": ("flight_path_angle", "angle"),
    "q": ("dynamic_pressure", "pressure"),
    "drag_area": ("drag_area", "area"),
    "load": ("drag_force", "force"),
    "Mach": ("mach", "dimensionless"),
    "stage": ("stage", None),
}


@dataclass
class SimulationResult:
    """A simulated trajectory of a design.

    Attributes
    ----------
    design : Design
        The design flown.
    settings : dict
        dive_angle [deg], atmosphere, fill_constant, fill_exponent, fill_diameter,
        drag_coefficient, trigger, final_q [psf], mach_warning.
    stages : list of StageResult
        Per-stage events.
    time, downrange, altitude, speed, flight_path_angle, dynamic_pressure, drag_area,
    drag_force, density, mach : numpy.ndarray
        Time histories [s, ft, ft, ft/s, deg, psf, ft^2 (canopy + payload), lbf,
        slug/ft^3, -], 41 points per smooth segment (plus the event point); stage
        boundaries appear twice (end of one stage, start of the next).
    success : bool
        False if the last stage never reached its final q within the safety horizon.
    message : str
    warnings : list of str
        Mach-number and altitude warnings (also issued with :mod:`warnings`).
    """

    design: object
    settings: dict
    stages: list
    time: np.ndarray
    downrange: np.ndarray
    altitude: np.ndarray
    speed: np.ndarray
    flight_path_angle: np.ndarray
    dynamic_pressure: np.ndarray
    drag_area: np.ndarray
    drag_force: np.ndarray
    density: np.ndarray
    mach: np.ndarray
    success: bool = True
    message: str = ""
    warnings: list = field(default_factory=list)
    #: operating stage (1-based) of every sample of the histories
    stage: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    def history(self, units: str = "report") -> dict:
        """The time history, one list per column of :data:`HISTORY_COLUMNS`, in ``units``.

        Columns: ``t`` [s], ``x`` downrange [ft], ``altitude`` [ft], ``V`` [ft/s],
        ``gamma`` flight-path angle below the horizontal [deg], ``q`` [psf],
        ``drag_area`` canopy + payload [ft^2], ``load`` drag force [lbf], ``Mach`` [-] and
        ``stage``; a stage boundary appears twice (end of one stage, start of the next).
        """
        from recopt.units import check_system, convert

        check_system(units)
        out = {}
        for key, (attribute, kind) in HISTORY_COLUMNS.items():
            values = np.asarray(getattr(self, attribute))
            out[key] = ([int(v) for v in values] if kind is None
                        else [float(v) for v in convert(values.astype(float), kind, units)])
        return out

    @property
    def final_time(self) -> float:
        """Time from deployment to the end of the last stage. [s]"""
        return self.stages[-1].t_end

    @property
    def altitude_loss(self) -> float:
        """ALT_0 minus the final altitude. [ft]"""
        return self.stages[-1].altitude_loss

    @property
    def final_q(self) -> float:
        """Dynamic pressure at the end. [psf]"""
        return self.stages[-1].q_end

    @property
    def final_altitude(self) -> float:
        """[ft]"""
        return self.stages[-1].altitude_end

    @property
    def mach_max(self) -> float:
        """Largest Mach number of the trajectory. [-]"""
        return functools.reduce(largest, (s.mach_max for s in self.stages))

    @property
    def peak_load(self) -> float:
        """Largest drag force of the trajectory. [lbf]"""
        return max(s.peak_load for s in self.stages)

    @property
    def load_basis(self) -> str:
        """Which load is checked against DLL."""
        if self.settings.get("inflation") is not None:
            return "simulated peak load (the inflation model flown)"
        return "X_S q CDS (+ q (CDS)_M/S) at the simulated opening q"

    def stage_loads(self) -> list:
        """The load of each stage checked against DLL [lbf] (see ``load_basis``).

        With an inflation model flown, the simulator's own peak; otherwise the closed
        form's opening load at the simulated q (a point mass with step or plain fill
        drag areas has no opening-shock overshoot of its own).
        """
        flown = self.settings.get("inflation") is not None
        return [s.peak_load if flown else max(s.peak_load, s.assumed_load)
                for s in self.stages]

    @property
    def loads_within_limit(self) -> bool:
        """True if every stage's load (``stage_loads``) is <= DLL (:data:`LOAD_RTOL` relative
        slack)."""
        dll = self.design.problem.design_limit_load
        return all(x <= dll * (1.0 + LOAD_RTOL) for x in self.stage_loads())

    def to_dict(self, units: str = "report") -> dict:
        """JSON-ready dict: ``settings``, ``stages``, ``final``, ``warnings``.

        ``stages`` has per stage ``end_time``, ``altitude``, ``q`` (at its end) and
        ``peak_load`` (and more); ``final`` has ``time``, ``altitude_loss``, ``q``.
        """
        from recopt.units import check_system, convert, label, text

        check_system(units)

        def c(value, kind):
            return float(convert(value, kind, units))

        p = self.design.problem
        settings = dict(self.settings)
        settings["final_q"] = c(settings["final_q"], "pressure")
        if settings.get("inflation"):
            settings["inflation"] = [text(x, units) for x in settings["inflation"]]
        stages = []
        for s in self.stages:
            stages.append({
                "stage": s.stage,
                "parachute": s.parachute,
                "end_trigger": s.end_trigger,
                "drag_area": c(s.drag_area, "area"),
                "start_time": c(s.t_start, "time"),
                "end_time": c(s.t_end, "time"),
                "dt": c(s.dt, "time"),
                "altitude": c(s.altitude_end, "length"),
                "dz": c(s.dz, "length"),
                "altitude_loss": c(s.altitude_loss, "length"),
                "q_start": c(s.q_start, "pressure"),
                "q": c(s.q_end, "pressure"),
                "peak_load": c(s.peak_load, "force"),
                "assumed_load": c(s.assumed_load, "force"),
                "peak_g": s.peak_g,
                "mach_max": s.mach_max,
                "fill_time": c(s.fill_time, "time"),
                "speed": c(s.speed_end, "velocity"),
                "flight_path_angle": s.flight_path_angle_end,
                "downrange": c(s.downrange_end, "length"),
            })
        dll = p.design_limit_load
        load_check = {
            "basis": self.load_basis,
            "design_limit_load": c(dll, "force"),
            "met": self.loads_within_limit,
            "stages": [{"stage": s.stage, "load": c(x, "force"),
                        "margin": c(dll - x, "force"), "met": x <= dll * (1.0 + LOAD_RTOL)}
                       for s, x in zip(self.stages, self.stage_loads())],
        }
        return {
            "problem": p.name,
            "source": p.source,
            "units": units,
            "design_method": self.design.method,
            "load_check": load_check,
            "q0": c(self.design.q0, "pressure"),
            "settings": settings,
            "success": self.success,
            "message": text(self.message, units),
            "warnings": [text(w, units) for w in self.warnings],
            "stages": stages,
            "history_units": {k: "-" if kind is None else label(kind, units)
                              for k, (_, kind) in HISTORY_COLUMNS.items()},
            "history": self.history(units),
            "final": {
                "time": c(self.final_time, "time"),
                "altitude_loss": c(self.altitude_loss, "length"),
                "q": c(self.final_q, "pressure"),
                "altitude": c(self.final_altitude, "length"),
                "downrange": c(self.stages[-1].downrange_end, "length"),
                "mach_max": self.mach_max,
                "peak_load": c(self.peak_load, "force"),
            },
            "closed_form": {
                "time": c(self.design.total_time, "time"),
                "altitude_loss": c(self.design.altitude_loss, "length"),
                "q": c(self.design.final_q, "pressure"),
            },
        }
