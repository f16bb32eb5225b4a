"""Recordings with known truth, for tests, benchmarks, notebooks and the study of identification off-model.

- Sea trials (thesis chapter 3): :mod:`~data_io.synthetic.sea_trial` (one subject's session and
  trial: the model simulated, every recording made), :mod:`~data_io.synthetic.study` (a whole study
  on disk, its index), :mod:`~data_io.synthetic.cli` (the ``shipbalance-synth`` command),
  :mod:`~data_io.synthetic.sample` (the bundled sample, ``data_io/data/sample_trial``).
- The virtual persons: :mod:`~data_io.synthetic.subjects` (bodies, gains, the four-link model
  built from them), :mod:`~data_io.synthetic.balance` (their controllers, off-model ones too),
  :mod:`~data_io.synthetic.body_motion` (where their links are), :mod:`~data_io.synthetic.deck_reaction`
  (the deck's reaction split between the feet).
- The instruments: :mod:`~data_io.synthetic.instruments` (AHRS, NAV, head IMU, load cell,
  insoles, the stomp), :mod:`~data_io.synthetic.motion_capture` (iPi BVH), :mod:`~data_io.synthetic.noise`.
- Single pieces with known truth: :mod:`~data_io.synthetic.insoles` (Tekscan insoles of a given force
  and centre), :mod:`~data_io.synthetic.load_cell` (the load cell's frame), and
  :mod:`~data_io.synthetic.standing_subject` (a rigid person of known mass, forces by rigid-body dynamics).

Nothing here imports ``diagrams`` or Drake at import time; the functions that simulate import them.
"""
