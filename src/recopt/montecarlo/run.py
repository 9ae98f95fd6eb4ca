"""A Monte Carlo run: chunks of samples drawn, flown, summarized and streamed to disk."""

from __future__ import annotations

import math
import os
import re
import sys
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from recopt.errors import ProblemError, SolverError, check_count
from recopt.montecarlo import flight as _flight
from recopt.montecarlo.dispersions import FAILURE_KEYS, Dispersions, check_given
from recopt.montecarlo.sampling import check_dispersions, draw
from recopt.montecarlo.stats import Accumulator, Band, wilson_interval
from recopt.problem import check_problem
from recopt.procedure.result import check_design
from recopt.units import Message, Quantity, check_system, label, to_si

__all__ = ["run_montecarlo", "MonteCarloResult", "nominal_design", "trajectory_hardware",
           "DESIGNS", "DEFAULT_SAMPLES", "OUT_EXTENSIONS", "chunk_size_for", "LOAD_RTOL"]

DESIGNS = ("baseline", "optimal", "hardware")
DEFAULT_SAMPLES = 10_000
#: the file types of the sample table (``out``): Parquet, or CSV by its name
OUT_EXTENSIONS = (".parquet", ".csv")
#: a load counts as above DLL beyond this relative slack (Constraint.met's)
LOAD_RTOL = 1e-9
_CHUNK = {"closed-form": 100_000, "trajectory": 2_000}
#: most samples of a run (a closed-form run streams 10^8 in bounded memory)
MAX_SAMPLES = 10**9
#: most samples of a chunk (one chunk's arrays are in memory at once) and most chunks
MAX_CHUNK, MAX_CHUNKS = 1_000_000, 1_000_000
_HIST_KEEP = 200_000  # loads per stage kept for the histogram plot
_BAND_POINTS = 201  # time points of the q(t) / altitude(t) band
_BAND_PILOT = 256  # flights of the pilot that fixes the band's time span and ranges
_BAND_KEYS = ("q", "altitude_loss")
_PILOT_CHUNK = 2**31 - 1  # the pilot's random streams: a chunk index no run reaches
#: unit kind of each column of the sample table (a stage's or cutter's "_k" left off)
_COLUMN_KINDS = {"dynamic_pressure": "pressure", "weight": "force", "altitude": "length",
                 "dive_angle": "angle", "drag_area": "area", "cutter_time": "time",
                 "q_open": "pressure", "load": "force", "stage_end": "time",
                 "total_time": "time", "altitude_loss": "length", "final_q": "pressure"}


def chunk_size_for(model: str) -> int:
    """Samples per chunk (part of what fixes the table: seed, samples, chunk size)."""
    if model not in _CHUNK:
        raise ProblemError("--model", model, f"one of {', '.join(_CHUNK)}")
    return _CHUNK[model]


def nominal_design(problem, which="baseline", objective=None, free=None, model="closed-form",
                   dive_angle=90.0, atmosphere="constant"):
    """The design whose hardware is flown, and a note on where it comes from.

    ``baseline``: what ``recopt design`` gives for the file; ``hardware``: the file's
    ``[design] drag_areas`` and ``cutter_times`` (ProblemError if absent); ``optimal``:
    the closed-form optimizer's design, or with ``model="trajectory"`` the trajectory
    optimizer's (:func:`recopt.trajopt.optimize_trajectory` at ``dive_angle`` and
    ``atmosphere``), its hardware given back to :func:`recopt.procedure.design`.
    """
    from recopt.procedure import design

    check_problem(problem)
    if which not in DESIGNS:
        raise ProblemError("--design", which, f"one of {', '.join(DESIGNS)}")
    if which != "optimal" and (objective or free):
        raise ProblemError("--objective/--free", objective or free, "only with --design optimal")
    if which == "hardware":
        if not problem.design.hardware:
            raise ProblemError("--design", "hardware",
                               "needs [design] drag_areas = [...] and cutter_times = [...] in "
                               "the problem file", problem.source)
        return design(problem), "the file's hardware ([design] drag_areas, cutter_times)"
    if which == "baseline":
        d = design(problem)
        return d, f"the design `recopt design` gives ({d.method})"
    kwargs = {}
    if objective:
        kwargs["objective"] = objective
    if free:
        kwargs["free"] = free
    if model == "trajectory":
        from recopt.trajopt import optimize_trajectory

        res = optimize_trajectory(problem, dive_angle=dive_angle, atmosphere=atmosphere,
                                  check=False, **kwargs)
        if not res.success:
            raise _no_optimum(problem, "the trajectory optimizer", res)
        return trajectory_hardware(problem, res), (
            f"the trajectory optimum ({res.objective}, dive angle {dive_angle:g} deg, "
            f"{atmosphere} density)")
    from recopt.optimizer import optimize

    res = optimize(problem, check=False, diagnose=False, **kwargs)
    if not res.success:
        raise _no_optimum(problem, "recopt optimize", res)
    return res.design, f"the closed-form optimum ({res.objective})"


