"""Built-in tcscframe plugin package (tcscframe_dstab): the polytopic D-stability LMI synthesisers.

- :mod:`~tcscframe_dstab.stages`: the two design stages (state feedback, controller dynamics) on
  one common balancing of the vertices, shared by every synthesiser below;
- :mod:`~tcscframe_dstab.two_stage`: ``dstab-lmi``, the two stages in order (Kuiava, Ramos &
  Bretas 2007);
- :mod:`~tcscframe_dstab.targeted`: ``dstab-lmi-targeted``, the engineer's specification (target
  modes, the others no worse) through the two stages; :mod:`~tcscframe_dstab.sequential`:
  ``dstab-lmi-sequential``, a decentralised controller one device at a time through it;
- :mod:`~tcscframe_dstab.robust` with :mod:`~tcscframe_dstab.alternating` and
  :mod:`~tcscframe_dstab.dual`: the less conservative variants (``robust-dstab``,
  ``dstab-lmi-alternating``, ``dstab-lmi-vertex``, ``dstab-lmi-dual``).

See ``docs/lmi-synthesis.md`` and ``docs/robust-design.md``.
"""
