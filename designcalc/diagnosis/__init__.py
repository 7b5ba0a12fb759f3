"""Model-discrepancy diagnosis: from measured runs, show what the simulation gets
wrong, name the cause among candidate mechanisms, extend the model and measure the gain.

Numerical core: never opens files, prints or plots. The command line is
:mod:`designcalc.cli.diagnose`, the HTML page :mod:`designcalc.report.diagnosis`.
"""

from .core import BIC_THRESHOLD, HOLDOUT_THRESHOLD, DiagnosisResult, run_diagnosis
from .mechanisms import ABSENT, NONE, vocabulary

__all__ = ["run_diagnosis", "DiagnosisResult", "vocabulary", "ABSENT", "NONE", "BIC_THRESHOLD",
           "HOLDOUT_THRESHOLD"]