def _no_optimum(problem, solver: str, res) -> SolverError:
    """The answer "no optimal design to fly" (exit 1, as recopt simulate gives it): an
    infeasible or unconverged problem is not bad input."""
    return SolverError(f"{problem.source}: --design optimal: {solver} did not succeed "
                       f"({res.status}): {res.message}; nothing flown")


def trajectory_hardware(problem, result):
    """The hardware of a trajectory optimum as a Design of ``problem`` (its limits).

    Its drag areas, cutter delays and q0 are flown as given ([design] hardware).
    """
    from recopt.procedure import design

    hardware = problem.with_values(deployment_q=float(result.q0)).with_design(
        drag_areas=tuple(float(a) for a in result.drag_areas),
        cutter_times=tuple(float(t) for t in result.cutter_times), alpha=None,
        last_alpha=None, deployment_q="given", operating_stages=None,
        stages_per_parachute=tuple(result.parachute.count(m)
                                   for m in range(1, max(result.parachute) + 1)))
    return design(hardware)


@dataclass
class MonteCarloResult:
    """Statistics of a Monte Carlo run (report units)."""

    nominal: object  #: recopt.montecarlo.flight.Nominal: the hardware flown
    design_note: str
    samples: int
    seed: int
    chunk_size: int
    dispersions: Dispersions
    stages: list  #: per stage: load summary, nominal load, p_exceed and its Wilson CI
    altitude_loss: dict
    final_q: dict
    total_time: dict
    limits: dict  #: limit name -> {limit, p_exceed, p_exceed_ci, exceed}
    any_exceed: dict  #: p_exceed of any stage's load above DLL, with its CI
    not_reached: int
    failed_samples: int  #: samples with a drawn failure (summarized apart)
    failures: list  #: outcome of each failure case, apart from the dispersed samples
    nominal_flight: dict  #: the undispersed hardware flown by the same model
    seconds: float = 0.0
    workers: object = None
    outputs: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    histograms: list = field(default_factory=list, repr=False)  #: loads kept per stage
    band: dict | None = field(default=None, repr=False)
    percentiles: dict = field(default_factory=dict)  #: how the percentiles were computed

    def to_dict(self) -> dict:
        """The JSON object of ``recopt montecarlo --json``."""
        n = self.nominal
        return {
            "samples": self.samples, "seed": self.seed, "chunk_size": self.chunk_size,
            "model": n.model, "dive_angle": n.dive_angle, "atmosphere": n.atmosphere,
            "design": {"note": self.design_note, "q0": n.q0, "drag_areas": list(n.drag_areas),
                       "cutter_times": list(n.cutter_times),
                       "cutter_delays": list(n.cutter_delays),
                       "shock_factors": list(n.shock_factors)},
            "dispersions": _dispersions_used(n, self.dispersions),
            "design_limit_load": n.design_limit_load,
            "stages": self.stages,
            "any_stage": self.any_exceed,
            "altitude_loss": self.altitude_loss, "final_q": self.final_q,
            "total_time": self.total_time, "limits": self.limits,
            "not_reached": self.not_reached, "failed_samples": self.failed_samples,
            "failures": self.failures, "nominal": self.nominal_flight,
            "seconds": self.seconds, "workers": self.workers, "outputs": self.outputs,
            "notes": self.notes, "percentiles": self.percentiles,
        }


