"""The stubs match the module: every name, parameter list (names, kinds, which have defaults,
and the literal defaults) of ``_texmap.pyi`` against the built ``texmap._texmap``, and back."""

import ast
import inspect
import pathlib

import texmap
from texmap import _texmap

STUB = pathlib.Path(texmap.__file__).with_name("_texmap.pyi")


def stub_tree():
    return ast.parse(STUB.read_text())


def stub_params(fn: ast.FunctionDef, skip_self=False):
    """``(name, kind, default)`` per parameter; default is the literal or ``...`` (none: None)."""
    a = fn.args
    out = []
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    for i, (p, d) in enumerate(zip(positional, defaults)):
        if skip_self and i == 0:
            continue
        kind = "POSITIONAL_ONLY" if p in a.posonlyargs else "POSITIONAL_OR_KEYWORD"
        out.append((p.arg, kind, None if d is None else ast.literal_eval(d)))
    for p, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((p.arg, "KEYWORD_ONLY", None if d is None else ast.literal_eval(d)))
    return out


def runtime_params(obj, skip_self=False):
    sig = inspect.signature(obj)
    out = []
    for i, p in enumerate(sig.parameters.values()):
        if skip_self and i == 0 and p.name == "self":
            continue
        kind = p.kind.name
        if kind == "POSITIONAL_ONLY" and not skip_self:
            kind = "POSITIONAL_OR_KEYWORD"
        default = None if p.default is inspect.Parameter.empty else p.default
        out.append((p.name, kind, default))
    return out


def normalize(params):
    # PyO3 marks `self` positional-only; the stub's methods need not.
    return [(n, "POSITIONAL_OR_KEYWORD" if k == "POSITIONAL_ONLY" else k, d) for n, k, d in params]


def test_functions_match():
    funcs = [n for n in stub_tree().body if isinstance(n, ast.FunctionDef)]
    assert funcs
    for fn in funcs:
        runtime = getattr(_texmap, fn.name)
        assert normalize(stub_params(fn)) == normalize(runtime_params(runtime)), fn.name


def test_texture_class_matches():
    cls = next(n for n in stub_tree().body if isinstance(n, ast.ClassDef) and n.name == "Texture")
    for item in cls.body:
        if not isinstance(item, ast.FunctionDef):
            continue
        is_property = any(isinstance(d, ast.Name) and d.id == "property" for d in item.decorator_list)
        if is_property:
            assert isinstance(inspect.getattr_static(_texmap.Texture, item.name), type(_texmap.Texture.width)), item.name
            continue
        if item.name == "__init__":
            runtime = runtime_params(_texmap.Texture)
        else:
            runtime = runtime_params(getattr(_texmap.Texture, item.name), skip_self=True)
        assert normalize(stub_params(item, skip_self=True)) == normalize(runtime), item.name
    stubbed = {i.name for i in cls.body if isinstance(i, ast.FunctionDef)} - {"__init__"}
    public = {n for n in dir(_texmap.Texture) if not n.startswith("_")}
    assert stubbed == public


def test_every_runtime_name_is_stubbed_and_constants_are_ints():
    tree = stub_tree()
    names = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    annotated = {n.target.id for n in tree.body if isinstance(n, ast.AnnAssign)}
    public = {n for n in dir(_texmap) if not n.startswith("_")} | {"__version__"}
    assert names | annotated == public
    for name in annotated - {"__version__"}:
        assert isinstance(getattr(_texmap, name), int), name


def test_package_exports_what_it_lists():
    for name in texmap.__all__:
        assert hasattr(texmap, name), name
    # The public warps keep OpenCV's positional order and defaults.
    sig = inspect.signature(texmap.warp_perspective)
    assert list(sig.parameters)[:6] == ["src", "M", "dsize", "flags", "border_mode", "border_value"]
    assert sig.parameters["flags"].default == texmap.INTER_LINEAR
    assert sig.parameters["border_value"].default == 0
    assert sig.parameters["filter"].kind is inspect.Parameter.KEYWORD_ONLY
    assert list(inspect.signature(texmap.remap).parameters)[:4] == ["src", "map_x", "map_y", "interpolation"]
