#!/usr/bin/python3
"""The rules of the code's shape that a compiler does not check, over every source file outside
tests/:

  length    no function longer than 80 lines, from its signature to its closing brace (the
            page's and the agent view's scripts' top-level functions too);
  statuses  no job or sweep status word as a C++ string literal, nor as an SQL literal ('done')
            inside one, outside common/job_status.cc (the one mapping: SQL is written with its
            SqlName and SqlNames); nor in the page's and the agent view's scripts as a
            JavaScript string (the page is served the names: its STATUS table), nor quoted in
            the Python client or the shell scripts under deploy/;
  layers    common/ includes neither worker/ nor coordinator/; worker/ and coordinator/ include
            each other never; under client/ only service/ (the commands that start a
            coordinator) includes coordinator/; the query side (client/query/, report/,
            dashboard/, the commands' shared helpers and the agent view they draw with)
            includes of worker/ only what acts (model.h, mountain_car.h, a program's kept
            file: models/program_artifact.h), no trainer; and
            client/query/ and client/agents/ include nothing of each other.

Usage: code_shape.py SOURCE_DIR [--self-test]. Prints each breach as FILE:LINE: what, and exits 1
when there is one, 0 when there is none.
"""
import pathlib
import re
import sys

MAX_LINES = 80
# The Python client and the shipped shell scripts: no status word quoted in them either (the
# Python client takes the names from the protocol's JobStatusCode).
OTHER_SCRIPTS = ("client/python/mcsweep/client.py", "client/python/mcsweep/trainer.py",
                 "client/python/mcsweep/__init__.py")
SHELL_DIRS = ("deploy",)
SCRIPTS = ("client/dashboard/page.html", "client/dashboard/job_page.html",
           "client/agent_view/agent_view.js", "client/agent_view/play_page.html")
STATUS_WORDS = {"queued", "running", "paused", "done", "failed", "cancelled", "stopped", "active"}
STATUS_MAPPING = "common/job_status.cc"
SQL_STATUS = re.compile(r"'(" + "|".join(sorted(STATUS_WORDS)) + r")'")
JS_STATUS = re.compile(r"""(["'`])(""" + "|".join(sorted(STATUS_WORDS)) + r")\1")
ROOTS = ("common", "coordinator", "worker", "client", "proto")


def strip(text):
    """The text with comments, string and character literals and preprocessor lines blanked
    (newlines kept, so offsets keep their line numbers), and the string literals found."""
    out = []
    literals = []  # (line, text)
    i, n, line = 0, len(text), 1
    at_line_start = True
    while i < n:
        c = text[i]
        if at_line_start and c == "#":
            while i < n and text[i] != "\n":  # a directive, continued lines too
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    line += 1
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        if c == "\n":
            out.append(c)
            line += 1
            at_line_start = True
            i += 1
            continue
        if c not in " \t":
            at_line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
            continue
        if text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            chunk = text[i:end]
            out.append("".join(ch if ch == "\n" else " " for ch in chunk))
            line += chunk.count("\n")
            i = end
            continue
        raw = re.match(r'R"([^(\s]*)\(', text[i:i + 20])
        if raw and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            close = ")" + raw.group(1) + '"'
            end = text.find(close, i + raw.end())
            end = n if end < 0 else end + len(close)
            chunk = text[i:end]
            out.append("".join(ch if ch == "\n" else " " for ch in chunk))
            line += chunk.count("\n")
            i = end
            continue
        if c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            if c == '"':
                literals.append((line, text[i + 1:j]))
            out.append(" " * (min(j, n - 1) - i + 1))
            i = j + 1
            continue
        out.append(c)
        i += 1
    return "".join(out), literals


