"""Review: recopt's flights against a point mass integrated here from first principles.

The reference of every check below is this file's own model, written from the equations of
docs/trajectory.md "Trajectory simulation" and the report's Sec. V: a planar point mass with
dV/dt = g sin(gamma) - g q (C_D S) / W_T, dgamma/dt = g cos(gamma) / V, dh/dt = -V sin(gamma),
q = rho V^2 / 2, rho from this file's own 1976 U.S. Standard Atmosphere (or the file's
constant), each reefed stage ended by its cutter at the design's time from deployment, the
last at q_F, integrated by scipy's LSODA at rtol 1e-11. recopt's simulator integrates with
cvodes at rtol 1e-10; over the few hundred steps of a flight the two agree to about 5e-9
(measured), so 1e-7 relative is the tolerance: 20 times the measured gap, far below any
modelling change (a 1 % change of a drag area moves these quantities by 1e-3 or more).

The trajectory optimum is re-flown by the same model: every constraint it claims met holds
on that flight, and no small change of its hardware within the bounds is feasible and better.
"""

import math

import numpy as np
import pytest

from helpers import problem
from recopt import design
from recopt.simulator import simulate

# the crew-escape drogue opens near Mach 0.93: the simulator says so, and it is no part of
# these checks
pytestmark = pytest.mark.filterwarnings("ignore::recopt.simulator.results.MachWarning")

FT = 0.3048  # m, exact
SLUG_PER_FT3 = 14.59390293720636 / FT**3  # kg/m^3 in one slug/ft^3

# U.S. Standard Atmosphere 1976 below 86 km: geopotential base heights [m], lapse rates
# [K/m], sea-level temperature and pressure, g0, R* / M0, the Earth radius of the
# geopotential conversion (NOAA-S/T 76-1562, Table 4 and Eqs. 18, 23, 33a, 33b)
_BASE = (0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0)
_LAPSE = (-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002)
_G0, _R, _EARTH = 9.80665, 8.31432e3 / 28.9644, 6356766.0


def _layer_bases():
    t, p = [288.15], [101325.0]
    for i, lapse in enumerate(_LAPSE):
        dh = _BASE[i + 1] - _BASE[i]
        t.append(t[-1] + lapse * dh)
        p.append(p[-1] * (math.exp(-_G0 * dh / (_R * t[-2])) if lapse == 0.0
                          else (t[-1] / t[-2]) ** (-_G0 / (_R * lapse))))
    return t, p


_TB, _PB = _layer_bases()


def standard_density(altitude_ft):
    """1976 standard-atmosphere density [slug/ft^3] at a geometric altitude [ft]."""
    z = altitude_ft * FT
    h = _EARTH * z / (_EARTH + z)  # geopotential altitude
    i = max(k for k in range(len(_LAPSE)) if _BASE[k] <= h) if h >= 0.0 else 0
    lapse, dh = _LAPSE[i], h - _BASE[i]
    t = _TB[i] + lapse * dh
    p = _PB[i] * (math.exp(-_G0 * dh / (_R * _TB[i])) if lapse == 0.0
                  else (t / _TB[i]) ** (-_G0 / (_R * lapse)))
    return p / (_R * t) / SLUG_PER_FT3


def test_own_atmosphere_reproduces_the_1976_table():
    # NOAA-S/T 76-1562 Table I (geometric altitude, kg/m^3, 5 printed digits: 1e-4)
    for metres, rho in ((0.0, 1.2250), (3000.0, 0.90925), (6000.0, 0.66011),
                        (11000.0, 0.36480), (20000.0, 0.088910)):
        assert standard_density(metres / FT) * SLUG_PER_FT3 == pytest.approx(rho, rel=1e-4)


