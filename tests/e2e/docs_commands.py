"""Every pcid command line and config key that README.md and docs/*.md show is one pcid accepts.

For each line of a fenced code block that runs pcid (``pcid ...``, ``./build/eval/pcid ...``), the
subcommand (and the sweep's sub-subcommand) must exist and every ``--flag`` must appear in that
command's ``--help``. Every dotted config key written in backticks or as ``key = "section.key"`` or
``--set section.key=...`` must be a key of the default config (``pcid config``). The sweep-file
format of docs/sweeps.md must be the text ``pcid sweep --help`` prints.

Usage: docs_commands.py PCID_BINARY SOURCE_DIR   (exit 0: all documented; 1: a list of problems)
"""

import pathlib
import re
import shlex
import subprocess
import sys

# Lines that run pcid: an optional prompt or path, then the binary.
PCID_LINE = re.compile(r"^\s*(?:\$\s*)?(?:\S*/)?pcid\s+(\S.*)$")
# A dotted config key as docs write one: `protocol.rho`, key = "protocol.rho", --set protocol.rho=
DOTTED_KEY = re.compile(
    r"(?:`|key = \"|--set )([a-z_]+\.[a-z_0-9]+)(?:`|\"|=)")
SUBCOMMANDS_WITH_SUBCOMMANDS = {"sweep"}
SHELL_LANGUAGES = {"", "sh", "bash", "shell", "console"}


def documents(root):
    yield root / "README.md"
    yield from sorted((root / "docs").glob("*.md"))


def code_lines(text):
    """(line number, line) of every line inside a fenced code block."""
    inside, shell, pending, start = False, False, "", 0
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("```"):
            # Shell blocks only: ```sh, ```bash, ```console or no language (```text: a diagram).
            inside, pending = not inside, ""
            shell = inside and line.strip()[3:].strip() in SHELL_LANGUAGES
            continue
        if not shell:
            continue
        if not pending:
            start = number
        if line.endswith("\\"):  # a shell line continued on the next
            pending += line[:-1] + " "
            continue
        yield start, pending + line
        pending = ""


def pcid_invocations(line):
    """The argument lists of every pcid call in one shell line (comments, pipes, redirects cut)."""
    line = re.sub(r"\s#.*$", "", line)
    for part in re.split(r"\|\||&&|\||;", line):
        match = PCID_LINE.match(part)
        if not match:
            continue
        args = re.split(r"\s[0-9]?>", " " + match.group(1))[0].strip()
        try:
            words = shlex.split(args)
        except ValueError:  # an unbalanced quote cut by a pipe inside it
            words = args.split()
        if words:
            yield words


def run(pcid, args):
    out = subprocess.run([pcid, *args], capture_output=True, text=True, timeout=60)
    return out.returncode, out.stdout + out.stderr


def help_text(pcid, command, cache):
    if command not in cache:
        code, text = run(pcid, [*command, "--help"])
        cache[command] = text if code == 0 else None
    return cache[command]


def default_config_keys(pcid):
    code, text = run(pcid, ["config"])
    if code != 0:
        raise SystemExit("pcid config failed:\n" + text)
    keys, section = set(), ""
    for line in text.splitlines():
        if m := re.match(r"^\[([a-z_]+)\]", line):
            section = m.group(1)
        elif m := re.match(r"^([a-z_0-9]+)\s*=", line):
            keys.add(f"{section}.{m.group(1)}" if section else m.group(1))
    return keys


def check_command(pcid, where, words, cache):
    command = tuple(words[:1])
    if words[0] in SUBCOMMANDS_WITH_SUBCOMMANDS and len(words) > 1 and not words[1].startswith("-"):
        command = tuple(words[:2])
    if command[0] in ("config", "version"):  # they print; no options to check
        return []
    text = help_text(pcid, command, cache)
    if text is None:
        return [f"{where}: 'pcid {' '.join(command)}' is not a command pcid accepts"]
    flags = [w.split("=")[0] for w in words if w.startswith("--")]
    return [f"{where}: 'pcid {' '.join(command)}' has no option {flag}"
            for flag in flags if not re.search(re.escape(flag) + r"\b", text)]


def check_sweep_format(pcid, root):
    header = (root / "eval/runner/sweep.h").read_text()
    fmt = re.search(r'kSweepFileFormat =\s*R"\((.*?)\)";', header, re.S).group(1)
    problems = []
    if fmt not in (root / "docs/sweeps.md").read_text():
        problems.append("docs/sweeps.md: does not quote kSweepFileFormat (eval/runner/sweep.h)")
    if fmt not in run(pcid, ["sweep", "--help"])[1]:
        problems.append("pcid sweep --help: does not print kSweepFileFormat")
    return problems


def main(pcid, root):
    root = pathlib.Path(root)
    keys = default_config_keys(pcid)
    sections = {k.split(".")[0] for k in keys if "." in k}
    cache, problems, commands = {}, [], 0
    for doc in documents(root):
        text = doc.read_text()
        name = doc.relative_to(root)
        for number, line in code_lines(text):
            for words in pcid_invocations(line):
                commands += 1
                problems += check_command(pcid, f"{name}:{number}", words, cache)
        for number, line in enumerate(text.splitlines(), 1):
            for key in DOTTED_KEY.findall(line):
                if key.split(".")[0] in sections and key not in keys:
                    problems.append(f"{name}:{number}: {key} is not a config key")
    problems += check_sweep_format(pcid, root)
    if commands < 20:
        problems.append(f"only {commands} pcid command lines found in README.md and docs/")
    print(f"{commands} documented pcid command lines, {len(cache)} --help texts checked")
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
