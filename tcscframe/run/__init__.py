"""The stages of a run, one module each, and the typed state they fill (:mod:`.state`).

``linearise`` → ``uncertainty`` → ``design`` → ``reduce`` → ``verify`` → ``simulate``; the
record is built once from the finished state (:mod:`.record`). The runner that calls them in
order is :class:`tcscframe.pipeline.Pipeline`; ``verify`` and ``simulate`` hand it independent
tasks (one per controller, one per simulation), which it runs side by side
(:mod:`.concurrent`).
"""