def _dispersions_used(nominal, dispersions):
    """Each dispersion with its absolute widths in report units (as drawn)."""
    from recopt.montecarlo.sampling import absolute_widths

    if dispersions is None:
        return {}
    out = dispersions.to_dict()
    for name, d in dispersions.items.items():
        _, widths = absolute_widths(nominal, d)
        key = "sigma_abs" if d.distribution == "normal" else "half_width_abs"
        # a design without a cutter has no delay to scatter: no width
        out[name][key] = widths if len(widths) > 1 else widths[0] if widths else None
        if name == "density":
            out[name]["note"] = "a factor on the model's density"
    return out


# ---------------------------------------------------------------------------
# One chunk (runs in a worker)
# ---------------------------------------------------------------------------


def _chunk_task(shared, chunk):
    """Draw and fly one chunk; return what the statistics need (and the table's columns).

    With a band (its grid and ranges in ``shared``) the chunk's q(t) and altitude loss(t)
    go into histograms here, so only fixed-size counts leave the worker.
    """
    nominal, dispersions, seed, chunk_size, samples, forced, table, band = shared
    start = chunk * chunk_size
    count = min(chunk_size, samples - start)
    sample = draw(nominal, dispersions, seed, chunk, count, forced)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        out = _flight.fly(nominal, sample, None if band is None else band["time"])
    failed = np.zeros(count, dtype=bool)
    if forced is None:
        for key in FAILURE_KEYS:
            failed |= sample[key].any(axis=1)
    compact = {"load": out.load, "total_time": out.total_time,
               "altitude_loss": out.altitude_loss, "final_q": out.final_q,
               "reached": out.reached, "altitude": sample["altitude"], "failed": failed}
    if band is not None:
        compact["band"] = {}
        for key, values in (("q", out.q_history), ("altitude_loss", out.altitude_history)):
            acc = Band(band[key][0], band[key][1])
            acc.add(values[~failed])
            compact["band"][key] = acc
    return chunk, compact, _columns(nominal, sample, out, start) if table else None


def _columns(nominal, sample, out, start):
    """The sample table of one chunk: every input and output, one column each."""
    n = nominal.stages
    cols = {"sample": np.arange(start, start + len(out.total_time), dtype=np.int64)}
    for key in ("dynamic_pressure", "weight", "altitude", "density", "dive_angle"):
        cols[key if key != "density" else "density_factor"] = sample[key]
    for k in range(n):
        cols[f"drag_area_{k + 1}"] = sample["drag_area"][:, k]
        cols[f"shock_factor_{k + 1}"] = sample["shock_factor"][:, k]
    for k in range(n - 1):
        cols[f"cutter_time_{k + 1}"] = sample["cutter_time"][:, k]
        for key in FAILURE_KEYS:
            cols[f"{key}_{k + 1}"] = sample[key][:, k]
    for k in range(n):
        cols[f"q_open_{k + 1}"] = out.q_open[:, k]
        cols[f"load_{k + 1}"] = out.load[:, k]
        cols[f"stage_end_{k + 1}"] = out.stage_end[:, k]
    cols["total_time"] = out.total_time
    cols["altitude_loss"] = out.altitude_loss
    cols["final_q"] = out.final_q
    cols["reached"] = out.reached
    cols["load_exceeds_dll"] = (out.load > nominal.design_limit_load * (1 + LOAD_RTOL)).any(axis=1)
    return cols


def _si_columns(cols) -> dict:
    """The sample table's columns in SI, each header naming its unit (``load_1 [N]``), as
    ``recopt batch --units si`` names its columns; counts, flags and factors unchanged."""
    out = {}
    for name, values in cols.items():
        kind = _COLUMN_KINDS.get(re.sub(r"_\d+$", "", name))
        if kind is None:
            out[name] = values
        else:
            out[f"{name} [{label(kind, 'si')}]"] = to_si(values, kind)
    return out


