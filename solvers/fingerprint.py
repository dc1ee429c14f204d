"""Fingerprints of compiled compositions: everything a kernel computes with, described by value.

A kernel is a numba closure over the functions and constants of one
composition (a system's drift, its time terms and Jacobian, the tableau
arrays, the scheme and noise codes, ...). Its fingerprint is a SHA-256 over:

* for every function it reaches, recursively: the bytecode, the constants
  (nested code objects included), the names it uses, the values of its
  closure cells and of the module globals it references, and, for a numba
  dispatcher, its compile options;
* values by content: numbers, strings, tuples, ``numpy`` arrays (dtype,
  shape, bytes);
* libraries whose code the version key covers (``math``, ``numpy``,
  ``numba``, ...) by name only;
* the Python, numba, llvmlite and numpy versions and the host CPU (name and
  features, as LLVM sees them).

So editing a user's drift, or a helper that it calls in another module, or a
constant it reads, gives another fingerprint. Anything else (an arbitrary
object in a closure, a jitclass, a ctypes pointer) cannot be described safely:
:func:`fingerprint` then returns ``None`` and the caller compiles per process.
"""

from __future__ import annotations

import hashlib
import platform
import sys
import types

import numpy as np

#: the suffix that :func:`solvers.kernel_cache.distinguish` adds to a compiled function's qualified name (its
#: content's digest); a fingerprint reads the name without it, so tagging changes no fingerprint
NAME_TAG = "__v"

# top-level packages whose code is described by their version (in the key), not by their source
LIBRARIES = frozenset({"builtins", "math", "cmath", "operator", "numpy", "numba", "llvmlite"})


class Unfingerprintable(TypeError):
    """A value that cannot be described by its content."""


def environment() -> tuple:
    """Versions and host CPU that the compiled code depends on.

    Returns
    -------
    tuple
        Python version, machine, numba, llvmlite and numpy versions, the CPU name and
        features numba compiles for, and numba's optimisation, bounds-check and JIT switches.
    """
    import llvmlite
    import llvmlite.binding as llvm
    import numba

    cpu = numba.config.CPU_NAME or llvm.get_host_cpu_name()
    features = numba.config.CPU_FEATURES or llvm.get_host_cpu_features().flatten()
    return (
        sys.version,
        platform.machine(),
        numba.__version__,
        llvmlite.__version__,
        np.__version__,
        cpu,
        features,
        numba.config.OPT,
        numba.config.BOUNDSCHECK,
        numba.config.DISABLE_JIT,
    )


def fingerprint(*parts) -> str | None:
    """SHA-256 hex digest of ``parts`` and :func:`environment`.

    Parameters
    ----------
    *parts : object
        What the compiled code depends on: Python functions (by their source, closure
        values and globals, followed into the functions they call), arrays, numbers,
        strings, tuples and dataclasses.

    Returns
    -------
    str or None
        The digest, or ``None`` if a part cannot be described by its content.
    """
    describer = _Describer()
    try:
        describer.add(("environment", environment()))
        describer.add(parts)
    except Unfingerprintable:
        return None
    return describer.hash.hexdigest()


def reached_dispatchers(dispatcher) -> list:
    """Every numba dispatcher ``dispatcher`` calls, itself first, followed through closure cells and the
    globals its code names (library code left out), each once.

    Parameters
    ----------
    dispatcher : numba dispatcher

    Returns
    -------
    list of numba dispatchers
    """
    found, seen, stack = [], set(), [dispatcher]
    while stack:
        value = stack.pop()
        if id(value) in seen:
            continue
        seen.add(id(value))
        if _is_dispatcher(value):
            found.append(value)
            fn = value.py_func
        elif isinstance(value, types.FunctionType) and not _library_name(value.__module__):
            fn = value
        elif isinstance(value, (tuple, list)):
            stack.extend(value)
            continue
        else:
            continue
        for cell in fn.__closure__ or ():
            try:
                stack.append(cell.cell_contents)
            except ValueError:
                pass
        for name in _code_names(fn.__code__):
            if name in fn.__globals__:
                stack.append(fn.__globals__[name])
    return found


def distinguish(dispatcher) -> bool:
    """Give every function ``dispatcher`` calls a qualified name that says what it computes.

    Numba names a compiled function by its qualified name and a counter of the process. The variants
    that one factory builds (an adaptive kernel with and without variational columns, say) share the
    qualified name of their inner functions; compiled in two processes, their stored object code can hold
    one symbol name for two different functions, and a process that loads both links one variant's kernel
    to the other's inner function. Each function's name gets the fingerprint of its own code and closure
    (:data:`NAME_TAG` and 12 hex digits), so equal names mean equal code; a function
    compiled before keeps the symbol it was compiled under in this process.

    Parameters
    ----------
    dispatcher : numba dispatcher
        A kernel about to be given the disk cache; it and every function it calls are named.

    Returns
    -------
    bool
        Whether every function could be fingerprinted (otherwise the kernel is not stored).
    """
    for reached in reached_dispatchers(dispatcher):
        fn = reached.py_func
        if NAME_TAG in fn.__qualname__:
            continue
        key = fingerprint(reached)
        if key is None:
            return False
        fn.__qualname__ = f"{fn.__qualname__}{NAME_TAG}{key[:12]}"
    return True


def _library_name(module_name: str | None) -> bool:
    return bool(module_name) and module_name.split(".")[0] in LIBRARIES


