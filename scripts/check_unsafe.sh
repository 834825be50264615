#!/usr/bin/env bash
# Fails when an `unsafe` block, fn, impl, trait or extern block in the project's Rust sources has
# no safety comment directly above it:
# - a block (`unsafe { .. }`), impl, trait or extern block: a `// SAFETY:` comment in the
#   comments directly above the statement or item that contains it (no blank line or code in
#   between), or on a line of that statement before the `unsafe`;
# - an `unsafe fn`: the same, or a `# Safety` section in its doc comment (the caller's
#   obligations, as rustdoc and clippy's `missing_safety_doc` expect).
# Function pointer types (`unsafe extern "C" fn(..)`) and `#[unsafe(..)]` attributes are not
# unsafe code and are skipped. Scans src/ proto/ clients/ tests/ benches/ examples/ fuzz/ (*.rs).
#
# Usage: bash scripts/check_unsafe.sh [DIR...]   (from anywhere; default: the directories above)
# It first checks itself on built-in samples (a documented and an undocumented block of each
# kind), so it cannot pass by finding nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
exec python3 - "$@" <<'PY'
import os
import re
import sys

DIRS = ["src", "proto", "clients", "tests", "benches", "examples", "fuzz"]
SKIP = {"target", ".git", "node_modules", "__pycache__"}


