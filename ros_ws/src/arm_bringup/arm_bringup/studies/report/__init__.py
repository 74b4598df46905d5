"""``arm report``: a run's page from its bag alone (:mod:`.page`, the figures of each stage in
:mod:`.lever`, :mod:`.kinematics`, :mod:`.dynamics`, :mod:`.impedance`, :mod:`.tlam`,
:mod:`.bounce`; the bag read by :mod:`.run_data`), and a sweep's comparison page
(:mod:`.sweep_report`)."""
