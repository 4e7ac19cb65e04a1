"""The commands of the ``mcflow`` command line, as functions of the parsed arguments (``mcflow.cli``
parses and dispatches)."""
