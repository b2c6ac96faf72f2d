"""The composition root: the `spatial-teach` command line, its subcommands, and the wiring of the
adapters (nlu, sim, voice, recorder) to agent's ports. Nothing imports app; app imports everything.
"""