def _code_names(code: types.CodeType) -> set:
    """Every global or attribute name used by ``code`` and the code objects nested in it."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _code_names(const)
    return names


class _Describer:
    """Feeds a canonical description of values into one hash; functions are described once (cycles allowed)."""

    def __init__(self):
        self.hash = hashlib.sha256()
        self.seen: dict[int, int] = {}
        self.keep: list = []  # keeps described functions alive, so their ids stay unique

    def write(self, *tokens) -> None:
        """Feed ``tokens`` (their ``repr``) to the hash, in order."""
        for token in tokens:
            data = token if isinstance(token, bytes) else str(token).encode()
            self.hash.update(len(data).to_bytes(8, "little"))
            self.hash.update(data)

    def add(self, value) -> None:  # noqa: C901 - one dispatch on the kind of value
        """Feed one value to the hash by its kind: code (recursively), arrays, numbers, containers, dispatchers."""
        if value is None or isinstance(value, (bool, int, float, complex, str)):
            self.write(type(value).__name__, repr(value))
        elif isinstance(value, bytes):
            self.write("bytes", value)
        elif isinstance(value, (tuple, list)):
            self.write(type(value).__name__, len(value))
            for item in value:
                self.add(item)
        elif isinstance(value, frozenset):
            self.write("frozenset", repr(sorted(value, key=repr)))
        elif value is Ellipsis:
            self.write("ellipsis")
        elif isinstance(value, np.ndarray):
            if value.dtype.hasobject:
                raise Unfingerprintable("object array")
            self.write("ndarray", value.dtype.str, value.shape, np.ascontiguousarray(value).tobytes())
        elif isinstance(value, np.generic):
            self.write("npscalar", value.dtype.str, value.tobytes())
        elif isinstance(value, np.dtype):
            self.write("dtype", value.str)
        elif _is_dispatcher(value):
            self._function(value.py_func, options=value.targetoptions)
        elif isinstance(value, types.FunctionType):
            if _library_name(value.__module__):
                self.write("library function", value.__module__, value.__qualname__)
            else:
                self._function(value)
        elif isinstance(value, types.ModuleType):
            if not _library_name(value.__name__):
                raise Unfingerprintable(f"module {value.__name__} (only its used attributes can be described)")
            self.write("library module", value.__name__)
        elif isinstance(value, (types.BuiltinFunctionType, np.ufunc, type)):
            module = getattr(value, "__module__", None) or "builtins"
            if not _library_name(module):
                raise Unfingerprintable(f"{type(value).__name__} from {module}")
            self.write("library object", module, getattr(value, "__qualname__", value.__name__))
        elif _library_name(type(value).__module__) and _is_numba_type(value):
            self.write("numba type", repr(value))
        else:
            raise Unfingerprintable(f"{type(value).__module__}.{type(value).__qualname__}")

    def _function(self, fn: types.FunctionType, options: dict | None = None) -> None:
        key = id(fn)
        if key in self.seen:
            self.write("function ref", self.seen[key])
            return
        self.seen[key] = len(self.seen)
        self.keep.append(fn)
        self.write("function", fn.__qualname__.partition(NAME_TAG)[0])  # the name before any content tag
        if options is not None:  # sets in canonical order: their repr follows the per-process string hash
            self.write(
                "options",
                repr(
                    sorted(
                        (k, repr(sorted(v)) if isinstance(v, (set, frozenset)) else repr(v)) for k, v in options.items()
                    )
                ),
            )
        self._code(fn.__code__)
        self.add(fn.__defaults__)
        self.add(tuple(sorted((fn.__kwdefaults__ or {}).items())))
        cells = fn.__closure__ or ()
        self.write("closure", len(cells))
        for name, cell in zip(fn.__code__.co_freevars, cells):
            self.write(name)
            try:
                contents = cell.cell_contents
            except ValueError:  # an empty cell
                raise Unfingerprintable(f"empty closure cell {name!r}") from None
            self.add(contents)
        names = _code_names(fn.__code__)
        module_globals = fn.__globals__
        for name in sorted(names):
            if name not in module_globals:
                continue  # a builtin, a local or an attribute name
            value = module_globals[name]
            self.write("global", name)
            if isinstance(value, types.ModuleType) and not _library_name(value.__name__):
                self._module_attributes(value, names)
            else:
                self.add(value)

    def _module_attributes(self, module: types.ModuleType, names: set) -> None:
        """A user module used as ``module.name``: every attribute of it that the code names."""
        self.write("module", module.__name__)
        for name in sorted(names):
            if hasattr(module, name):
                self.write("attribute", name)
                value = getattr(module, name)
                if isinstance(value, types.ModuleType) and not _library_name(value.__name__):
                    self._module_attributes(value, names)
                else:
                    self.add(value)

    def _code(self, code: types.CodeType) -> None:
        self.write(
            "code",
            code.co_argcount,
            code.co_kwonlyargcount,
            code.co_flags,
            code.co_code,
            getattr(code, "co_exceptiontable", b""),
            code.co_names,
            code.co_varnames,
            code.co_freevars,
            code.co_cellvars,
        )
        for const in code.co_consts:
            if isinstance(const, types.CodeType):
                self._code(const)
            else:
                self.add(const)


def _is_dispatcher(value) -> bool:
    from numba.core.dispatcher import Dispatcher

    return isinstance(value, Dispatcher)


def _is_numba_type(value) -> bool:
    from numba.core.types import Type

    return isinstance(value, Type)
