r"""``arm study bounce``: the identified arm in the collective-bounce loop (issue 12).

Modules: :mod:`.inputs` (the runs and what their bags recorded), :mod:`.compute` (the
loop at every instant, the margins and the coupled time simulation with the linear pilot, no
files), :mod:`.sensitivity` (every pilot variant with every combination of the loop's
elements), :mod:`.nonlinear` (the loop with the nonlinear forward-dynamics arm), :mod:`.files`
(the CSVs and the printed table), :mod:`.figures` (root locus, critical gearing, frequency
responses, the coupled simulation).

The loop's elements (issue 21) are options: the vehicle's dynamic inflow, and a transport delay
and a servo-actuator on the collective (:mod:`arm_coupling.elements`); every table names them.

For every frozen instant of a run, from the run's bag alone:

1. the impedance stage is rebuilt with the run's settings (preset, cockpit, TLAM level, from
   the bag's custom metadata) and fed the instant's recorded joint kinematics and muscle
   activations; its lever message must equal the recorded one byte for byte (the same arm,
   the same numbers), and its linearisation gives the **biodynamic feedthrough**
   :math:`H(s) = b/(m s^2 + r s + k)` [rad per m/s²] (:mod:`arm_impedance.feedthrough`);
2. H is closed with the hover rotorcraft (:mod:`arm_coupling.rotorcraft`, Bo105 by default)
   through the collective gearing G (:mod:`arm_coupling.loop`): the **critical gearing** and
   the **bounce mode** at the nominal gearing;
3. beside it, **Mayo's mesomorph** (15th ERF, 1989; the shape
   :math:`(4.02 s + 555.4)/(s^2 + 13.31 s + 555.4)` as MBDyn's test of it prints it, unit
   static gain): its published gain was not available to us, so it is used with *our arm's*
   static gain at each instant ("Mayo's dynamics, our static deflection") and compared
   through the critical *loop* gain :math:`G_{crit}\,|H(0)|` [rad of blade pitch per m/s²],
   which does not depend on that gain. Pilot models with a known gain (e.g. Venrooij et al.'s,
   CEAS Aeronautical Journal 4, 2013) are added with ``--pilot-model FILE``.

Input: a run (a bag directory of ``arm run`` / ``arm process``) or a sweep's output folder
(every run in it: TLAM levels and body types side by side); a log is processed first, into
``DIR/runs``, for ``--preset`` × ``--tlam``, by the CLI verb (``arm_bringup.cli.study``: the
sweep is orchestration, above this layer). Output in ``DIR``: ``bounce.csv`` (one row per
run and instant), ``summary.csv`` (per run), ``pilots.csv`` (the pilot models),
``root_locus.csv``, ``frequency_response.csv``, ``sensitivity.csv``, ``coupled.csv``,
``coupled_modes.csv``, ``nonlinear.csv``, ``nonlinear_modes.csv`` and the figures
``root_locus.png``, ``critical_gearing.png``, ``feedthrough.png``, ``coupled.png``,
``nonlinear.png`` (when an instant's arm is stable with the full stiffness: :mod:`.nonlinear`);
and for each run ``<bag>/bounce/bounce.csv``,
which the run's report (``arm report``) shows.
"""
