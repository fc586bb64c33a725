#!/usr/bin/env python3
"""Runs one viscell step of a pipeline on one asset and writes its envelope.

The Snakefile calls this for every (asset, step, variant) job. It builds the
viscell command line from the step's parameters, runs it with --json, and
writes one JSON envelope (the file Snakemake tracks):

  {"asset", "step", "variant", "status": "ok" | "failed" | "skipped",
   "exit_code", "error" (the first 'error:' line), "command", "wall_ms",
   "files": {role: path} (the data files next to the envelope),
   "report": the viscell JSON report (also kept for a failed check)}

An asset's own failure (exit 2 bad input, 3 a check or a verification
failed, 4 a resource limit) is a result, recorded with status "failed" and
exit 0, so that a rerun does not retry it and the others go on; the steps
after it record "skipped". A usage error (1: the config is wrong) or an
internal error (5) fails the job, which Snakemake reports. stderr of viscell
goes to the log file.

usage: viscell_step.py --threads N --spec JSON  (see the Snakefile's step_spec)
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

# Exit codes of viscell (SPEC.md) that describe the asset, not the pipeline.
ASSET_FAILURES = {2: "bad input", 3: "a check or verification failed", 4: "a resource limit would be exceeded"}

# Flags of `viscell simplify` that define its viewcell: `evaluate` measures
# against the same viewcell as the simplification it evaluates.
VIEWCELL_FLAGS = ("viewcell", "halfspace", "plane", "eye")


def flags_from_params(params):
    """{"res": 64, "no-tetgen": true, "eye": [[0,0,5],[1,0,5]]} -> CLI flags.

    true: the bare flag; false/null: left out; a list: the flag with its values;
    a list of lists: the flag repeated (repeatable options such as --eye)."""
    out = []
    for key, value in params.items():
        flag = "--" + key
        if value is None or value is False:
            continue
        if value is True:
            out.append(flag)
        elif isinstance(value, list) and value and all(isinstance(v, list) for v in value):
            for v in value:
                out += [flag] + [str(x) for x in v]
        elif isinstance(value, list):
            out += [flag] + [str(x) for x in value]
        else:
            out += [flag, str(value)]
    return out


def write_json_atomically(path, obj):
    folder = os.path.dirname(path) or "."
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".json")
    with os.fdopen(fd, "w") as f:
        json.dump(obj, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)


def read_envelope(path):
    with open(path) as f:
        return json.load(f)


def bbox_of(viscell, mesh):
    """The mesh's bounding box from `viscell info` (for halfspace-above-bbox)."""
    out = subprocess.run([viscell, "info", mesh, "--json", "--quiet"], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"viscell info {mesh} failed: {out.stderr.strip()}")
    box = json.loads(out.stdout)["bbox"]
    return box["min"], box["max"]


def resolve_params(viscell, mesh, params):
    """Pipeline-level conveniences turned into viscell flags.

    halfspace-above-bbox: D  -> --halfspace on the plane D bounding-box
    diagonals above the mesh's top (z max), the side +z: one config gives every
    asset of a folder a viewcell at the same relative distance."""
    params = dict(params)
    dist = params.pop("halfspace-above-bbox", None)
    if dist is not None:
        lo, hi = bbox_of(viscell, mesh)
        diag = sum((b - a) ** 2 for a, b in zip(lo, hi)) ** 0.5
        cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
        params["halfspace"] = [cx, cy, hi[2] + float(dist) * diag, 0, 0, 1]
    return params


