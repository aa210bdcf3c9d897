"""Live views for the experimenter (imported only on request, e.g. :mod:`.rerun_view` for ``--rerun``)."""
