"""Packaging: the stubs describe the native module exactly; py.typed ships."""

import ast
import inspect
from pathlib import Path

import posture
from posture import _posture, _sweep

PKG_DIR = Path(posture.__file__).parent
STUB = PKG_DIR / "_posture.pyi"


def _stub_tree():
    return ast.parse(STUB.read_text())


_NO_DEFAULT = "<required>"


def _params(fn: ast.FunctionDef):
    """(name, default) of each parameter of a stub function; `*`/`**` prefixes for varargs."""
    a = fn.args
    pos = a.posonlyargs + a.args
    defaults = [_NO_DEFAULT] * (len(pos) - len(a.defaults)) + [ast.literal_eval(d) for d in a.defaults]
    out = list(zip([x.arg for x in pos], defaults))
    if a.vararg:
        out.append(("*" + a.vararg.arg, _NO_DEFAULT))
    out += [(x.arg, _NO_DEFAULT if d is None else ast.literal_eval(d)) for x, d in zip(a.kwonlyargs, a.kw_defaults)]
    if a.kwarg:
        out.append(("**" + a.kwarg.arg, _NO_DEFAULT))
    return [(n, d) for n, d in out if n not in ("self", "cls")]


def _runtime_params(obj):
    sig = inspect.signature(obj)
    out = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls", "$self", "$cls"):
            continue
        default = _NO_DEFAULT if p.default is p.empty else p.default
        if p.kind is p.VAR_POSITIONAL:
            out.append(("*" + p.name, default))
        elif p.kind is p.VAR_KEYWORD:
            out.append(("**" + p.name, default))
        else:
            out.append((p.name, default))
    return out


def test_py_typed_and_stub_ship():
    assert (PKG_DIR / "py.typed").is_file()
    assert STUB.is_file()


def test_public_names_match():
    tree = _stub_tree()
    stub_names = {
        n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and not n.name.startswith("_")
    }
    runtime = {n for n in dir(_posture) if not n.startswith("_")}
    assert stub_names == runtime
    # Plus the pure-Python layer (its annotations are its stubs; py.typed covers them).
    assert set(posture.__all__) == runtime | {"__version__"} | set(_sweep.__all__)


def test_python_layer_signatures():
    sig = inspect.signature(posture.sweep)
    assert list(sig.parameters) == ["scenarios", "client", "progress"]
    assert [p.kind for p in sig.parameters.values()] == [
        inspect.Parameter.POSITIONAL_OR_KEYWORD,
        inspect.Parameter.KEYWORD_ONLY,
        inspect.Parameter.KEYWORD_ONLY,
    ]
    assert sig.parameters["client"].default is None and sig.parameters["progress"].default is True
    assert all(p.annotation is not p.empty for p in sig.parameters.values())
    assert sig.return_annotation is not sig.empty
    assert issubclass(posture.SweepError, RuntimeError)


def test_signatures_match():
    tree = _stub_tree()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            assert _params(node) == _runtime_params(getattr(_posture, node.name)), node.name
        if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            cls = getattr(_posture, node.name)
            stub_members = {}
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    stub_members[item.name] = item
            runtime_members = {
                n for n, v in vars(cls).items() if not n.startswith("_") and (callable(v) or isinstance(v, (staticmethod, property)) or inspect.isdatadescriptor(v) or inspect.ismethoddescriptor(v))
            }
            public_stub = {n for n in stub_members if not n.startswith("_")}
            assert public_stub == runtime_members, node.name
            for name, item in stub_members.items():
                if name.startswith("_") and name != "__init__":
                    continue
                is_prop = any(isinstance(d, ast.Name) and d.id == "property" for d in item.decorator_list)
                if is_prop:
                    assert inspect.isdatadescriptor(vars(cls)[name]), f"{node.name}.{name}"
                    continue
                target = cls if name == "__init__" else getattr(cls, name)
                assert _params(item) == _runtime_params(target), f"{node.name}.{name}"


def test_docstrings_present():
    for name in posture.__all__:
        obj = getattr(posture, name)
        if callable(obj):
            assert obj.__doc__ and len(obj.__doc__) > 20, name
