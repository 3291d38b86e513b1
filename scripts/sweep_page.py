"""Shared by the sweeps' page generators (rd_sweep.sh, remesh_sweep.sh): what sweep_samples in
sweep_common.sh left in its folder, and the list of refused samples."""
import os


def read_runs(folder):
    """The samples that ran (names) and those refused ([name, message])."""
    def lines(name):
        path = f"{folder}/{name}"
        return [l.rstrip("\n") for l in open(path)] if os.path.exists(path) else []
    return lines("done"), [l.split("|", 1) for l in lines("failed")]


def print_refused(failed, command):
    if failed:
        print(f"\nSamples `srwave {command}` refused (its message):\n")
        for name, message in failed:
            print(f"- {name}: {message}")
