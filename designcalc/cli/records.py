"""The record options of ``designcalc diagnose`` and ``designcalc report`` (issue 26): how measured
records are read (``--channel``, ``--vibrometer``, ``--inertia``) and diagnosed (``--signal``,
``--holdout``, ``--train-fraction``, ``--starts``, ``--per-record``, ``--jobs``,
``--dask-scheduler``), defined once in :data:`OPTIONS`.

:func:`record_options` adds every one of them to a verb's command line and hands the verb one
:class:`RecordOptions`; :meth:`RecordOptions.check` refuses bad values (one line, exit 2) and
:meth:`RecordOptions.read` reads the records and gives the arguments of
:func:`designcalc.app.diagnose.diagnose_case`, so that ``report --measured`` diagnoses exactly as
``diagnose --measured`` does with the same options.
"""

from __future__ import annotations

import functools
import inspect
from dataclasses import dataclass, fields
from typing import List, Optional

import typer

from ..errors import InputError

#: name -> (type, typer option): the record options, in the order of the help
OPTIONS = {
    "signal": (str, typer.Option("auto", "--signal", help="Fit signal: auto | omega | theta | alpha.")),
    "holdout": (str, typer.Option("auto", "--holdout", help="Held-out protocol: auto | window | runs.")),
    "train_fraction": (float, typer.Option(0.6, "--train-fraction",
                                           help="Share of the active record fitted (window protocol).")),
    "starts": (int, typer.Option(2, "--starts", help="Least-squares starts per candidate.")),
    "vibrometer": (Optional[str], typer.Option(None, "--vibrometer",
                                               help="Rig geometry for a raw u_dot column: "
                                                    "'L_uo,phi_o,phi_f[,theta_f]'.")),
    "inertia": (Optional[str], typer.Option(None, "--inertia",
                                            help="Chain case: the measured inertia (default: the one carrying the "
                                                 "applied torque).")),
    "channel": (Optional[List[str]], typer.Option(None, "--channel", metavar="NAME=CHANNEL",
                                                  help="Read the recognised column NAME (t, theta, omega, alpha, "
                                                       "torque, u_dot) from the file's CHANNEL, e.g. "
                                                       "omega=ArmVelocity; repeatable.")),
    "per_record": (bool, typer.Option(True, "--per-record/--no-per-record",
                                      help="With several records, also diagnose each record alone and say "
                                           "whether it agrees with the joint diagnosis (per_record).")),
    "jobs": (Optional[int], typer.Option(None, "--jobs",
                                         help="Local processes diagnosing the records alone (default: one per "
                                              "record up to the CPU count; 1, serial, on 2 CPUs or fewer and "
                                              "for a chain case).")),
    "dask_scheduler": (Optional[str], typer.Option(None, "--dask-scheduler", metavar="ADDRESS",
                                                   help="Diagnose the records alone on this dask.distributed "
                                                        "scheduler instead.")),
}


@dataclass(frozen=True)
class RecordOptions:
    """The values of the record options of one command line (see :data:`OPTIONS`)."""

    signal: str = "auto"
    holdout: str = "auto"
    train_fraction: float = 0.6
    starts: int = 2
    vibrometer: Optional[str] = None
    inertia: Optional[str] = None
    channel: Optional[List[str]] = None
    per_record: bool = True
    jobs: Optional[int] = None
    dask_scheduler: Optional[str] = None

    def check(self) -> None:
        """Refuse a value out of range, naming the option."""
        if self.signal not in ("auto", "omega", "theta", "alpha"):
            raise InputError("--signal", self.signal, "must be auto, omega, theta or alpha")
        if self.holdout not in ("auto", "window", "runs"):
            raise InputError("--holdout", self.holdout, "must be auto, window or runs")
        if not 0.2 <= self.train_fraction <= 0.9:
            raise InputError("--train-fraction", self.train_fraction, "must be between 0.2 and 0.9")
        if not 1 <= self.starts <= 10:
            raise InputError("--starts", self.starts, "must be between 1 and 10")
        if self.jobs is not None and self.jobs < 1:
            raise InputError("--jobs", self.jobs, "must be >= 1")

    def given(self) -> list[tuple[str, object]]:
        """(``--name``, value) of the options given a value other than their default."""
        default = RecordOptions()
        return [(OPTIONS[f.name][1].param_decls[0].split("/")[0], getattr(self, f.name)) for f in fields(self)
                if getattr(self, f.name) != getattr(default, f.name)]

    def read(self, case, files) -> tuple[list, dict]:
        """The measured runs of ``files`` read for ``case`` with these options (refused before any
        output is written) and the keyword arguments of
        :func:`designcalc.app.diagnose.diagnose_case` for them."""
        from ..app.diagnose import diagnosis_model, read_runs, record_jobs, vibrometer_geometry
        from ..files.measured import parse_channel_options
        from ..sweep import run_tasks

        self.check()
        channels = parse_channel_options(self.channel)
        model = diagnosis_model(case, self.inertia)  # refuses a model the diagnosis does not support
        geometry = vibrometer_geometry(self.vibrometer, model)
        runs = read_runs(case, files, geometry, self.inertia, channels)
        jobs = self.jobs if self.jobs is not None else record_jobs(model, len(files))
        return runs, dict(signal=self.signal, holdout=self.holdout, train_fraction=self.train_fraction,
                          starts=self.starts, geometry=geometry, runs=runs, inertia=self.inertia,
                          per_record=self.per_record, jobs=jobs, dask_scheduler=self.dask_scheduler,
                          executor=run_tasks)


def record_options(command):
    """Decorator of a verb: adds every record option (:data:`OPTIONS`) to its command line after
    its own options and calls it with ``records``, their :class:`RecordOptions`."""
    signature = inspect.signature(command)
    own = [p for name, p in signature.parameters.items() if name != "records"]
    added = [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=option, annotation=kind)
             for name, (kind, option) in OPTIONS.items()]

    @functools.wraps(command)
    def verb(**kwargs):
        records = RecordOptions(**{name: kwargs.pop(name) for name in OPTIONS})
        return command(records=records, **kwargs)

    verb.__signature__ = signature.replace(parameters=[p.replace(kind=inspect.Parameter.KEYWORD_ONLY)
                                                      for p in own] + added)
    verb.__annotations__ = {k: v for k, v in command.__annotations__.items() if k != "records"}
    verb.__annotations__.update({name: kind for name, (kind, _) in OPTIONS.items()})
    return verb
