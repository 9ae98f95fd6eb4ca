"""Point-mass trajectory simulation of a staged recovery system (the report's Sec. V).

The closed form of :mod:`recopt.core.staging` assumes a vertical trajectory, step increases
of drag area, constant density, a point mass and subsonic flight (Sec. V.A). This
module flies any :class:`~recopt.procedure.Design` numerically and lifts those
assumptions one at a time (dive angle, cutter times, standard atmosphere, filling time,
Mach number); :func:`simulate_batch` flies many vertical step-drag cases at once.

Theory and scope: docs/theory.md, "The trajectory simulator".
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from recopt.core import atmosphere as _atm
from recopt.core import dynamics, staging
from recopt.core.dynamics import (
    ATMOSPHERES,
    DEFAULT_DRAG_COEFFICIENT,
    FILL_EXPONENT_RANGE,
    fill_diameter,
    fill_time,
)
from recopt.problem import ProblemError
from recopt.simulator.flow import SAMPLES as _SAMPLES
from recopt.simulator.flow import filling_area, flow, root, steady_area
from recopt.units import Message, Quantity

__all__ = [
    "simulate",
    "flight_obstacle",
    "simulate_batch",
    "SimulationResult",
    "HISTORY_COLUMNS",
    "StageResult",
    "BatchResult",
    "MachWarning",
    "check_design_problem",
    "point_mass_equations",
    "batch_inputs",
    "fill_time",
    "fill_diameter",
    "ATMOSPHERES",
    "TRIGGERS",
    "FILL_DIAMETERS",
    "DEFAULT_DRAG_COEFFICIENT",
    "DEFAULT_MACH_WARNING",
]

TRIGGERS = ("time", "q")  #: what ends a reefed stage
FILL_DIAMETERS = ("stage", "nominal")  #: which diameter D enters t_f = n D / V


#: Mach number above which a MachWarning is issued (the report's technique is
#: "limited to the subsonic regime", Sec. V.A.5; compressibility matters from ~0.8).
DEFAULT_MACH_WARNING = 0.8

_MAX_LAST_STAGE = 3600.0  # s, safety horizon of the last stage (no cutter)
#: altitude of the ground [ft]: the flight stops there. Sea level, the datum of the
#: problem's altitudes and of the standard atmosphere
GROUND_ALTITUDE = 0.0


class MachWarning(UserWarning):
    """The trajectory leaves the subsonic regime the report's technique assumes."""


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------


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
        from recopt.units import convert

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
        return max(s.mach_max for s in self.stages)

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
        """True if every stage's load (``stage_loads``) is <= DLL (1e-9 relative slack)."""
        dll = self.design.problem.design_limit_load
        return all(x <= dll * (1.0 + 1e-9) for x in self.stage_loads())

    def to_dict(self, units: str = "report") -> dict:
        """JSON-ready dict: ``settings``, ``stages``, ``final``, ``warnings``.

        ``stages`` has per stage ``end_time``, ``altitude``, ``q`` (at its end) and
        ``peak_load`` (and more); ``final`` has ``time``, ``altitude_loss``, ``q``.
        """
        from recopt.units import convert, label, text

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
                        "margin": c(dll - x, "force"), "met": x <= dll * (1.0 + 1e-9)}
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


# ---------------------------------------------------------------------------
# Input checks
# ---------------------------------------------------------------------------

_PHYSICS_FIELDS = ("weight", "deployment_altitude", "design_limit_load", "density", "gravity",
                   "shock_factor", "payload_drag_area")


def flight_obstacle(design) -> str | None:
    """Why ``design``'s stage table cannot be flown, or None if it can.

    A stage that never disreefs (alpha >= 1, or a time that is not a number), a drag
    area that is not above 0, or a design without stages has no cutter times or areas
    to fly: such a design is infeasible, and its verdict says why.
    """
    from recopt.units import Message, Quantity
    from recopt.util.finite import is_finite, number

    s = design.stages
    if not design.operating_stages:
        return "the design has no stages (no design of at most the allowed N exists)"
    for n in range(design.operating_stages):
        a, area, t = s.alpha[n], s.drag_area[n], s.t[n]
        if not (is_finite(a) and 0.0 <= a < 1.0):
            return (f"stage {n + 1} has alpha = {number(a, '.4g') if is_finite(a) else 'none'}"
                    ", outside [0, 1): it never reaches its disreef q, so it has no cutter time")
        if not (is_finite(area) and area > 0.0):
            if not is_finite(area):
                return f"stage {n + 1} has drag area none: a canopy needs one above 0"
            return Message("stage {n} has drag area {area:.4g}: a canopy needs one above 0",
                           n=n + 1, area=Quantity(area, "area"))
        if not is_finite(t):
            return f"stage {n + 1} has no finite disreef time"
    if not (is_finite(s.q_disreef[-1]) and s.q_disreef[-1] > 0.0):
        return "the last stage ends at no positive dynamic pressure"
    return None


def check_design_problem(design, problem) -> None:
    """Raise ProblemError if ``design`` was not made for ``problem``.

    The fields that enter the physics (weight, deployment altitude, DLL, density,
    gravity, shock factor, payload drag area) must be equal.
    """
    if problem is None or problem is design.problem:
        return
    for name in _PHYSICS_FIELDS:
        mine, theirs = getattr(design.problem, name), getattr(problem, name)
        if mine != theirs:
            raise ProblemError(
                f"design (problem field {name})", mine,
                f"the design was made for a problem with {name} = {mine!r}, but this problem "
                f"has {name} = {theirs!r}; design it for this problem (recopt.procedure.design "
                f"or recopt.optimizer.optimize) before simulating", problem.source)


