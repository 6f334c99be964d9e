"""The package's modules and the imports between them, read from the source (never imported).

A module's *closure* is the module, the package modules it imports, the packages they are in
(importing ``a.b`` runs ``a/__init__.py`` first), and so on transitively. Every ``import`` and
``from ... import`` statement counts, relative ones included and those inside functions (they
run when the function does); an import computed at run time (``importlib.import_module``) is
not seen. The digest of a closure is what a kernel's cache folder and a stage's input digest
are keyed by: it changes with an edit of any module the code can run, and with nothing else.
"""
import ast
import functools
import hashlib
from pathlib import Path

#: The folder of this package.
PACKAGE_DIR = Path(__file__).resolve().parent


def module_files(package_dir):
    """Every module of the package in ``package_dir``.

    Parameters
    ----------
    package_dir : pathlib.Path
        The package's folder; its name is the package's name.

    Returns
    -------
    dict
        ``{dotted name: path}``, a package named by its ``__init__.py``
        (``pipeline.physics`` -> ``pipeline/physics/__init__.py``).
    """
    package_dir = Path(package_dir)
    files = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = (package_dir.name, *path.relative_to(package_dir).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        files[".".join(parts)] = path
    return files


def _parent(name):
    return name.rpartition(".")[0]


def _statements(body):
    # Statements only, nested ones included (an import is a statement; expressions need no visit).
    for node in body:
        yield node
        for field in ("body", "orelse", "finalbody", "handlers", "cases"):
            yield from _statements(getattr(node, field, ()))


def direct_imports(name, path, modules):
    """The modules among ``modules`` that module ``name`` (its source in ``path``) imports itself.

    Parameters
    ----------
    name : str
        Dotted name of the module.
    path : pathlib.Path
        Its source file (``__init__.py`` for a package).
    modules : collection of str
        Dotted names of the package's modules; imports of anything else are left out.

    Returns
    -------
    set of str
        Also the package ``name`` is in, which Python imports before ``name``.
    """
    is_package = Path(path).name == "__init__.py"
    found = {_parent(name)}
    for node in _statements(ast.parse(Path(path).read_bytes(), filename=str(path)).body):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = name if is_package else _parent(name)
                for _ in range(node.level - 1):
                    anchor = _parent(anchor)
                base = ".".join(part for part in (anchor, node.module) if part)
            found.add(base)
            # ``from a import b`` imports the module a.b when there is one, else takes a's attribute b.
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return {module for module in found if module in modules and module != name}


def import_graph(package_dir):
    """``{module: frozenset of the modules it imports itself}`` over the package in ``package_dir``."""
    files = module_files(package_dir)
    return {name: frozenset(direct_imports(name, path, files)) for name, path in files.items()}


def closure(imports, names):
    """The modules ``names`` and every module they reach through imports (a frozenset).

    Parameters
    ----------
    imports : callable or dict
        ``imports(name)`` or ``imports[name]``: the modules that module imports itself (a dict
        such as :func:`import_graph`'s, or a function that reads only the modules reached).
    names : iterable of str
        Dotted names of modules of the package.
    """
    direct = imports.__getitem__ if isinstance(imports, dict) else imports
    seen, todo = set(), list(names)
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(set(direct(name)) - seen)
    return frozenset(seen)


def files_digest(files, names):
    """SHA-1 (hex) of the modules ``names``: their dotted names and their sources' bytes.

    Parameters
    ----------
    files : dict
        ``{dotted name: path}`` (:func:`module_files`).
    names : collection of str
        The modules to digest, in any order.
    """
    digest = hashlib.sha1()
    for name in sorted(names):
        digest.update(f"{name}\0".encode())
        digest.update(Path(files[name]).read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


# This package as it was imported, each module read at most once per process.
@functools.lru_cache(maxsize=1)
def _files():
    return module_files(PACKAGE_DIR)


@functools.lru_cache(maxsize=None)
def _imports(name):
    return direct_imports(name, _files()[name], _files())


def package_modules():
    """Dotted names of this package's modules (a frozenset)."""
    return frozenset(_files())


def package_closure(*names):
    """The closure (:func:`closure`) of the modules ``names`` of this package."""
    return closure(_imports, names)


@functools.lru_cache(maxsize=None)
def closure_digest(*names):
    """Digest (:func:`files_digest`) of the closure of the modules ``names`` of this package."""
    return files_digest(_files(), package_closure(*names))
