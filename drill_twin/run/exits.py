"""Exit codes of ``drill-twin`` and the node scripts (README, "CLI")."""

EXIT_OK = 0             # the run did what was asked
EXIT_FAILED = 1         # the run failed: a stall, a dead worker, an incomplete recording
EXIT_BAD_INPUT = 2      # bad options, case files, parameters or output paths (one-line error)
EXIT_INTERRUPTED = 130  # Ctrl-C (after a clean shutdown)
