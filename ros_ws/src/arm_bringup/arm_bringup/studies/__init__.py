"""The studies and the reports: above the stages, below the orchestration and the CLI.

Inside arm_bringup the layers are, bottom up (``tests/test_architecture.py`` enforces them):

- the core: ``errors``, ``stages`` (the pipeline description, the run settings), ``inputs``,
  ``logs/``, ``compile``, ``run_stats``;
- ``studies/`` (this package): may import the core and every package below arm_bringup;
- the orchestration: ``batch``, ``sweep``, ``live``, ``monitor``, ``progress``;
- ``cli/``.

What a study needs of the orchestration (the bounce study of a log processes it first with
``arm process``) is done by the CLI verb, which then calls the study.

Modules:
    results: figures, PNG, CSV write/read, HTML helpers, and where a run's files go.
    thesis: the thesis' figures the studies compare against.
    errors: the studies' and the reports' errors (one line, exit 2).
    trace: a lever trace of a log, its frozen instants, a pilot's IK along it.
    max_moments/, stepper/: files and printed tables of the validation studies of thesis 3.6,
        whose numbers ``arm_dynamics.max_moments`` and ``arm_dynamics.stepper`` compute.
    tlam/, body_types/, bounce/: ``compute`` (arrays in, a dataclass out, no files) and
        ``files`` (the CSVs, the figures and the printed table).
    report/: ``arm report``: the run page, its per-stage figure modules, the bag reader, the
        sweep page.
"""
