"""What a run may cost and the bounds it is held to, checked before it runs.

:mod:`~balloonlqr.limits.costs` holds each chapter's cost model (one core's CPU seconds and the
peak bytes of a run, from measured constants); :mod:`~balloonlqr.limits.bounds` derives from it
the bound of every size parameter, which ``balloonlqr list`` states and the check before a run
enforces, and holds the other bounds several chapters share (the step command, the sample
interval against the closed loop's speed, whether the design models exist, integer counts).
The chapters' ``Params`` call them; nothing here runs a study.
"""
