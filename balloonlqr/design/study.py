"""The study's setup, in one place: LQR weights per loop, the P and M cases, run settings.

The chapters' ``Params`` (:mod:`balloonlqr.chapters`) take their defaults from here, and each
notebook's parameters cell is generated from those defaults.

* :data:`WEIGHTS`: the LQR weights of each loop on its motor-free states.  The azimuth
  weights are Table 2's; the paper gives none for elevation, so those are *chosen here*
  (the Table 2 chapter justifies them).
* :data:`CASES`: the off-nominal parameter sets of Sec. V, as relative variations
  (:meth:`balloonlqr.model.params.BalloonParams.varied`): P and M for the MIMO loop; for the
  decoupler-only loop, P lowers the decoupler motor constant alone.
* :data:`RUN`: the sample interval, the step command, the flywheel speed, the lengths of
  the runs of Figs. 6–8, and the two controller choices the text leaves open, where the
  command enters (``command_entry``) and what the amplifiers deliver (``drive``; see
  :mod:`balloonlqr.sim.closed_loop` and the time-response chapter).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

from ..model.params import BalloonParams
from ..model.paper import SEC5, TABLE2

__all__ = ["LoopWeights", "Variation", "WEIGHTS", "CASES", "RUN", "weights", "case_params", "cases"]


@dataclass(frozen=True)
class LoopWeights:
    """LQR weights of one loop: diagonals of Q (motor-free states) and R, and their source."""

    Q_diag: tuple
    R_diag: tuple
    source: str


@dataclass(frozen=True)
class Variation:
    """A relative change of the motor parameters (see :meth:`BalloonParams.varied`)."""

    friction: float = 0.0
    motor_constant: float = 0.0
    motors: str = "EDW"
    description: str = ""

    def apply(self, params: BalloonParams, *, back_emf_varies: bool = False) -> BalloonParams:
        """``params`` varied by this change; the back-emf constants follow the motor constants if asked."""
        return params.varied(friction=self.friction, motor_constant=self.motor_constant,
                             back_emf=self.motor_constant if back_emf_varies else 0.0, motors=self.motors)


#: The LQR weights of each loop (``"mimo"``, ``"siso"``, ``"elevation"``) on its motor-free states.
WEIGHTS = MappingProxyType({
    "mimo": LoopWeights(tuple(TABLE2["mimo"]["Q_diag"]), tuple(TABLE2["mimo"]["R_diag"]), "Table 2"),
    "siso": LoopWeights(tuple(TABLE2["siso"]["Q_diag"]), tuple(TABLE2["siso"]["R_diag"]), "Table 2"),
    "elevation": LoopWeights((1, 10, 0), (10,),
                             "chosen here: the paper gives no elevation weights (see the Table 2 chapter)"),
})

#: The off-nominal cases P and M of Sec. V for each azimuth loop, as relative variations.
CASES = MappingProxyType({
    "mimo": MappingProxyType({
        "P": Variation(friction=1.0, motor_constant=-0.5,
                       description="friction +100 %, motor constants −50 % (Sec. V)"),
        "M": Variation(friction=-1.0, motor_constant=0.5,
                       description="friction −100 %, motor constants +50 % (Sec. V)"),
    }),
    "siso": MappingProxyType({
        "P": Variation(motor_constant=-0.2, motors="D",
                       description="decoupler motor constant −20 % (Sec. V)"),
        "M": Variation(friction=-1.0, motor_constant=0.5,
                       description="friction −100 %, motor constants +50 % (Sec. V)"),
    }),
})

#: The run settings of Sec. V and Figs. 6-8, and the two controller choices the text leaves open.
RUN = MappingProxyType({
    "dt": TABLE2["mimo"]["dt"],                 # controller sample interval, s (Table 2)
    "command_deg": SEC5["command_deg"],         # the azimuth step of Figs. 6 and 8, deg
    "flywheel_rpm": SEC5["flywheel_rpm"],       # the flywheel's commanded and initial speed, rpm
    "t_final": 300.0,                           # length of the MIMO runs, s (Figs. 6-7)
    "siso_t_final": 400.0,                      # length of the decoupler-only runs, s (Fig. 8)
    "command_entry": "error",                   # the step enters the P term too (time-response chapter)
    "drive": "voltage",                         # Table 2's gains drive voltage rates, as its rows say
})


def weights(loop: str) -> tuple[list, list]:
    """``(Q_diag, R_diag)`` of a loop, as lists (see :data:`WEIGHTS`)."""
    try:
        w = WEIGHTS[loop]
    except KeyError:
        raise ValueError(f"loop must be one of {tuple(WEIGHTS)}, got {loop!r}") from None
    return list(w.Q_diag), list(w.R_diag)


def case_params(params: BalloonParams, loop: str, case: str, *, back_emf_varies: bool = False) -> BalloonParams:
    """The parameters of case ``"nominal"``, ``"P"`` or ``"M"`` of a loop (see :data:`CASES`)."""
    if loop not in CASES:
        raise ValueError(f"loop must be one of {tuple(CASES)}, got {loop!r}")
    if case == "nominal":
        return params
    if case not in CASES[loop]:
        raise ValueError(f"case must be 'nominal', 'P' or 'M', got {case!r}")
    return CASES[loop][case].apply(params, back_emf_varies=back_emf_varies)


def cases(params: BalloonParams, loop: str, *, back_emf_varies: bool = False) -> dict[str, BalloonParams]:
    """``{"nominal": …, "P": …, "M": …}`` for a loop."""
    return {c: case_params(params, loop, c, back_emf_varies=back_emf_varies) for c in ("nominal", "P", "M")}
