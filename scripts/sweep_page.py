"""Shared by the page generators (rd_sweep.sh, remesh_sweep.sh, rd_table.sh): what sweep_samples
in sweep_common.sh left in its folder, the list of refused samples, and the SR meshes an
`srwave rd --json` report coded."""
import os


def sr_mesh_name(m):
    """"base vertices / levels" of an rd row or base_search entry."""
    return f"{m['base_vertices']} / {m['levels']}"


def rates_by_sr_mesh(report):
    """The srwave rates (params, in row order) of an rd report, by the SR mesh that coded them."""
    rates = {}
    for r in report["rows"]:
        if r["codec"] == "srwave":
            rates.setdefault(sr_mesh_name(r), []).append(r["param"])
    return rates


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
