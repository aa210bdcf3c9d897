"""``coadapt compare`` and ``coadapt sweep``: the arms of :mod:`coadapt_study.arms` trained on paired
units, one arm run at a time, in one comparison or in every cell of a grid."""
