"""Chapter 06's envelope names where the benchmarks import them (the study is
:mod:`balloonlqr.studies.pointing.envelope`, the records :mod:`.pointing_records`)."""

from ..studies.pointing.envelope import cell_settings
from .pointing_records import ENVELOPE_LOOPS, envelope_records, yield_tolerance

__all__ = ["ENVELOPE_LOOPS", "run_settings", "envelope_records", "yield_tolerance"]


def run_settings(ch) -> dict:
    """The keywords of every envelope hold of ``ch`` (:func:`.pointing_accuracy.start`)."""
    return cell_settings(ch.common, sources=ch.P.envelope_sources, duration_s=ch.P.envelope_duration_s)