def _check_inputs(dive_angle, atmosphere, fill_constant, fill_exponent, trigger, fill_diam,
                  drag_coefficient, mach_warning):
    def number(name, value):
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ProblemError(name, value, "a number") from None
        if not math.isfinite(v):
            raise ProblemError(name, value, "a finite number")
        return v

    theta = number("dive_angle", dive_angle)
    if not 0.0 < theta <= 90.0:
        raise ProblemError("dive_angle", dive_angle,
                           "the dive angle theta_0 below the horizontal must lie in (0, 90] deg "
                           "(90 = vertical, the report's case)")
    if atmosphere not in ATMOSPHERES:
        raise ProblemError("atmosphere", atmosphere, f"one of {', '.join(ATMOSPHERES)}")
    if trigger not in TRIGGERS:
        raise ProblemError("trigger", trigger,
                           "'time' (cutters fire at the design's t_DRn) or 'q' (disreef at q_DRn)")
    if fill_diam not in FILL_DIAMETERS:
        raise ProblemError("fill_diameter", fill_diam, f"one of {', '.join(FILL_DIAMETERS)}")
    n = 0.0 if fill_constant is None else number("fill_constant", fill_constant)
    if n < 0.0:
        raise ProblemError("fill_constant", fill_constant,
                           "the fill constant n (t_f = n D / V) must be >= 0 (0 or None: step "
                           "increases of drag area, the report's model)")
    j = number("fill_exponent", fill_exponent)
    low, high = FILL_EXPONENT_RANGE
    if not low <= j <= high:
        raise ProblemError("fill_exponent", fill_exponent,
                           f"the exponent j of (t/t_f)^j must be in [{low:g}, {high:g}] "
                           "(1 = linear growth)")
    cd = number("drag_coefficient", drag_coefficient)
    if cd <= 0.0:
        raise ProblemError("drag_coefficient", drag_coefficient, "a C_D > 0")
    m = number("mach_warning", mach_warning)
    if m <= 0.0:
        raise ProblemError("mach_warning", mach_warning, "a Mach number > 0")
    return theta, n, j, cd, m


# ---------------------------------------------------------------------------
# The simulation
# ---------------------------------------------------------------------------


_SCALAR_DENSITY = []  # cache: recopt.core.atmosphere.density traced once into a CasADi Function


def _standard_density_scalar():
    """recopt.core.atmosphere.density as a float -> float function, for the right-hand side.

    The same implementation, traced once with a CasADi SX symbol into a
    ``casadi.Function`` (agrees with the float path to ~1e-15 relative, tested): a call
    costs ~20 us against ~100 us for the numpy path on a scalar. Without CasADi, the
    numpy path.
    """
    if not _SCALAR_DENSITY:
        try:
            import casadi
        except ImportError:  # pragma: no cover - casadi is a dependency
            density = _atm.density
            _SCALAR_DENSITY.append(lambda h: float(density(h)))
        else:
            h = casadi.SX.sym("h")
            fn = casadi.Function("standard_density", [h], [_atm.density(h)])
            _SCALAR_DENSITY.append(lambda x: float(fn(x)))
    return _SCALAR_DENSITY[0]


def _density_function(atmosphere, rho_const):
    """(scalar function, array function) of the density [slug/ft^3] at h [ft]."""
    if atmosphere == "constant":
        return (lambda h: rho_const), (lambda h: np.full(np.shape(h), rho_const))
    density = _atm.density
    return _standard_density_scalar(), (lambda h: np.asarray(density(h), dtype=float))


def simulate(design, dive_angle=90.0, atmosphere="constant", fill_constant=None,
             fill_exponent=1.0, trigger="time", *, problem=None, final_q=None,
             fill_diameter="stage", drag_coefficient=DEFAULT_DRAG_COEFFICIENT,
             mach_warning=DEFAULT_MACH_WARNING,
             max_last_stage_time=_MAX_LAST_STAGE,
             ground=GROUND_ALTITUDE, inflation=None) -> SimulationResult:
    """Fly a design as a planar point mass, stage by stage.

    Parameters
    ----------
    design : Design
        From :func:`recopt.procedure.design`, :func:`recopt.procedure.evaluate` or
        ``recopt.optimizer.optimize(...).design``.
    dive_angle : float
        Initial flight-path angle theta_0 below the horizontal, in (0, 90]. [deg]
    atmosphere : {"constant", "standard"}
        Constant density ``problem.density`` (the report's), or the 1976 standard
        atmosphere at the current altitude. Deployment speed V_0 = sqrt(2 q_0 / rho_0)
        with rho_0 the model's density at ALT_0.
    fill_constant : float or None
        Fill constant n of t_f = n D / V. None or 0: step increases (the report).
    fill_exponent : float
        j: during t_f the drag area grows as A_prev + (A_n - A_prev) (t/t_f)^j.
    trigger : {"time", "q"}
        A reefed stage ends when its cutter fires at the design's t_DRn after
        deployment ("time"; for M > 1 still times from the first deployment), or when q
        reaches the design's q_DRn ("q").
    problem : Problem, optional
        If given, must be the problem the design was made for (else ProblemError).
    final_q : float, optional
        Dynamic pressure that ends the last stage [psf]; default the design's q_DRN.
    fill_diameter : {"stage", "nominal"}
        D of stage n: "stage" the diameter of a canopy of the stage's own drag area,
        sqrt(4 (C_D S)_Rn / (pi C_D)) (a reefed canopy taken as a smaller canopy);
        "nominal" the full-open diameter of its parachute, from the largest drag area
        of that parachute stage.
    drag_coefficient : float
        C_D used to turn drag areas into diameters; default 0.544, the report's 15.3 ft
        ribbon drogue of 100 ft^2.
    mach_warning : float
        Issue a MachWarning when the Mach number exceeds this.
    max_last_stage_time : float
        Safety horizon of the last stage [s]; not reaching final_q in it is a failure.
    ground : float or None
        Altitude of the ground [ft] (default sea level, 0): the flight stops when it gets
        there (stage ``end_trigger`` "ground", ``success`` False, a warning). None flies
        on below it, as the closed form does (for comparisons with it).
    inflation : InflationModel or True, optional
        Fly the inflation model of :mod:`recopt.inflation` (True: the design problem's
        ``[inflation]``, or its defaults) instead of ``fill_constant``/``fill_exponent``:
        per-stage n, j, C_k, t_k, t_f = n D0 / V with D0 of the stage's parachute, the
        first stage of each parachute from zero drag area, and ``deployment_time``
        before line stretch (payload drag only; cutters fire that much later).

    Returns
    -------
    SimulationResult

    Notes
    -----
    Stage 1 opens at deployment (t = 0) from zero canopy drag; stage n opens at the
    end of stage n - 1 and its drag area grows from stage n - 1's to its own (also
    across a change of parachute stage, an idealised hand-over). The peak load of a
    stage is the largest drag force the point mass feels (found on the 41 output
    samples of each segment and, for an interior maximum, refined where its rate falls
    through 0, integrating from the nearest sample); ``assumed_load`` is the closed form's
    X_S q (C_D S) + q (C_D S)_M/S (Eq. 1 / Appendix) at the simulated opening q. A
    point mass whose drag area only grows cannot reproduce an opening shock factor:
    its step-model peak is q (C_D S + (C_D S)_M/S), X_S times less on the canopy part.
    The peak load factor is peak_load / W_T. The Mach number uses the standard
    atmosphere's speed of sound at the current altitude in either density model.
    """
    theta, n_fill, j_fill, cd, mach_limit = _check_inputs(
        dive_angle, atmosphere, fill_constant, fill_exponent, trigger, fill_diameter,
        drag_coefficient, mach_warning)
    check_design_problem(design, problem)
    obstacle = flight_obstacle(design)
    if obstacle:
        raise ProblemError("design", design.method, f"cannot be flown: {obstacle}",
                           design.problem.source)
    p = design.problem
    rho_of, rho_arr = _density_function(atmosphere, float(p.density))
    q_final = float(design.stages.q_disreef[-1]) if final_q is None else float(final_q)
    if q_final <= 0:
        raise ProblemError("final_q", final_q, "a dynamic pressure > 0 psf")
    model = None
    if inflation is not None and inflation is not False:
        from recopt.inflation import InflationModel

        model = (p.inflation or InflationModel()) if inflation is True else inflation
    flight = _Flight(weight=float(p.weight), gravity=float(p.gravity),
                     payload=float(p.payload_drag_area), atmosphere=atmosphere,
                     density=float(p.density), rho_of=rho_of, rho_arr=rho_arr,
                     vertical=theta == 90.0, ground=None if ground is None else float(ground),
                     trigger=trigger, q_final=q_final, horizon=max_last_stage_time)
    fills = _stage_fills(design, model, n_fill, j_fill, fill_diameter, cd)
    alt0 = float(p.deployment_altitude)
    y = np.array([0.0, alt0, math.sqrt(2.0 * float(design.q0) / rho_of(alt0)),
                  math.radians(theta)])
    stages, pieces, success, message = _fly_stages(
        flight, design, fills, y, 0.0 if model is None else model.deployment_time)
    settings = {
        "dive_angle": theta, "atmosphere": atmosphere,
        "fill_constant": n_fill if n_fill > 0 else None, "fill_exponent": j_fill,
        "fill_diameter": fill_diameter, "drag_coefficient": cd, "trigger": trigger,
        "final_q": q_final, "mach_warning": mach_limit,
        "inflation": None if model is None else model.describe(),
        "deployment_time": 0.0 if model is None else model.deployment_time,
    }
    result = SimulationResult(design=design, settings=settings, stages=stages,
                              success=success, message=message,
                              **_histories(pieces, flight.payload, rho_arr))
    _warn(result, mach_limit, p)
    return result


