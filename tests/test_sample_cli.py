"""`unihm-eval sample` end to end on small random-weight checkpoints written by the PyTorch twin."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import unihm_eval as ue  # noqa: E402
from model.reference import unihm as twin  # noqa: E402
from test_sampler_parity import HOI, SMALL  # noqa: E402

PROMPTS = ["a person walks forward", "# a comment line", "", "60|a person jumps", "a person sits down",
           "a person turns left", "40 | a person waves", "a person runs", "a person picks up the box", "a person"]


def run(cli, *args, env=None):
    return subprocess.run([cli, *map(str, args)], capture_output=True, text=True, env=env)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("sample_cli")
    twin.UniHM.from_config(SMALL, seed=3).export(str(d / "small.safetensors"))
    twin.UniHM.from_config(HOI, seed=4).export(str(d / "hoi.safetensors"))
    (d / "prompts.txt").write_text("\n".join(PROMPTS) + "\n")
    return d


def test_sample_writes_a_motion_set_that_scores(cli, files, tmp_path):
    out = tmp_path / "gen.npz"
    r = run(cli, "sample", "--weights", files / "small.safetensors", "--texts", files / "prompts.txt", "--seed", 1,
            "--out", out, "--frames", 50)
    assert r.returncode == 0, r.stderr
    assert "backbone" in r.stderr and "denoiser" in r.stderr  # the per-stage breakdown
    s = ue.load_motion_set(str(out))
    texts = [p.split("|")[-1].strip() for p in PROMPTS if p and not p.startswith("#")]
    assert list(s["texts"]) == texts
    assert s["lengths"].tolist() == [50, 60, 50, 50, 40, 50, 50, 50]
    assert s["joints"].shape == (8, 60, 22, 3) and s["fps"] == 30
    assert s["body_pose"].shape == (8, 60, 63) and s["root_trans"].shape == (8, 60, 3)
    # the same as the Python face with the same seed (prompt i = sample index i)
    sampler = ue.Sampler(str(files / "small.safetensors"))
    py = sampler.sample(texts[1], seed=1, frames=60)
    first = sampler.sample([texts[0]], seed=1, frames=50)
    np.testing.assert_array_equal(s["joints"][0, :50], first["joints"][0])
    assert not np.array_equal(s["joints"][1, :60], py["joints"])  # index 1, not index 0, keys prompt 1's noise
    # scores (weight-free features; the set against itself). The test sampler's weights are random, so its
    # bodies are not plausible (bone lengths follow no skeleton): the checks are bypassed, not loosened.
    res = tmp_path / "r.json"
    r = run(cli, "score", "--gt", out, "--gen", out, "--features", "kinetic", "--replications", 2, "--batch-size", 4,
            "--diversity-times", 3, "--out", res, "--quiet", "--no-plausibility-check")
    assert r.returncode == 0, r.stderr
    metrics = json.loads(res.read_text())["rows"][0]["metrics"]
    assert "fid" in metrics and np.isfinite(metrics["fid"]["mean"])


def test_sample_is_bit_identical_across_threads(cli, files, tmp_path):
    outs = []
    for threads in (1, 2):
        out = tmp_path / f"t{threads}.npz"
        r = run(cli, "sample", "--weights", files / "small.safetensors", "--texts", files / "prompts.txt", "--seed", 5,
                "--out", out, "--threads", threads, "--top-k", 4, "--temperature", 0.9)
        assert r.returncode == 0, r.stderr
        outs.append(np.load(out))
    for key in ("joints", "body_pose", "root_trans", "root_orient"):
        np.testing.assert_array_equal(outs[0][key], outs[1][key])


def test_sample_with_object_scene_and_waypoints(cli, files, tmp_path):
    mesh = tmp_path / "box.obj"
    v = [(x, y, z) for x in (-0.2, 0.2) for y in (0, 0.4) for z in (-0.2, 0.2)]
    faces = [(1, 2, 4), (1, 4, 3), (5, 7, 8), (5, 8, 6), (1, 5, 6), (1, 6, 2), (3, 4, 8), (3, 8, 7), (1, 3, 7),
             (1, 7, 5), (2, 6, 8), (2, 8, 4)]
    mesh.write_text("".join(f"v {a} {b} {c}\n" for a, b, c in v) + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    scene = tmp_path / "room.npy"
    np.save(scene, np.random.default_rng(0).random((16, 8, 12)) < 0.2)
    way = tmp_path / "way.npy"
    np.save(way, np.zeros((2, 12), np.float32))
    (tmp_path / "p.txt").write_text("a person picks up the box\na person lifts the box\n")
    out = tmp_path / "hoi.npz"
    r = run(cli, "sample", "--weights", files / "hoi.safetensors", "--texts", tmp_path / "p.txt", "--object", mesh,
            "--scene", scene, "--waypoints", way, "--frames", 45, "--out", out)
    assert r.returncode == 0, r.stderr
    s = ue.load_motion_set(str(out))
    assert list(s["object_name"]) == ["box", "box"] and list(s["scene_name"]) == ["room", "room"]
    assert s["object_trans"].shape == (2, 45, 3) and s["object_rot"].shape == (2, 45, 3, 3)
    rot = s["object_rot"].reshape(-1, 3, 3).astype(np.float64)
    np.testing.assert_allclose(rot @ np.swapaxes(rot, 1, 2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-5)
    # object points are sampled deterministically: the same run gives the same file
    out2 = tmp_path / "hoi2.npz"
    assert run(cli, "sample", "--weights", files / "hoi.safetensors", "--texts", tmp_path / "p.txt", "--object", mesh,
               "--scene", scene, "--waypoints", way, "--frames", 45, "--out", out2).returncode == 0
    np.testing.assert_array_equal(np.load(out)["joints"], np.load(out2)["joints"])


@pytest.mark.parametrize("problem", ["weights", "truncated_weights", "empty_prompts", "long_prompt", "waypoints",
                                     "missing_object", "object_without_encoder", "margin_without_scene"])
def test_bad_inputs_exit_2_naming_file_and_problem(cli, files, tmp_path, problem):
    weights, prompts = files / "small.safetensors", files / "prompts.txt"
    extra, expect = [], []
    if problem == "weights":
        weights = tmp_path / "bad.safetensors"
        weights.write_bytes(b"not a safetensors file at all")
        expect = ["bad.safetensors"]
    elif problem == "truncated_weights":
        weights = tmp_path / "cut.safetensors"
        data = (files / "small.safetensors").read_bytes()
        weights.write_bytes(data[: len(data) - 100])
        expect = ["cut.safetensors"]
    elif problem == "empty_prompts":
        prompts = tmp_path / "empty.txt"
        prompts.write_text("# nothing\n\n")
        expect = ["empty.txt", "no prompts"]
    elif problem == "long_prompt":
        prompts = tmp_path / "long.txt"
        prompts.write_text("a person walks\n999|a person runs for a long time\n")
        expect = ["long.txt", "line 2", "999 frames"]
    elif problem == "waypoints":
        way = tmp_path / "way.npy"
        np.save(way, np.zeros((3, 5), np.float32))
        extra = ["--waypoints", way]
        expect = ["way.npy", "(7, 6)"]
    elif problem == "missing_object":
        weights = files / "hoi.safetensors"
        extra = ["--object", tmp_path / "nope.obj"]
        expect = ["nope.obj"]
    elif problem == "object_without_encoder":
        mesh = tmp_path / "tri.obj"
        mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        extra = ["--object", mesh]
        expect = ["no object encoder"]
    elif problem == "margin_without_scene":  # the margin would have no room to keep clear of
        extra = ["--clearance-margin", 0.3]
        expect = ["--clearance-margin", "needs --scene"]
    out = tmp_path / "gen.npz"
    r = run(cli, "sample", "--weights", weights, "--texts", prompts, "--out", out, "--frames", 196, *extra)
    assert r.returncode == 2, (r.returncode, r.stderr)
    for word in expect:
        assert word in r.stderr, r.stderr
    assert not out.exists()
    assert not list(tmp_path.glob("gen*"))  # nothing half-written
