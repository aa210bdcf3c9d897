"""``python -m coadapt_study`` = the ``coadapt`` command."""

from coadapt_study.cli.app import exit_with_main

exit_with_main()