class _Writer:
    """Streams chunks of the sample table to Parquet or CSV; atomic on close."""

    def __init__(self, path, units="report"):
        self.path = str(path)
        self.kind = "csv" if self.path.lower().endswith(".csv") else "parquet"
        self.tmp = f"{self.path}.tmp{os.getpid()}"
        self.units = units
        self.writer = None

    def write(self, cols):
        import pyarrow as pa

        table = pa.table(_si_columns(cols) if self.units == "si" else cols)
        if self.writer is None:
            if self.kind == "csv":
                import pyarrow.csv as pacsv

                self.writer = pacsv.CSVWriter(self.tmp, table.schema)
            else:
                import pyarrow.parquet as pq

                self.writer = pq.ParquetWriter(self.tmp, table.schema)
        self.writer.write_table(table)

    def close(self, ok=True):
        if self.writer is not None:
            self.writer.close()
            if ok:
                os.replace(self.tmp, self.path)
            elif os.path.exists(self.tmp):
                os.remove(self.tmp)


class _Summary:
    """Per-run statistics, fed chunk by chunk in chunk order."""

    def __init__(self, nominal, keep_histograms):
        n = nominal.stages
        self.nominal = nominal
        self.loads = [Accumulator() for _ in range(n)]
        self.exceed = [0] * n
        self.any_exceed = 0
        self.count = 0
        self.quantities = {k: Accumulator() for k in ("altitude_loss", "final_q", "total_time")}
        self.limit_counts = {}
        self.not_reached = 0
        self.keep = [[] for _ in range(n)] if keep_histograms else None
        self.kept = 0
        self.band = None  #: key -> Band, merged over the chunks

    def add(self, compact, mask=None):
        """Add one chunk's flights (``compact`` of :func:`_chunk_task`; rows ``mask``)."""
        nom = self.nominal
        band = compact.pop("band", None)
        if band is not None:
            if self.band is None:
                self.band = band
            else:
                for key, acc in band.items():
                    self.band[key].merge(acc)
        if mask is not None:
            compact = {k: v[mask] for k, v in compact.items()}
        load = compact["load"]
        m = len(load)
        if m == 0:
            return
        self.count += m
        over = load > nom.design_limit_load * (1 + LOAD_RTOL)
        for k in range(nom.stages):
            self.loads[k].add(load[:, k])
            self.exceed[k] += int(over[:, k].sum())
        self.any_exceed += int(over.any(axis=1).sum())
        for key, acc in self.quantities.items():
            acc.add(self._end_state(compact, key))
        self.not_reached += int((~compact["reached"]).sum())
        for name, limit, bad in self._limit_checks(compact):
            self.limit_counts.setdefault(name, [limit, 0])[1] += int(bad.sum())
        if self.keep is not None and self.kept < _HIST_KEEP:
            take = min(m, _HIST_KEEP - self.kept)
            for k in range(nom.stages):
                self.keep[k].append(load[:take, k])
            self.kept += take

    @staticmethod
    def _end_state(c, key):
        # a flight that never reaches the end q has no finite altitude loss or time to it:
        # it ranks above every flight that does (the final q is its terminal q, finite)
        if key == "final_q":
            return c[key]
        return np.where(c["reached"], c[key], np.inf)

    def _limit_checks(self, c):
        # a flight that never reaches the end q fails every limit of the end state
        nom = self.nominal
        yield "final_q", nom.final_q_limit, ~(c["final_q"] <= nom.final_q_limit * (1 + 1e-9))
        lost = np.where(c["reached"], c["altitude_loss"], np.inf)
        if nom.max_altitude_loss is not None:
            yield "max_altitude_loss", nom.max_altitude_loss, \
                lost > nom.max_altitude_loss * (1 + 1e-9)
        if nom.final_altitude is not None:
            yield "final_altitude", nom.final_altitude, \
                c["altitude"] - lost < nom.final_altitude * (1 - 1e-9)
        if nom.max_time is not None:
            t = np.where(c["reached"], c["total_time"], np.inf)
            yield "max_time", nom.max_time, t > nom.max_time * (1 + 1e-9)

    def stages(self, nominal_loads):
        out = []
        for k, acc in enumerate(self.loads):
            out.append({"stage": k + 1, "load": acc.summary(),
                        "nominal_load": nominal_loads[k],
                        "exceed": self.exceed[k],
                        "p_exceed": self.exceed[k] / self.count if self.count else None,
                        "p_exceed_ci": list(wilson_interval(self.exceed[k], self.count))})
        return out

    def limits(self):
        return {name: {"limit": limit, "exceed": bad,
                       "p_exceed": bad / self.count if self.count else None,
                       "p_exceed_ci": list(wilson_interval(bad, self.count))}
                for name, (limit, bad) in self.limit_counts.items()}

    def brief(self, label):
        """A failure case's outcome."""
        return {"case": label, "samples": self.count,
                "p_exceed": self.any_exceed / self.count if self.count else None,
                "p_exceed_ci": list(wilson_interval(self.any_exceed, self.count)),
                "max_load": [acc.maximum if acc.count else None for acc in self.loads],
                "p99_load": [acc.summary()["p99"] for acc in self.loads],
                "not_reached": self.not_reached,
                "altitude_loss": self.quantities["altitude_loss"].summary(),
                "total_time": self.quantities["total_time"].summary(),
                "limits": self.limits()}