def long_functions(text):
    """(first line, lines, name) of each function body at namespace scope longer than MAX_LINES."""
    code, _ = strip(text)
    found = []
    depth = 0  # braces open that are not a namespace's or an extern "C"'s
    opened = []  # per open brace: counts toward depth?
    statement_start = 0
    function = None  # (start offset, depth at open)
    for i, c in enumerate(code):
        if c == "{":
            head = code[statement_start:i]
            is_scope = re.search(r'\b(namespace\b[^;{}]*|extern\s*)$', head.strip() + " ") is not None
            is_scope = is_scope or re.match(r'\s*(inline\s+)?namespace\b', head) is not None
            is_scope = is_scope or re.match(r'\s*extern\s*$', head) is not None
            if not is_scope and depth == 0 and function is None:
                sig = re.sub(r'\s+', ' ', head).strip()
                if re.search(r'\)\s*(const|override|noexcept|final|mutable|\s|->\s*[\w:<>,*& ]+)*$',
                             sig) or re.search(r'\)\s*:\s*.*\)\s*$', sig):
                    if not re.match(r'(class|struct|union|enum)\b', sig):
                        function = (statement_start, sig)
            opened.append(not is_scope)
            if not is_scope:
                depth += 1
            statement_start = i + 1
        elif c == "}":
            counted = opened.pop() if opened else False
            if counted:
                depth -= 1
            if counted and depth == 0 and function is not None:
                start = function[0]
                while start < i and code[start] in " \t\n":
                    start += 1
                first = code.count("\n", 0, start) + 1
                last = code.count("\n", 0, i) + 1
                if last - first + 1 > MAX_LINES:
                    name = re.sub(r'\(.*', '', function[1]).split(" ")[-1]
                    found.append((first, last - first + 1, name))
                function = None
            statement_start = i + 1
        elif c == ";" and depth == 0:
            statement_start = i + 1
    return found


def long_script_functions(text):
    """(first line, lines, name) of each top-level function of a script (a .js file, or the
    script of a page) longer than MAX_LINES: from `function NAME(` at the start of a line to the
    first `}` that starts one after it."""
    found = []
    start = name = None
    for number, line in enumerate(text.splitlines(), 1):
        m = re.match(r'(async\s+)?function\s+(\w+)\s*\(', line)
        if m and start is None:
            start, name = number, m.group(2)
            if line.rstrip().endswith("}") and line.count("{") == line.count("}"):
                start = None  # a one-line function
            continue
        if start is not None and line.startswith("}"):
            if number - start + 1 > MAX_LINES:
                found.append((start, number - start + 1, name))
            start = None
    return found


def includes(text):
    for number, line in enumerate(text.splitlines(), 1):
        m = re.match(r'\s*#\s*include\s+"([^"]+)"', line)
        if m:
            yield number, m.group(1)


# The query side's files, and the only worker/ headers they may include: a model and its
# environment (mcsweep_agent), never a trainer.
TRAINER_FREE = ("client/query/", "client/report/", "client/dashboard/", "client/agent_view/",
                "client/command_util.", "client/output_cells.", "client/progress.",
                "client/source_options.")
AGENT_HEADERS = ("worker/model.h", "worker/mountain_car.h", "worker/models/program_artifact.h")


def layer_breach(rel, header):
    top = rel.split("/")[0]
    if top == "common" and header.startswith(("worker/", "coordinator/", "client/")):
        return "common/ is below worker/ and coordinator/"
    if top == "worker" and header.startswith(("coordinator/", "client/")):
        return "worker/ includes no coordinator or client code"
    if top == "coordinator" and header.startswith(("worker/", "client/")):
        return "coordinator/ includes no worker or client code"
    if (top == "client" and header.startswith("coordinator/") and
            not rel.startswith("client/service/")):
        return "only client/service/ (the commands that start a coordinator) includes coordinator/"
    if rel.startswith("client/query/") and header.startswith("client/agents/"):
        return "client/query/ is below the agent commands (what both need is client/ or agent_view/)"
    if rel.startswith("client/agents/") and header.startswith("client/query/"):
        return "the agent commands include no query command's file (shared code is client/'s)"
    if (rel.startswith(TRAINER_FREE) and header.startswith("worker/") and
            header not in AGENT_HEADERS):
        return ("the query side links no trainer: of worker/ only " + ", ".join(AGENT_HEADERS) +
                " (an algorithm's data is common/algorithms/)")
    return None


