"""The ``drill-twin`` command and its subcommands (one module each)."""
