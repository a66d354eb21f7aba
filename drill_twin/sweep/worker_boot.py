"""Preloaded by the local pool's forkserver only (never import it elsewhere).

It makes the forkserver, and so every worker forked from it, ignore SIGINT from the first
instruction: Ctrl-C reaches the whole process group, and only the parent should act on it
(it stops handing out cells and keeps the partial CSV). The forkserver records the SIGINT
disposition after its preloads and gives it to each child, which is why it is set here
rather than in a pool initializer (a worker still starting up would otherwise die with a
KeyboardInterrupt traceback). Then it loads the compiled core (:mod:`drill_twin.sweep.warm`).
"""

import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)

import drill_twin.sweep.warm  # noqa: E402,F401  (after the signal: loading takes a while)
