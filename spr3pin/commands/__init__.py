"""Subcommands of the ``spr3pin`` command line (one module each: ``add_parser`` and ``run``)."""
