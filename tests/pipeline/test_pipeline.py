#!/usr/bin/python3
"""The Snakemake pipelines end to end (scripts/pipeline.sh, pipelines/Snakefile,
pipelines/viscell_step.py, scripts/report.py), on real meshes of shared/data
and one broken file.

Checked against independent facts, not the pipeline's own earlier output:
the voxel grids written (.npy, counted by numpy) hold as many set voxels as
viscell's reports say and as the check recomputed; the broken asset fails
alone with viscell's own error line; Snakemake's own messages for a rerun
("Nothing to be done"), a parameter change (only the changed jobs) and a
cluster run (through a stand-in sbatch that runs each job script); the HTML
report rendered by headless Chromium with no broken picture.

Run by ctest (label pipeline) with VISCELL and VISCELL_SHARED_DATA set.
"""
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
DATA = os.environ.get("VISCELL_SHARED_DATA", os.path.join(REPO, "..", "shared", "data"))
BROKEN = os.path.join(REPO, "tests", "data", "bad", "bad_obj_index_out_of_range.obj")


def run(cmd, cwd, env=None, check_rc=None):
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if check_rc is not None and proc.returncode != check_rc:
        raise AssertionError(f"{cmd} exited {proc.returncode}, expected {check_rc}\n"
                             f"stdout:\n{proc.stdout[-4000:]}\nstderr:\n{proc.stderr[-4000:]}")
    return proc


def job_counts(snakemake_output):
    """{rule: count} from Snakemake's 'Job stats' table."""
    counts = {}
    m = re.search(r"Job stats:\n(.*?)\n\n", snakemake_output + "\n\n", re.S)
    if not m:
        return counts
    for line in m.group(1).splitlines()[2:]:
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit() and parts[0] != "total":
            counts[parts[0]] = int(parts[1])
    return counts


def write_config(path, out, assets, res=(32, 64), extra=""):
    variants = "\n".join(f"      res{r}: {{res: {r}}}" for r in res)
    with open(path, "w") as f:
        f.write(f"""assets: {json.dumps(assets)}
out: {out}
steps: [info, repair, voxelize, check_voxelize]
params:
  repair: {{no-tetgen: true, hausdorff-samples: 2000}}
  voxelize:
    mode: solid
    variants:
{variants}
{extra}""")


