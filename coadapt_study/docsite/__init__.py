"""Pages of the documentation site generated from the code at build time (see ``mkdocs.yml``)."""