def fly(q0, p, areas, cutters, *, dive=90.0, atmosphere="constant", fill=None, shock=1.5):
    """This file's flight of step (or filling) drag areas; one dict per stage.

    ``fill``: (n, j), t_f = n D / V at the stage's opening, D the diameter of a canopy of
    the stage's own area at C_D0 = 100 / (pi 15.3^2 / 4), growing from the previous
    stage's area as (t/t_f)^j (the first stage from zero): docs/trajectory.md "Trajectory
    simulation".
    """
    from scipy.integrate import solve_ivp

    def rho(h):
        return p.density if atmosphere == "constant" else standard_density(h)

    g, w, pay = p.gravity, p.weight, p.payload_drag_area
    vertical = dive == 90.0
    y = np.array([0.0, p.deployment_altitude, math.sqrt(2 * q0 / rho(p.deployment_altitude)),
                  math.radians(dive)])
    t, prev, out = 0.0, 0.0, []
    cd0 = 100.0 / (math.pi * 15.3**2 / 4.0)
    for k, area in enumerate(areas):
        t0, last = t, k == len(areas) - 1
        t_f = 0.0 if fill is None else fill[0] * math.sqrt(4 * area / (math.pi * cd0)) / y[2]

        def s_of(tt, area=area, prev=prev, t0=t0, t_f=t_f):
            if t_f == 0.0 or tt >= t0 + t_f:
                return area
            return prev + (area - prev) * max((tt - t0) / t_f, 0.0) ** fill[1]

        def rates(tt, s, s_of=s_of):
            drag = 0.5 * rho(s[1]) * s[2] ** 2 * (s_of(tt) + pay)
            sg, cg = (1.0, 0.0) if vertical else (math.sin(s[3]), math.cos(s[3]))
            return [s[2] * cg, -s[2] * sg, g * sg - g * drag / w, g * cg / s[2]]

        def at_final_q(_t, s):
            return 0.5 * rho(s[1]) * s[2] ** 2 - p.final_q
        at_final_q.terminal = True

        q_open = 0.5 * rho(y[1]) * y[2] ** 2
        end = t0 + 1e4 if last else cutters[k]
        peak = 0.0
        for a, b in ((t0, min(t0 + t_f, end)), (min(t0 + t_f, end), end)):
            if b <= a:
                continue
            sol = solve_ivp(rates, (a, b), y, method="LSODA", rtol=1e-11, atol=1e-9,
                            dense_output=True, events=at_final_q if last else None)
            hit = last and sol.t_events[0].size > 0
            b, y = (sol.t_events[0][0], sol.y_events[0][0]) if hit else (b, sol.y[:, -1])
            ts = np.linspace(a, b, 2001)
            ys = sol.sol(ts)
            qs = 0.5 * np.array([rho(h) for h in ys[1]]) * ys[2] ** 2
            peak = max(peak, float(np.max(qs * (np.array([s_of(x) for x in ts]) + pay))))
            t = b
            if hit:
                break
        out.append({"t": t, "z": p.deployment_altitude - y[1], "q": 0.5 * rho(y[1]) * y[2] ** 2,
                    "peak": peak, "load": shock * q_open * area + q_open * pay})
        prev = s_of(t)
    return out


CASES = [("rpv_class1", 90.0, "constant", None), ("rpv_class1", 25.0, "standard", None),
         ("crew_escape", 90.0, "standard", None), ("crew_escape", 30.0, "standard", None),
         ("rpv_class1", 25.0, "standard", (8.0, 0.5)), ("crew_escape", 90.0, "constant",
                                                        (8.0, 1.0))]


@pytest.mark.parametrize("name, dive, atmosphere, fill", CASES)
def test_simulated_flight_against_own_integration(name, dive, atmosphere, fill):
    p = problem(name)
    d = design(p)
    kw = {} if fill is None else {"fill_constant": fill[0], "fill_exponent": fill[1]}
    r = simulate(d, dive_angle=dive, atmosphere=atmosphere, **kw)
    ref = fly(d.q0, p, list(d.stages.drag_area), list(d.stages.t[:-1]), dive=dive,
              atmosphere=atmosphere, fill=fill)
    assert r.success
    for st, mine in zip(r.stages, ref, strict=True):
        for what, got, want in (("end time", st.t_end, mine["t"]),
                                ("altitude loss", st.altitude_loss, mine["z"]),
                                ("q at the end", st.q_end, mine["q"]),
                                ("X_S q_open CDS", st.assumed_load, mine["load"])):
            assert got == pytest.approx(want, rel=1e-7), (
                f"{name} {dive} deg {atmosphere} fill {fill}, stage {st.stage}: expected "
                f"{what} {want:.10g} within 1e-7, got {got:.10g}")
        # the peak drag force: this file samples 2001 points per piece, so its maximum lies
        # below the true one by at most the force's curvature over half a sample spacing
        # (below 1e-6 relative here); recopt refines its peak between samples
        assert mine["peak"] * (1 - 1e-9) <= st.peak_load <= mine["peak"] * (1 + 1e-6), (
            name, st.stage, st.peak_load, mine["peak"])
    assert r.final_q == pytest.approx(p.final_q, rel=1e-9)