@dataclass(frozen=True)
class _Flight:
    """What every stage of one flight shares: the point mass, the air, the ground, the ends."""

    weight: float  #: W_T [lbf]
    gravity: float  #: g [ft/s^2]
    payload: float  #: (C_D S)_M/S [ft^2]
    atmosphere: str  #: density model, one of ATMOSPHERES
    density: float  #: rho of the constant model [slug/ft^3]
    rho_of: object  #: density [slug/ft^3] at h [ft], scalar
    rho_arr: object  #: the same on arrays
    vertical: bool  #: a vertical dive (theta_0 = 90 deg) keeps gamma fixed
    ground: float | None  #: altitude that stops the flight [ft]; None: none
    trigger: str  #: what ends a reefed stage, one of TRIGGERS
    q_final: float  #: dynamic pressure that ends the last stage [psf]
    horizon: float  #: safety horizon of a stage ended by q [s]

    def flow(self, area_fn):
        """The integrator of the point mass under the drag area ``area_fn(t)``."""
        return flow(area_fn, self.payload, self.gravity, self.weight, self.atmosphere,
                    self.density, self.vertical)

    def q(self, state) -> float:
        """Dynamic pressure [psf] of a state (x, h, V, gamma)."""
        return float(dynamics.dynamic_pressure(self.rho_of(state[1]), state[2]))


@dataclass(frozen=True)
class _Fill:
    """How one stage's canopy fills: in t_f = n D / V, its drag area grows to the stage's."""

    constant: float  #: n (0: a step increase)
    exponent: float  #: j of A_prev + (A_n - A_prev) (t / t_f)^j
    diameter: float  #: D [ft]
    #: the inflation model's stage: C_k, t_k [s], and whether it is a parachute's first
    #: (which opens from zero drag area)
    modelled: bool = False
    overinflation: float = 1.0
    overinflation_time: float = 0.0
    first_of_parachute: bool = False

    def time(self, speed: float) -> float:
        """t_f [s] at the opening speed [ft/s]."""
        if not self.modelled and self.constant <= 0.0:
            return 0.0
        return fill_time(self.constant, self.diameter, speed)

    def segments(self, start, t_f, previous, area) -> list:
        """(t_begin, t_end, area_fn) of the filling from drag area ``previous`` to ``area``."""
        if self.modelled:
            from recopt.inflation import inflation_pieces

            return inflation_pieces(start, t_f, previous, area, self.exponent,
                                    self.overinflation, self.overinflation_time)
        if t_f <= 0.0:
            return []
        return [(start, start + t_f,
                 functools.partial(filling_area, start, t_f, self.exponent, previous, area))]


def _stage_fills(design, model, n_fill, j_fill, fill_diameter, cd) -> list:
    """One :class:`_Fill` per operating stage: the inflation model's, or n and j given."""
    chute = list(design.parachute)
    areas = [float(a) for a in design.stages.drag_area]
    if model is not None:
        from recopt.inflation import stage_roles

        return [_Fill(n, j, d0, modelled=True, overinflation=ck, overinflation_time=tk,
                      first_of_parachute=role == "reefed")
                for n, j, ck, tk, d0, role in zip(
                    model.stage_values("fill_constant", chute),
                    model.stage_values("fill_exponent", chute),
                    model.stage_values("overinflation", chute),
                    model.stage_values("overinflation_time", chute),
                    model.diameters(chute, areas), stage_roles(chute))]
    if n_fill <= 0.0:
        return [_Fill(n_fill, j_fill, 0.0) for _ in areas]
    nominal = {}
    for m, a in zip(chute, areas):
        nominal[m] = max(nominal.get(m, 0.0), a)
    return [_Fill(n_fill, j_fill, _fill_d(a if fill_diameter == "stage" else nominal[m], cd))
            for m, a in zip(chute, areas)]


@dataclass(frozen=True)
class _StageEnd:
    """What ends a stage: its cutter at a time, or q reaching a target (or the horizon)."""

    time: float  #: latest end [s]
    q_target: float | None  #: q that ends it [psf]; None: the cutter
    trigger: str  #: "final", "cutter" or "q" (StageResult.end_trigger)
    direction: float  #: sense of the q crossing (-1 falling, +1 rising, 0 none)


