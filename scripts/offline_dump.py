#!/usr/bin/env python3
"""Prints the offline part of a `pcid dump`: every section but the closed loop's rows.

Leaves out the closed_loop_* sections, the closed-loop proposals' windows and scores, the
metrics and intervals of closed-loop subsets and of the '(channels)' pseudo-channel, the
closed-loop episodes' `episodes` rows, and the closed loop's run_params (d_obs's obs_mean_*,
obs_cov_*). Two runs whose offline rows agree print the same bytes,
whatever their closed loops did:

    pcid dump --db results.sqlite | scripts/offline_dump.py | md5sum
"""
import sys


def offline(lines):
    closed_windows, section = set(), None
    for line in lines:
        if line.startswith("## "):
            section = line.strip()
        elif section == "## closed_loop_proposals":
            closed_windows.add(line.split("|", 1)[0])
    section = None
    for line in lines:
        if line.startswith("## "):
            section = line.strip()
        if section is not None and section.startswith("## closed_loop"):
            continue
        fields = line.split("|")
        if section in ("## scores", "## windows") and fields[0] in closed_windows:
            continue
        if section in ("## metrics", "## intervals") and len(fields) > 1 and (
                "closed_loop" in fields[1] or fields[0] == "(channels)"):
            continue
        if section == "## episodes" and "closed_loop" in line:
            continue
        if section == "## run_params" and line.startswith(("obs_mean_", "obs_cov_")):
            continue
        yield line


def main():
    if len(sys.argv) > 1:
        sys.exit(__doc__)
    sys.stdout.writelines(offline(sys.stdin.readlines()))


if __name__ == "__main__":
    main()