def check(source_dir):
    breaches = []
    root = pathlib.Path(source_dir)
    for top in ROOTS:
        for path in sorted((root / top).rglob("*")):
            if path.suffix not in (".cc", ".h") or "third_party" in path.parts:
                continue
            rel = path.relative_to(root).as_posix()
            text = path.read_text(encoding="utf-8", errors="replace")
            for first, lines, name in long_functions(text):
                breaches.append(f"{rel}:{first}: {name} is {lines} lines (at most {MAX_LINES})")
            if rel != STATUS_MAPPING:
                for line, literal in strip(text)[1]:
                    if literal in STATUS_WORDS:
                        breaches.append(f'{rel}:{line}: the status "{literal}" spelt outside '
                                        f"{STATUS_MAPPING} (use JobStatusName/SweepStatusName)")
                    for word in SQL_STATUS.findall(literal):
                        breaches.append(f"{rel}:{line}: the status '{word}' spelt in SQL "
                                        f"outside {STATUS_MAPPING} (use SqlName/SqlNames)")
            for line, header in includes(text):
                why = layer_breach(rel, header)
                if why:
                    breaches.append(f"{rel}:{line}: includes {header}: {why}")
    others = list(OTHER_SCRIPTS) + sorted(
        p.relative_to(root).as_posix() for d in SHELL_DIRS for p in (root / d).rglob("*.sh"))
    for rel in others:
        path = root / rel
        if not path.exists():
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#")[0] if rel.endswith(".py") else line
            if code.lstrip().startswith("#"):
                continue
            for m in JS_STATUS.finditer(code):
                breaches.append(f"{rel}:{number}: the status {m.group(0)} spelt outside "
                                f"{STATUS_MAPPING} (Python: JOB_STATUSES from the protocol)")
    for rel in SCRIPTS:
        path = root / rel
        if not path.exists():
            continue
        for first, lines, name in long_script_functions(path.read_text(encoding="utf-8")):
            breaches.append(f"{rel}:{first}: {name} is {lines} lines (at most {MAX_LINES})")
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("//")[0]
            for m in JS_STATUS.finditer(code):
                breaches.append(f"{rel}:{number}: the status {m.group(0)} spelt in the script "
                                f"(use the page's STATUS table, served from {STATUS_MAPPING})")
    return breaches


def self_test():
    """The checker on made-up code: each rule must catch its breach and pass the rest."""
    body = "\n".join("  x += %d;" % k for k in range(80))
    long_fn = "namespace a {\nint F(int x) {\n" + body + "\n  return x;\n}\n}  // namespace a\n"
    assert [n for _, n, _ in long_functions(long_fn)] == [83], long_functions(long_fn)
    short = "int G(int x) const {\n  auto f = [](int y) { return y; };\n  return f(x);\n}\n"
    assert long_functions(short) == []
    ctor = "Foo::Foo(int a)\n    : a_(a) {\n" + body + "\n}\n"
    assert [n for _, n, _ in long_functions(ctor)] == [83]
    table = "const int kT[] = {\n" + ",\n".join("1" for _ in range(100)) + "};\n"
    assert long_functions(table) == []
    klass = "class C {\n public:\n" + "\n".join("  int f%d() { return %d; }" % (k, k)
                                                 for k in range(90)) + "\n};\n"
    assert long_functions(klass) == []
    commented = "// int H() {\n/* { */ int H() {\n  const char* s = \"}\";\n  return 0;\n}\n"
    assert long_functions(commented) == []
    _, literals = strip('x == "failed"; // "done"\ny = R"(stopped)";\n')
    assert [l for _, l in literals] == ["failed"], literals
    _, literals = strip('Stmt s(db, "UPDATE jobs SET status = \'done\' WHERE id = ?");\n')
    assert [SQL_STATUS.findall(l) for _, l in literals] == [["done"]], literals
    assert JS_STATUS.findall('if (j.status === "stopped") x = 1;') == [('"', "stopped")]
    js = "function big(a) {\n" + "\n".join("  a += %d;" % k for k in range(80)) + "\n}\n"
    assert [(n, name) for _, n, name in long_script_functions(js)] == [(82, "big")]
    assert long_script_functions("function f() { return 1; }\nasync function g() {\n}\n") == []
    assert not JS_STATUS.findall("if (j.status === STATUS.stopped) x = 1;")
    assert layer_breach("client/query/source.h", "coordinator/store.h")
    assert not layer_breach("client/service/embedded.h", "coordinator/store.h")
    assert layer_breach("common/rng.h", "worker/checkpoint.h")
    assert not layer_breach("worker/dqn.cc", "common/rng.h")
    assert layer_breach("client/query/best_command.cc", "worker/trainer.h")
    assert not layer_breach("client/query/report_command.cc", "worker/model.h")
    assert not layer_breach("client/agents/trained_model_size.cc", "worker/trainer.h")
    assert layer_breach("client/agents/evaluate_command.cc", "client/query/output_cells.h")
    assert layer_breach("client/query/report_command.cc", "client/agents/agent_source.h")
    assert not layer_breach("client/query/report_command.cc", "client/agent_view/agent_view.h")
    print("self-test passed")


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    if "--self-test" in sys.argv:
        self_test()
    breaches = check(sys.argv[1])
    for b in breaches:
        print(b)
    print(f"{len(breaches)} breaches of the code's shape")
    return 1 if breaches else 0


if __name__ == "__main__":
    sys.exit(main())
