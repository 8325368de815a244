"""What a rerun changed: each chapter's headline results, and every changed value ranked.

:data:`HEADLINES` is the one place where a chapter declares the few results (3 to 8) that answer
its question; ``balloonlqr run`` prints them at its end beside the book's values
(:func:`headline_lines`), and ``balloonlqr compare RUN [REFERENCE]`` prints them first, then
every value that changed beyond :mod:`balloonlqr.book.verify`'s tolerances, largest relative
change first, each with the unit its key names (:func:`compare_lines`).  ``compare`` is not a
reproduction check: it exits 0 whatever changed (``verify`` is the check).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping

from . import verify

__all__ = ["Headline", "HEADLINES", "headlines_of", "lookup", "headline_lines", "changed_values", "unit_of",
           "compare_lines", "compare_dirs"]


@dataclass(frozen=True)
class Headline:
    """One headline result: its label, its key path in the results file, how it is shown.

    Attributes
    ----------
    label : str
        What it is, in words ("MIMO rms pointing error").
    path : str
        Its key path, as :mod:`balloonlqr.book.verify` writes it (``modes.mimo.rms_error_arcsec``,
        ``mimo.K_continuous[0][2]``).
    unit : str
        The unit shown after the number ("″", "°", "dB", "s", "%"...).
    scale : float
        The factor from the stored value to the shown one (100 for a fraction shown in %).
    words : tuple of str, optional
        For a boolean: the words of true and false ("meets", "misses").
    """

    label: str
    path: str
    unit: str = ""
    scale: float = 1.0
    words: tuple[str, str] | None = None


_H = Headline
_PAPER_AGREEMENT = "paper_agreement.this run's plant parameters"

#: The headline results of each chapter, by its short name (the notebook's stem without its number).
HEADLINES: Mapping[str, tuple[Headline, ...]] = {
    "summary": (_H("claims matched", "counts.matched"), _H("claims that differ", "counts.differs"),
                _H("claims not checkable", "counts.not checkable")),
    "dynamics": (_H("first torsional mode ω_n", "torsional_modes[0].wn", "rad/s"),
                 _H("first torsional mode ζ", "torsional_modes[0].zeta"),
                 _H("energy falls with friction", "energy_monotone_with_friction", words=("yes", "no"))),
    "state_spaces": (_H("MIMO (motor-free) PBH min σ", "pbh.mimo_nomotor.min_sigma"),
                     _H("MIMO (motor-free) controllable", "pbh.mimo_nomotor.controllable", words=("yes", "no")),
                     _H("decoupler-only (motor-free) PBH min σ", "pbh.siso_nomotor.min_sigma"),
                     _H("elevation (motor-free) PBH min σ", "pbh.elevation_nomotor.min_sigma")),
    "lqr_synthesis": (_H("MIMO largest gain error against Table 2", f"{_PAPER_AGREEMENT}.mimo.continuous_max_rel_error",
                         "%", 100),
                      _H("decoupler-only largest gain error against Table 2",
                         f"{_PAPER_AGREEMENT}.siso.continuous_max_rel_error", "%", 100),
                      _H("MIMO gain u̇_W on E_ψ", "mimo.K_continuous[0][2]"),
                      _H("MIMO gain u̇_D on E_ψ", "mimo.K_continuous[1][2]"),
                      _H("MIMO slowest closed-loop eigenvalue", "mimo.closed_loop_eigenvalues[0]", "rad/s"),
                      _H("decoupler-only slowest closed-loop eigenvalue", "siso.closed_loop_eigenvalues[0]", "rad/s"),
                      _H("elevation slowest closed-loop eigenvalue", "elevation.closed_loop_eigenvalues[0]",
                         "rad/s")),
    "singular_values": (_H("min σ(I + L) at the motor inputs", "min_sv_return_difference_db", "dB"),
                        _H("gain margin", "gain_margin_db", "dB"), _H("phase margin", "phase_margin_deg", "°"),
                        _H("disk phase margin", "disk_phase_margin_deg", "°"),
                        _H("Eq. (46) smallest gap over P", "min_gap_db", "dB"),
                        _H("μ-certified scale of the P/M box", "mu.k_mu")),
    "time_responses": (_H("MIMO overshoot", "mimo.nominal.overshoot_deg", "°"),
                       _H("MIMO 2 % settling time", "mimo.nominal.settling_time_s", "s"),
                       _H("MIMO IAE", "mimo.nominal.iae_deg_s", "°·s"),
                       _H("MIMO peak flywheel voltage", "mimo.nominal.max_abs_voltage.u_W", "V"),
                       _H("MIMO peak flywheel speed", "mimo.nominal.max_flywheel_rpm", "rpm"),
                       _H("decoupler-only overshoot", "siso.nominal.overshoot_deg", "°"),
                       _H("decoupler-only 2 % settling time", "siso.nominal.settling_time_s", "s")),
    "pointing_accuracy": (_H("MIMO rms", "modes.mimo.rms_error_arcsec", "″"),
                          _H("MIMO peak", "modes.mimo.peak_error_arcsec", "″"),
                          _H("MIMO time at the amplifier limit", "modes.mimo.saturated_fraction", "%", 100),
                          _H("MIMO verdict", "modes.mimo.meets_0p1_deg", words=("meets 0.1°", "misses 0.1°")),
                          _H("decoupler-only rms", "modes.decoupler_only.rms_error_arcsec", "″"),
                          _H("decoupler-only verdict", "modes.decoupler_only.meets_0p1_deg",
                             words=("meets 0.1°", "misses 0.1°")),
                          _H("elevation verdict", "modes.elevation.meets_0p1_deg", words=("meets 0.1°", "misses 0.1°"))),
    "monte_carlo": (_H("stable samples", "yield.stable", "%", 100),
                    _H("samples meeting every step specification", "yield.all_step", "%", 100),
                    _H("samples within 0.1° on the hold", "yield.pointing", "%", 100),
                    _H("samples Eq. (46) certifies", "eq46_certified_fraction", "%", 100),
                    _H("samples inside the μ box", "mu_box_fraction", "%", 100),
                    _H("median hold rms", "hold.rms_arcsec.median", "″")),
    "errata": (),
    "reproducing": (),
    "pointing_design": (_H("recommended design", "recommended"),
                        _H("race: Monte Carlo yield of 0.1°", "designs.race.monte_carlo_yield.value", "%", 100),
                        _H("as designed: Monte Carlo yield of 0.1°", "designs.as_designed.monte_carlo_yield.value",
                           "%", 100),
                        _H("feed-forward: Monte Carlo yield of 0.1°", "designs.feedforward.monte_carlo_yield.value",
                           "%", 100),
                        _H("re-weighted: Monte Carlo yield of 0.1°", "designs.reweighted.monte_carlo_yield.value",
                           "%", 100),
                        _H("race: envelope yield", "designs.race.envelope_yield", "%", 100)),
    "explore": (),
}


def headlines_of(stem: str) -> tuple[Headline, ...]:
    """The headlines of the chapter whose notebook stem (``03_lqr_synthesis``) or short name is ``stem``."""
    short = stem.split("_", 1)[1] if re.match(r"\d\d_", stem) else stem
    return HEADLINES.get(short, ())


_STEP = re.compile(r"\.?([^.\[\]]+)|\[(\d+)\]")


def lookup(tree: Any, path: str) -> Any:
    """The value at ``path`` (``a.b[0][2]``; a key may hold spaces and quotes); ``KeyError`` if absent.

    Examples
    --------
    >>> lookup({"a": {"b c": [1, [2, 3]]}}, "a.b c[1][0]")
    2
    """
    node, pos = tree, 0
    for m in _STEP.finditer(path):
        if m.start() != pos:
            raise KeyError(path)
        pos = m.end()
        key, index = m.group(1), m.group(2)
        try:
            node = node[int(index)] if index is not None else node[key]
        except (KeyError, IndexError, TypeError):
            raise KeyError(path) from None
    return node


def _shown(h: Headline, value: Any) -> str:
    """A headline value as the command prints it (4 significant digits, a bound as "< b")."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return h.words[0 if value else 1] if h.words else str(value).lower()
    if isinstance(value, str):
        return value
    if isinstance(value, dict) and len(value) == 1 and next(iter(value)) in verify.BOUND_KEYS:
        side, b = next(iter(value.items()))
        return f"{'<' if side == 'below' else '>'} {_num(b * h.scale)}{h.unit}"
    if isinstance(value, dict) and "infinite" in value:
        return ("+" if value["infinite"] > 0 else "−") + "∞"
    if isinstance(value, list) and len(value) == 2 and h.unit == "rad/s" and all(isinstance(v, (int, float)) for v in value):
        re_, im = value
        return f"{_num(re_)} {'+' if im >= 0 else '−'} {_num(abs(im))}j {h.unit}"
    if isinstance(value, list):
        return "[" + ", ".join(_num(v * h.scale) for v in value) + f"]{' ' + h.unit if h.unit else ''}"
    return f"{_num(value * h.scale)}{_sep(h.unit)}{h.unit}"