def _stage_end(flight, seq, n, last, t, clock, q_start) -> _StageEnd:
    """How stage ``n`` (0-based), opening at ``t`` [s] with q ``q_start``, ends."""
    if last:
        t_end, q_target, why = t + flight.horizon, flight.q_final, "final"
    elif flight.trigger == "time":
        return _StageEnd(clock + float(seq.t[n]), None, "cutter", 0.0)
    else:
        t_end, q_target, why = t + flight.horizon, float(seq.q_disreef[n]), "q"
    # the sense of the crossing is the design's own (q falls in a decelerating stage)
    falls = float(seq.q_disreef[n]) <= float(seq.q_start[n])
    if (q_start <= q_target) if falls else (q_start >= q_target):
        t_end = t  # already there: the stage ends as it opens
    return _StageEnd(t_end, q_target, why, -1.0 if falls else 1.0)


def _deploy(flight, y, deployment_time):
    """(pieces, state) of the flight from deployment to line stretch (payload drag only)."""
    if deployment_time <= 0.0:
        return [], y
    no_canopy = _constant(0.0)
    piece = _integrate(flight.flow(no_canopy), y, 0.0, deployment_time, no_canopy)
    return [piece], piece.ys[-1].copy()


def _fly_segments(flight, segments, y, end, hit, chunk, pieces):
    """Integrate a stage's segments from state ``y``, appending to ``pieces``.

    Returns (state, q target reached, ground reached).
    """
    grounded = False
    for ta, tb, area_fn in segments:
        if tb <= ta:
            continue
        fl = flight.flow(area_fn)
        if end.q_target is None:
            piece = _integrate(fl, y, ta, tb, area_fn)
        else:
            piece, hit = _march(fl, y, ta, tb, area_fn, flight.rho_arr, end.q_target,
                                end.direction, chunk)
        if flight.ground is not None:
            piece, grounded = _stop_at_ground(piece, flight.ground)
        pieces.append(piece)
        y = piece.ys[-1].copy()
        if grounded or (hit and end.q_target is not None):
            break
    return y, hit, grounded


def _fly_stages(flight, design, fills, y, deployment_time):
    """Fly the operating stages in turn from deployment state ``y``.

    Returns (StageResults, pieces of each stage, success, message); the flight stops
    at the first stage that fails.
    """
    seq = design.stages
    p = design.problem
    areas = [float(a) for a in seq.drag_area]
    chute = list(design.parachute)
    shocks = p.shock_factors(design.operating_stages)
    alt0 = float(p.deployment_altitude)
    stages, pieces = [], []
    message = "reached the final dynamic pressure"
    # line stretch after deployment: the cutters' clock starts there
    deploy_pieces, y = _deploy(flight, y, deployment_time)
    t = clock = deployment_time if deploy_pieces else 0.0
    prev_area = 0.0
    for n, (area, fill) in enumerate(zip(areas, fills)):
        last = n == len(areas) - 1
        q_s = flight.q(y)
        t_f = fill.time(float(y[2]))
        end = _stage_end(flight, seq, n, last, t, clock, q_s)
        t_open = t
        segs = [(ta, min(tb, end.time), fn) for ta, tb, fn in fill.segments(
                    t, t_f, 0.0 if fill.first_of_parachute else prev_area, area)
                if ta < end.time]
        segs.append((segs[-1][1] if segs else t, end.time, _constant(area)))
        stage_pieces = list(deploy_pieces) if n == 0 else []
        y, hit, grounded = _fly_segments(flight, segs, y, end,
                                         end.q_target is None or end.time == t,
                                         1.25 * max(float(seq.dt[n]), 1e-2), stage_pieces)
        failure = _stage_failure(flight, n, last, grounded, hit, end, stage_pieces)
        peak, mach_stage, peak_canopy = _stage_peaks(stage_pieces, flight.payload,
                                                     flight.rho_arr, y, area)
        stages.append(StageResult(
            stage=n + 1, parachute=chute[n], drag_area=area,
            end_trigger="ground" if grounded else end.trigger,
            t_start=t_open, t_end=float(stage_pieces[-1].ts[-1]) if stage_pieces else t_open,
            altitude_start=float(_alt_at_start(stages, alt0)), altitude_end=float(y[1]),
            q_start=q_s, q_end=flight.q(y), peak_load=peak,
            assumed_load=float(staging.opening_load(q_s, area, shocks[n], flight.payload)),
            peak_g=peak / flight.weight, mach_max=mach_stage, fill_time=t_f,
            speed_end=float(y[2]), flight_path_angle_end=math.degrees(float(y[3])),
            downrange_end=float(y[0]), altitude_loss=alt0 - float(y[1]),
            peak_canopy_load=peak_canopy))
        pieces.append(stage_pieces)
        t = stages[-1].t_end
        # the next stage grows from the drag area reached (a cutter may fire mid-fill)
        prev_area = stage_pieces[-1].area_fn(t) if stage_pieces else area
        if failure is not None:
            return stages, pieces, False, failure
    return stages, pieces, True, message


def _constant(area):
    """The drag area function of a steady stage."""
    return functools.partial(steady_area, area)


def _stage_failure(flight, n, last, grounded, hit, end, pieces):
    """The message of a stage that reached the ground or missed its q, else None."""
    if grounded:
        return Message("the system reaches the ground (altitude {h:,.0f}) in stage {n} "
                       "at t = {t:.3f} s, before {goal}: the flight stops there",
                       h=Quantity(flight.ground, "length"), n=n + 1, t=float(pieces[-1].ts[-1]),
                       goal="q_F" if last else "its cutter fires")
    if not hit:
        return Message("stage {n} did not reach q = {q:.6g} within {horizon:g} s",
                       n=n + 1, q=Quantity(end.q_target, "pressure"), horizon=flight.horizon)
    return None


@dataclass
class _Piece:
    """Samples of one smooth segment of a stage, and how to restart from them."""

    ts: np.ndarray
    ys: np.ndarray  # (samples, 4): x, h, V, gamma
    area_fn: object
    flow: object  # recopt.simulator.flow.BoundFlow of the segment
    #: (density, q, drag area, Mach) at the samples, computed once (:func:`_samples`)
    samples: tuple | None = None

    def state_at(self, t):
        """State at time t inside the segment, integrated from the sample before it."""
        i = int(np.clip(np.searchsorted(self.ts, t) - 1, 0, len(self.ts) - 1))
        if t == self.ts[i]:
            return self.ys[i]
        return self.flow.end(self.ys[i], self.ts[i], t)


_EVENT_TOL = 1e-12  # s, how closely the time of an event (q, ground) is found


def _integrate(fl, y, ta, tb, area_fn):
    ts = np.linspace(ta, tb, _SAMPLES)
    return _Piece(ts, fl.samples(y, ta, tb), area_fn, fl)


