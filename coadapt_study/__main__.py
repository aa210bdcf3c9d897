"""``python -m coadapt_study`` = the ``coadapt`` command."""

from coadapt_study.cli.app import main

main()
