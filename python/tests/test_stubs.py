"""The type stubs say what the runtime does: every function's and method's
parameters and defaults, the planners ``method`` takes, the learners the
``learn`` docstring lists. (An equivalent of ``mypy.stubtest`` for what it
would check here, with no dependency of its own.)"""

import ast
import inspect
import pathlib
import pytest

import carrot
import carrot._carrot

STUBS = pathlib.Path(carrot.__file__).parent


def _stub_functions(path):
    """name -> ast FunctionDef, for top-level functions and for methods (as Class.name); the first of overloads."""
    tree = ast.parse(path.read_text())
    found = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            found.setdefault(node.name, node)
        elif isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    found.setdefault(node.name + "." + item.name, item)
    return found


def _stub_params(fn):
    args = fn.args
    positional = args.posonlyargs + args.args
    defaults = [None] * (len(positional) - len(args.defaults)) + list(args.defaults)
    params = [(a.arg, d) for a, d in zip(positional, defaults)]
    params += [(a.arg, d) for a, d in zip(args.kwonlyargs, args.kw_defaults)]
    if params and params[0][0] in ("self", "cls"):
        params = params[1:]
    return params, args.kwarg is not None


def _runtime(module, qualname):
    obj = module
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


CASES = [(STUBS / "__init__.pyi", carrot), (STUBS / "_carrot.pyi", carrot._carrot)]


@pytest.mark.parametrize("stub,module", CASES, ids=["carrot", "carrot._carrot"])
def test_every_stubbed_function_has_the_runtimes_parameters_and_defaults(stub, module):
    checked = 0
    for name, fn in _stub_functions(stub).items():
        properties = any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list)
        if name.split(".")[-1].startswith("__") or properties:
            continue
        obj = _runtime(module, name)
        sig = inspect.signature(obj)
        runtime = [(p.name, p.default) for p in sig.parameters.values()
                   if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL) and p.name not in ("self", "cls")]
        params, has_kwargs = _stub_params(fn)
        assert [p for p, _ in params] == [p for p, _ in runtime], name
        assert has_kwargs == any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values()), name
        for (p, stub_default), (_, default) in zip(params, runtime):
            if stub_default is None:
                assert default is inspect.Parameter.empty, "%s: %s has a default at runtime" % (name, p)
            elif isinstance(stub_default, ast.Constant) and stub_default.value is not Ellipsis:
                assert default == stub_default.value, "%s: %s = %r in the stub, %r at runtime" % (
                    name, p, stub_default.value, default)
            else:
                assert default is not inspect.Parameter.empty, "%s: %s has no default at runtime" % (name, p)
        checked += 1
    assert checked >= 5  # the test read the stub


def test_the_method_literal_lists_every_planner():
    tree = ast.parse((STUBS / "__init__.pyi").read_text())
    solve = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "solve")
    method = next(a for a in solve.args.args if a.arg == "method")
    literal = [e.value for e in method.annotation.slice.elts]
    assert sorted(literal) == sorted(carrot.METHODS)


def test_the_learn_docstring_lists_every_learner():
    for name in carrot.ALGORITHMS:
        assert "``%s``" % name in carrot.learn.__doc__, name