def _march(fl, y, ta, tb, area_fn, rho_arr, q_target, direction, chunk):
    """Integrate from ta until q crosses q_target in ``direction`` (or tb).

    The crossing is bracketed on the samples and located by Newton's method on q's
    rate (:func:`recopt.simulator.flow.root`), each trial integrated from the
    bracketing sample, to |dt| <= 1e-12 s.
    """
    def ev(states):
        states = np.atleast_2d(states)
        return dynamics.dynamic_pressure(rho_arr(states[:, 1]), states[:, 2]) - q_target

    all_t, all_y = [np.array([ta])], [np.asarray(y, dtype=float)[None, :]]
    t0, y0 = ta, np.asarray(y, dtype=float)
    while t0 < tb:
        t1 = min(tb, t0 + chunk)
        ts = np.linspace(t0, t1, _SAMPLES)
        ys = fl.samples(y0, t0, t1)
        e = -direction * ev(ys)  # > 0 before the crossing
        idx = np.nonzero(e[1:] <= 0.0)[0]
        if idx.size:
            i = int(idx[0])
            y_i = ys[i]

            def f(tt, _t=ts[i], _y=y_i):
                q, rate = fl.pressure(tt, fl.end(_y, _t, tt))
                return -direction * (q - q_target), -direction * rate
            if e[i + 1] == 0.0 or f(ts[i + 1])[0] >= 0.0:
                # on the sample itself (re-integration differs at the 1e-12 level)
                t_hit = ts[i + 1]
            else:
                t_hit = root(f, ts[i], ts[i + 1], _EVENT_TOL)
            y_hit = ys[i + 1] if t_hit == ts[i + 1] else fl.end(y_i, ts[i], t_hit)
            all_t += [ts[1:i + 1], np.array([t_hit])]
            all_y += [ys[1:i + 1], y_hit[None, :]]
            return _Piece(np.concatenate(all_t), np.vstack(all_y), area_fn, fl), True
        all_t.append(ts[1:])
        all_y.append(ys[1:])
        t0, y0 = t1, ys[-1]
        chunk *= 2.0
    return _Piece(np.concatenate(all_t), np.vstack(all_y), area_fn, fl), False


def _stop_at_ground(piece, ground):
    """``piece`` cut where the altitude first reaches ``ground`` [ft], and whether it did.

    The crossing is bracketed on the samples and located by Newton's method on dh/dt,
    each trial integrated from the sample before it, to 1e-12 s (as the q events of
    :func:`_march`).
    """
    below = np.nonzero(piece.ys[:, 1] <= ground)[0]
    if not below.size:
        return piece, False
    k = int(below[0])
    fl = piece.flow
    if k == 0:
        return _Piece(piece.ts[:1], piece.ys[:1], piece.area_fn, fl), True
    t0, y0 = piece.ts[k - 1], piece.ys[k - 1]

    def height(tt):
        yy = fl.end(y0, t0, tt)
        return yy[1] - ground, fl.rates(tt, yy)[1]
    t_hit = piece.ts[k] if height(piece.ts[k])[0] >= 0.0 else root(
        height, t0, piece.ts[k], _EVENT_TOL)
    y_hit = fl.end(y0, t0, t_hit)
    y_hit[1] = ground  # it is there to the event's 1e-12 s (a 1e-9 ft rounding otherwise)
    return _Piece(np.append(piece.ts[:k], t_hit), np.vstack([piece.ys[:k], y_hit]),
                  piece.area_fn, fl), True


def _fill_d(area, cd):
    # fill_diameter as a float (inside ``simulate`` its argument of that name hides it)
    return float(fill_diameter(area, cd))


def _alt_at_start(stages, alt0):
    return stages[-1].altitude_end if stages else alt0


_DH = 1.0  # finite-difference step of d rho / dh [ft]


def _drho_dh(rho_of, h):
    """d rho / dh [slug/ft^4] by a central difference over +-_DH (0 for constant density)."""
    return (rho_of(h + _DH) - rho_of(h - _DH)) / (2.0 * _DH)


def _equations(area_fn, payload, g, weight, rho_of, vertical=False):
    """Right-hand side and Jacobian of :func:`recopt.core.dynamics.rates` for scipy's LSODA.

    The Jacobian is analytic except d rho / dh, a central difference over +-1 ft of
    the density model (0 for constant density).
    """
    rates, jacobian = dynamics.rates, dynamics.rates_jacobian

    def rhs(t, y):
        return rates(y[1], y[2], y[3], area_fn(t) + payload, rho_of(y[1]), weight, g,
                     vertical=vertical)

    def jac(t, y):
        h = y[1]
        return jacobian(h, y[2], y[3], area_fn(t) + payload, rho_of(h), _drho_dh(rho_of, h),
                        weight, g, vertical=vertical)

    return rhs, jac


def _samples(pc, payload, rho_arr):
    """Density, q, drag area (canopy + payload) and Mach number at the samples of a piece.

    Computed once per piece: the stage's peaks and the histories read the same samples,
    and the standard atmosphere's speed of sound is the costly part.
    """
    if pc.samples is None:
        ys = pc.ys
        rho = rho_arr(ys[:, 1])
        q = dynamics.dynamic_pressure(rho, ys[:, 2])
        # the drag-area laws are elementwise arithmetic: one call on every sample time
        cds = np.broadcast_to(pc.area_fn(pc.ts), pc.ts.shape) + payload
        mach = ys[:, 2] / np.asarray(_atm.speed_of_sound(ys[:, 1]), dtype=float)
        pc.samples = (rho, q, cds, mach)
    return pc.samples


def _stage_peaks(stage_pieces, payload, rho_arr, y_end, area):
    """Largest drag force (canopy + payload), Mach number and canopy drag force of a stage."""
    best_f, best_m, best_c = 0.0, 0.0, 0.0
    for pc in stage_pieces:
        ts = pc.ts
        if len(ts) < 2:
            continue
        _, q, cds, mach = _samples(pc, payload, rho_arr)
        for extra, which in ((payload, "all"), (0.0, "canopy")):
            force = q * (cds - payload + extra)
            k = int(np.argmax(force))
            f = float(force[k])
            if 0 < k < len(ts) - 1:  # interior maximum (filling): refine between the samples
                f = max(f, _refined_peak(pc, k, extra))
            if which == "all":
                best_f = max(best_f, f)
            else:
                best_c = max(best_c, f)
        best_m = max(best_m, float(np.max(mach)))
    if not any(len(pc.ts) > 1 for pc in stage_pieces):
        rho = float(rho_arr(y_end[1]))
        q_end = float(dynamics.dynamic_pressure(rho, y_end[2]))
        best_f, best_c = q_end * (area + payload), q_end * area
        best_m = float(y_end[2] / _atm.speed_of_sound(y_end[1]))
    return best_f, best_m, best_c