@unittest.skipUnless(shutil.which("snakemake"), "snakemake is missing (Debian package snakemake; scripts/setup.sh)")
class PipelineTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="viscell-pipeline-")
        assets = os.path.join(cls.work, "assets")
        os.makedirs(os.path.join(assets, "cad"))
        os.makedirs(os.path.join(assets, "broken"))
        for name in ("spot.obj", "fandisk.obj"):
            shutil.copy(os.path.join(DATA, "cad", name), os.path.join(assets, "cad", name))
        shutil.copy(BROKEN, os.path.join(assets, "broken", "index_out_of_range.obj"))
        cls.config = os.path.join(cls.work, "voxelize.yaml")
        write_config(cls.config, "out", "assets")
        cls.env = dict(os.environ)
        cls.env["VISCELL"] = os.environ.get("VISCELL", os.path.join(REPO, "build", "viscell"))
        cls.first = run([os.path.join(REPO, "scripts", "pipeline.sh"), cls.config, "--cores", "2"], cls.work,
                        cls.env)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.work, ignore_errors=True)

    def envelope(self, asset, step, variant="default", out="out"):
        with open(os.path.join(self.work, out, asset, step, f"{variant}.json")) as f:
            return json.load(f)

    def test_1_broken_asset_fails_alone_with_its_message(self):
        self.assertEqual(self.first.returncode, 3, self.first.stderr[-3000:])
        bad = self.envelope("broken/index_out_of_range.obj", "info")
        self.assertEqual(bad["status"], "failed")
        self.assertEqual(bad["exit_code"], 2)
        self.assertIn("index_out_of_range.obj", bad["error"])
        self.assertIn("out of range", bad["error"])
        for step, variant in (("voxelize", "res32"), ("check_voxelize", "res64")):
            self.assertEqual(self.envelope("broken/index_out_of_range.obj", step, variant)["status"], "skipped")
        with open(os.path.join(self.work, "out", "report", "summary.md")) as f:
            md = f.read()
        self.assertIn("broken/index_out_of_range.obj", md.split("## Steps")[0])
        self.assertIn(bad["error"], md)

    def test_2_every_good_asset_has_its_reports_and_grids(self):
        for asset in ("cad/spot.obj", "cad/fandisk.obj"):
            self.assertEqual(self.envelope(asset, "info")["status"], "ok")
            rep = self.envelope(asset, "repair")
            self.assertEqual(rep["status"], "ok")
            self.assertTrue(os.path.exists(rep["files"]["mesh"]))
            for res in (32, 64):
                vox = self.envelope(asset, "voxelize", f"res{res}")
                chk = self.envelope(asset, "check_voxelize", f"res{res}")
                self.assertEqual(vox["status"], "ok")
                self.assertEqual(chk["status"], "ok")
                self.assertEqual(vox["mesh_in"], rep["files"]["mesh"])  # the repaired mesh, not the input
                grid = np.load(vox["files"]["grid"])
                self.assertEqual(grid.shape, (res, res, res))
                self.assertEqual(int(grid.sum()), vox["report"]["set_voxels"])
                self.assertEqual(chk["report"]["set_voxels"], vox["report"]["set_voxels"])
                self.assertEqual(chk["report"]["classes"]["ours_wrong"], 0)
        with open(os.path.join(self.work, "out", "report", "summary.csv")) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), 3 * (2 + 2 * 2))
        self.assertEqual(sum(r["status"] == "failed" for r in rows), 2)  # its info and repair

    def test_3_rerun_does_nothing(self):
        again = run(["snakemake", "-s", os.path.join(REPO, "pipelines", "Snakefile"), "--configfile", self.config,
                     "--cores", "2"], self.work, self.env, 0)
        self.assertIn("Nothing to be done", again.stdout + again.stderr)

    def test_4_changed_parameter_reruns_only_its_jobs(self):
        changed = os.path.join(self.work, "changed.yaml")
        write_config(changed, "out", "assets", res=(32, 48))
        dry = run(["snakemake", "-s", os.path.join(REPO, "pipelines", "Snakefile"), "--configfile", changed,
                   "--cores", "2", "-n"], self.work, self.env, 0)
        counts = job_counts(dry.stdout)
        # res48 is new for three assets; res32 is unchanged; the report follows.
        self.assertEqual(counts.get("voxelize"), 3, dry.stdout[-3000:])
        self.assertEqual(counts.get("check_voxelize"), 3)
        self.assertNotIn("repair", counts)
        param = os.path.join(self.work, "param.yaml")
        write_config(param, "out", "assets", extra="  check_voxelize: {rules: exact}\n")
        dry = run(["snakemake", "-s", os.path.join(REPO, "pipelines", "Snakefile"), "--configfile", param,
                   "--cores", "2", "-n"], self.work, self.env, 0)
        counts = job_counts(dry.stdout)
        self.assertEqual(counts.get("check_voxelize"), 6, dry.stdout[-3000:])
        self.assertNotIn("voxelize", counts)

    def test_5_retry_failed_redoes_the_failure_only(self):
        dry = run([os.path.join(REPO, "scripts", "pipeline.sh"), self.config, "--retry-failed", "-n"], self.work,
                  self.env)
        counts = job_counts(dry.stdout)
        # The broken asset's failed info and repair, the skipped steps after them, the report.
        self.assertEqual(counts, {"info": 1, "repair": 1, "voxelize": 2, "check_voxelize": 2, "report": 1, "all": 1},
                         dry.stdout[-3000:])

    def test_6_cluster_submission(self):
        out = "out-cluster"
        config = os.path.join(self.work, "cluster.yaml")
        write_config(config, out, "assets/cad/spot.obj", res=(32,))
        dry = run([os.path.join(REPO, "scripts", "pipeline.sh"), config, "--profile",
                   os.path.join(REPO, "pipelines", "profiles", "slurm"), "-n"], self.work, self.env, 0)
        self.assertEqual(job_counts(dry.stdout).get("voxelize"), 1, dry.stdout[-3000:])
        env = dict(self.env)
        env["PATH"] = HERE + os.pathsep + env["PATH"]  # tests/pipeline/sbatch: runs each job script here
        env["SBATCH_LOG"] = os.path.join(self.work, "sbatch.log")
        run([os.path.join(REPO, "scripts", "pipeline.sh"), config, "--profile",
             os.path.join(REPO, "pipelines", "profiles", "slurm"), "--latency-wait", "5"], self.work, env, 0)
        with open(env["SBATCH_LOG"]) as f:
            lines = f.read().splitlines()
        self.assertEqual(len(lines), 4, lines)  # info, repair, voxelize, check_voxelize (report runs locally)
        for rule in ("info", "repair", "voxelize", "check_voxelize"):
            self.assertTrue(any(f"--job-name=viscell-{rule} " in l for l in lines), lines)
        self.assertTrue(all("--cpus-per-task=1 --mem=4000M --time=60" in l for l in lines), lines)
        vox = self.envelope("spot.obj", "voxelize", "res32", out=out)
        self.assertEqual(int(np.load(vox["files"]["grid"]).sum()), vox["report"]["set_voxels"])

    @unittest.skipUnless(shutil.which("chromium"), "chromium is missing (Debian package chromium; scripts/setup.sh)")
    def test_2b_report_renders(self):
        html = os.path.join(self.work, "out", "report", "report.html")
        shot = os.path.join(self.work, "report.png")
        r = run([os.path.join(REPO, "scripts", "screenshot_report.sh"), html, shot], self.work, self.env, 0)
        m = re.search(r"images=(\d+) broken=(\d+) plots=(\d+)", r.stdout)
        self.assertIsNotNone(m, r.stdout)
        images, broken, plots = map(int, m.groups())
        self.assertEqual(broken, 0)
        self.assertGreaterEqual(plots, 1)  # the voxelize error against time
        self.assertGreaterEqual(images, plots + 4)  # and one slice picture per grid
        self.assertGreater(os.path.getsize(shot), 10000)


if __name__ == "__main__":
    unittest.main(verbosity=2)
