"""Where numba keeps lt's compiled kernels: one folder per version of the sources.

numba's own cache sits beside each source file and is keyed by that file alone. That
has two faults for lt: a kernel that calls a kernel in another file keeps its stale
machine code when only the callee changes, and a reinstall (or a fresh venv) of the
same sources starts from nothing. ``SourceTreeLocator`` keys every lt kernel by a
hash of all of lt's Python sources and stores it under
``$LT_CACHE_DIR/numba/<hash>/`` (default ``~/.cache/lt``): an edit to any kernel's
sources gives a new folder, and the same sources, wherever installed, find their kernels. The hash covers the modules that
use numba and the lt modules they import (``kernel_sources``), so an edit to the report
or a stage keeps the compiled kernels.

A kernel outside lt that calls lt's kernels (a benchmark's timed part, a user's robot)
holds their machine code too, and numba's own cache, keyed by its file alone, would keep
running the old lt after lt changed. ``CallerLocator`` keys such kernels, those of any
module that imports lt, by lt's hash as well as by their own file.

``install()`` must run before the first kernel is decorated, so ``lt/__init__.py``
calls it; it only registers the locator with numba and reads no source until numba
asks for a kernel's cache.
"""

from __future__ import annotations

import hashlib
import itertools
import os
import pickle
import re
import secrets
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from numba.core import bytecode, caching, event

__all__ = ["install", "cache_root", "sources_hash", "kernel_cache_dir", "SourceTreeLocator", "CallerLocator",
           "CompileTime", "compile_timer"]

PACKAGE_DIR = Path(__file__).resolve().parent


def cache_root() -> Path:
    """``$LT_CACHE_DIR`` (default ``~/.cache/lt``): trained networks and compiled kernels."""
    return Path(os.environ.get("LT_CACHE_DIR") or Path.home() / ".cache" / "lt")


_FROM = re.compile(r"^[ \t]*from[ \t]+([\w.]+)[ \t]+import[ \t]+(\([^)]*\)|[^\n#;]*)", re.M)
_IMPORT = re.compile(r"^[ \t]*import[ \t]+([^\n#;]+)", re.M)


def _imports(path: Path) -> list[str]:
    """The absolute module names a source file imports (``from a.b import c`` gives a.b, a.b.c).

    A scan of the import statements' text, not a parse: it runs in every process that
    imports lt, and parsing every module took seconds. A line inside a string that reads
    like an import only adds a file to the hash, never leaves one out.
    """
    text = path.read_text(encoding="utf-8", errors="replace")
    names = []
    for line in _IMPORT.findall(text):
        names += [part.split()[0] for part in line.split(",") if part.strip()]
    for module, what in _FROM.findall(text):
        if module.startswith("."):
            continue
        names.append(module)
        names += [f"{module}.{part.split()[0]}" for part in what.strip("()").replace("\\", " ").split(",")
                  if part.split()]
    return names


def _lt_imports(path: Path, root: Path) -> set[Path]:
    """The lt modules a source file imports (``import lt.x``, ``from lt.x import y``)."""
    found = set()
    for name in _imports(path):
        if name == "lt" or not name.startswith("lt."):
            continue
        base = root.joinpath(*name.split(".")[1:])
        for candidate in (base.with_suffix(".py"), base / "__init__.py"):
            if candidate.is_file():
                found.add(candidate)
    return found


def kernel_sources(root: Path = PACKAGE_DIR) -> list[Path]:
    """lt's modules that use numba, and every lt module they import, directly or not.

    A compiled kernel holds the machine code of the kernels it calls and the values of
    the globals it reads, so these files are what its cache depends on; an edit
    elsewhere (the report, a stage) leaves the compiled kernels valid. This module is
    among them: a change to how the cache is written starts a fresh one.
    """
    todo = [p for p in root.rglob("*.py")
            if any(n.split(".")[0] == "numba" for n in _imports(p))]
    seen: set[Path] = set()
    while todo:
        path = todo.pop()
        if path not in seen:
            seen.add(path)
            todo.extend(_lt_imports(path, root) - seen)
    return sorted(seen)


@lru_cache(maxsize=4)
def sources_hash(root: Path = PACKAGE_DIR) -> str:
    """SHA-256 (16 hex digits) over the path and content of ``kernel_sources(root)``."""
    digest = hashlib.sha256()
    for path in kernel_sources(root):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()[:16]


def kernel_cache_dir() -> Path:
    """The folder holding the compiled kernels of these sources."""
    return cache_root() / "numba" / sources_hash()


class SourceTreeLocator(caching._CacheLocator):
    """A numba cache locator for functions defined in lt's own modules."""

    def __init__(self, py_func, py_file):
        self._lineno = py_func.__code__.co_firstlineno
        relative = Path(py_file).resolve().relative_to(PACKAGE_DIR)
        self._cache_path = str(kernel_cache_dir() / relative.parent)

    def get_cache_path(self):
        return self._cache_path

    def get_source_stamp(self):
        # The folder already names the sources' hash; the stamp only has to be stable.
        return sources_hash()

    def get_disambiguator(self):
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            Path(py_file).resolve().relative_to(PACKAGE_DIR)
        except (ValueError, OSError):
            return None  # not one of lt's kernels: CallerLocator or numba's own locators decide
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None  # an unwritable cache: numba falls back on its own locators
        return self


class CallerLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """A numba cache locator for the kernels of a module outside lt that imports lt.

    Their cache lives under ``kernel_cache_dir()/callers/``, in a folder per source
    folder; numba's mixin stamps it with the file's modification time and size, as numba
    stamps any source file: an edit to the file, or to lt's kernels (a new
    ``kernel_cache_dir``), compiles them again.
    """

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        folder = str(Path(py_file).resolve().parent)
        self._cache_path = str(kernel_cache_dir() / "callers" / hashlib.sha256(folder.encode()).hexdigest()[:16])

    def get_cache_path(self):
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file):
        if not _imports_lt(str(py_file)):
            return None  # no lt kernel in its machine code: numba's own locators decide
        return super().from_function(py_func, py_file)


@lru_cache(maxsize=256)
def _imports_lt(py_file: str) -> bool:
    """Whether the source file imports lt (False for a file that cannot be read)."""
    try:
        path = Path(py_file).resolve()
        return path.is_file() and any(n == "lt" or n.startswith("lt.") for n in _imports(path))
    except OSError:
        return False


_load_index = caching.IndexDataCacheFile._load_index


def _tolerant_load_index(self):
    """numba's index of a kernel's compiled signatures, or none when it cannot be read here.

    The index pickles the argument types of every signature compiled, by reference: a
    robot record defined in a module this process cannot import (a user's own robot, the
    tests' gimbal) makes unpickling fail, and numba would raise instead of compiling.
    Treated as empty, the kernel is compiled again and the index rewritten.
    """
    try:
        return _load_index(self)
    except (ImportError, AttributeError, pickle.UnpicklingError, EOFError):
        return {}


@contextmanager
def _exclusive(path: str):
    """An exclusive lock on ``path`` (created if missing) across processes; none where
    the platform has no ``fcntl``."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    with open(path, "a+b") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _locked_save(self, key, data):
    """numba's ``IndexDataCacheFile.save``, safe when processes save at the same time.

    numba reads the index, picks the first data-file number the index does not use,
    writes the index, then the data. Two processes compiling one kernel for different
    types (a sweep's workers, one per robot) could both pick number 1: the index then
    names one type's signature and the file holds the other's machine code, which the
    next process loads and runs. Here the read-pick-write runs under a lock on the
    index; a number is never reused while its file exists, even when the index could
    not be read (``_tolerant_load_index``); and the data is written before the index
    names it.
    """
    with _exclusive(self._index_path + ".lock"):
        overloads = self._load_index()
        data_name = overloads.get(key)
        if data_name is None:
            prefix, suffix = self._data_name_pattern.split("{number:d}")
            used = set(overloads.values()) | {p.name for p in Path(self._cache_path).glob(f"{prefix}*{suffix}")}
            data_name = next(self._data_name(i) for i in itertools.count(1) if self._data_name(i) not in used)
            overloads[key] = data_name
        self._save_data(data_name, data)
        self._save_index(overloads)


class _RandomIds:
    """Function ids for numba's symbol names, drawn at random instead of counted from 1.

    numba names a compiled function by module, qualified name, argument types and an id
    from a per-process counter. Two functions with one qualified name and one signature
    (``lt.robots.kernels``' per-operation overloads are all ``_typed.<locals>.<lambda>``)
    compiled in different processes could then get the same symbol. Both cached, a
    process that loads the two links every call to the first one loaded: the 3-SPS-1S
    Jacobian kernel ran its inverse kinematics. numba issue 10486 is this fault. 64
    random bits per function make such a clash as good as impossible, in spawned and in
    forked processes alike.
    """

    def __iter__(self):
        return self

    def __next__(self) -> int:
        return secrets.randbits(64)


def install() -> None:
    """Put ``SourceTreeLocator`` and ``CallerLocator`` first among numba's cache locators
    (idempotent); read caches whose index names a type this process cannot import as
    empty; save under a lock, so that processes compiling at once cannot mix up their
    kernels; and give compiled functions random ids, so that kernels compiled in
    different processes never share a symbol name (``_RandomIds``)."""
    locators = caching.CacheImpl._locator_classes
    for position, locator in enumerate((SourceTreeLocator, CallerLocator)):
        if locator not in locators:
            locators.insert(position, locator)
    caching.IndexDataCacheFile._load_index = _tolerant_load_index
    caching.IndexDataCacheFile.save = _locked_save
    if not isinstance(bytecode.FunctionIdentity._unique_ids, _RandomIds):
        bytecode.FunctionIdentity._unique_ids = _RandomIds()


@dataclass
class CompileTime:
    """Seconds numba spent compiling, or loading compiled code from its cache, in a ``compile_timer``."""

    seconds: float = 0.0


@contextmanager
def compile_timer():
    """Measure the time numba spends compiling in the block: ``with compile_timer() as c: ...``.

    It times numba's compiler lock, which numba holds both to compile and to load a
    kernel from its cache; nested compilations (a kernel compiling the kernels it calls)
    count once.
    """
    measured = CompileTime()
    listener = event.TimingListener()
    with event.install_listener("numba:compiler_lock", listener):
        yield measured
    measured.seconds = listener.duration if listener.done else 0.0
