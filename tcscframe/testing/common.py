"""What every conformance check shares: the skip signal, the plugin instances a check runs
on, and the licence rule for GPL dependencies."""

from __future__ import annotations


class CheckSkipped(Exception):
    """A check that does not apply to this plugin (the reason is the message)."""


#: Third-party libraries under the GPL that a plugin may require (``Plugin.requires``): a
#: plugin that needs one must say so in its ``licence_note`` (the default install is GPL-free).
GPL_MODULES = {"slycot": "GPL-2.0", "cvxopt": "GPL-3.0", "sdpap": "GPL-2.0"}


def instances(registry, kind: str, name: str, workdir, **arguments) -> list:
    """One instance of plugin ``name`` per parameter set of its ``conformance_examples``."""
    cls = registry.get(kind, name)
    return [registry.create(kind, name, params, **arguments)
            for params in cls.conformance_examples(workdir)]


def check_declared_metadata(registry, kind: str, name: str) -> None:
    """A one-line ``summary``; a ``licence_note`` naming the GPL when a required module is a
    GPL library (:data:`GPL_MODULES`)."""
    cls = registry.get(kind, name)
    assert cls.summary, f"{kind} {name!r} declares no summary (shown by `tcscframe plugins`)"
    gpl = sorted(module for module in cls.requires if module in GPL_MODULES)
    if gpl:
        assert "GPL" in cls.licence_note, (
            f"{kind} {name!r} requires {gpl} (GPL) but its licence_note does not say so: "
            f"{cls.licence_note!r}")

__all__ = [
    "CheckSkipped", "instances", "check_declared_metadata", "GPL_MODULES",
]