def _refined_peak(pc, k, extra):
    """Largest q ((C_D S)(t) + extra) [lbf] next to sample k, an interior maximum of a piece.

    Where dF/dt falls through 0 between sample k and a neighbour, by Newton's method on
    d2F/dt2, each trial integrated from the sample before it; 0 if dF/dt does not turn
    there (the largest sample then stands).
    """
    fl, ts, ys = pc.flow, pc.ts, pc.ys

    def slope_at(i):
        return fl.force(ts[i], ys[i], extra)[1]
    i = k if slope_at(k) > 0.0 else k - 1
    if not slope_at(i) > 0.0 >= slope_at(i + 1):
        return 0.0

    def slope(tt):
        _, rate, curvature = fl.force(tt, fl.end(ys[i], ts[i], tt), extra)
        return rate, curvature
    t_peak = root(slope, ts[i], ts[i + 1], 1e-9 * max(1.0, ts[-1]))
    return fl.force(t_peak, fl.end(ys[i], ts[i], t_peak), extra)[0]


def _histories(pieces, payload, rho_arr):
    cols = {k: [] for k in ("time", "downrange", "altitude", "speed", "flight_path_angle",
                            "dynamic_pressure", "drag_area", "drag_force", "density", "mach",
                            "stage")}
    for number, stage_pieces in enumerate(pieces, start=1):
        for pc in stage_pieces:
            cols["stage"].append(np.full(len(pc.ts), number))
            ts, ys = pc.ts, pc.ys
            rho, q, a, mach = _samples(pc, payload, rho_arr)
            cols["time"].append(ts)
            cols["downrange"].append(ys[:, 0])
            cols["altitude"].append(ys[:, 1])
            cols["speed"].append(ys[:, 2])
            cols["flight_path_angle"].append(np.degrees(ys[:, 3]))
            cols["dynamic_pressure"].append(q)
            cols["drag_area"].append(a)
            cols["drag_force"].append(q * a)
            cols["density"].append(rho)
            cols["mach"].append(mach)
    return {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in cols.items()}


def _warn(result, mach_limit, problem):
    mach = result.mach_max
    if mach > mach_limit:
        worst = max(result.stages, key=lambda s: s.mach_max)
        sup = " (supersonic)" if mach > 1.0 else ""
        text = (f"Mach {mach:.3f}{sup} exceeds {mach_limit:g} (stage {worst.stage}): the report's "
                f"technique assumes subsonic flight (Sec. V.A.5); compressibility is not modelled")
        result.warnings.append(text)
        warnings.warn(text, MachWarning, stacklevel=3)
    flown = result.settings.get("inflation") is not None
    what = "the simulated peak load" if flown else "the closed form's opening load X_S q CDS"
    for s, load in zip(result.stages, result.stage_loads()):
        if load > problem.design_limit_load * (1.0 + 1e-9):
            result.warnings.append(Message(
                "stage {n} opens at q = {q:.1f}: {what} = {load:,.0f} exceeds DLL = {dll:,.0f}",
                n=s.stage, q=Quantity(s.q_start, "pressure"), what=what,
                load=Quantity(load, "force"), dll=Quantity(problem.design_limit_load, "force")))
    h_end = result.final_altitude
    if result.stages[-1].end_trigger == "ground":
        warnings.warn(result.message, UserWarning, stacklevel=3)
    elif problem.final_altitude is not None and h_end < problem.final_altitude:
        text = Message("final altitude {h:,.0f} is below ALT_F = {alt_f:,.0f}",
                       h=Quantity(h_end, "length"),
                       alt_f=Quantity(problem.final_altitude, "length"))
        result.warnings.append(text)
    if not result.success:
        result.warnings.append(result.message)


# ---------------------------------------------------------------------------
# Many vertical step-drag cases at once
# ---------------------------------------------------------------------------


@dataclass
class BatchResult:
    """Vectorised vertical step-drag simulations (report units; arrays over cases).

    Attributes
    ----------
    t_end, q_end, altitude_loss : numpy.ndarray, shape (cases, stages)
        End time from deployment [s], dynamic pressure at the end [psf] and cumulative
        altitude loss [ft] of every stage.
    final_time, final_altitude_loss, final_q : numpy.ndarray, shape (cases,)
    reached : numpy.ndarray of bool
        False where the last stage did not reach final_q within the horizon.
    method : str
        What was integrated and how.
    """

    t_end: np.ndarray
    q_end: np.ndarray
    altitude_loss: np.ndarray
    final_time: np.ndarray
    final_altitude_loss: np.ndarray
    final_q: np.ndarray
    reached: np.ndarray
    method: str
    #: q(t) [psf] and altitude loss(t) [ft] at ``record_times``, shape (cases, times);
    #: None unless asked for
    q_history: np.ndarray | None = None
    altitude_history: np.ndarray | None = None


_ALL = slice(None)  # every case of a batch


class _Recorder:
    """q and altitude loss of every case at fixed times, filled step by step.

    Between two integration steps the values are interpolated linearly (the steps are a
    small fraction of a stage); after a flight's end it holds its final values; where a
    flight was not integrated (never reaching final_q, stopped early) the values are NaN.
    """

    def __init__(self, times, cases):
        self.times = np.asarray(times, dtype=float)
        if self.times.ndim != 1 or np.any(np.diff(self.times) < 0.0):
            raise ProblemError("record_times", times, "a one-dimensional increasing array [s]")
        self.q = np.full((cases, self.times.size), np.nan)
        self.z = np.full_like(self.q, np.nan)

    def start(self, q, z):
        at_zero = self.times <= 0.0
        self.q[:, at_zero] = np.asarray(q)[:, None]
        self.z[:, at_zero] = np.asarray(z)[:, None]

    def step(self, idx, t0, t1, q0, q1, z0, z1):
        """Fill the times in (t0, t1] of the cases ``idx`` (index array or _ALL)."""
        rows = np.arange(self.q.shape[0])[idx]
        j = np.searchsorted(self.times, t0, side="right")
        last = np.searchsorted(self.times, t1, side="right")
        span = np.where(t1 > t0, t1 - t0, 1.0)
        while True:
            take = np.nonzero(j < last)[0]
            if take.size == 0:
                return
            jj = j[take]
            frac = (self.times[jj] - t0[take]) / span[take]
            self.q[rows[take], jj] = q0[take] + frac * (q1[take] - q0[take])
            self.z[rows[take], jj] = z0[take] + frac * (z1[take] - z0[take])
            j[take] += 1

    def finish(self, t_final, q_final, z_final, reached):
        after = (self.times[None, :] > t_final[:, None]) & reached[:, None]
        self.q = np.where(after, q_final[:, None], self.q)
        self.z = np.where(after, z_final[:, None], self.z)


