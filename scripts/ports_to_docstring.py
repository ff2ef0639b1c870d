"""Move node classes' literal ``ports = (...)`` into a ``Ports:`` section of their docstrings.

usage: .venv/bin/python scripts/ports_to_docstring.py FILE CLASS [CLASS ...]   (from the repository root)

Each entry is written from the class's live PortSpec (name, type as the source names it, default,
required) and its shared-port calls (``GOAL.input(role, ...)`` becomes ``goal (in shared): role``,
with ``shared_ports`` on the class). It refuses (assert) what it cannot carry over exactly.
Afterwards: ``ruff check --select F401 --fix`` for the imports left unused, ``ruff format``, and
compare ``capermoma plugins list`` and ``capermoma tree export-groot`` with their output before.
"""

import ast
import importlib
import json
import sys
import textwrap

path, names = sys.argv[1], sys.argv[2:]
src = open(path).read()
lines = src.split("\n")
tree = ast.parse(src)

parts = path[:-3].split("/")
modname = ".".join(parts[2:] if parts[0] == "plugins" else parts)  # plugins/<dist>/<package>/<module>.py
mod = importlib.import_module(modname)

edits = []  # (start_line0, end_line0_exclusive, new_lines)


def lit(v):
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    t = repr(v)
    assert ast.literal_eval(t) == v and type(ast.literal_eval(t)) is type(v), v
    return t


def kw(call, name, pos=None):
    for k in call.keywords:
        if k.arg == name:
            return k.value
    if pos is not None and len(call.args) > pos:
        return call.args[pos]
    return None


for node in tree.body:
    if not (isinstance(node, ast.ClassDef) and node.name in names):
        continue
    cls = getattr(mod, node.name)
    specs = {p.name: p for p in cls.ports}
    assign = [
        s
        for s in node.body
        if isinstance(s, ast.Assign) and [t.id for t in s.targets if isinstance(t, ast.Name)] == ["ports"]
    ]
    assert len(assign) == 1, node.name
    assign = assign[0]
    assert isinstance(assign.value, ast.Tuple), node.name
    entries, shared = [], []
    for el, spec in zip(assign.value.elts, cls.ports, strict=True):
        assert isinstance(el, ast.Call), ast.unparse(el)
        f = el.func
        if isinstance(f, ast.Attribute):  # SHARED.input(...)
            shared.append(f.value.id)
            method = f.attr
            role = kw(el, "role", 0)
            role = ast.literal_eval(role) if role is not None else ""
            direction = {"input": "in", "output": "out", "inout": "inout"}[method]
            head = f"{spec.name} ({direction} shared"
            d = kw(el, "default")
            if d is not None:
                head += " = " + lit(ast.literal_eval(d))
            r = kw(el, "required")
            if r is not None:
                r = ast.literal_eval(r)
                if method == "input" and r is False and d is None:
                    head += ", optional"
                elif method == "inout" and r is True:
                    head += ", required"
                else:
                    assert (method == "input" and r) or (method == "inout" and not r), ast.unparse(el)
            text = role
        else:
            fn = f.id
            direction = {"InputPort": "in", "OutputPort": "out", "InOutPort": "inout"}[fn]
            t = kw(el, "type", 1)
            ttext = ast.unparse(t) if t is not None else ("str" if fn == "InputPort" else "object")
            head = f"{spec.name} ({direction} {ttext}"
            if spec.default is not None:
                assert fn == "InputPort"
                head += " = " + lit(spec.default)
            if fn == "InputPort" and spec.required != (spec.default is None):
                head += ", required" if spec.required else ", optional"
            if fn == "InOutPort" and spec.required:
                head += ", required"
            text = spec.description
        assert "\\" not in text and '"""' not in text and "\n" not in text, text
        entry = head + "):" + (" " + text if text else "")
        wrapped = textwrap.wrap(
            entry,
            width=120,
            initial_indent=" " * 8,
            subsequent_indent=" " * 12,
            break_long_words=False,
            break_on_hyphens=False,
        )
        assert " ".join(w.strip() for w in wrapped) == entry, entry
        entries.extend(wrapped)
    # docstring
    ds = node.body[0]
    assert isinstance(ds, ast.Expr) and isinstance(ds.value, ast.Constant)
    a, b = ds.lineno - 1, ds.end_lineno - 1
    doc_lines = lines[a : b + 1]
    if a == b:
        one = doc_lines[0]
        assert one.rstrip().endswith('"""'), one
        new_doc = [one.rstrip()[:-3], "", "    Ports:", *entries, '    """']
    else:
        last = doc_lines[-1]
        assert last.strip() == '"""', last
        new_doc = [*doc_lines[:-1], "", "    Ports:", *entries, last]
    edits.append((a, b + 1, new_doc))
    pa, pb = assign.lineno - 1, assign.end_lineno
    repl = [f"    shared_ports = ({', '.join(shared)}{',' if len(shared) == 1 else ''})"] if shared else []
    # drop a blank line left behind when nothing replaces the block
    if not repl and pb < len(lines) and lines[pb].strip() == "" and lines[pa - 1].strip() == "":
        pb += 1
    edits.append((pa, pb, repl))

assert len(edits) == 2 * len(names), (len(edits), names)
for a, b, new in sorted(edits, reverse=True):
    lines[a:b] = new
open(path, "w").write("\n".join(lines))
print(f"{path}: {', '.join(names)}")
