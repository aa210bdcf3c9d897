"""Test data and test doubles for code that uses the toolkit, like ``numpy.testing``: shared by the
package's tests and its benchmarks (``coadapt bench``), and usable by a study's own tests.

- :mod:`.fake_cohort`: a synthetic cohort written as real study files (participant folders, baseline
  and retrain runs), for the analysis and export without a simulator.
- :mod:`.protocols`: the shipped protocol shortened (1 s episodes, small episode limits), a scripted
  device and an answers file, for sessions that must finish in seconds; a protocol section with a few
  settings changed (:func:`.protocols.changed`).
- :mod:`.doubles`: stand-ins for what a session drives: a hand-driven clock, a device that replays
  commands, a window and a plant that record what they are asked.
- :mod:`.ports`: a free loopback port for a server under test.
- :mod:`.records`: a steps row and an ``episodes.csv`` row with every column filled.
"""