def build_command(spec, upstream):
    """The viscell argument list and the data files of one step."""
    step, v = spec["step"], spec["viscell"]
    base = os.path.abspath(os.path.splitext(spec["envelope"])[0])  # absolute: a report may be read from anywhere
    mesh = os.path.abspath(spec["mesh"] if upstream.get("mesh") is None else upstream["mesh"])
    params = resolve_params(v, mesh, spec["params"])
    files = {}
    if step == "info":
        cmd = [v, "info", mesh]
    elif step == "repair":
        files["mesh"] = f"{base}.{spec['mesh_format']}"
        cmd = [v, "repair", mesh, files["mesh"]]
    elif step == "voxelize":
        files["grid"] = f"{base}.{spec.get('grid_format', 'npy')}"
        cmd = [v, "voxelize", mesh, "--out", files["grid"]]
    elif step == "check_voxelize":
        cmd = [v, "check", "voxelize", mesh]
    elif step == "visibility":
        # The hidden-samples bits too: the report measures a hough variant
        # against an exact one bit for bit.
        files["shadow"], files["hidden"] = f"{base}.png", f"{base}.npy"
        cmd = [v, "visibility", mesh, "--out-shadow", files["shadow"], "--out-hidden", files["hidden"]]
    elif step == "penumbra":
        files["drawing"] = f"{base}.svg"
        cmd = [v, "penumbra", mesh, "--out", files["drawing"]]
    elif step == "simplify":
        files["mesh"] = f"{base}.{spec['mesh_format']}"
        cmd = [v, "simplify", mesh, "--out", files["mesh"]]
        has_viewcell = any(k in params for k in VIEWCELL_FLAGS)
        if params.get("method", "vd" if has_viewcell else "qem") == "vd":
            # vd's bound is over its mapping: evaluate measures at its pairs.
            files["mapping"] = f"{base}.map"
            cmd += ["--out-mapping", files["mapping"]]
    elif step == "evaluate":
        # The simplification's own input and viewcell, measured independently.
        simplified = upstream["simplified"]
        original = simplified["mesh_in"]
        for key in VIEWCELL_FLAGS:
            if key in simplified["params"] and key not in params:
                params[key] = simplified["params"][key]
        cmd = [v, "simplify", "--evaluate", original, simplified["mesh"]]
        if simplified.get("mapping"):
            cmd += ["--mapping", simplified["mapping"]]
    else:
        raise ValueError(f"unknown step {step}")
    cmd += flags_from_params(params) + ["--threads", str(spec.get("threads", 1)), "--json"]
    return cmd, files, params, mesh


def upstream_state(spec):
    """What this step takes from the steps before it, or why it is skipped."""
    state = {}
    for role, path in spec.get("upstream", {}).items():
        env = read_envelope(path)
        if env["status"] != "ok":
            return None, f"{env['step']} {env['status']}: {env.get('error') or 'no error line'}"
        if role == "mesh":
            state["mesh"] = env["files"]["mesh"]
        elif role == "simplified":
            state["simplified"] = {"mesh": env["files"]["mesh"], "mesh_in": env["mesh_in"], "params": env["params"],
                                   "mapping": env["files"].get("mapping")}
        # role "after": ordering only (check_voxelize after voxelize).
    return state, None


def first_error_line(stderr):
    for line in stderr.splitlines():
        if line.startswith("error:"):
            return line[len("error:"):].strip()
    lines = [l for l in stderr.splitlines() if l.strip()]
    return lines[-1].strip() if lines else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", required=True, help="the job as JSON (written by the Snakefile)")
    ap.add_argument("--threads", type=int, default=1, help="viscell --threads (results do not depend on it)")
    args = ap.parse_args()
    spec = json.loads(args.spec)
    spec["threads"] = args.threads

    envelope = {"asset": spec["asset"], "step": spec["step"], "variant": spec["variant"], "source": spec["mesh"]}
    os.makedirs(os.path.dirname(spec["log"]), exist_ok=True)
    upstream, skipped_because = upstream_state(spec)
    if upstream is None:
        envelope.update(status="skipped", error=skipped_because, exit_code=None, files={}, report=None)
        with open(spec["log"], "w") as log:
            log.write(f"skipped: {skipped_because}\n")
        write_json_atomically(spec["envelope"], envelope)
        return 0

    cmd, files, params, mesh_in = build_command(spec, upstream)
    start = time.monotonic()
    with open(spec["log"], "w") as log:
        log.write("$ " + " ".join(cmd) + "\n")
        log.flush()
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        log.write(proc.stderr)
    wall_ms = (time.monotonic() - start) * 1e3
    try:
        report = json.loads(proc.stdout) if proc.stdout.strip() else None
    except json.JSONDecodeError:
        report = None
    envelope.update(command=cmd, params=params, mesh_in=mesh_in, wall_ms=wall_ms, exit_code=proc.returncode,
                    report=report, files={k: p for k, p in files.items() if os.path.exists(p)})
    if proc.returncode == 0:
        envelope.update(status="ok", error=None)
    elif proc.returncode in ASSET_FAILURES:
        envelope.update(status="failed",
                        error=first_error_line(proc.stderr) or ASSET_FAILURES[proc.returncode])
    else:
        sys.stderr.write(proc.stderr)
        sys.stderr.write(f"viscell_step: {' '.join(cmd)} exited {proc.returncode}; see {spec['log']}\n")
        return proc.returncode or 1
    write_json_atomically(spec["envelope"], envelope)
    return 0


if __name__ == "__main__":
    sys.exit(main())
