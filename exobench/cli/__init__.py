"""The ``exobench`` command line."""