def lex(text):
    """Rust tokens (kind, text, line) with comments, strings and chars stripped out, and the
    comments by line: {line: [comment text, ...]}."""
    toks, comments = [], {}
    i, n, line = 0, len(text), 1

    def add_comment(start_line, body):
        for k, part in enumerate(body.split("\n")):
            comments.setdefault(start_line + k, []).append(part)

    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
        elif c.isspace():
            i += 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            add_comment(line, text[i:j])
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            add_comment(line, text[i:j])
            line += text.count("\n", i, j)
            i = j
        elif (m := re.match(r'(?:b|c)?r(#*)"', text[i:i + 300])) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            close = '"' + m.group(1)
            j = text.find(close, i + m.end())
            j = n if j < 0 else j + len(close)
            toks.append(("str", "", line))
            line += text.count("\n", i, j)
            i = j
        elif c == '"' or (c in "bc" and text.startswith('"', i + 1) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_"))):
            j = i + (1 if c == '"' else 2)
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            toks.append(("str", "", line))
            line += text.count("\n", i, j + 1)
            i = j + 1
        elif c == "'" or (c == "b" and text.startswith("'", i + 1)):
            j = i + (1 if c == "'" else 2)
            if j < n and text[j] == "\\":
                k = text.find("'", j + 2)
                i = (n if k < 0 else k + 1)
                toks.append(("char", "", line))
            elif j + 1 < n and text[j + 1] == "'":
                i = j + 2
                toks.append(("char", "", line))
            else:  # a lifetime or label
                k = j
                while k < n and (text[k].isalnum() or text[k] == "_"):
                    k += 1
                toks.append(("lifetime", text[i:k], line))
                i = max(k, i + 1)
        elif c.isalpha() or c == "_":
            j = i
            while j < n and (text[j].isalnum() or text[j] == "_"):
                j += 1
            word = text[i:j]
            if word == "r" and text.startswith("#", j):  # raw identifier r#name
                k = j + 1
                while k < n and (text[k].isalnum() or text[k] == "_"):
                    k += 1
                toks.append(("ident", text[i:k], line))
                i = k
            else:
                toks.append(("ident", word, line))
                i = j
        elif c.isdigit():
            j = i
            while j < n and (text[j].isalnum() or text[j] in "_."):
                if text[j] == "." and not (j + 1 < n and text[j + 1].isdigit()):
                    break
                j += 1
            toks.append(("num", text[i:j], line))
            i = j
        else:
            toks.append(("punct", c, line))
            i += 1
    return toks, comments


def classify(toks, k):
    """What the `unsafe` at toks[k] introduces, or None when it is not unsafe code."""
    nxt = [t[1] for t in toks[k + 1:k + 5]] + [""] * 4
    kinds = [t[0] for t in toks[k + 1:k + 5]] + [""] * 4
    if k > 0 and toks[k - 1][1] == "#" or nxt[0] == "(":
        return None  # #[unsafe(no_mangle)] and the like
    if nxt[0] == "{":
        return "block"
    if nxt[0] in ("impl", "trait"):
        return nxt[0]
    if nxt[0] == "fn":
        return "fn" if kinds[1] == "ident" else None  # `unsafe fn(..)` is a pointer type
    if nxt[0] == "extern":
        if kinds[1] == "str":
            nxt, kinds = nxt[1:], kinds[1:]
        if nxt[1] == "fn":
            return "fn" if kinds[2] == "ident" else None
        if nxt[1] == "{":
            return "extern block"
    return "unsafe"  # anything else that says unsafe: check it too


def anchor(toks, k):
    """The first token of the statement, item, argument or match arm holding toks[k]: scan
    back to the nearest `;`, `{`, `}` or `,` that is not inside brackets, skipping over
    bracketed groups (an opening bracket of a group that holds the `unsafe` is passed)."""
    depth = 0
    j = k - 1
    while j >= 0:
        t = toks[j][1] if toks[j][0] == "punct" else None
        if t in (")", "]"):
            depth += 1
        elif t in ("(", "["):
            if depth == 0:
                pass  # inside an argument list: keep going to the statement's start
            else:
                depth -= 1
        elif t in (";", "{", "}", ",") and depth == 0:
            # An attribute right before an item (`#[..] unsafe fn`) belongs to it; a `{` or
            # `}` of a closure or block inside the statement ends the search, which is what
            # clippy does too.
            break
        j -= 1
    return toks[j + 1][2] if j + 1 < len(toks) else toks[k][2]


def documented(kind, comments, lines, first, at):
    """Whether a safety comment covers an `unsafe` on line `at` whose statement starts on
    `first`."""
    def ok(texts):
        for c in texts:
            body = c.lstrip("/!* ").strip()
            if c.lstrip().startswith("//") and not c.lstrip().startswith(("///", "//!")) and body.startswith("SAFETY:"):
                return True
            if "SAFETY:" in c and c.lstrip().startswith("/*"):
                return True
            if kind == "fn" and c.lstrip().startswith("///") and re.match(r"#+\s*Safety\b", body):
                return True
        return False

    # Comments on the statement's own lines, up to the unsafe.
    if ok([c for ln in range(first, at + 1) for c in comments.get(ln, [])]):
        return True
    # The comment lines (and attributes) directly above the statement.
    block, ln = [], first - 1
    while ln >= 1:
        src = lines[ln - 1].strip()
        if ln in comments and (src.startswith("//") or src.startswith("/*") or src.startswith("*")):
            block += comments[ln]
        elif src.startswith("#[") or src.startswith("#!["):
            pass
        else:
            break
        ln -= 1
    return ok(block)


def check_text(text):
    """Undocumented `unsafe` sites in `text`: [(line, kind)]."""
    toks, comments = lex(text)
    lines = text.split("\n")
    bad = []
    for k, (kind, word, line) in enumerate(toks):
        if kind != "ident" or word != "unsafe":
            continue
        what = classify(toks, k)
        if what is None:
            continue
        if not documented(what, comments, lines, anchor(toks, k), line):
            bad.append((line, what))
    return bad


SELF_TESTS = [
    # (source, number of undocumented sites)
    ("fn f() {\n    // SAFETY: fine.\n    unsafe { g() }\n}\n", 0),
    ("fn f() {\n    unsafe { g() }\n}\n", 1),
    ("fn f() {\n    // SAFETY: a.\n    let a = unsafe { g() };\n    let b = unsafe { g() };\n}\n", 1),
    ("fn f() {\n    // SAFETY: multi-line\n    // reason.\n    let x =\n        unsafe { g() };\n}\n", 0),
    ("fn f() {\n    let x = // SAFETY: inline.\n        unsafe { g() };\n}\n", 0),
    ("fn f() {\n    // SAFETY: wrong place.\n\n    unsafe { g() }\n}\n", 1),
    ("fn f() {\n    // not a safety comment\n    unsafe { g() }\n}\n", 1),
    ("fn f() {\n    // SAFETY: ok.\n    Ok(unsafe { std::slice::from_raw_parts(p, n) })\n}\n", 0),
    ("/// Docs.\n///\n/// # Safety\n/// `p` valid.\n#[no_mangle]\npub unsafe extern \"C\" fn h(p: *const u8) {}\n", 0),
    ("/// Docs without a safety section.\npub unsafe fn h() {}\n", 1),
    ("/// # Safety\n/// only fns may use a doc section.\nunsafe impl Send for X {}\n", 1),
    ("// SAFETY: X holds no thread-bound state.\nunsafe impl Send for X {}\n", 0),
    ("type F = Option<unsafe extern \"C\" fn(u: *mut u8)>;\n", 0),
    ("fn f() { let s = \"unsafe { not code }\"; let c = 'u'; }\n", 0),
    ("fn f() { /* unsafe { in a comment } */ }\n", 0),
    ("fn f() {\n    // SAFETY: the closure's block.\n    v.iter().map(|x| unsafe { g(x) });\n}\n", 0),
    ("fn f<'a>(x: &'a u8) {\n    unsafe { g() }\n}\n", 1),
    ("fn f() {\n    match x {\n        // SAFETY: arm a.\n        A => unsafe { g() },\n        B => unsafe { g() },\n    }\n}\n", 1),
    ("fn f() {\n    let s = r#\"unsafe { \"quoted\" }\"#;\n}\n", 0),
]


def self_test():
    for src, want in SELF_TESTS:
        got = check_text(src)
        if len(got) != want:
            print(f"check_unsafe self-test failed: expected {want} undocumented, got {got} in:\n{src}")
            return False
    return True


def main(argv):
    if not self_test():
        return 2
    roots = argv or DIRS
    files = []
    for root in roots:
        if os.path.isfile(root):
            files.append(root)
            continue
        for d, subdirs, names in os.walk(root):
            subdirs[:] = sorted(s for s in subdirs if s not in SKIP)
            files += [os.path.join(d, f) for f in sorted(names) if f.endswith(".rs")]
    sites = bad = 0
    for path in files:
        with open(path, encoding="utf-8") as f:
            text = f.read()
        toks, _ = lex(text)
        sites += sum(1 for t in toks if t[0] == "ident" and t[1] == "unsafe")
        for line, what in check_text(text):
            print(f"{path}:{line}: unsafe {what} without a `// SAFETY:` comment directly above it")
            bad += 1
    print(f"check_unsafe: {len(files)} files, {sites} `unsafe` tokens, {bad} undocumented")
    return 1 if bad else 0


sys.exit(main(sys.argv[1:]))
PY