# ---------------------------------------------------------------------------


def run_montecarlo(design, dispersions=None, *, samples=DEFAULT_SAMPLES, seed=0,
                   model="closed-form", dive_angle=90.0, atmosphere="constant", out=None,
                   workers=None, scheduler=None, chunk_size=None, progress=False,
                   design_note="", keep_plot_data=False, end_q=None,
                   units="report") -> MonteCarloResult:
    """Fly the hardware of ``design`` ``samples`` times under ``dispersions``.

    Parameters
    ----------
    design : Design
        Its drag areas and cutter times (``stages.t``) are the hardware flown.
    dispersions : Dispersions, optional
        Default: the problem's ``[dispersions]`` (none: every sample is nominal).
    samples : int
        Number of dispersed flights.
    seed : int
        Seed of every random stream (with ``samples`` and ``chunk_size`` it fixes the
        table).
    model : {"closed-form", "trajectory"}
        Vertical step closed form (exact per stage), or the vectorized trajectory.
    dive_angle : float
        theta_0 [deg] (trajectory model).
    atmosphere : {"constant", "standard"}
        Density model (standard: trajectory model only).
    out : str, optional
        Sample table file (.parquet or .csv), streamed chunk by chunk.
    workers : int, optional
        Local worker processes (default: the cores); 0 in this process.
    scheduler : str, optional
        Dask scheduler address.
    chunk_size : int, optional
        Samples per chunk (default by model: 100,000 closed form, 2,000 trajectory).
    progress : bool
        A progress bar on stderr.
    design_note : str
        Where the design comes from (shown in the output).
    keep_plot_data : bool
        Keep loads for the histograms and the q(t) / altitude(t) band.
    end_q : float, optional
        q that ends each flight [psf]; default the design's final q_DRN.
    units : {"report", "si"}
        Of the sample table ``out``: in SI every quantity is converted and its header
        names its unit (``q_open_1 [Pa]``); the result itself is in report units.

    Returns
    -------
    MonteCarloResult
    """
    check_design(design)
    from recopt.simulator.inputs import refuse_unflyable

    refuse_unflyable(design, "nothing flown")
    theta = _check_arguments(model, atmosphere, dive_angle, samples, seed, chunk_size, out,
                             workers)
    check_system(units)
    # numpy's whole numbers as Python's, which the JSON and the random streams take
    samples, seed = int(samples), int(seed)
    chunk_size, workers = (None if v is None else int(v) for v in (chunk_size, workers))
    if check_given(dispersions) is None:
        dispersions = design.problem.dispersions or Dispersions()
    nominal = _flight.nominal_from_design(design, model, theta, atmosphere, end_q)
    check_dispersions(nominal, dispersions)
    chunk_size = chunk_size or chunk_size_for(model)
    t0 = time.perf_counter()
    notes = []
    spec = _band_spec(nominal, dispersions, seed) if keep_plot_data else None
    summary, drawn, where = _run(nominal, dispersions, seed, samples, chunk_size, out, workers,
                                 scheduler, progress, None, keep_plot_data, spec, units)
    outputs = [str(out)] if out else []
    nominal_flight = _nominal_flight(nominal)
    failures = ([drawn.brief("drawn failures (stage_skipped / cutter_never_fires "
                             "probabilities)")] if drawn.count else [])
    failures += _failure_cases(nominal, dispersions, seed, samples, chunk_size, workers,
                               scheduler, progress)
    if summary.count == 0:
        notes.append("every sample had a drawn failure: no statistics of the dispersed "
                     "hardware")
    unflown = _inflation_note(design, nominal_flight["loads"])
    if unflown is not None:
        notes.append(unflown)
    band = _band(nominal, spec, summary.band) if spec is not None else None
    histograms = ([np.concatenate(k) if k else np.empty(0) for k in summary.keep]
                  if summary.keep is not None else [])
    percentiles = _percentile_method(summary)
    if percentiles["method"] == "histogram":
        notes.append(_histogram_note(percentiles))
    return MonteCarloResult(
        nominal=nominal, design_note=design_note, samples=samples, seed=seed,
        chunk_size=chunk_size, dispersions=dispersions,
        stages=summary.stages(nominal_flight["loads"]),
        altitude_loss=summary.quantities["altitude_loss"].summary(),
        final_q=summary.quantities["final_q"].summary(),
        total_time=summary.quantities["total_time"].summary(),
        limits=summary.limits(),
        any_exceed={"exceed": summary.any_exceed,
                    "p_exceed": summary.any_exceed / summary.count if summary.count else None,
                    "p_exceed_ci": list(wilson_interval(summary.any_exceed, summary.count))},
        not_reached=summary.not_reached, failed_samples=drawn.count, failures=failures,
        nominal_flight=nominal_flight, seconds=time.perf_counter() - t0, workers=where,
        outputs=outputs, notes=notes, histograms=histograms, band=band,
        percentiles=percentiles)