def _sep(unit: str) -> str:
    return "" if unit in ("″", "°", "%", "") else " "


def _num(x: float) -> str:
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return str(x)
    if isinstance(x, int) or (math.isfinite(x) and x == int(x) and abs(x) < 1e6):
        return f"{int(x)}"
    return f"{x:.4g}".replace("-", "−")


def _relative(a: Any, b: Any) -> float | None:
    """``(b - a) / |a|`` for two finite numbers, a a reference; None otherwise."""
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in (a, b)):
        return None
    if not (math.isfinite(a) and math.isfinite(b)) or a == 0:
        return None
    return (b - a) / abs(a)


def headline_lines(stem: str, run: Mapping, reference: Mapping | None) -> list[str]:
    """``label reference → run (±x %)`` for each headline of ``stem`` (``label run`` without a reference).

    A headline the run's results lack is skipped; one equal within ``verify``'s tolerances reads
    ``label value (unchanged)``.
    """
    lines = []
    for h in headlines_of(stem):
        try:
            new = lookup(run, h.path)
        except KeyError:
            continue
        if reference is None:
            lines.append(f"{h.label} {_shown(h, new)}")
            continue
        try:
            old = lookup(reference, h.path)
        except KeyError:
            lines.append(f"{h.label} {_shown(h, new)} (not in the reference)")
            continue
        if not verify.compare(old, new):
            lines.append(f"{h.label} {_shown(h, new)} (unchanged)")
            continue
        rel = _relative(old, new)
        change = f" ({'+' if rel > 0 else '−'}{abs(100 * rel):.3g} %)" if rel is not None else ""
        lines.append(f"{h.label} {_shown(h, old)} → {_shown(h, new)}{change}")
    return lines


