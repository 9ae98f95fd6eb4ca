"""The warnings ``recopt design`` prints on stderr, written once: the CLI prints them and
the review report shows them."""

from __future__ import annotations

import math

__all__ = ["mach_warning", "design_warnings", "envelope_mach_note"]


def mach_warning(d, units="report"):
    """``recopt simulate``'s Mach warning (its default limit), of the design's deployment,
    where the design is fastest, or None: at the design's density, the speed a
    constant-density flight starts at, else at the standard atmosphere's density at ALT_0,
    the speed ``--atmosphere standard`` starts at (faster where the design density is a
    mean with the denser air below); that it is unknown where ALT_0 is outside the standard
    atmosphere's tables, whose speed of sound it takes."""
    from recopt.core import atmosphere
    from recopt.simulator.inputs import DEFAULT_MACH_WARNING, mach_warning_text

    altitude = float(d.problem.deployment_altitude)
    low, high = atmosphere.ALTITUDE_RANGE
    if not low <= altitude <= high:  # beyond the tables their formulas are extrapolated
        from recopt.units import Message, Quantity, text

        return text(Message("the Mach number at deployment is unknown: ALT_0 = {h:,.0f} is "
                            "outside the standard atmosphere's tables ({low:,.0f} to "
                            "{high:,.0f}), whose speed of sound it takes",
                            h=Quantity(altitude, "length"), low=Quantity(low, "length"),
                            high=Quantity(high, "length")), units)
    warning = mach_warning_text(d.deployment_mach, DEFAULT_MACH_WARNING, "at deployment")
    if warning is not None or not d.operating_stages:
        return warning
    rho = float(atmosphere.density(altitude))
    mach = d.deployment_mach_at(rho)
    where = (f"at deployment in the standard atmosphere: its density at ALT_0 is "
             f"{rho / float(d.problem.density):.3g} times the design density; Mach "
             f"{d.deployment_mach:.3f} at the design density")
    return mach_warning_text(mach, DEFAULT_MACH_WARNING, where)


def design_warnings(d, units="report", atmosphere=None) -> list:
    """Every warning ``recopt design`` prints of design ``d``, in ``units``: the Mach
    number at deployment, and the defaults a designer should not rely on.

    ``atmosphere`` "standard": the design is flown in the standard atmosphere (a
    trajectory Monte Carlo), so its Mach number at deployment is the one at the standard
    atmosphere's density at ALT_0, the speed those flights start at, whatever the design
    density's."""
    from recopt.output.text import default_warnings

    mach = (_standard_mach_warning(d, units) if atmosphere == "standard"
            else mach_warning(d, units))
    return ([] if mach is None else [mach]) + default_warnings(d.problem)


def _standard_mach_warning(d, units):
    """:func:`mach_warning` of a flight that starts in the standard atmosphere at ALT_0."""
    from recopt.core import atmosphere
    from recopt.simulator.inputs import DEFAULT_MACH_WARNING, mach_warning_text

    altitude = float(d.problem.deployment_altitude)
    low, high = atmosphere.ALTITUDE_RANGE
    if not low <= altitude <= high:  # no density there: mach_warning's own sentence
        return mach_warning(d, units)
    return mach_warning_text(d.deployment_mach_at(float(atmosphere.density(altitude))),
                             DEFAULT_MACH_WARNING, "at deployment in the standard atmosphere")


#: the q0 columns of an envelope's rows, each a largest deployment q0 [psf]
_ENVELOPE_Q0 = ("equal_alpha_q0", "optimal_q0", "trajectory_q0")


def envelope_mach_note(rows, keys, problem):
    """The note of an envelope (rows in report units) whose largest q0 deploys above Mach
    0.8 at some point, or None: ``recopt design``'s Mach warning of each point's designs,
    the speed at q0 at the point's design density or in the standard atmosphere at its
    ALT_0, whichever is faster, over the speed of sound there. A point outside the
    standard atmosphere's tables has no speed of sound and is not counted."""
    from recopt.core import atmosphere
    from recopt.problem import unit_kind
    from recopt.simulator.inputs import DEFAULT_MACH_WARNING
    from recopt.units import SI_UNITS, Message, Quantity

    low, high = atmosphere.ALTITUDE_RANGE
    above, worst = 0, None
    for r in rows:
        altitude = float(r.get("deployment.altitude", problem.deployment_altitude))
        q0s = [r.get(c) for c in _ENVELOPE_Q0]
        q0s = [q for q in q0s if isinstance(q, float) and math.isfinite(q)]
        if not q0s or not low <= altitude <= high:
            continue
        densities = [float(atmosphere.density(altitude))]
        if r.get("density") is not None:
            densities.append(float(r["density"]))
        mach = math.sqrt(2.0 * max(q0s) / min(densities)) / float(
            atmosphere.speed_of_sound(altitude))
        if mach > DEFAULT_MACH_WARNING:
            above += 1
            if worst is None or mach > worst[0]:
                worst = (mach, r)
    if worst is None:
        return None
    mach, r = worst
    where, values = [], {}
    for i, k in enumerate(keys):
        try:
            kind = unit_kind(k)
        except (KeyError, TypeError):
            kind = None
        kind = kind if kind in SI_UNITS else "dimensionless"  # a count or a ratio
        where.append(f"{k} = {{v{i}:,.6g}}")
        values[f"v{i}"] = Quantity(float(r[k]), kind)
    return Message(
        f"the largest q0 deploys above Mach {DEFAULT_MACH_WARNING:g} at {above} of "
        f"{len(rows)} points (up to Mach {mach:.3f}, at {', '.join(where)}; the speed at q0 "
        "at the design density or in the standard atmosphere at ALT_0, whichever is faster, "
        "over the speed of sound there): the report's technique assumes subsonic flight "
        "(Sec. V.A.5); compressibility is not modelled", **values)
