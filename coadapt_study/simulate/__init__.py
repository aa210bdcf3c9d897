"""Simulations in silico: the whole study with a synthetic cohort (:mod:`.cohort`), and the arm
comparisons and sweeps (:mod:`.comparison`), both run as jobs by the modules here (the job protocol,
the executors, the progress bar and the paired sampling units)."""
