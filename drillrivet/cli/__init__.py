"""The ``drillrivet`` command line: a thin parser (``main``) and one module per command."""
