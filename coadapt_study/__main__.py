"""``python -m coadapt_study`` = the ``coadapt`` command."""

import sys

from coadapt_study.cli.app import main

sys.exit(main())
