"""Recorded sessions in other tools' formats (``coadapt export``): Minari datasets for offline RL."""
