"""Plugin discovery and lookup by name.

Plugins are modules exposed through the entry-point group ``tcscframe`` (the built-ins are
registered in our own ``pyproject.toml`` exactly like a third party's). Discovery happens once,
on first use of :func:`get_registry` (never at import time), and is cached; tests build their own
:class:`Registry` from explicit modules with discovery switched off.

Failure isolation: a plugin module that fails to import, implements an unknown hook, or returns
something that is not a plugin class of the right kind is recorded as *broken* with its
entry-point name and the error; every other plugin still loads. A plugin that calls
``sys.exit()`` or raises ``KeyboardInterrupt`` while it is imported is broken like any other.
A real Ctrl-C during discovery is the user's, not the plugin's: a SIGINT handler records it
while the plugins load (:func:`_recording_sigint`), and a recorded SIGINT propagates as
``KeyboardInterrupt`` (exit 130) even when the plugin's code caught it or turned it into
another exception.
Two plugins of one kind with one name are a *conflict*: both are listed by ``tcscframe
plugins``, and looking the name up raises a :class:`PluginError` naming both sources, so only
experiments that use that name are refused.

Bounded import: a plugin whose import takes longer than :data:`SLOW_IMPORT_NOTICE_S` is named
on stderr while it is awaited, and one that takes longer than the import bound (default
:data:`DEFAULT_IMPORT_TIMEOUT_S`, ``TCSCFRAME_PLUGIN_IMPORT_TIMEOUT``) is interrupted and listed
as broken, so that ``tcscframe validate`` and ``tcscframe plugins`` never wait longer for it.
(The bound is an alarm in the main thread: it interrupts Python code and sleeps, which is what
a slow import runs.)
"""

from __future__ import annotations

import contextlib
import functools
import importlib.metadata
import logging
import os
import signal
import sys
import threading
import traceback
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

import pluggy

from . import hookspecs
from .errors import ConfigurationError, PluginError, SolverUnavailableError, Terminated
from .interfaces import PLUGIN_KINDS, Plugin

ENTRY_POINT_GROUP = "tcscframe"
#: Set to 1 to skip entry-point discovery (only explicitly registered modules load).
DISABLE_AUTOLOAD_ENV = "TCSCFRAME_DISABLE_PLUGIN_AUTOLOAD"
#: The solver-backend name that picks the preferred installed backend.
AUTO_BACKEND = "auto"
#: Seconds one plugin may take to import before it is listed as broken (the environment
#: variable sets another bound; 0: none).
IMPORT_TIMEOUT_ENV = "TCSCFRAME_PLUGIN_IMPORT_TIMEOUT"
DEFAULT_IMPORT_TIMEOUT_S = 30.0
#: Seconds after which a plugin still importing is named on stderr.
SLOW_IMPORT_NOTICE_S = 10.0


class PluginImportTimeout(Exception):
    """A plugin's import took longer than the bound."""


def _import_timeout() -> float:
    try:
        return max(0.0, float(os.environ.get(IMPORT_TIMEOUT_ENV, DEFAULT_IMPORT_TIMEOUT_S)))
    except ValueError:
        return DEFAULT_IMPORT_TIMEOUT_S


@contextlib.contextmanager
def _bounded_import(name: str):
    """Name a slow plugin on stderr, and interrupt its import after the bound."""
    seconds = _import_timeout()
    done = threading.Event()

    def notice():
        if not done.wait(SLOW_IMPORT_NOTICE_S):
            print(f"tcscframe: waiting for plugin {name!r} to import (more than "
                  f"{SLOW_IMPORT_NOTICE_S:g} s; at most {seconds:g} s, {IMPORT_TIMEOUT_ENV})",
                  file=sys.stderr, flush=True)
    threading.Thread(target=notice, daemon=True, name="tcscframe-slow-import").start()
    armed = (seconds > 0 and threading.current_thread() is threading.main_thread()
             and signal.getitimer(signal.ITIMER_REAL)[0] == 0)  # never over a run's deadline
    if armed:
        def on_alarm(signum, frame):
            print(f"tcscframe: plugin {name!r} did not import within {seconds:g} s; it is "
                  "skipped (tcscframe plugins lists it as broken)", file=sys.stderr,
                  flush=True)
            raise PluginImportTimeout(f"its import did not finish within {seconds:g} s "
                                      f"({IMPORT_TIMEOUT_ENV} sets the bound)")
        previous = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        done.set()
        if armed:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)


