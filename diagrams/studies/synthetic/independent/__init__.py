"""Independent virtual persons: written apart from the fitted model, to judge the pipeline by what it predicts.

- :mod:`~diagrams.studies.synthetic.independent.person`: the person as a Drake ``MultibodyPlant`` of eleven
  bodies (de Leva's segments, :mod:`data_io.synthetic.independent_body`), both feet in compliant contact with
  a deck driven along the ship's motion;
- :mod:`~diagrams.studies.synthetic.independent.controller`: its balance, Peterka's independent-channel model
  (sensory weights on the deck's normal, the gravito-inertial and the visual vertical; a neural delay line;
  PID; intrinsic stiffness and damping; coloured motor noise; a drifting lean; hip and frontal channels);
- :mod:`~diagrams.studies.synthetic.independent.simulation`: the diagram and the run (falls recorded, Hof's
  extrapolated CoM against the base of support, an optional push);
- :mod:`~diagrams.studies.synthetic.independent.stepping`: the person's own stepping rule (Hof's XcoM out of the
  standing feet's soles) and the step in the dynamics (opt-in; its status in its docstring);
- :mod:`~diagrams.studies.synthetic.independent.recordings`: a trial's recordings in the instruments' files,
  the truth apart.

Nothing here imports the Kane plant, the sensory controller, the distribution h, Table 3.2 or the package's
anthropometry (``tests/test_independent_person.py`` reads the imports).
"""
