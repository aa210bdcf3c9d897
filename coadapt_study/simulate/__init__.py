"""``coadapt simulate``: the whole study in silico with a synthetic cohort."""