@dataclass(frozen=True)
class PluginEntry:
    """One registered plugin class and where it came from."""

    kind: str
    name: str
    cls: type
    source: str  # entry-point name (or module name for explicit registration)
    distribution: str = ""
    version: str = ""

    @property
    def missing_requirements(self) -> list[str]:
        return self.cls.missing_requirements()

    @property
    def available(self) -> bool:
        return not self.missing_requirements


@dataclass(frozen=True)
class BrokenPlugin:
    """A plugin source that could not be loaded, with the reason."""

    source: str
    distribution: str
    error: str


def get_plugin_manager() -> pluggy.PluginManager:
    """A fresh plugin manager with tcscframe's hook specifications and nothing registered."""
    manager = pluggy.PluginManager(hookspecs.PROJECT_NAME)
    manager.add_hookspecs(hookspecs)
    return manager


def _describe(exc: BaseException) -> str:
    # The last frame of the plugin's own code says where to look; importlib's frames do not.
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if not f.filename.startswith("<frozen")] if exc.__traceback__ else []
    where = f" ({frames[-1].filename}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


#: What a plugin may raise while it is imported or its hooks run without taking the process
#: down: any error, and ``sys.exit()`` / ``KeyboardInterrupt`` raised by the plugin's own code
#: (a real Ctrl-C during discovery is told apart by :func:`_recording_sigint` and propagates).
_PLUGIN_FAILURES = (Exception, SystemExit, KeyboardInterrupt)


@contextlib.contextmanager
def _recording_sigint():
    """Record a real SIGINT while the block runs; yields a function that raises
    ``KeyboardInterrupt`` if one arrived.

    Why: a plugin raising ``KeyboardInterrupt`` at import is broken, but a ``KeyboardInterrupt``
    from the user's Ctrl-C looks the same to an ``except``; only the signal handler knows
    which it was. The handler still raises at once (the import is interrupted as before), and
    chains to a handler the program installed. Main thread only (where Python runs signal
    handlers); elsewhere, or when SIGINT is ignored, nothing is recorded."""
    received = threading.Event()

    def check():
        if received.is_set():
            raise KeyboardInterrupt("interrupted while the plugins were loading")

    previous = signal.getsignal(signal.SIGINT) \
        if threading.current_thread() is threading.main_thread() else None
    if not callable(previous):
        yield check
        return

    def on_sigint(signum, frame):
        received.set()
        previous(signum, frame)
    signal.signal(signal.SIGINT, on_sigint)
    try:
        yield check
    finally:
        signal.signal(signal.SIGINT, previous)
        check()  # one that arrived at the very end is not lost either


def _reraise_termination(exc: BaseException) -> None:
    """SIGTERM arrives as :class:`Terminated` (a ``KeyboardInterrupt``): it is the user's, not
    the plugin's."""
    if isinstance(exc, Terminated):
        raise exc


@dataclass(frozen=True)
class NameConflict:
    """Two or more plugins of one kind registered under one name (none of them is used)."""

    kind: str
    name: str
    entries: tuple[PluginEntry, ...]

    @property
    def message(self) -> str:
        sources = " and by ".join(
            f"{e.source!r} ({e.cls.__module__}.{e.cls.__qualname__})" for e in self.entries)
        return f"duplicate {self.kind} name {self.name!r}: registered by {sources}"


