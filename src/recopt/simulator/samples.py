"""What a flight's samples say: each stage's peak load and Mach number, the time histories,
and the warnings (Mach, DLL, ground, ALT_F) of a simulated trajectory."""

from __future__ import annotations

import math
import warnings

import numpy as np

from recopt.core import atmosphere as _atm
from recopt.core import dynamics
from recopt.simulator.flow import root
from recopt.simulator.inputs import mach_warning_text
from recopt.simulator.results import LOAD_RTOL, MachWarning, largest
from recopt.units import Message, Quantity

__all__ = ["samples", "sample_all", "stage_peaks", "histories", "mach_warnings", "warn"]


def samples(pc, payload, rho_arr):
    """Density, q, drag area (canopy + payload) and Mach number at the samples of a piece.

    Computed once per piece: the stage's peaks and the histories read the same samples.
    """
    if pc.samples is None:
        h = pc.ys[:, 1]
        _sample(pc, payload, rho_arr(h), _sound(h))
    return pc.samples


def sample_all(pieces, payload, rho_arr) -> None:
    """:func:`samples` of every piece, the atmosphere (the density model and the standard
    atmosphere's speed of sound, the costly part) evaluated once on all their altitudes."""
    todo = [pc for pc in pieces if pc.samples is None]
    if not todo:
        return
    h = np.concatenate([pc.ys[:, 1] for pc in todo])
    rho, sound = rho_arr(h), _sound(h)
    start = 0
    for pc in todo:
        part = slice(start, start + len(pc.ts))
        _sample(pc, payload, rho[part], sound[part])
        start = part.stop


def _sound(altitude):
    """The standard atmosphere's speed of sound [ft/s], NaN outside its tables: beyond
    them its layers' formulas are extrapolated (a temperature that falls through 0 K
    some 300,000 ft above their top), so the Mach number there is unknown."""
    low, high = _atm.ALTITUDE_RANGE
    h = np.asarray(altitude, dtype=float)
    return np.where((h >= low) & (h <= high), _atm.speed_of_sound(h), np.nan)


def _sample(pc, payload, rho, sound):
    """Set ``pc.samples`` from the density and the speed of sound at its samples."""
    ys = pc.ys
    q = dynamics.dynamic_pressure(rho, ys[:, 2])
    # the drag-area laws are elementwise arithmetic: one call on every sample time
    cds = np.broadcast_to(pc.area_fn(pc.ts), pc.ts.shape) + payload
    mach = ys[:, 2] / np.asarray(sound, dtype=float)
    pc.samples = (rho, q, cds, mach)


def stage_peaks(stage_pieces, payload, rho_arr, y_end, area):
    """Largest drag force (canopy + payload), Mach number and canopy drag force of a stage."""
    best_f, best_m, best_c = 0.0, 0.0, 0.0
    for pc in stage_pieces:
        ts = pc.ts
        if len(ts) < 2:
            continue
        _, q, cds, mach = samples(pc, payload, rho_arr)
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
        best_m = largest(best_m, float(np.max(mach)))
    if not any(len(pc.ts) > 1 for pc in stage_pieces):
        rho = float(rho_arr(y_end[1]))
        q_end = float(dynamics.dynamic_pressure(rho, y_end[2]))
        best_f, best_c = q_end * (area + payload), q_end * area
        best_m = float(y_end[2] / _sound(y_end[1]))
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


def histories(pieces, payload, rho_arr):
    cols = {k: [] for k in ("time", "downrange", "altitude", "speed", "flight_path_angle",
                            "dynamic_pressure", "drag_area", "drag_force", "density", "mach",
                            "stage")}
    for number, stage_pieces in enumerate(pieces, start=1):
        for pc in stage_pieces:
            cols["stage"].append(np.full(len(pc.ts), number))
            ts, ys = pc.ts, pc.ys
            rho, q, a, mach = samples(pc, payload, rho_arr)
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


def mach_warnings(result, mach_limit) -> list:
    """The Mach sentences of a flight: its largest Mach number above ``mach_limit``, with
    the stage where it is; where the flight leaves the standard atmosphere's tables, that
    its Mach number is unknown, and the largest one within them above the limit."""
    mach = result.mach_max
    if math.isnan(mach):
        low, high = _atm.ALTITUDE_RANGE
        texts = [Message("the Mach number is unknown: the flight leaves the standard "
                         "atmosphere's tables ({low:,.0f} to {high:,.0f}), whose speed of "
                         "sound it takes", low=Quantity(low, "length"),
                         high=Quantity(high, "length"))]
        # where the tables reach, the flight may already be faster than the limit
        known = ~np.isnan(result.mach)
        if known.any():
            k = int(np.argmax(np.where(known, result.mach, -np.inf)))
            text = mach_warning_text(float(result.mach[k]), mach_limit,
                                     f"stage {int(result.stage[k])}, within the tables")
            if text is not None:
                texts.append(text)
        return texts
    if mach > mach_limit:
        worst = max(result.stages, key=lambda s: s.mach_max)
        return [mach_warning_text(mach, mach_limit, f"stage {worst.stage}")]
    return []


def warn(result, mach_limit, problem):
    for text in mach_warnings(result, mach_limit):
        result.warnings.append(text)
        warnings.warn(str(text), MachWarning, stacklevel=3)
    flown = result.settings.get("inflation") is not None
    what = "the simulated peak load" if flown else "the closed form's opening load X_S q CDS"
    for s, load in zip(result.stages, result.stage_loads()):
        if load > problem.design_limit_load * (1.0 + LOAD_RTOL):
            result.warnings.append(Message(
                # one decimal, or 3 significant digits below 10 (the stage tables' rule)
                "stage {n} opens at q = {q:" + (".1f" if abs(s.q_start) >= 10.0 else ".3g")
                + "}: {what} = {load:,.0f} exceeds DLL = {dll:,.0f}",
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