def _inflation_note(design, nominal_loads):
    """The note of a design whose problem has an ``[inflation]`` model, which neither model
    flies (each stage opens as a step), or None: the design's stage times come from its
    fills, so its nominal flight is not its table; the stage whose load differs most."""
    from recopt.units import Message, Quantity

    if design.problem.inflation is None:
        return None
    text = ("the problem's [inflation] is not flown: each stage opens as a step, without "
            "its fill or a deployment time, at the design's cutter times, which come from "
            "its fills")
    table = [float(x) for x in design.stages.load]
    gaps = [(abs(f - t) / t, k) for k, (f, t) in enumerate(zip(nominal_loads, table))
            if f is not None and math.isfinite(f) and t > 0.0]
    gap, k = max(gaps, default=(0.0, 0))
    if not gap > LOAD_RTOL:
        return Message(text)
    return Message(text + "; so the nominal flight is not the design's table: stage {n} "
                   "opens at {flown:,.0f}, the table's load is {table:,.0f} (recopt simulate "
                   "flies the fills)", n=k + 1, flown=Quantity(nominal_loads[k], "force"),
                   table=Quantity(table[k], "force"))


def _check_arguments(model, atmosphere, dive_angle, samples, seed, chunk_size, out,
                     workers=None) -> float:
    """ProblemError for an argument of :func:`run_montecarlo` out of range; theta_0 [deg]."""
    from recopt.simulator import ATMOSPHERES

    if model not in _flight.MODELS:
        raise ProblemError("--model", model, f"one of {', '.join(_flight.MODELS)}")
    if atmosphere not in ATMOSPHERES:
        raise ProblemError("--atmosphere", atmosphere, f"one of {', '.join(ATMOSPHERES)}")
    theta = _dive_angle(dive_angle)
    if model == "closed-form" and (theta != 90.0 or atmosphere != "constant"):
        raise ProblemError("--model", model,
                           "the closed form is vertical with constant density: --dive-angle "
                           "and --atmosphere standard need --model trajectory")
    _check_counts(model, samples, seed, chunk_size, workers)
    if out is not None:
        from recopt.output.files import check_output

        check_output("--out", out, OUT_EXTENSIONS)
    return theta