def simulate_batch(q0, drag_areas, cutter_times, weight, gravity, final_q, *,
                   density=None, deployment_altitude=None, atmosphere="constant",
                   payload_drag_area=0.0, substeps=200, horizon=600.0, dive_angle=90.0,
                   density_scale=1.0, record_times=None) -> BatchResult:
    """Integrate many vertical, step-drag, cutter-timed descents at once (numpy).

    Parameters
    ----------
    q0 : array, shape (cases,)
        Deployment dynamic pressure. [psf]
    drag_areas : array, shape (cases, stages)
        Canopy drag area of each stage. [ft^2]
    cutter_times : array, shape (cases, stages - 1)
        Time from deployment at which each reefed stage's cutter fires. [s]
    weight, gravity : float or array (cases,)
        W_T [lbf], g [ft/s^2].
    final_q : float or array (cases,)
        Dynamic pressure that ends the last stage. [psf]
    density : float or array, optional
        Constant density [slug/ft^3] (``atmosphere="constant"``).
    deployment_altitude : float or array, optional
        ALT_0 [ft] (needed for ``atmosphere="standard"``).
    atmosphere : {"constant", "standard"}
    payload_drag_area : float or array
        [ft^2]
    substeps : int
        Fixed steps per reefed stage (each stage of each case is cut into this many
        equal steps, so every cutter time is a step end).
    horizon : float
        Longest last stage [s].
    dive_angle : float or array (cases,)
        Initial flight-path angle theta_0 below the horizontal, in (0, 90] [deg]; 90
        (vertical, the default) integrates the vertical equations only.
    density_scale : float or array (cases,)
        Factor on the model's density (a dispersed atmosphere) [-].
    record_times : array, optional
        Increasing times from deployment [s] at which q and the altitude loss of every
        case are recorded (``BatchResult.q_history``, ``altitude_history``): linear
        between integration steps, held at the final values after a case's end, NaN
        where a case was not integrated.

    Returns
    -------
    BatchResult

    Notes
    -----
    What this is: the classical explicit Runge-Kutta method of order 4 with a fixed
    step, on the vertical equations dh/dt = -V, dV/dt = g - g q (C_D S + (C_D S)_M/S)
    / W_T (:func:`recopt.core.dynamics.rates`; planar, with the flight-path angle as a third
    state, when a dive angle is below 90 deg), applied to all cases in one numpy array.
    It is not the stiff integrator of
    :func:`simulate`: at these steps (a stage of seconds over 200 steps, against the
    time constant V_T / (2 g) of one to several seconds) the ODE is not stiff and RK4
    is stable and accurate to about 1e-8 relative. The last stage runs with steps of
    its own time scale V_T / g / 50 until q falls below final_q; the crossing is
    then located by a few secant iterations on the length of the last step (each a
    full RK4 step from the bracketing state), so the end time is exact to the
    scheme's order. Constant or standard density; no filling time (use
    :func:`simulate` for that).
    """
    if atmosphere not in ATMOSPHERES:
        raise ProblemError("atmosphere", atmosphere, f"one of {', '.join(ATMOSPHERES)}")
    areas = np.atleast_2d(np.asarray(drag_areas, dtype=float))
    cases, count = areas.shape
    cut = np.asarray(cutter_times, dtype=float).reshape(cases, count - 1)
    q0 = np.broadcast_to(np.asarray(q0, dtype=float), (cases,))
    W = np.broadcast_to(np.asarray(weight, dtype=float), (cases,))
    g = np.broadcast_to(np.asarray(gravity, dtype=float), (cases,))
    qf = np.broadcast_to(np.asarray(final_q, dtype=float), (cases,))
    P = np.broadcast_to(np.asarray(payload_drag_area, dtype=float), (cases,))
    theta = np.broadcast_to(np.asarray(dive_angle, dtype=float), (cases,))
    scale = np.broadcast_to(np.asarray(density_scale, dtype=float), (cases,))
    if not np.all((theta > 0.0) & (theta <= 90.0)):
        raise ProblemError("dive_angle", dive_angle, "dive angles in (0, 90] deg")
    vertical = bool(np.all(theta == 90.0))
    if atmosphere == "constant":
        if density is None:
            raise ProblemError("density", None, "a constant density is needed [slug/ft^3]")
        rho_c = np.broadcast_to(np.asarray(density, dtype=float), (cases,))

        rho_c = rho_c * scale

        def rho_of(h, idx=_ALL):
            return rho_c[idx]
        alt0 = np.zeros(cases) if deployment_altitude is None else np.broadcast_to(
            np.asarray(deployment_altitude, dtype=float), (cases,))
    else:
        if deployment_altitude is None:
            raise ProblemError("deployment_altitude", None,
                               "ALT_0 [ft] is needed with the standard atmosphere")
        alt0 = np.broadcast_to(np.asarray(deployment_altitude, dtype=float), (cases,))

        def rho_of(h, idx=_ALL):
            return scale[idx] * np.asarray(_atm.density(h), dtype=float)

    # every per-case function takes the indices of the cases its arrays hold (all of them,
    # or the last stage's cases still flying)
    y = (alt0.astype(float).copy(), np.sqrt(2.0 * q0 / rho_of(alt0)), np.radians(theta))

    def q_of(state, idx=_ALL):
        return dynamics.dynamic_pressure(rho_of(state[0], idx), state[1])

    def f(state, cds, idx):
        hh, vv, gg = state
        rate = dynamics.rates(hh, vv, gg, cds, rho_of(hh, idx), W[idx], g[idx],
                              vertical=vertical)
        return rate[1], rate[2], rate[3]

    def rk4(state, cds, dt, idx=_ALL):
        k1 = f(state, cds, idx)
        k2 = f(tuple(x + 0.5 * dt * k for x, k in zip(state, k1)), cds, idx)
        k3 = f(tuple(x + 0.5 * dt * k for x, k in zip(state, k2)), cds, idx)
        k4 = f(tuple(x + dt * k for x, k in zip(state, k3)), cds, idx)
        return tuple(x + dt / 6.0 * (a + 2 * b + 2 * c + d)
                     for x, a, b, c, d in zip(state, k1, k2, k3, k4))

    t_end = np.zeros((cases, count))
    q_end = np.zeros((cases, count))
    z_end = np.zeros((cases, count))
    t = np.zeros(cases)
    rec = None if record_times is None else _Recorder(record_times, cases)
    if rec is not None:
        q_rec, z_rec = q_of(y), alt0 - y[0]
        rec.start(q_rec, z_rec)
    for n in range(count - 1):
        cds = areas[:, n] + P
        dt = (cut[:, n] - t) / substeps
        for i in range(substeps):
            y = rk4(y, cds, dt)
            if rec is not None:
                t_new = cut[:, n] if i == substeps - 1 else t + (i + 1) * dt
                q_new, z_new = q_of(y), alt0 - y[0]
                rec.step(_ALL, t + i * dt, t_new, q_rec, q_new, z_rec, z_new)
                q_rec, z_rec = q_new, z_new
        t = cut[:, n].copy()
        t_end[:, n], q_end[:, n], z_end[:, n] = t, q_of(y), alt0 - y[0]
    # last stage: march until q <= q_F, then secant on the last step's length
    cds = areas[:, -1] + P
    v_t = np.sqrt(2.0 * W / (rho_of(y[0]) * cds))
    dt = v_t / g / 50.0
    reached = q_of(y) <= qf
    step_t = np.zeros(cases)
    yb = tuple(x.copy() for x in y)  # state at the start of the bracketing step
    q_terminal = W / cds
    idx = np.nonzero(~reached)[0]  # the cases still flying, and their states
    ya = tuple(x[idx] for x in y)
    elapsed = np.zeros(idx.size)
    while idx.size:
        # q can no longer fall to q_F once q_T sin(gamma) >= q_F: at q = q_F the speed
        # would grow (g sin(gamma) >= the drag's g q_F / q_T) and the density does not fall
        # on the way down; such flights end here (not reached) instead of at the horizon
        never = (q_of(ya, idx) > qf[idx]) & (q_terminal[idx] * np.sin(ya[2]) >= qf[idx])
        yn = rk4(ya, cds[idx], dt[idx], idx)
        q_next = q_of(yn, idx)
        if rec is not None:
            t_now = t[idx] + elapsed
            rec.step(idx, t_now, t_now + dt[idx], q_of(ya, idx), q_next,
                     alt0[idx] - ya[0], alt0[idx] - yn[0])
        crossed = ~never & (q_next <= qf[idx])
        hit = idx[crossed]
        for full, part in zip(yb, ya):
            full[hit] = part[crossed]
        step_t[hit] = elapsed[crossed]
        reached[hit] = True
        elapsed = elapsed + dt[idx]
        flying = ~never & ~crossed & (elapsed <= horizon)
        idx, ya, elapsed = idx[flying], tuple(x[flying] for x in yn), elapsed[flying]
    # secant on tau in [0, dt] with g(tau) = q(rk4(yb, tau)) - q_F
    lo, hi = np.zeros(cases), np.where(reached, dt, 0.0)
    glo = q_of(yb) - qf
    ghi = q_of(rk4(yb, cds, hi)) - qf
    for _ in range(30):
        denom = np.where(ghi - glo == 0.0, 1.0, ghi - glo)
        tau = np.where(ghi - glo == 0.0, hi, hi - ghi * (hi - lo) / denom)
        tau = np.clip(tau, 0.0, np.maximum(hi, lo) * 1.0 + 0.0)
        gt = q_of(rk4(yb, cds, tau)) - qf
        lo, glo, hi, ghi = hi, ghi, tau, gt
        if np.all(np.abs(gt) <= 1e-12 * qf):
            break
    already = q_of(yb) <= qf
    tau = np.where(already & (step_t == 0.0) & (hi == 0.0), 0.0, hi)
    yf = rk4(yb, cds, tau)
    t_fin = t + step_t + tau
    t_end[:, -1] = t_fin
    q_end[:, -1] = q_of(yf)
    z_end[:, -1] = alt0 - yf[0]
    plane = "vertical" if vertical else "planar (dive angle)"
    if rec is not None:
        rec.finish(t_fin, q_end[:, -1], z_end[:, -1], reached)
    return BatchResult(t_end=t_end, q_end=q_end, altitude_loss=z_end, final_time=t_fin,
                       final_altitude_loss=alt0 - yf[0], final_q=q_end[:, -1],
                       reached=reached,
                       method=(f"{plane} point mass, step drag, cutter times; fixed-step "
                               f"explicit RK4 ({substeps} steps per reefed stage), secant on the "
                               f"last step for q_F; atmosphere {atmosphere}"),
                       q_history=None if rec is None else rec.q,
                       altitude_history=None if rec is None else rec.z)