@dataclass
class Registry:
    """Every plugin class by kind and name, plus the broken sources and the name conflicts."""

    entries: dict[str, dict[str, PluginEntry]] = field(
        default_factory=lambda: {kind: {} for kind in PLUGIN_KINDS})
    broken: list[BrokenPlugin] = field(default_factory=list)
    conflicts: dict[tuple[str, str], NameConflict] = field(default_factory=dict)

    # -- building ---------------------------------------------------------------------------
    @classmethod
    def discover(cls, extra_modules: Iterable[Any] = (), autoload: bool | None = None):
        """Load every entry point of the ``tcscframe`` group (unless ``autoload`` is false or
        the environment switch is set) and the given modules."""
        if autoload is None:
            autoload = os.environ.get(DISABLE_AUTOLOAD_ENV, "") not in ("1", "true", "yes")
        registry = cls()
        if autoload:
            with _recording_sigint() as interrupted:
                for entry_point in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
                    registry._load_entry_point(entry_point, interrupted)
        for module in extra_modules:
            registry.add_module(module, getattr(module, "__name__", repr(module)))
        logging.getLogger("tcscframe").debug(
            "plugins: %d registered, %d broken, %d name conflicts",
            sum(len(kind) for kind in registry.entries.values()), len(registry.broken),
            len(registry.conflicts))
        return registry

    def _load_entry_point(self, entry_point, interrupted) -> None:
        """Import one entry point's module and register it; ``interrupted()`` raises
        ``KeyboardInterrupt`` when the user pressed Ctrl-C meanwhile (whatever the plugin did
        with it)."""
        distribution = getattr(entry_point, "dist", None)
        dist_name = distribution.name if distribution else ""
        dist_version = distribution.version if distribution else ""
        try:
            with _bounded_import(entry_point.name):
                module = entry_point.load()
        except _PLUGIN_FAILURES as exc:  # a broken plugin must not take others down
            _reraise_termination(exc)
            interrupted()
            self.broken.append(BrokenPlugin(entry_point.name, dist_name, _describe(exc)))
            return
        interrupted()
        self.add_module(module, entry_point.name, dist_name, dist_version)
        interrupted()

    def add_module(self, module, source: str, distribution: str = "", version: str = ""):
        """Register one plugin module (an object with ``tcsc_register_*`` hookimpls).

        Each module is checked in a plugin manager of its own so that a bad one is isolated.
        """
        manager = get_plugin_manager()
        try:
            manager.register(module, name=source)
            manager.check_pending()
        except _PLUGIN_FAILURES as exc:
            _reraise_termination(exc)
            self.broken.append(BrokenPlugin(source, distribution, _describe(exc)))
            return
        staged: list[PluginEntry] = []
        for hook_name, kind in hookspecs.HOOK_KINDS.items():
            try:
                results = getattr(manager.hook, hook_name)()
            except _PLUGIN_FAILURES as exc:
                _reraise_termination(exc)
                self.broken.append(BrokenPlugin(source, distribution,
                                                f"{hook_name}: {_describe(exc)}"))
                return
            interface = PLUGIN_KINDS[kind]
            for returned in results:
                for cls in (returned if isinstance(returned, (list, tuple)) else [returned]):
                    problem = self._check_class(cls, interface)
                    if problem:
                        self.broken.append(BrokenPlugin(source, distribution,
                                                        f"{hook_name}: {problem}"))
                        return
                    staged.append(PluginEntry(kind, cls.name, cls, source, distribution,
                                              version))
        for entry in staged:
            key = (entry.kind, entry.name)
            if key in self.conflicts:
                if all(e.cls is not entry.cls for e in self.conflicts[key].entries):
                    old = self.conflicts[key]
                    self.conflicts[key] = NameConflict(*key, old.entries + (entry,))
                continue
            existing = self.entries[entry.kind].get(entry.name)
            if existing is not None and existing.cls is not entry.cls:
                # neither is used: which one wins would depend on the installation order
                del self.entries[entry.kind][entry.name]
                self.conflicts[key] = NameConflict(*key, (existing, entry))
                continue
            self.entries[entry.kind][entry.name] = entry

    @staticmethod
    def _check_class(cls, interface) -> str:
        if not (isinstance(cls, type) and issubclass(cls, interface)):
            return f"{cls!r} is not a subclass of {interface.__name__}"
        if not isinstance(getattr(cls, "name", None), str) or not cls.name:
            return f"{cls.__qualname__} has no name"
        if getattr(cls, "__abstractmethods__", None):
            return (f"{cls.__qualname__} leaves abstract methods unimplemented: "
                    f"{sorted(cls.__abstractmethods__)}")
        return ""

    # -- lookup -----------------------------------------------------------------------------
    def names(self, kind: str) -> list[str]:
        return sorted(self.entries[kind])

    def listing(self, kind: str) -> str:
        """The plugins of ``kind`` for an error message, installed ones apart from those
        whose requirements are missing: ``installed: clarabel, scs; not installed: cvxopt``."""
        installed = [n for n in self.names(kind) if self.entries[kind][n].available]
        missing = [n for n in self.names(kind) if not self.entries[kind][n].available]
        text = f"installed: {', '.join(installed) or '(none)'}"
        return text + (f"; not installed: {', '.join(missing)}" if missing else "")

    def entry(self, kind: str, name: str) -> PluginEntry:
        """The entry of a plugin, or a :class:`PluginError` that lists what exists."""
        if kind not in self.entries:
            raise PluginError(f"unknown plugin kind {kind!r}; kinds are {sorted(self.entries)}")
        if (kind, name) in self.conflicts:
            raise PluginError(self.conflicts[(kind, name)].message + "; uninstall one of them")
        try:
            return self.entries[kind][name]
        except KeyError:
            broken = ""
            if self.broken:
                broken = "; broken plugins: " + ", ".join(b.source for b in self.broken)
            raise PluginError(f"unknown {kind} {name!r}; {self.listing(kind)}{broken}"
                              ) from None

    def get(self, kind: str, name: str) -> type[Plugin]:
        return self.entry(kind, name).cls

    def create(self, kind: str, name: str, parameters: Mapping[str, Any] | None = None,
               **kwargs) -> Plugin:
        """Instantiate a plugin with validated parameters.

        Raises
        ------
        PluginError
            Unknown name, or missing optional requirements.
        ConfigurationError
            Parameters rejected by the plugin's own model.
        """
        entry = self.entry(kind, name)
        if entry.missing_requirements:
            raise PluginError(f"{kind} {name!r} needs {', '.join(entry.missing_requirements)},"
                              f" which is not installed{_licence_hint(entry.cls)}; "
                              f"{self.listing(kind)}")
        params = validate_parameters(entry.cls, parameters or {})
        plugin = entry.cls(params, **kwargs)
        plugin.registry = self  # the plugins it builds come from here too (Plugin.registry)
        return plugin

    # -- solver backends --------------------------------------------------------------------
    def backend_preference(self) -> list[PluginEntry]:
        """Installed solver backends in the order ``auto`` tries them (by ``auto_priority``,
        lower first; backends without one, or without the ``"psd"`` cone, are never chosen
        automatically)."""
        ranked = [e for e in self.entries["solver backend"].values()
                  if e.cls.auto_priority is not None and "psd" in e.cls.cones and e.available]
        return sorted(ranked, key=lambda e: (e.cls.auto_priority, e.name))

    def create_backend(self, name: str = AUTO_BACKEND, options: Mapping[str, Any] | None = None):
        """The backend called ``name``, or for ``"auto"`` the preferred installed one."""
        if name == AUTO_BACKEND:
            ranked = self.backend_preference()
            if not ranked:
                raise SolverUnavailableError("no solver backend is installed for 'auto'; "
                                             f"registered: {self.names('solver backend')}")
            name = ranked[0].name
        entry = self.entry("solver backend", name)
        if not entry.available:
            raise SolverUnavailableError(
                f"solver backend {name!r} is not installed (needs "
                f"{', '.join(entry.missing_requirements)}){_licence_hint(entry.cls)}; "
                f"{self.listing('solver backend')}")
        return self.create("solver backend", name, options)

    # -- reporting --------------------------------------------------------------------------
    def table(self) -> list[dict[str, str]]:
        """Rows for ``tcscframe plugins``."""
        rows = []
        for kind in PLUGIN_KINDS:
            for name in self.names(kind):
                entry = self.entries[kind][name]
                missing = entry.missing_requirements
                status = "ok" if not missing else f"needs {', '.join(missing)}"
                rows.append({"kind": kind, "name": name,
                             "distribution": entry.distribution or entry.source,
                             "version": entry.version, "status": status,
                             "licence": entry.cls.licence_note,
                             "summary": entry.cls.summary})
        return rows


def _licence_hint(cls) -> str:
    return f" ({cls.licence_note})" if cls.licence_note else ""


def validate_parameters(cls, raw: Mapping[str, Any]):
    """Validate ``raw`` with ``cls.Parameters``; errors become a :class:`ConfigurationError`
    whose paths are relative to the parameters block (the schema adds file and line)."""
    from pydantic import ValidationError

    try:
        return cls.Parameters(**dict(raw))
    except ValidationError as exc:
        raise ConfigurationError(
            [("", None, ".".join(str(p) for p in err["loc"]), err["msg"])
             for err in exc.errors()]) from None
    except TypeError as exc:
        raise ConfigurationError([("", None, "", str(exc))]) from None


@functools.lru_cache(maxsize=1)
def get_registry() -> Registry:
    """The process-wide registry, discovered on first call and cached."""
    return Registry.discover()


def refresh_registry() -> Registry:
    """Forget the cached registry (after installing a plugin) and discover again."""
    get_registry.cache_clear()
    return get_registry()