def _dive_angle(dive_angle) -> float:
    """theta_0 [deg] of ``--dive-angle``, in [0, 90] (ProblemError otherwise)."""
    from recopt.simulator.inputs import check_dive_angle

    return check_dive_angle(dive_angle, "--dive-angle")


def _check_counts(model, samples, seed, chunk_size, workers) -> None:
    """ProblemError for a count of :func:`run_montecarlo` out of range: the samples, the
    seed, the chunk size (and the chunks it makes), the workers."""
    for name, value, low, high in (("--samples", samples, 1, MAX_SAMPLES),
                                   ("--seed", seed, 0, None),
                                   ("--chunk-size", chunk_size, 1, MAX_CHUNK),
                                   ("--workers", workers, 0, None)):
        if value is None and name in ("--chunk-size", "--workers"):
            continue
        check_count(name, value, low, high,
                    " (0: in this process)" if name == "--workers" else "")
    chunks = math.ceil(samples / (chunk_size or chunk_size_for(model)))
    if chunks > MAX_CHUNKS:
        raise ProblemError("--chunk-size", chunk_size, f"at least "
                           f"{math.ceil(samples / MAX_CHUNKS):,} for {samples:,} samples (at "
                           f"most {MAX_CHUNKS:,} chunks)")


def _failure_cases(nominal, dispersions, seed, samples, chunk_size, workers, scheduler,
                   progress) -> list:
    """The brief of each enumerated failure (a stage skipped, a cutter that never fires)
    forced on every sample, one run each."""
    failures = []
    for kind in dispersions.enumerated:
        for k in range(nominal.stages - 1):
            label = (f"stage {k + 1} skipped (cutter {k + 1} fires at once)"
                     if kind == "stage_skipped" else f"cutter {k + 1} never fires")
            case, _, _ = _run(nominal, dispersions, seed, samples, chunk_size, None, workers,
                              scheduler, progress, (kind, k), False, None)
            failures.append(case.brief(label))
    return failures


def _histogram_note(percentiles) -> Message:
    """The note of percentiles read off histograms: their bins and the loads' resolution."""
    worst = Message.join(", ", [Message("{r:.3g~}", r=Quantity(r, "force"))
                                for r in percentiles["resolution"]["load"]])
    return Message("percentiles from a {bins:,}-bin histogram per quantity (more than "
                   "{exact:,} samples), each within one bin: loads to {worst} {unit:unit}",
                   bins=percentiles["bins"], exact=percentiles["exact_limit"], worst=worst,
                   unit=Quantity(0.0, "force"))


def _percentile_method(summary):
    """Exact, or a histogram per quantity with each one's resolution (its bin width)."""
    accs = list(summary.loads) + list(summary.quantities.values())
    exact = all(acc.exact for acc in accs)
    first = summary.loads[0]
    return {"method": "exact" if exact else "histogram", "exact_limit": first.exact_limit,
            "bins": first.bins,
            "resolution": {"load": [acc.resolution for acc in summary.loads],
                           **{k: acc.resolution for k, acc in summary.quantities.items()}}}


def _run(nominal, dispersions, seed, samples, chunk_size, out, workers, scheduler, progress,
         forced, keep, band, units="report"):
    from recopt.batch import run_chunks

    chunks = list(range(math.ceil(samples / chunk_size)))
    summary = _Summary(nominal, keep)
    drawn = _Summary(nominal, False)
    writer = _Writer(out, units) if out else None
    pending = {}
    state = {"next": 0}
    bar = None
    if progress:
        from tqdm import tqdm

        label = "montecarlo" if forced is None else f"failure {forced[0]} {forced[1] + 1}"
        bar = tqdm(total=samples, unit="sample", file=sys.stderr, dynamic_ncols=True,
                   mininterval=0.5, desc=label)

    def finished(result):
        # chunks complete in any order; statistics and table are taken in chunk order,
        # so that a run's numbers do not depend on where its chunks ran
        pending[result[0]] = result
        while state["next"] in pending:
            _, compact, columns = pending.pop(state["next"])
            state["next"] += 1
            failed = compact["failed"]
            summary.add(compact, ~failed if failed.any() else None)
            if failed.any():
                drawn.add(compact, failed)
            if writer is not None:
                writer.write(columns)
            if bar is not None:
                bar.update(len(failed))

    shared = (nominal, dispersions, seed, chunk_size, samples, forced, writer is not None, band)
    ok = False
    try:
        run_chunks(_chunk_task, shared, chunks, finished, workers=workers, scheduler=scheduler,
                   preload=["recopt.montecarlo.run"])
        ok = True
    finally:
        if writer is not None:
            writer.close(ok)
        if bar is not None:
            bar.close()
    where = scheduler or (0 if workers == 0 or len(chunks) <= 1 else
                          (workers or os.cpu_count() or 1))
    return summary, drawn, where