#: Key suffixes and the units they name (the project's naming rule: ``_s``, ``_deg_s``, ``_arcsec``...).
_UNITS = (("_deg_s2", "°·s²"), ("_deg_s", "°/s"), ("_rad_s", "rad/s"), ("_arcsec", "″"), ("_deg", "°"),
          ("_db", "dB"), ("_rpm", "rpm"), ("_per_s", "1/s"), ("_rad", "rad"), ("_s", "s"), ("_pct", "%"),
          ("_V", "V"), ("voltage", "V"), ("fraction", "fraction"), ("yield", "fraction"))


def unit_of(path: str) -> str:
    """The unit that a key path's last named key declares by its suffix (``""`` when none)."""
    names = [m.group(1) for m in _STEP.finditer(path) if m.group(1)]
    for name in reversed(names):
        for suffix, unit in _UNITS:
            if name.endswith(suffix) or name == suffix.strip("_"):
                return unit
        if name not in ("below", "above", "value", "median", "min", "max", "mean") and not name.startswith(("u_", "ω")):
            break
    return ""


def changed_values(reference: Any, run: Any, *, stem: str = "") -> list[verify.Difference]:
    """The values of ``run`` that differ from ``reference`` beyond ``verify``'s tolerances: the recorded
    parameters first, then the others ranked by relative change (largest first; changes of type,
    structure or text after the numbers)."""
    diffs = verify.compare(reference, run, path=stem, provenance=verify.PROVENANCE_KEYS)
    diffs = [d for d in diffs if d.rule is None or d.rule.kind != "provenance"]
    inputs, results = verify.split_parameters(diffs) if stem else ([], diffs)

    def rank(d):
        rel = _relative(d.reference, d.candidate)
        return (0, -abs(rel)) if rel is not None else (1, 0.0)

    return inputs + sorted(results, key=rank)


def _diff_line(d: verify.Difference) -> str:
    unit = unit_of(d.path)
    rel = _relative(d.reference, d.candidate)
    change = f" ({'+' if rel > 0 else '−'}{abs(100 * rel):.3g} %)" if rel is not None else ""
    suffix = f" {unit}" if unit else ""
    return f"  {d.path}: {verify._short(d.reference)} → {verify._short(d.candidate)}{suffix}{change}"


def compare_lines(stem: str, reference: Mapping, run: Mapping) -> Iterator[str]:
    """The report of ``balloonlqr compare`` for one results file: its headlines, then every changed value."""
    yield f"{stem}:"
    heads = headline_lines(stem, run, reference)
    for line in heads:
        yield f"  {line}"
    diffs = changed_values(reference, run, stem=stem)
    if not diffs:
        yield "  no value changed beyond verify's tolerances"
        return
    inputs, results = verify.split_parameters(diffs)
    if inputs:
        yield f"  {len(inputs)} changed input{'s' if len(inputs) != 1 else ''} (the recorded parameters):"
        yield from (_diff_line(d) for d in inputs)
    yield (f"  {len(results)} changed result{'s' if len(results) != 1 else ''}, largest relative change first"
           " (beyond verify's tolerances):")
    yield from (_diff_line(d) for d in results)


def _load(path: Path) -> Any:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def compare_dirs(run_dir: Path, reference_dir: Path) -> Iterator[str]:
    """:func:`compare_lines` for every ``<stem>.json`` of ``run_dir`` that ``reference_dir`` also holds.

    Raises
    ------
    FileNotFoundError
        When ``run_dir`` holds no results file that ``reference_dir`` has too.
    ValueError
        When a results file cannot be read as JSON, naming it.
    """
    pairs = [(p, reference_dir / p.name) for p in sorted(run_dir.glob("*.json"))
             if not p.name.startswith(".") and (reference_dir / p.name).is_file()]
    if not pairs:
        raise FileNotFoundError(f"{run_dir} holds no results file (<stem>.json) that {reference_dir} holds too")
    for run_file, ref_file in pairs:
        loaded = []
        for f in (run_file, ref_file):
            try:
                loaded.append(_load(f))
            except (OSError, ValueError) as exc:
                raise ValueError(f"{f} cannot be read as a results file: {exc}") from None
        run, ref = loaded
        yield from compare_lines(run_file.stem, ref, run)