def batch_inputs(designs):
    """Arrays for :func:`simulate_batch` from a list of designs with the same N.

    Returns
    -------
    dict
        Keyword arguments of :func:`simulate_batch` (constant density, the designs'
        q_DRN as final_q).
    """
    count = designs[0].operating_stages
    if any(d.operating_stages != count for d in designs):
        raise ProblemError("designs", [d.operating_stages for d in designs],
                           "every design of a batch must have the same number of stages")
    return {
        "q0": np.array([d.q0 for d in designs]),
        "drag_areas": np.array([d.stages.drag_area for d in designs], dtype=float),
        "cutter_times": np.array([d.stages.t[:-1] for d in designs], dtype=float),
        "weight": np.array([d.problem.weight for d in designs]),
        "gravity": np.array([d.problem.gravity for d in designs]),
        "final_q": np.array([d.stages.q_disreef[-1] for d in designs]),
        "density": np.array([d.problem.density for d in designs]),
        "deployment_altitude": np.array([d.problem.deployment_altitude for d in designs]),
        "payload_drag_area": np.array([d.problem.payload_drag_area for d in designs]),
    }


def point_mass_equations(area_fn, payload_drag_area, gravity, weight, density_of,
                         vertical=False):
    """Right-hand side and Jacobian of the simulator's planar point-mass equations.

    Parameters
    ----------
    area_fn : callable
        Canopy drag area at time t [ft^2].
    payload_drag_area : float
        (C_D S)_M/S [ft^2].
    gravity : float
        g. [ft/s^2]
    weight : float
        W_T. [lbf]
    density_of : callable
        rho [slug/ft^3] at altitude h [ft].
    vertical : bool
        Keep the flight vertical exactly (gamma = 90 deg).

    Returns
    -------
    (rhs, jac)
        Functions of (t, y) with y = (x [ft], h [ft], V [ft/s], gamma [rad]), for
        ``scipy.integrate.odeint(..., tfirst=True)``.
    """
    return _equations(area_fn, payload_drag_area, gravity, weight, density_of, vertical)