def _nominal_flight(nominal):
    """The undispersed hardware flown by the same model: the reference of every sample."""
    sample = draw(nominal, None, 0, 0, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = _flight.fly(nominal, sample)

    def val(x):
        x = float(x)
        return x if math.isfinite(x) else None

    return {"loads": [val(v) for v in f.load[0]], "q_open": [val(v) for v in f.q_open[0]],
            "stage_end": [val(v) for v in f.stage_end[0]],
            "total_time": val(f.total_time[0]), "altitude_loss": val(f.altitude_loss[0]),
            "final_q": val(f.final_q[0]), "reached": bool(f.reached[0])}


def _band_spec(nominal, dispersions, seed):
    """The band's time grid and each time point's histogram range, from a pilot run.

    The pilot (its own random streams) flies a few hundred dispersed flights: the grid
    runs to 5 % past the 99th percentile of their ends (a flight whose last stage's
    terminal q is just below q_F takes very long to reach it), and each point's range is
    the pilot's
    widened by half its span on each side (values beyond still count, in the under- and
    overflow bins).
    """
    pilot = draw(nominal, dispersions, seed, _PILOT_CHUNK, _BAND_PILOT)
    nominal_sample = draw(nominal, None, 0, 0, 1)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN points after every end
        ends = np.concatenate([_flight.fly(nominal, pilot).total_time,
                               _flight.fly(nominal, nominal_sample).total_time])
        ends = ends[np.isfinite(ends)]
        if ends.size == 0:
            return None
        times = np.linspace(0.0, 1.05 * float(np.percentile(ends, 99.0)), _BAND_POINTS)
        flown = _flight.fly(nominal, pilot, times)
        nominal_flown = _flight.fly(nominal, nominal_sample, times)
        spec = {"time": times}
        for key, values, nominal_values in (
                ("q", flown.q_history, nominal_flown.q_history),
                ("altitude_loss", flown.altitude_history, nominal_flown.altitude_history)):
            values = np.concatenate([values, nominal_values])
            lo, hi = np.nanmin(values, axis=0), np.nanmax(values, axis=0)
            lo, hi = np.where(np.isfinite(lo), lo, 0.0), np.where(np.isfinite(hi), hi, 0.0)
            span = np.maximum(hi - lo, 1e-9 * np.maximum(np.abs(hi), 1.0))
            spec[key] = (lo - 0.5 * span, hi + 0.5 * span)
            spec[f"{key}_nominal"] = nominal_values[0]
    return spec


def _band(nominal, spec, bands):
    """q(t) and altitude loss(t) percentiles (5, 50, 95 %) over every flight, with the
    nominal flight, and the resolution of each (the widest bin a percentile came from)."""
    if spec is None or bands is None:
        return None
    out = {"time": spec["time"], "samples": bands["q"].flights, "model": nominal.model,
           "bins": bands["q"].bins, "resolution": {}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for key in _BAND_KEYS:
            values, resolution = bands[key].percentiles((5.0, 50.0, 95.0))
            out[key] = values
            out[f"{key}_nominal"] = spec[f"{key}_nominal"]
            out["resolution"][key] = float(np.nanmax(resolution)) \
                if np.isfinite(resolution).any() else None
    return out
