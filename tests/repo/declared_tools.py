#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Every program the booth's tests and scripts run comes from a declared Debian package.

    python3 tests/repo/declared_tools.py ROOT          check the tree at ROOT (exit 1 on a finding)
    python3 tests/repo/declared_tools.py --self-test   the checker against trees it makes

A fresh Debian 12 machine has only what a minimal root has (the Essential and Priority: required
packages) plus what `firmware/scripts/debian-packages.txt` installs. This reads every shell script
under tests/, firmware/scripts/ and .ci/, takes the word in each command position (after `;`,
`|`, `&&`, `$(`, `then`, `exec`, `timeout N`, ...; heredoc bodies, comments and quoted text left
out), and for each that is not a shell builtin, keyword or function of the script, finds the
program in the system's folders and the package that owns it (dpkg -S). The C++ tests' own
std::system() calls are read too. A program that no system folder holds, or whose package is
neither declared nor part of a minimal root, is a finding, named with the first file and line
that calls it.
"""
import os
import re
import subprocess
import sys
import tempfile

SYSTEM_DIRS = ["/usr/sbin", "/usr/bin", "/sbin", "/bin"]
SCRIPT_DIRS = ["tests", "firmware/scripts", ".ci"]
PACKAGE_LIST = "firmware/scripts/debian-packages.txt"

BUILTINS = set("""
    . : [ [[ ]] alias bg bind break builtin caller cd command compgen complete continue declare
    dirs disown echo enable eval exec exit export false fc fg getopts hash help history jobs kill
    let local logout mapfile popd printf pushd pwd read readarray readonly return set shift shopt
    source suspend test times trap true type typeset ulimit umask unalias unset wait
    if then else elif fi case esac for select while until do done in function time coproc { } !
""".split())
# Words after which the next word is the command (prefix words and keywords).
PREFIXES = {"if", "then", "else", "elif", "do", "while", "until", "!", "exec", "command", "time",
            "nice", "env", "sudo", "builtin", "setsid", "nohup", "{"}
# Prefix programs whose next non-option word is an argument, then the command (timeout 30 cmd).
PREFIX_WITH_ARG = {"timeout"}
# Commands whose words are no commands at all.
NO_COMMAND = {"for", "case", "select", "function", "declare", "local", "export", "readonly"}


def fail(msg):
    print(f"declared_tools: {msg}", file=sys.stderr)
    sys.exit(2)


CASE_PATTERN = re.compile(r"^(\s*)\(?[A-Za-z0-9_*.?\"'/=-]+(\s*\|\s*[A-Za-z0-9_*.?\"'/=-]+)*\)(?!\))")


def shell_text(lines):
    """The script with the bodies of its here-documents blanked and case patterns taken off
    (line numbers kept)."""
    out, terminator = [], None
    for line in lines:
        if terminator is not None:
            out.append("")
            if line.strip() == terminator:
                terminator = None
            continue
        match = re.search(r"<<-?\s*(['\"]?)([A-Za-z_][A-Za-z0-9_]*)\1", line)
        if match and "<<<" not in line:
            terminator = match.group(2)
        out.append(CASE_PATTERN.sub(r"\1", line))
    return "\n".join(out)


class Lexer:
    """Splits shell text into simple commands (lists of words), following quotes and $( )."""

    def __init__(self, text):
        self.text = text
        self.commands = []  # (line number, [words])

    def scan(self, start, stop):
        """Scans self.text[start:stop]."""
        text = self.text[:stop]
        words, word, i, depth = [], None, start, 0
        command_start = start

        redirect = False

        def end_word():
            nonlocal word, redirect
            if word is not None and not redirect:
                words.append(word)
            if word is not None:
                redirect = False
            word = None

        def end_command():
            nonlocal words, command_start
            end_word()
            if words:
                self.commands.append((self.text.count("\n", 0, command_start) + 1, words))
            words = []
            command_start = i + 1

        while i < len(text):
            c = text[i]
            if c == "\\" and i + 1 < len(text):
                word = (word or "") + text[i + 1]
                i += 2
                continue
            if c == "#" and word is None:
                while i < len(text) and text[i] != "\n":
                    i += 1
                continue
            if c == "'":
                close = text.find("'", i + 1)
                close = len(text) if close < 0 else close
                word = (word or "") + text[i + 1:close]
                i = close + 1
                continue
            if c == '"':
                i = self.scan_double_quoted(text, i + 1)
                word = (word or "") + "\"\""
                continue
            if c == "$" and text.startswith("${", i):
                close = find_closing(text, i + 1, "{", "}")
                word = (word or "") + "$"
                i = close + 1
                continue
            if c == "(" and text.startswith("((", i) and word is None:
                # An arithmetic command, (( i++ )): no program.
                i = find_closing(text, i, "(", ")") + 1
                continue
            if c == "(" and word is not None and word.endswith("="):
                # An array assignment, name=(a b c): its words are no command.
                i = find_closing(text, i, "(", ")") + 1
                word += "()"
                continue
            if c == "$" and text.startswith("$((", i):
                close = find_closing(text, i + 1)
                word = (word or "") + "$"
                i = close + 1
                continue
            if c == "$" and text.startswith("$(", i):
                close = find_closing(text, i + 1)
                self.scan(i + 2, close)
                word = (word or "") + "$"
                i = close + 1
                continue
            if c == "`":
                close = text.find("`", i + 1)
                close = len(text) if close < 0 else close
                self.scan(i + 1, close)
                word = (word or "") + "$"
                i = close + 1
                continue
            if c in " \t":
                end_word()
            elif c in ";&|\n":
                end_command()
            elif c == "(":
                end_command()
                depth += 1
            elif c == ")":
                if depth == 0:
                    # A case pattern ("asan | asan-ci)"): its words are no command.
                    end_word()
                    words = []
                else:
                    end_command()
                    depth -= 1
            elif c in "<>":
                end_word()
                # A redirection's target is no command: the next word is dropped.
                j = i + 1
                while j < len(text) and text[j] in "<>&": j += 1
                while j < len(text) and text[j] in " \t": j += 1
                redirect = True
                i = j
                continue
            else:
                word = (word or "") + c
            i += 1
        end_command()

    def scan_double_quoted(self, text, i):
        """Scans from just after an opening double quote; returns the index after its close."""
        while i < len(text) and text[i] != '"':
            if text[i] == "\\":
                i += 2
                continue
            if text.startswith("$((", i):
                i = find_closing(text, i + 1) + 1
                continue
            if text.startswith("$(", i):
                close = find_closing(text, i + 1)
                self.scan(i + 2, close)
                i = close + 1
                continue
            i += 1
        return i + 1


def find_closing(text, open_index, opening="(", closing=")"):
    """The index of the bracket that closes the one at open_index (quotes followed)."""
    depth, i = 0, open_index
    while i < len(text):
        c = text[i]
        if c == "\\":
            i += 2
            continue
        if c == "'":
            close = text.find("'", i + 1)
            i = len(text) if close < 0 else close + 1
            continue
        if c == opening:
            depth += 1
        elif c == closing:
            depth -= 1
            if depth == 0:
                return i
        i += 1
    return len(text)


def command_word(words):
    """The program a simple command runs, or None (assignments and prefixes skipped)."""
    i = 0
    while i < len(words):
        w = words[i]
        if re.match(r"^[A-Za-z_][A-Za-z0-9_]*(\[[^]]*\])?\+?=", w):
            i += 1
            continue
        if w in NO_COMMAND:
            return None
        if w in PREFIXES:
            i += 1
            while w in ("env", "nice", "sudo", "setsid") and i < len(words) and (
                    words[i].startswith("-") or "=" in words[i]):
                i += 1
            continue
        if w in PREFIX_WITH_ARG:
            i += 1
            while i < len(words) and words[i].startswith("-"):
                i += 1
            i += 1  # the duration
            continue
        return w
    return None


def script_files(root):
    for top in SCRIPT_DIRS:
        for folder, dirs, files in os.walk(os.path.join(root, top)):
            dirs[:] = [d for d in dirs if d not in ("corpus", "crashes", "data")]
            for name in sorted(files):
                path = os.path.join(folder, name)
                if name.endswith(".sh") or first_line(path).startswith(("#!/bin/sh", "#!/usr/bin/env bash", "#!/bin/bash")):
                    yield path


def first_line(path):
    try:
        with open(path, "rb") as f:
            return f.readline(200).decode("utf-8", "replace")
    except OSError:
        return ""


def functions_of(text):
    return set(re.findall(r"^\s*(?:function\s+)?([A-Za-z_][A-Za-z0-9_-]*)\s*\(\)", text, re.M))


def calls_in_script(path, functions):
    """(program, line) for every command position of the script."""
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = f.read().split("\n")
    lexer = Lexer(shell_text(lines))
    lexer.scan(0, len(lexer.text))
    for number, words in lexer.commands:
        word = command_word(words)
        if word is None or word in BUILTINS or word in functions:
            continue
        if any(word.startswith(folder + "/") for folder in SYSTEM_DIRS):
            word = os.path.basename(word)  # /usr/bin/time: a system program by its path
        elif not re.match(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$", word):
            continue  # a path of the project's, a variable, a glob: no program looked up by name
        yield word, number


def calls_in_cpp(root):
    """(program, path, line) of the C++ tests' std::system("PROGRAM ...") calls."""
    for folder, _, files in os.walk(os.path.join(root, "tests")):
        for name in sorted(files):
            if not name.endswith(".cpp"):
                continue
            path = os.path.join(folder, name)
            with open(path, encoding="utf-8", errors="replace") as f:
                for number, line in enumerate(f, 1):
                    for match in re.finditer(r'std::system\(\s*"([A-Za-z0-9_.+-]+)', line):
                        yield match.group(1), path, number


def declared_packages(root):
    path = os.path.join(root, PACKAGE_LIST)
    if not os.path.isfile(path):
        fail(f"{path}: missing")
    names = set()
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line:
                names.add(line)
    return names


def minimal_root_packages():
    """The installed packages a minimal Debian root has too (Essential: yes or Priority: required)."""
    out = subprocess.run(["dpkg-query", "-W", "-f=${Package}\t${Essential}\t${Priority}\n"],
                         capture_output=True, text=True, check=True).stdout
    base = set()
    for row in out.splitlines():
        name, essential, priority = (row.split("\t") + ["", ""])[:3]
        if essential == "yes" or priority == "required":
            base.add(name)
    return base


def dependencies_of(packages):
    """The packages that the installed ones among PACKAGES depend on directly (they come along)."""
    out = subprocess.run(["dpkg-query", "-W", "-f=${Package}\t${Depends}\t${Pre-Depends}\n"],
                         capture_output=True, text=True, check=True).stdout
    deps = set()
    for row in out.splitlines():
        name, *fields = row.split("\t")
        if name not in packages:
            continue
        for field in fields:
            for relation in field.split(","):
                # Of "a | b" a fresh machine gets a: only the first alternative counts.
                dep = relation.split("|")[0].strip().split(" ")[0].split(":")[0]
                if dep:
                    deps.add(dep)
    return deps


def owning_package(program):
    """(package, path) of the system folder's program, or (None, None) when no folder holds it."""
    for folder in SYSTEM_DIRS:
        path = os.path.join(folder, program)
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            continue
        candidates = [path, os.path.realpath(path)]
        candidates += [c.replace("/usr/bin/", "/bin/").replace("/usr/sbin/", "/sbin/") for c in candidates]
        candidates += [c.replace("/bin/", "/usr/bin/", 1) if c.startswith("/bin/") else c for c in candidates]
        for candidate in dict.fromkeys(candidates):
            result = subprocess.run(["dpkg-query", "-S", candidate], capture_output=True, text=True)
            owners = [row.split(":", 1)[0].split(",")[0].strip() for row in result.stdout.splitlines()
                      if row and not row.startswith("diversion by")]
            if result.returncode == 0 and owners:
                return owners[0], path
        return "", path
    return None, None


def check(root):
    declared = declared_packages(root)
    declared |= dependencies_of(declared)
    base = minimal_root_packages()
    scripts = list(script_files(root))
    functions = set()
    for path in scripts:
        with open(path, encoding="utf-8", errors="replace") as f:
            functions |= functions_of(f.read())
    first_call = {}
    for path in scripts:
        for program, number in calls_in_script(path, functions):
            first_call.setdefault(program, f"{os.path.relpath(path, root)}:{number}")
    for program, path, number in calls_in_cpp(root):
        first_call.setdefault(program, f"{os.path.relpath(path, root)}:{number}")
    findings = []
    for program in sorted(first_call):
        package, path = owning_package(program)
        where = first_call[program]
        if package is None:
            findings.append(f"{where}: '{program}' is in no system folder ({', '.join(SYSTEM_DIRS)}): "
                            "no Debian package provides it here")
        elif package == "":
            findings.append(f"{where}: '{program}' ({path}) belongs to no Debian package")
        elif package not in declared and package not in base:
            findings.append(f"{where}: '{program}' comes from the package '{package}', which "
                            f"{PACKAGE_LIST} does not list and a minimal Debian root does not have")
    for f in findings:
        print(f, file=sys.stderr)
    print(f"declared_tools: {len(first_call)} programs called, {len(findings)} undeclared")
    return 1 if findings else 0


def self_test():
    """The checker finds an undeclared program and passes once it is declared."""
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        os.makedirs(os.path.join(tmp, "tests"))
        os.makedirs(os.path.join(tmp, "firmware/scripts"))
        script = os.path.join(tmp, "tests", "t.sh")
        with open(script, "w") as f:
            f.write("#!/usr/bin/env bash\n# python3 in a comment is no call\n"
                    "f() { :; }\nf; echo 'grep in quotes'\n"
                    "n=$(python3 -c 'print(1)' | sed 's/1/2/')\ncase $n in\n  gzip | bzip2) true ;;\nesac\n"
                    "a=(gzip bzip2)\n(( n++ ))\necho \"${n:?usage: gzip}\"\n")
        packages = os.path.join(tmp, PACKAGE_LIST)
        for listed, want in (("", 1), ("python3", 0)):
            with open(packages, "w") as f:
                f.write(f"# test\n{listed}\n")
            got = check(tmp)
            if got != want:
                print(f"self-test: with '{listed}' declared the check gave {got}, wanted {want}",
                      file=sys.stderr)
                failures += 1
    print(f"self-test: {2 - failures} passed, {failures} failed")
    return 1 if failures else 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) != 2 or not os.path.isdir(argv[1]):
        fail("usage: declared_tools.py ROOT | --self-test")
    return check(argv[1])


if __name__ == "__main__":
    sys.exit(main(sys.argv))