def _feasible(p, q0, areas, cutters, dive, atmosphere, rtol=1e-9):
    """This file's flight of the hardware: None if it breaks a limit by more than ``rtol``
    relative (the optimizer's constraints hold to 1e-6 of its FEASIBILITY_RTOL; its
    re-flights agree to 1e-8), else the end state."""
    areas, cutters = list(areas), list(cutters)
    if any(b < a for a, b in zip(areas, areas[1:])) or cutters[0] <= 0.0 or \
            any(b <= a for a, b in zip(cutters, cutters[1:])):
        return None
    if p.min_drag_area_ratio is not None and \
            areas[0] / areas[-1] < p.min_drag_area_ratio * (1 - rtol):
        return None
    if p.max_cutter_time is not None and cutters[-1] > p.max_cutter_time * (1 + rtol):
        return None
    ref = fly(q0, p, areas, cutters, dive=dive, atmosphere=atmosphere,
              shock=p.shock_factors(len(areas))[0])
    if any(s["load"] > p.design_limit_load * (1 + rtol) for s in ref):
        return None
    z, t = ref[-1]["z"], ref[-1]["t"]
    for value, limit in ((z, p.max_altitude_loss), (t, p.max_time)):
        if limit is not None and value > limit * (1 + rtol):
            return None
    if p.final_altitude is not None and p.deployment_altitude - z < p.final_altitude * (1 - rtol):
        return None
    return {"altitude": z, "time": t, "stages": ref}


OPTIMA = [("rpv_class1", "q0", 25.0, "standard"), ("crew_escape", "time", 90.0, "constant"),
          ("crew_escape", "altitude", 30.0, "standard")]


@pytest.mark.slow
@pytest.mark.parametrize("name, objective, dive, atmosphere", OPTIMA)
def test_trajectory_optimum_reflown_meets_its_limits_and_is_locally_optimal(
        name, objective, dive, atmosphere):
    from recopt.trajopt import optimize_trajectory

    p = problem(name)
    r = optimize_trajectory(p, objective, dive_angle=dive, atmosphere=atmosphere, check=False)
    assert r.success, r.message
    q0, areas, cutters = r.q0, np.array(r.drag_areas), np.array(r.cutter_times)
    mine = _feasible(p, q0, areas, cutters, dive, atmosphere)
    assert mine is not None, f"{name}: the optimum breaks a limit on this file's flight"
    # the optimum's own figures on this flight (RK4 shooting against LSODA: 1e-7)
    assert mine["altitude"] == pytest.approx(r.altitude_loss, rel=1e-7)
    assert mine["time"] == pytest.approx(r.total_time, rel=1e-7)
    for st, ref in zip(r.stages, mine["stages"], strict=True):
        assert st["load"] == pytest.approx(ref["load"], rel=1e-7)
    # the margins it reports are this flight's: (limit - value) / limit, to 1e-7
    reported = {c["name"]: c for c in r.to_dict()["constraints"]}
    if p.max_altitude_loss is not None:
        assert reported["altitude loss"]["margin"] == pytest.approx(
            1 - mine["altitude"] / p.max_altitude_loss, abs=1e-7)
    # local optimality: each drag area and cutter delay moved by +-0.1 % (an existing
    # final canopy stays), and four random directions of that size: none is feasible on
    # this flight and better than the optimum by more than 1e-7 relative (first-order
    # gains of a non-optimal point would be about 1e-3)
    free_areas = len(areas) - (1 if p.final_drag_area is not None else 0)
    rng = np.random.default_rng(0)
    moves = []
    for i in range(free_areas + len(cutters)):
        for sign in (1.0, -1.0):
            da, dc = np.zeros_like(areas), np.zeros_like(cutters)
            if i < free_areas:
                da[i] = sign * 1e-3 * areas[i]
            else:
                dc[i - free_areas] = sign * 1e-3 * cutters[i - free_areas]
            moves.append((da, dc))
    for _ in range(4):
        da = np.zeros_like(areas)
        da[:free_areas] = 1e-3 * areas[:free_areas] * rng.standard_normal(free_areas)
        moves.append((da, 1e-3 * cutters * rng.standard_normal(cutters.size)))
    for da, dc in moves:
        if objective == "q0":  # better: the same flight survives a larger q0
            assert _feasible(p, q0 * (1 + 1e-7), areas + da, cutters + dc, dive,
                             atmosphere) is None, (name, da, dc)
        else:
            other = _feasible(p, q0, areas + da, cutters + dc, dive, atmosphere)
            assert other is None or other[objective] >= mine[objective] * (1 - 1e-7), (
                name, da, dc, other and other[objective], mine[objective])
