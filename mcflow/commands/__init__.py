"""The commands of the ``mcflow`` command line, as functions of the parsed arguments: ``mcflow.cli``
parses and dispatches through :data:`COMMANDS` (command -> module of this package, function)."""

COMMANDS = {
    "run": ("run", "run"),
    "explain": ("inspect", "explain"),
    "graph": ("inspect", "graph"),
    "ops": ("inspect", "ops"),
    "export": ("export", "export"),
    "clean": ("cache", "clean"),
    "cache": ("cache", "cache"),
    "synth": ("synth", "synth"),
    "styles": ("styles", "styles"),
}
